"""What tceas-ctrl assumes about python-control and SciPy: fails loudly if it changes.

:mod:`tceas_ctrl._compat` reads ``syslist``, ``connect_map``, ``input_map``,
``output_map`` and ``params`` of an interconnected system. These tests check
the meaning of that layout against python-control's own evaluation on a
diagram with gains, sums, external inputs and outputs taken from block
inputs, so a python-control release that lays it out differently fails here
first, with a message that names the attribute.
"""

import warnings

import control as ct
import numpy as np
import pytest

from tceas_ctrl._compat import SUPPORTED_CONTROL, block_functions, interconnect_layout
from tceas_ctrl.engine import compile_loop


def _diagram():
    integrator = ct.nlsys(lambda t, x, u, p: [u[0] - p["a"] * x[0], u[1]], None,
                          inputs=["e", "w"], outputs=["y1", "y2"], states=["x1", "x2"],
                          name="integrator", params={"a": 2.0})
    gain = ct.nlsys(None, lambda t, x, u, p: [3.0 * u[0] + np.sin(t), u[1] * u[0]],
                    inputs=["y1", "r"], outputs=["g1", "g2"], name="gain")
    lti = ct.ss([[-1.0]], [[1.0, 0.5]], [[2.0]], [[0.0, 0.1]], inputs=["g1", "g2"],
                outputs=["z"], states=["s"], name="lti")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return ct.interconnect(
            [integrator, gain, lti],
            connections=[["integrator.e", "-gain.g1", ("lti", "z", 0.5)],
                         ["integrator.w", "lti.z"], ["gain.y1", "integrator.y1"],
                         ["lti.g1", "gain.g1"], ["lti.g2", "gain.g2"]],
            inplist=[["gain.r"]], inputs=["r"],
            outlist=["integrator.y1", ("lti", "z", -2.0), "gain.r", "gain.g2"],
            outputs=["y", "mz", "r_seen", "g2"])


def test_supported_python_control():
    assert tuple(int(p) for p in ct.__version__.split(".")[:2]) == SUPPORTED_CONTROL


def test_layout_means_what_the_compiled_loop_assumes(rng):
    sys = _diagram()
    layout = interconnect_layout(sys)
    assert [b.name for b in layout.blocks] == ["integrator", "gain", "lti"]
    assert layout.params["a"] == 2.0
    compiled = compile_loop(sys)
    for _ in range(5):
        t, x, u = rng.uniform(0, 3), rng.normal(size=sys.nstates), rng.normal(size=1)
        np.testing.assert_allclose(compiled.rhs(t, x, u), sys.dynamics(t, x, u), rtol=1e-13)
        np.testing.assert_allclose(compiled.output(t, x, u), sys.output(t, x, u), rtol=1e-13)


def test_a_changed_layout_fails_loudly():
    sys = _diagram()
    sys.connect_map = sys.connect_map[:, :-1]      # what a different layout would look like
    with pytest.raises(TypeError, match=r"InterconnectedSystem\.connect_map is ndarray of "
                                        r"shape .* expected an array of shape"):
        interconnect_layout(sys)


def test_block_functions_pass_the_diagram_params():
    block = ct.nlsys(lambda t, x, u, p: [p["k"] * u[0]], lambda t, x, u, p: [p["k"] * x[0]],
                     inputs=["u"], outputs=["y"], states=["x"], params={"k": 1.0}, name="b")
    update, output = block_functions(block, {"k": 5.0})
    assert update(0.0, [1.0], [2.0]) == [10.0] and output(0.0, [1.0], [0.0]) == [5.0]


def test_user_blocks_are_not_touched():
    """The compiled engine calls a user block's functions with the diagram's merged
    parameters (as python-control does) without python-control's per-call refresh of the
    block's ``_current_params``, read here only to check that it stays as it was."""
    a = ct.nlsys(lambda t, x, u, p: [p["k"] * u[0] - x[0]], lambda t, x, u, p: [x[0]],
                 inputs=["u"], outputs=["y"], states=["x"], params={"k": 2.0}, name="a")
    b = ct.nlsys(None, lambda t, x, u, p: [1.0 + 0.0 * u[0]], inputs=["y"], outputs=["u"],
                 params={"k": 5.0}, name="b")
    diagram = ct.interconnect([a, b], inputs=[], outputs=["y"])
    before = dict(a._current_params)
    compiled = compile_loop(diagram, feedthrough={"a": False})
    fast = compiled.rhs(0.0, [1.0])
    assert dict(a._current_params) == before
    np.testing.assert_array_equal(fast, diagram.dynamics(0.0, [1.0], []))   # the merged k
    assert dict(a._current_params) != before       # python-control's own call refreshes it


def test_scipy_bdf_still_factors_through_lu_and_solve_lu():
    """DirectLU replaces BDF's ``lu``/``solve_lu`` attributes and counts ``nlu``."""
    import scipy.integrate
    from tceas_ctrl._compat import SOLVE_IVP_METHODS

    plain = scipy.integrate.BDF(lambda t, y: -y, 0.0, np.ones(3), 1.0)
    for name in ("lu", "solve_lu", "nlu", "J", "y"):
        assert hasattr(plain, name), f"scipy BDF has no attribute {name!r} any more"
    ours = SOLVE_IVP_METHODS["BDF"](lambda t, y: -y, 0.0, np.ones(3), 1.0)
    assert ours.lu is not plain.lu
    while ours.status == "running":
        ours.step()
    assert ours.status == "finished" and ours.nlu > 0
    assert abs(ours.y[0] - np.exp(-1.0)) < 1e-3


def test_scipy_ode_solvers_still_step_as_finish_at_bound_expects():
    """FinishAtBound reads ``status``, ``t``, ``t_bound`` and ``direction`` after ``step()``."""
    from tceas_ctrl._compat import SOLVE_IVP_METHODS
    for name, cls in SOLVE_IVP_METHODS.items():
        solver = cls(lambda t, y: -y, 0.0, np.ones(2), 0.1)
        for attr in ("status", "t", "t_bound", "direction"):
            assert hasattr(solver, attr), f"scipy {name} has no attribute {attr!r} any more"
        while solver.status == "running":
            assert solver.step() is None
        assert solver.status == "finished" and solver.t == 0.1


def test_the_process_pool_still_has_the_manager_thread_we_join():
    """tceas_ctrl._compat.join_pool_manager waits for it after an interrupted pool."""
    import threading
    from concurrent.futures import ProcessPoolExecutor
    with ProcessPoolExecutor(1) as pool:
        pool.submit(int).result()
        assert isinstance(pool._executor_manager_thread, threading.Thread)
