"""Simulation: the paper's runs, converged metrics, clear failures."""

import math

import numpy as np
import pytest

import tceas_ctrl as tc
from tceas_ctrl.blocks import disturbance_block, lugre_friction_block

TIGHTER = {"rtol": tc.DEFAULT_SOLVER["rtol"] / 10,
           "atol": {k: v / 10 for k, v in tc.DEFAULT_SOLVER["atol"].items()}}


def _signal(resp, name):
    return resp.outputs[resp.output_labels.index(name)]


@pytest.fixture(scope="module")
def paper_runs():
    """The paper's six 10 s runs with the default settings (no disturbance)."""
    return {(c, r): tc.simulate(tc.closed_loop(c, r), T=10.0)
            for c in ("ARSTC", "ARSC", "ARC") for r in ("positioning", "servo")}


@pytest.mark.parametrize("controller", ["ARSTC", "ARSC", "ARC"])
@pytest.mark.parametrize("reference", ["positioning", "servo"])
def test_paper_runs_complete_and_stay_bounded(paper_runs, controller, reference):
    resp = paper_runs[(controller, reference)]
    assert resp.time[-1] == 10.0 and resp.time.size == 10001
    assert resp.solver["t_reached"] == pytest.approx(10.0)
    for name in ("z1h", "z1a"):
        assert np.max(np.abs(_signal(resp, name))) < 1e-6          # rad
    assert np.max(np.abs(_signal(resp, "uh"))) < 100.0               # V
    assert np.max(np.abs(_signal(resp, "ua"))) < 2000.0
    # the plant reached the command
    assert _signal(resp, "qa")[-1] == pytest.approx(_signal(resp, "xda")[-1], abs=1e-8)
    if controller != "ARSC":
        box = tc.AdaptationParams()
        theta = np.vstack([_signal(resp, f"thetahat[{i}]") for i in range(6)])
        assert np.all(theta >= np.array(box.theta_min)[:, None])
        assert np.all(theta <= np.array(box.theta_max)[:, None])
    m = tc.tracking_metrics(resp)
    assert all(math.isfinite(v) and v > 0 for axis in m.to_dict().values()
               for v in axis.values())


def test_adaptation_learns_the_friction_with_a_large_gamma():
    """With the paper's Gamma the estimates barely move in 10 s (spec section 12); with
    Gamma scaled by 1e12 they approach the true friction, inside the box, and ARSTC's
    error falls far below ARSC's."""
    gamma = 1e12 * np.array(tc.AdaptationParams().gamma)
    fast = tc.AdaptationParams(gamma=gamma)
    arstc = tc.simulate(tc.closed_loop("ARSTC", "servo", adaptation_params=fast), T=10.0)
    arsc = tc.simulate(tc.closed_loop("ARSC", "servo"), T=10.0)
    late = (6.0, 10.0)
    m_arstc = tc.tracking_metrics(arstc, window=late)
    m_arsc = tc.tracking_metrics(arsc, window=late)
    assert m_arstc.h.Ae < 0.1 * m_arsc.h.Ae and m_arstc.a.Ae < 0.1 * m_arsc.a.Ae
    # the raw states (not the clipped outputs) stay in the box
    box = tc.AdaptationParams()
    states = arstc.states[4:10]
    assert np.all(states >= np.array(box.theta_min)[:, None] - 1e-9)
    assert np.all(states <= np.array(box.theta_max)[:, None] + 1e-9)
    # and the estimates moved towards the truth: the friction error shrank
    theta = tc.FrictionParams().theta
    assert np.linalg.norm(states[:, -1] - theta) < 0.8 * np.linalg.norm(states[:, 0] - theta)


def test_paper_gamma_barely_moves_the_estimates(paper_runs):
    resp = paper_runs[("ARSTC", "positioning")]
    moved = np.abs(resp.states[4:10, -1] - resp.states[4:10, 0])
    assert np.all(moved < 1e-6)


def test_arc_error_is_larger_than_arstc_under_a_disturbance():
    dist = dict(dh=lambda t: 2e4 * math.sin(20 * t), da=lambda t: 1e4 * math.sin(15 * t))
    metrics = {c: tc.tracking_metrics(tc.simulate(
        tc.closed_loop(c, "positioning", disturbance_block(**dist)), T=2.0))
        for c in ("ARSTC", "ARC")}
    for axis in ("h", "a"):
        arstc, arc = getattr(metrics["ARSTC"], axis), getattr(metrics["ARC"], axis)
        assert arc.Me > 1.5 * arstc.Me and arc.Ae > 1.5 * arstc.Ae
    # the quasi-static prediction z1 = D / (k1 (k2 + k2s)) for the elevation
    M11 = tc.model.matrices([0.1, 0.6], [0, 0])[0][0, 0]
    assert metrics["ARSTC"].h.Me == pytest.approx(2e4 / M11 / (5000 * 2200) * 1e3, rel=0.1)


