"""The FMU of the generated controller: it validates, and its co-simulation is the library's run.

Needs CasADi, a C compiler and FMPy (the [fmu] extra); skips, saying which, without them.
"""

import shutil
import zipfile

import numpy as np
import pytest

pytest.importorskip("casadi", reason="tracing the controller needs CasADi: pip install '.[fast]'")
pytest.importorskip("fmpy", reason="the FMU needs FMPy: pip install '.[fmu]'")
if shutil.which("cc") is None and shutil.which("gcc") is None:
    pytest.skip("no C compiler (cc) on this machine", allow_module_level=True)

from fmpy.validation import validate_fmu  # noqa: E402

import tceas_ctrl as tc  # noqa: E402
from tceas_ctrl.codegen import digital_step  # noqa: E402
from tceas_ctrl.codegen.command import codegen_loop  # noqa: E402
from tceas_ctrl.codegen.fmu import write_fmu  # noqa: E402
from tceas_ctrl.codegen.pil import FMUController, fmu_run  # noqa: E402
from tceas_ctrl.params import DigitalParams  # noqa: E402

HARDWARE = DigitalParams(rate=10000.0, encoder_bits=20, speed_estimator="observer",
                         delay_samples=1, voltage_limit=(600.0, 700.0))


@pytest.fixture(scope="module")
def generated(tmp_path_factory):
    loop = codegen_loop("ARSTC", HARDWARE)
    step = digital_step(loop)
    return loop, step, write_fmu(step, tmp_path_factory.mktemp("fmu"))


def test_the_fmu_validates_and_holds_its_sources_and_binary(generated):
    _, _, path = generated
    assert validate_fmu(path) == []
    names = set(zipfile.ZipFile(path).namelist())
    assert {"modelDescription.xml", "binaries/linux64/tceas_controller.so",
            "sources/fmu.c", "sources/tceas_controller.c", "sources/tceas_controller.h",
            "sources/fmi2Functions.h"} <= names
    xml = zipfile.ZipFile(path).read("modelDescription.xml").decode()
    assert 'name="controller_k1h" valueReference=' in xml and 'variability="tunable"' in xml
    assert 'stepSize="0.0001"' in xml and 'canHandleVariableCommunicationStepSize="false"' in xml


def test_its_cosimulation_is_the_simulated_controllers_run(generated):
    # the library gives the simulated controller's run bit for bit (test_codegen): the FMU
    # is checked against the simulated controller here
    loop, step, path = generated
    fmu = FMUController(path, step)
    try:
        resp = fmu_run(loop, fmu, T=10.0)
    finally:
        fmu.close()
    metrics = tc.tracking_metrics(resp).to_dict()
    simulated = tc.simulate_sampled(loop, T=10.0)
    expected = tc.tracking_metrics(simulated).to_dict()
    for axis in ("h", "a"):
        for m in ("Me", "Ae", "Se"):
            assert metrics[axis][m] == pytest.approx(expected[axis][m], rel=1e-9)
    for name in ("uh", "ua"):
        np.testing.assert_allclose(resp.sampled.outputs[resp.sampled.output_labels.index(name)],
                                   simulated.sampled.outputs[
                                       simulated.sampled.output_labels.index(name)],
                                   rtol=1e-9, atol=1e-9)


def test_the_fmu_refuses_another_step_and_instances_are_apart(generated):
    _, step, path = generated
    one, two = FMUController(path, step), FMUController(path, step)
    try:
        r = [0.0] * 6
        y1 = one.outputs_at(0.0, [0.01, 0.02] + r)
        y2 = two.outputs_at(0.0, [0.0, 0.0] + r)
        assert not np.array_equal(y1, y2)
        with pytest.raises(Exception, match=r"fmi2DoStep failed with status 3 \(error\)"):
            one.slave.doStep(currentCommunicationPoint=1e-4, communicationStepSize=2e-4)
        with pytest.raises(RuntimeError, match="asked twice at t = 0.0 s with other inputs"):
            two.outputs_at(0.0, [0.5, 0.0] + r)
    finally:
        one.close(), two.close()
