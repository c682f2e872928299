"""The numba engine: the same loop as the Python compiled loop, to rounding.

Skipped where numba is not installed, except the tests of what happens then.
"""

import threading

import numpy as np
import pytest

import tceas_ctrl as tc
from tceas_ctrl import jit
from tceas_ctrl.blocks import road_disturbance
from tceas_ctrl.signals import Sinusoid

needs_numba = pytest.mark.skipif(not jit.available(), reason="numba is not installed")


def _loops():
    model = tc.PlantParams().replace(mh=tc.PlantParams().mh * 1.1)
    loops = {f"{c} {r}": tc.closed_loop(c, r) for c in ("ARSTC", "ARSC", "ARC")
             for r in ("positioning", "servo")}
    loops["road"] = tc.closed_loop("ARSTC", "servo", road_disturbance(seed=2))
    loops["road, state-space vehicle"] = tc.closed_loop(
        "ARSC", "positioning", road_disturbance(seed=3, vehicle_model="state_space"))
    loops["mismatch"] = tc.closed_loop("ARC", "servo", controller_model=model)
    loops["smooth"] = tc.closed_loop(
        "ARSTC", "servo", gains=tc.ControllerGains(robust="both", eps=1e-3, delta_d=1.0))
    loops["user disturbance"] = tc.closed_loop(
        "ARSTC", "servo", tc.blocks.disturbance_block(dh=Sinusoid(2e3, 5.0), fs=30.0))
    return loops