@pytest.mark.parametrize("reference", ["positioning", "servo"])
def test_metrics_are_converged_in_the_tolerances(paper_runs, reference):
    """Tightening every tolerance tenfold changes Me, Ae, Se by less than 1 %."""
    loop = tc.closed_loop("ARSTC", reference)
    tight = tc.tracking_metrics(tc.simulate(loop, T=10.0, **TIGHTER))
    default = tc.tracking_metrics(paper_runs[("ARSTC", reference)])
    assert default.relative_change(tight) < 0.01


def test_road_metrics_are_converged_in_the_tolerances():
    loop = tc.closed_loop("ARSTC", "positioning", tc.blocks.road_disturbance(seed=0))
    default = tc.tracking_metrics(tc.simulate(loop, T=10.0))
    tight = tc.tracking_metrics(tc.simulate(loop, T=10.0, **TIGHTER))
    assert default.relative_change(tight) < 0.01


def test_default_solver_is_the_documented_one():
    """README, the simulation module and the benchmark figures describe these values;
    change them together."""
    assert tc.DEFAULT_SOLVER == {
        "method": "cvode", "fallback": ("odeint", "BDF"), "rtol": 1e-12, "jacobian": "auto",
        "atol": {"angle": 1e-13, "speed": 1e-10, "estimate": 1e-14, "vehicle": 1e-7,
                 "other": 1e-9}}


def test_explicit_solver_agrees(paper_runs):
    """A different method family gives the same metrics (short run, DOP853)."""
    loop = tc.closed_loop("ARC", "servo")
    bdf = tc.tracking_metrics(tc.simulate(loop, T=1.0))
    dop = tc.tracking_metrics(tc.simulate(loop, T=1.0, method="DOP853", rtol=1e-12,
                                          atol={"angle": 1e-14, "speed": 1e-11, "estimate": 1e-9}))
    assert dop.relative_change(bdf) < 0.01


def test_a_step_ending_one_ulp_short_of_the_horizon_finishes():
    """SciPy's step logic can stop at t_bound - 1 ulp and then fail; the wrapper finishes."""
    from tceas_ctrl._compat import FinishAtBound as _FinishAtBound

    class Short:                     # a solver whose step lands one ulp short
        def __init__(self):
            self.t, self.t_bound, self.direction, self.status = 0.0, 1.0, 1.0, "running"

        def step(self):
            self.t = np.nextafter(self.t_bound, 0.0)
            return None

    solver = type("Wrapped", (_FinishAtBound, Short), {})()
    solver.step()
    assert solver.status == "finished" and solver.t == 1.0

    class Far(Short):                # a real gap is left alone
        def step(self):
            self.t = 0.5

    solver = type("Wrapped", (_FinishAtBound, Far), {})()
    solver.step()
    assert solver.status == "running" and solver.t == 0.5


def test_an_explicit_solver_class_gets_no_jacobian():
    import scipy.integrate
    resp = tc.simulate(tc.closed_loop("ARC"), T=0.01, method=scipy.integrate.RK45, rtol=1e-8,
                       atol=1e-12)
    assert resp.time[-1] == 0.01


def test_initial_state_starts_on_the_reference():
    loop = tc.closed_loop("ARSTC", "servo")
    x0 = tc.initial_state(loop, t0=4.0)
    xd, vd, _ = tc.signals.ServoReference()(4.0)
    np.testing.assert_array_equal(x0[:4], np.r_[xd, vd])
    np.testing.assert_array_equal(x0[4:], np.zeros(6))
    x0 = tc.initial_state(loop, theta_hat0=[1, 2, 3, 4, 5, 6])
    np.testing.assert_array_equal(x0[4:], [1, 2, 3, 4, 5, 6])
    resp = tc.simulate(loop, T=0.01, theta_hat0=[1, 2, 3, 4, 5, 6])
    assert _signal(resp, "thetahat[5]")[0] == 6.0


