"""The generated C controller: traced from the kernels, built with -Werror, verified in the loop.

Needs CasADi (the [fast] extra) and a C compiler; skips, saying which, without them.
"""

import shutil
import subprocess

import numpy as np
import pytest

pytest.importorskip("casadi", reason="tracing the controller needs CasADi: pip install '.[fast]'")
if shutil.which("cc") is None and shutil.which("gcc") is None:
    pytest.skip("no C compiler (cc) on this machine", allow_module_level=True)

import tceas_ctrl as tc  # noqa: E402
from tceas_ctrl.codegen import CController, build_shared, digital_step, write_library  # noqa: E402
from tceas_ctrl.codegen.command import AGREEMENT, codegen_loop, generate_controller  # noqa: E402
from tceas_ctrl.codegen.library import source_text  # noqa: E402
from tceas_ctrl.codegen.pil import compare_runs  # noqa: E402
from tceas_ctrl.params import ControllerGains, DigitalParams  # noqa: E402

#: The issue's configuration: 20-bit encoder, observer, one sample of delay, a limit reached.
HARDWARE = DigitalParams(rate=10000.0, encoder_bits=20, speed_estimator="observer",
                         delay_samples=1, voltage_limit=(600.0, 700.0))


@pytest.fixture(scope="module")
def arstc():
    loop = codegen_loop("ARSTC", HARDWARE)
    return loop, digital_step(loop)


def test_the_traced_step_is_the_simulated_controller(arstc, rng):
    loop, step = arstc
    assert step.input_labels == ("qh", "qa") and step.fixed_blocks == ("encoder",)
    for _ in range(5):
        x = step.initial_state + rng.normal(0.0, 1e-3, step.initial_state.size)
        u, r = rng.normal(0.1, 0.05, 2), rng.normal(0.0, 0.2, 6)
        full = np.concatenate([u])
        x_next, y = step.evaluate(x, u, r)
        # the simulated diagram computes its command from t: compare at a time, with its r
        t = float(rng.uniform(0.0, 10.0))
        y_sim = loop.digital.output(t, x, full)
        r_sim = [y_sim[loop.digital.output_labels.index(s)] for s in step.reference_labels]
        x_next, y = step.evaluate(x, u, r_sim)
        np.testing.assert_array_equal(y, y_sim)
        np.testing.assert_array_equal(x_next, loop.digital.dynamics(t, x, full))


@pytest.mark.parametrize("precision", ["double", "single"])
def test_the_library_builds_with_no_warning_and_with_its_makefile(arstc, precision, tmp_path):
    _, step = arstc
    files = write_library(step, tmp_path, precision)
    assert set(files) == {"tceas_controller.h", "tceas_controller.c", "Makefile", "README.md"}
    source = (tmp_path / "tceas_controller.c").read_text()
    assert "#include <math.h>" in source and "malloc" not in source and "static " not in source
    assert [line for line in source.splitlines() if line.startswith("#include")] == [
        "#include <math.h>", '#include "tceas_controller.h"']
    build_shared(tmp_path)                         # raises on any warning (-Werror and stderr)
    if precision == "single":
        assert "tanhf(" in source and "double" not in source.split("*/", 1)[1]
    if shutil.which("make"):
        done = subprocess.run(["make"], cwd=tmp_path, capture_output=True, text=True)
        assert done.returncode == 0 and not done.stderr, done.stderr
        assert (tmp_path / "libtceas_controller.a").is_file()


@pytest.mark.parametrize("controller", ["ARSTC", "ARSC", "ARC"])
def test_in_the_loop_the_c_controller_is_the_simulated_one(controller, tmp_path):
    loop = codegen_loop(controller, HARDWARE)
    step = digital_step(loop)
    write_library(step, tmp_path)
    c = CController(build_shared(tmp_path), step)
    np.testing.assert_array_equal(c.initial_state(), step.initial_state)
    agreement = compare_runs(loop, c, T=10.0)
    assert agreement.samples == 100000
    assert agreement.voltage_gap <= AGREEMENT and agreement.metric_gap <= AGREEMENT
    resp = tc.simulate_sampled(loop, T=10.0)
    sat = resp.sampled.outputs[resp.sampled.output_labels.index("sat_a")]
    assert sat.mean() > 0.001                     # the limit is reached


def test_a_change_to_a_kernel_changes_the_generated_code(monkeypatch):
    from tceas_ctrl.blocks import digital as blocks
    before = source_text(digital_step(codegen_loop("ARSTC", HARDWARE)), "double")

    def half_limit(t, x, u, k, xp):               # a kernel that limits at half the voltage
        uh, ua = xp.clip(u[0], -0.5 * k[0], 0.5 * k[0]), xp.clip(u[1], -0.5 * k[1], 0.5 * k[1])
        return (uh, ua, xp.where(uh != u[0], 1.0, 0.0), xp.where(ua != u[1], 1.0, 0.0))

    monkeypatch.setattr(blocks, "limit_outputs", half_limit)
    after = source_text(digital_step(codegen_loop("ARSTC", HARDWARE)), "double")
    assert after != before and "0.5" in after