@needs_numba
@pytest.mark.parametrize("name", list(_loops()))
def test_right_hand_side_equals_the_python_loop(name):
    loop = _loops()[name]
    compiled = tc.compile_loop(loop)
    f = compiled.jitted().function()
    rng = np.random.default_rng(1)
    for t in (0.0, 0.7, 3.4, 8.9):
        x = tc.initial_state(loop, t0=t) + 1e-4 * rng.standard_normal(loop.nstates)
        np.testing.assert_allclose(f(t, x), compiled.rhs(t, x), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(f(t, x), loop.dynamics(t, x, []), rtol=1e-11, atol=1e-9)


@needs_numba
def test_callables_of_time_are_evaluated_in_python():
    loop = _loops()["user disturbance"]
    assert tc.compile_loop(loop).jitted().python_sources == ("disturbance",)
    assert tc.compile_loop(_loops()["ARSTC servo"]).jitted().python_sources == ()


@needs_numba
def test_harmonic_sum_kernel_equals_the_vectorized_sum():
    from tceas_ctrl.backend import SCALAR
    from tceas_ctrl.blocks.road import harmonic_sum_outputs
    block = road_disturbance(seed=4)[0]
    kernel = block.tceas.kernel
    for t in (0.0, 1.3, 9.7):
        np.testing.assert_allclose(harmonic_sum_outputs(t, (), (), kernel.jit.constants, SCALAR),
                                   kernel.output(t, (), ()), rtol=1e-12, atol=1e-15)


@needs_numba
@pytest.mark.parametrize("scenario", ["ideal", "road"])
def test_simulation_equals_the_python_engine(scenario):
    disturbance = road_disturbance() if scenario == "road" else None
    loop = tc.closed_loop("ARSTC", "servo", disturbance)
    # one solver for both (by default numba gets CVODE, which the Python engine has not)
    fast = tc.simulate(loop, T=2.0, engine="numba", method="odeint")
    slow = tc.simulate(loop, T=2.0, engine="compiled", method="odeint")
    assert fast.solver["engine"] == "numba" and slow.solver["engine"] == "compiled"
    assert fast.output_labels == slow.output_labels
    # the road's harmonic sum adds in another order: rounding, which the stiff solver
    # carries to about 1e-9 rad; the metrics agree far inside the 1 % convergence rule
    np.testing.assert_allclose(fast.states, slow.states, rtol=0, atol=1e-8)
    change = tc.tracking_metrics(fast).relative_change(tc.tracking_metrics(slow))
    assert change < 1e-5
    if scenario == "ideal":
        assert np.array_equal(fast.states, slow.states)


@needs_numba
def test_auto_falls_back_for_a_block_without_compiled_form():
    import control as ct
    # a user's friction block: python-control's functions, no compiled form (LuGre has one)
    user = ct.nlsys(None, lambda t, x, u, params: [10.0 * u[0], 10.0 * u[1]],
                    inputs=["wh", "wa"], outputs=["Tfh", "Tfa"], name="friction")
    loop = tc.closed_loop("ARSTC", "positioning", friction=user)
    assert tc.simulate(loop, T=0.05).solver["engine"] == "compiled"
    with pytest.raises(ValueError, match=r"cannot compile \['friction'\]"):
        tc.simulate(loop, T=0.05, engine="numba")


@needs_numba
def test_kernel_errors_keep_their_python_message():
    loop = tc.closed_loop("ARSTC", "positioning")
    x0 = tc.initial_state(loop)
    x0[0] = 3.0                       # beyond the cylinder's range
    with pytest.raises(tc.SimulationError, match=r"raised ValueError at t = 0 s: qh = 3\.0"):
        tc.simulate(loop, T=0.1, X0=x0, engine="numba")


@needs_numba
def test_threads_share_one_loop():
    loop = tc.closed_loop("ARC", "servo")
    alone = tc.simulate(loop, T=0.5, engine="numba")
    results = [None] * 4

    def run(i):
        results[i] = tc.simulate(loop, T=0.5, engine="numba")
    threads = [threading.Thread(target=run, args=(i,)) for i in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    for resp in results:
        assert resp.solver["nfev"] == alone.solver["nfev"]
        assert np.array_equal(resp.states, alone.states)


def test_disabled_numba_is_a_clear_error_and_auto_uses_python(monkeypatch):
    monkeypatch.setenv(jit.DISABLE_VARIABLE, "1")
    loop = tc.closed_loop("ARSC", "positioning")
    assert tc.simulate(loop, T=0.05).solver["engine"] == "compiled"
    with pytest.raises(jit.JitUnavailableError, match="numba is not installed"):
        tc.simulate(loop, T=0.05, engine="numba")


def test_engine_choice_is_checked():
    with pytest.raises(ValueError, match="engine = 'fast' is not allowed"):
        tc.simulate(tc.closed_loop("ARSC", "positioning"), T=0.05, engine="fast")


def _sampled(controller="ARSTC", disturbance=None, **digital):
    settings = dict(rate=5000.0, encoder_bits=18, speed_estimator="observer", delay_samples=1,
                    voltage_limit=(400.0, 400.0))
    settings.update(digital)
    return tc.sampled_loop(controller, "servo", disturbance, digital=tc.DigitalParams(**settings),
                           gains=tc.ControllerGains().scaled(0.1))


@needs_numba
@pytest.mark.parametrize("case", [
    {}, {"controller": "ARSC"}, {"speed_estimator": "difference", "delay_samples": 0},
    {"speed_estimator": "filtered", "slew_limit": (2e4, 2e4)}, {"speed_estimator": "exact"},
    {"road": True}])
def test_sampled_run_equals_the_python_loop_bit_for_bit(case):
    case = dict(case)
    road = road_disturbance(seed=1) if case.pop("road", False) else None
    loop = _sampled(disturbance=road, **case)
    fast = tc.simulate_sampled(loop, T=0.3, dt=2.5e-4, engine="numba")
    slow = tc.simulate_sampled(loop, T=0.3, dt=2.5e-4, engine="compiled")
    assert fast.solver["engine"] == "numba" and slow.solver["engine"] == "compiled"
    # the same arithmetic in the same order (dt is not a multiple of Ts: partial steps too)
    assert np.array_equal(fast.states, slow.states)
    assert np.array_equal(fast.sampled.outputs, slow.sampled.outputs)
    assert fast.solver["nfev"] == slow.solver["nfev"]


@needs_numba
def test_sampled_noise_stays_in_python():
    loop = _sampled(encoder_noise=1e-6)
    assert tc.simulate_sampled(loop, T=0.01).solver["engine"] == "compiled"
    with pytest.raises(ValueError, match=r"cannot compile \['encoder'\]"):
        tc.simulate_sampled(loop, T=0.01, engine="numba")


@needs_numba
def test_sampled_instability_is_reported_by_the_compiled_run():
    loop = tc.sampled_loop("ARSTC", "positioning", digital=tc.DigitalParams(rate=500.0))
    with pytest.raises(tc.SimulationError, match="is unstable: q[ha] = .* rad at t = "):
        tc.simulate_sampled(loop, T=2.0, engine="numba")


@needs_numba
def test_a_long_delay_line_runs_in_python_under_auto():
    # 1000 samples of delay: 2000 states, beyond what numba's tuples take (it refused them
    # with a 52-line traceback); the Python loop runs it in a fraction of a second
    loop = tc.sampled_loop("ARSC", digital=tc.DigitalParams(rate=10_000, delay_samples=1000))
    resp = tc.simulate_sampled(loop, T=0.02)
    assert resp.solver["engine"] == "compiled"
    with pytest.raises(ValueError, match=r"\['delay'\] have more than 128 states, inputs or "
                                         r"outputs"):
        tc.simulate_sampled(loop, T=0.02, engine="numba")