def test_plant_starts_on_a_reference_block_of_the_user():
    import control as ct

    def output(t, x, u, p):
        return [0.3 + 0.1 * t, 0.2, 0.1, 0.0, 0.0, 0.0]
    own = ct.nlsys(None, output, inputs=0, outputs=list(tc.blocks.REFERENCE_SIGNALS),
                   name="own_reference")
    loop = tc.closed_loop("ARC", own)
    np.testing.assert_allclose(tc.initial_state(loop)[:4], [0.3, 0.2, 0.1, 0.0])
    resp = tc.simulate(loop, T=0.05)
    assert np.max(np.abs(resp.outputs[resp.output_labels.index("uh")])) < 100.0


def test_initial_state_arguments():
    with pytest.raises(TypeError, match="must be a control.NonlinearIOSystem"):
        tc.initial_state("ARSTC")
    with pytest.raises(ValueError, match="t0 = nan"):
        tc.initial_state(tc.closed_loop("ARC"), t0=float("nan"))
    with pytest.raises(ValueError, match=r"U = \[1, 2\] is not allowed: .* has no inputs"):
        tc.simulate(tc.closed_loop("ARC"), T=0.1, U=[1, 2])


def test_lugre_loop_runs():
    resp = tc.simulate(tc.closed_loop("ARSTC", "servo", friction=lugre_friction_block()), T=1.0)
    assert np.max(np.abs(_signal(resp, "z1h"))) < 1e-6


def test_solver_failure_raises_with_cause_and_time():
    def blows_up(t):
        return float("nan") if t > 0.05 else 0.0
    loop = tc.closed_loop("ARC", disturbance=disturbance_block(dh=blows_up))
    with pytest.raises(tc.SimulationError, match=r"t = 0\.05") as info:
        tc.simulate(loop, T=0.2)
    assert 0.05 <= info.value.t_reached < 0.06


def test_exception_in_a_block_raises_with_time():
    def broken(t):
        if t > 0.02:
            raise ZeroDivisionError("sensor lost")
        return 0.0
    loop = tc.closed_loop("ARC", disturbance=disturbance_block(da=broken))
    with pytest.raises(tc.SimulationError, match=r"raised ZeroDivisionError at t = 0\.02.*"
                                                 r"sensor lost"):
        tc.simulate(loop, T=0.1)
    # the system is left usable
    assert tc.simulate(tc.closed_loop("ARC"), T=0.01).solver["nfev"] > 0


def test_non_finite_output_is_reported():
    loop = tc.closed_loop("ARSC", disturbance=disturbance_block(
        fs=lambda t: float("inf") if t >= 0.005 else 0.0))
    with pytest.raises(tc.SimulationError, match=r"t = 0\.00"):
        tc.simulate(loop, T=0.01, method="RK45", rtol=1e-3, atol=1e-6)


@pytest.mark.parametrize("engine", ["compiled", "interconnect"])
def test_nan_of_a_user_block_is_traced_to_the_block_and_signal(engine):
    """python-control reports this as 'algebraic loop detected'; we name the source."""
    import control as ct
    source = ct.nlsys(None, lambda t, x, u, p: [math.nan if t > 0.005 else 0.0, 0.0, 0.0, 0.0],
                      inputs=[], outputs=["dh", "da", "fc", "fs"], name="my_disturbance")
    loop = tc.closed_loop("ARSTC", "positioning", disturbance=source)
    with pytest.raises(tc.SimulationError, match=r"the first non-finite signal: output 'dh' of "
                       r"block 'my_disturbance' = nan at t = 0\.005\d* s \(its states and "
                       r"inputs are finite\)"):
        tc.simulate(loop, T=0.02, engine=engine)


def test_a_huge_adaptation_gain_is_named_in_the_failure():
    from tceas_ctrl.params import AdaptationParams
    loop = tc.closed_loop("ARSTC", "positioning",
                          adaptation_params=AdaptationParams(gamma=(1e300,) * 6))
    with pytest.raises(tc.SimulationError, match=r"step size.*the adaptation gain Gamma reaches "
                       r"1e\+300, 9\.09e\+297 times the paper's largest \(110\)"):
        tc.simulate(loop, T=0.02)