def test_a_tuned_parameter_is_the_gain_it_names(tmp_path):
    loop = codegen_loop("ARSC", DigitalParams())
    step = digital_step(loop)
    write_library(step, tmp_path)
    c = CController(build_shared(tmp_path), step)
    c.params.controller_k1h *= 2.0
    doubled = digital_step(tc.sampled_loop("ARSC", "servo", digital=DigitalParams(),
                                           gains=ControllerGains(k1=(10000.0, 8500.0))))
    x, u, r = c.initial_state(), [0.01, 0.02, 0.1, 0.2], [0.02, 0.01, 0.0, 0.0, 0.0, 0.0]
    _, y = c.step(x, u, r)
    _, y_ref = doubled.evaluate(x, u, r)
    np.testing.assert_allclose(y, [y_ref[step.output_labels.index(s)] for s in c.output_labels],
                               rtol=1e-15)


def test_the_command_writes_the_library_and_its_report(tmp_path, capsys):
    from tceas_ctrl.cli import main
    out = tmp_path / "c"
    assert main(["codegen", "--out", str(out), "--encoder-bits", "20", "--velocity", "observer",
                 "--delay-samples", "1", "--voltage-limit", "600", "700", "--T", "0.5",
                 "--precision", "single"]) == 0
    printed = capsys.readouterr().out
    assert "in the loop, double precision within 0 of the simulated voltages" in printed
    report = (out / "codegen_report.md").read_text()
    assert "| single |" in report and "C, single" in report
    assert "within 1e-09 (bitwise): yes" in report
    assert "typedef float tceas_real;" in (out / "tceas_controller.h").read_text()
    readme = (out / "README.md").read_text()
    assert "| `in->qh` | qh | rad |" in readme and "| `out->uh` | uh | V |" in readme


@pytest.mark.parametrize("argv, message", [
    (["--rate", "0"], "argument --rate: '0' is not allowed"),
    (["--encoder-bits", "0"], "argument --encoder-bits: '0' is not allowed"),
    (["--velocity", "magic"], "argument --velocity: invalid choice: 'magic'"),
    (["--precision", "quad"], "argument --precision: invalid choice: 'quad'"),
    (["--voltage-limit", "600"], "argument --voltage-limit: expected 2 arguments"),
])
def test_bad_options_get_one_line(argv, message, tmp_path, capsys):
    from tceas_ctrl.cli import main
    with pytest.raises(SystemExit):
        main(["codegen", "--out", str(tmp_path / "c"), *argv])
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


@pytest.mark.parametrize("argv, message", [
    (["--encoder-bits", "40"], "encoder_bits = 40 is not allowed"),
    (["--rate", "100", "--velocity", "filtered"], None),
    (["--T", "0.0005"], "--T 0.0005 is not allowed"),
    (["--controller", "PID"], "--controller 'PID' is not allowed: must be one of ARSTC, ARSC"),
    (["--controller", "user_controllers:make_pd", "--gain-scale", "2"],
     "gain_scale = 2.0 is not allowed with your controller"),
])
def test_bad_values_get_one_line(argv, message, tmp_path, capsys):
    from tceas_ctrl.cli import main
    code = main(["codegen", "--out", str(tmp_path / "c"), "--no-verify", *argv])
    err = capsys.readouterr().err
    if message is None:
        assert code == 0
    else:
        assert code == 2 and message in err and "Traceback" not in err


def test_encoder_noise_is_refused():
    loop = tc.sampled_loop("ARSTC", digital=DigitalParams(encoder_bits=20, encoder_noise=1e-6))
    with pytest.raises(ValueError, match=r"encoder_noise = 1e-06 is not allowed for generated"):
        digital_step(loop)


def test_generate_controller_refuses_a_bad_precision(tmp_path):
    with pytest.raises(ValueError, match=r"precision = 'half' is not allowed"):
        generate_controller(tmp_path, precision="half", verify=False)


def test_the_fmu_without_fmpy_says_what_to_install(monkeypatch):
    import sys

    from tceas_ctrl.codegen.fmu import fmi_headers
    monkeypatch.setitem(sys.modules, "fmpy", None)
    with pytest.raises(OSError, match=r'--fmu needs FMPy .*pip install "tceas-ctrl\[fmu\]"'):
        fmi_headers()


def test_your_controller_is_generated_and_verified_too(tmp_path):
    loop = codegen_loop("user_controllers:make_pd", HARDWARE)
    step = digital_step(loop)
    assert {"pd_kp_h", "pd_kd_h"} <= {p.name for p in step.parameters if p.tunable}
    write_library(step, tmp_path)
    agreement = compare_runs(loop, CController(build_shared(tmp_path), step), T=2.0)
    assert agreement.voltage_gap <= AGREEMENT and agreement.metric_gap <= AGREEMENT