def test_first_nonfinite_names_a_state_derivative():
    import control as ct
    # a user's disturbance with one state whose derivative turns NaN (its output stays finite)
    user = ct.nlsys(lambda t, x, u, p: [math.nan if t > 0.25 else 0.0],
                    lambda t, x, u, p: [x[0], 0.0, 0.0, 0.0], inputs=[], states=["s"],
                    outputs=["dh", "da", "fc", "fs"], name="user")
    loop = tc.closed_loop("ARSTC", "positioning", disturbance=user)
    compiled = tc.compile_loop(loop, feedthrough={"user": False})
    x = np.append(tc.initial_state(tc.closed_loop("ARSTC", "positioning"), 0.5), 0.0)
    assert compiled.first_nonfinite(0.1, x) is None
    assert compiled.first_nonfinite(0.5, x) == ("derivative of state 'user_s' of block 'user' "
                                                "is not finite at t = 0.5 s (its states and "
                                                "inputs are finite)")
    # a NaN state is not made by a block at this instant: nothing to blame here
    bad = x.copy()
    bad[0] = math.nan
    assert compiled.first_nonfinite(0.5, bad) is None


@pytest.mark.parametrize("kwargs, error, pattern", [
    ({"T": 0.0}, ValueError, r"T = 0\.0 is not allowed: must be > t0 = 0\.0"),
    ({"T": float("nan")}, ValueError, r"T = nan"),
    ({"T": 1.0, "dt": 0.3}, ValueError, r"dt = 0\.3 is not allowed: T - t0 = 1\.0 s"),
    ({"dt": -1e-3}, ValueError, r"dt = -0\.001 is not allowed"),
    ({"X0": np.zeros(3)}, ValueError, r"X0 has shape \(3,\): must be 10 finite values"),
    ({"X0": np.zeros(10), "theta_hat0": np.zeros(6)}, ValueError, "either X0 or theta_hat0"),
    ({"theta_hat0": [600, 0, 0, 0, 0, 0]}, ValueError, r"theta_hat0\[0\] \(fs1h\) = 600\.0"),
    ({"jacobian": "exact", "method": "BDF"}, ValueError, r"jacobian = 'exact' is not allowed"),
    ({"jacobian": np.zeros((2, 2)), "method": "BDF"}, ValueError,
     r"jacobian has shape \(2, 2\)"),
    ({"rtol": -1.0}, ValueError, r"rtol = -1\.0 is not allowed"),
    ({"method": "Euler"}, ValueError, r"method = 'Euler' is not allowed: must be one of"),
    ({"atol": {"angle": 1e-12}}, ValueError, r"atol has no entry 'speed'"),
    ({"atol": {"angel": 1e-12}}, ValueError, r"atol keys \['angel'\] are not allowed"),
    ({"atol": np.ones(3)}, ValueError, r"atol has shape \(3,\)"),
])
def test_bad_arguments(kwargs, error, pattern):
    kwargs = {"T": 0.1, **kwargs}
    with pytest.raises(error, match=pattern):
        tc.simulate(tc.closed_loop("ARSTC"), **kwargs)


def test_theta_hat0_without_adaptation():
    with pytest.raises(ValueError, match="has no adaptation block"):
        tc.simulate(tc.closed_loop("ARSC"), T=0.1, theta_hat0=np.zeros(6))


def test_not_a_system():
    with pytest.raises(TypeError, match="must be a control.NonlinearIOSystem"):
        tc.simulate("ARSTC")


def test_estimates_outside_the_box_are_refused_through_x0_too():
    loop = tc.closed_loop("ARSTC", "positioning")
    x0 = tc.initial_state(loop)
    x0[4] = -1.0
    with pytest.raises(ValueError, match=r"X0\[4\] \(adaptation_thetahat\[0\]\) = -1.0 is not "
                                         r"allowed: an estimate must lie in"):
        tc.simulate(loop, T=0.01, X0=x0)


@pytest.mark.parametrize("kwargs, error, match", [
    ({"rtol": 10}, ValueError, r"rtol = 10.0 is not allowed: must be > 0 and <= 0.1"),
])
def test_solver_settings_out_of_range(kwargs, error, match):
    with pytest.raises(error, match=match):
        tc.simulate(tc.closed_loop("ARC"), T=0.01, **kwargs)


def test_user_argument_names_in_errors():
    with pytest.raises(TypeError, match="controller_model = 'x' is not allowed"):
        tc.closed_loop(controller_model="x")
    with pytest.raises(TypeError, match="controller_friction = 3 is not allowed"):
        tc.closed_loop(controller_friction=3)
    with pytest.raises(TypeError, match=r"ControllerGains.k1 = \('5000', '8500'\) is not "
                                        "allowed: must be real numbers"):
        tc.ControllerGains(k1=("5000", "8500"))
    with pytest.raises(TypeError, match="not strings or booleans"):
        tc.ControllerGains(k2=(True, 1600.0))


def test_default_solver_is_read_only():
    with pytest.raises(TypeError):
        tc.DEFAULT_SOLVER["rtol"] = 1e-3
    with pytest.raises(TypeError):
        tc.DEFAULT_SOLVER["atol"]["angle"] = 1.0


def test_an_output_grid_too_large_is_refused_before_allocating():
    with pytest.raises(ValueError, match=r"give 100000001 grid points, above the 2000001 "
                                         "allowed .* use a larger dt"):
        tc.simulate(tc.closed_loop("ARC"), T=1.0, dt=1e-8)


def test_simulation_error_crosses_a_process_pool():
    import pickle
    error = pickle.loads(pickle.dumps(tc.SimulationError("failed at t = 0.4 s", 0.4)))
    assert str(error) == "failed at t = 0.4 s" and error.t_reached == 0.4


def test_a_failed_odeint_run_keeps_only_solved_points():
    # the calibrated road stalls LSODA (near 0.44 s with numba: excess work; at 0.19 s in
    # Python, where rounding differs: its evaluation budget); the default falls back to BDF
    loop = tc.closed_loop("ARSTC", "servo", tc.blocks.road_disturbance(scale=2950.0))
    with pytest.raises(tc.SimulationError, match=r"odeint \(LSODA\) failed") as info:
        tc.simulate(loop, T=0.6, method="odeint")
    assert 0.0 < info.value.t_reached < 0.6
    fallback = tc.simulate(loop, T=0.6)
    if "cvode_unavailable" in fallback.solver:
        assert fallback.solver["method"] == "BDF" and "odeint at t = " in fallback.solver[
            "fallback_from"]
    else:                     # CVODE finishes the calibrated road
        assert fallback.solver["method"] == "cvode" and "fallback_from" not in fallback.solver


def test_an_odeint_run_over_its_budget_falls_back(monkeypatch):
    monkeypatch.setattr(tc.simulation, "ODEINT_MAX_EVALUATIONS_PER_POINT", 1)
    loop = tc.closed_loop("ARSC", "positioning")
    with pytest.raises(tc.SimulationError,
                       match=r"stalled: 1\d\d right-hand-side evaluations by t = "):
        tc.simulate(loop, T=0.05, method="odeint")
    resp = tc.simulate(loop, T=0.05)
    if "cvode_unavailable" in resp.solver:
        assert resp.solver["method"] == "BDF" and "stalled" in resp.solver["fallback_from"]
    else:                     # CVODE needs fewer than one evaluation per output point here
        assert resp.solver["method"] == "cvode"


def test_a_second_run_of_one_diagram_reuses_its_compiled_loop():
    import control as ct

    from tceas_ctrl.evaluators import compiled_loop
    mine = ct.nlsys(None, lambda t, x, u, p: np.full(4, p["amp"]), inputs=0,
                    outputs=["dh", "da", "fc", "fs"], name="mine", params={"amp": 0.0})
    loop = tc.closed_loop("ARSTC", "servo", mine)
    first = compiled_loop(loop)
    assert compiled_loop(loop) is first
    loop.params["amp"] = 1.0             # python-control lets a diagram's params change
    assert compiled_loop(loop) is not first
    other = tc.closed_loop("ARSTC", "servo")
    assert compiled_loop(other) is not compiled_loop(loop)


def test_a_finished_diagram_is_not_kept_alive_by_its_compiled_loop():
    import gc
    import weakref
    loop = tc.closed_loop("ARC", "servo")
    tc.simulate(loop, T=0.01)
    gone = weakref.ref(loop)
    del loop
    gc.collect()
    assert gone() is None


def test_an_initial_state_that_is_not_numbers_is_named():
    with pytest.raises(TypeError, match=r"X0 = \['a', 'a', 'a', 'a'\] is not allowed: must be "
                                        r"4 numbers"):
        tc.simulate(tc.closed_loop("ARSC"), 0.1, X0=["a"] * 4)


@pytest.mark.parametrize("U", ["a", ["a"], [[1.0, "b"]]])
def test_an_input_that_is_not_numbers_is_named(U):
    import control as ct
    lag = ct.nlsys(lambda t, x, u, p: -x + u, None, inputs=["u"], outputs=["x"], states=["x"],
                   name="lag")
    with pytest.raises(ValueError, match=r"^U = .* is not allowed: must be numbers"):
        tc.simulate(lag, T=0.1, U=U)
