"""The sampled-data loop: wiring, the hybrid simulation, and what its blocks guarantee."""

import numpy as np
import pytest

import tceas_ctrl as tc
from tceas_ctrl.blocks import road_disturbance
from tceas_ctrl.engine import compile_loop

#: Gains a 5 kHz loop tolerates (the paper's need about 10 kHz).
SLOW = tc.ControllerGains().scaled(0.25)


def test_digital_diagram_compiles_to_python_controls_own_evaluation():
    digital = tc.DigitalParams(rate=5000, encoder_bits=14, encoder_noise=1e-5,
                               speed_estimator="observer", delay_samples=2,
                               voltage_limit=(80.0, 60.0), slew_limit=(2e5, 2e5))
    loop = tc.sampled_loop("ARSTC", "servo", digital=digital)
    compiled = compile_loop(loop.digital)
    xc, xd = tc.sampled_initial_state(loop, t0=0.4)
    rng = np.random.default_rng(1)
    xd = xd + rng.normal(0, 1e-3, xd.size)
    xd[4:10] = np.clip(xd[4:10] + 5.0, 0, None)     # estimates inside the box
    u = xc[:2] + 1e-4
    nxt, y = compiled.step(0.4, xd, u)
    np.testing.assert_allclose(nxt, loop.digital.dynamics(0.4, xd, u), rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(y, loop.digital.output(0.4, xd, u), rtol=1e-13, atol=1e-13)


def test_initial_state_starts_without_a_kick():
    digital = tc.DigitalParams(speed_estimator="difference", delay_samples=1, encoder_bits=20)
    loop = tc.sampled_loop("ARC", "servo", digital=digital)
    resp = tc.simulate_sampled(loop, T=0.01)
    s = resp.sampled
    # the first estimated speed is the reference's up to one encoder step per sample
    step = 2 * np.pi / 2**20
    assert abs(s.outputs["wh_est"][0] - s.outputs["vdh"][0]) <= step * digital.rate
    # the delay line holds the first command: the applied voltage does not jump
    assert s.outputs["uh"][0] == s.outputs["uh_cmd"][0]


def _error_gap(rate, T=0.5):
    """Largest difference of z1h between the sampled run and the continuous run, rad.

    (The azimuth's gap at 40 kHz, 1e-12 rad, is near the continuous solver's
    own tolerance; the elevation's stays above it.)
    """
    loop = tc.sampled_loop("ARSTC", "positioning", digital=tc.DigitalParams(rate=rate))
    sampled = tc.simulate_sampled(loop, T=T)
    continuous = tc.simulate(tc.closed_loop("ARSTC", "positioning"), T=T)
    return np.abs(sampled.outputs["z1h"] - continuous.outputs["z1h"]).max()


def test_sampled_run_converges_to_the_continuous_run_at_first_order():
    rates = (10000.0, 20000.0, 40000.0)
    gaps = [_error_gap(rate) for rate in rates]
    orders = [np.log2(a / b) for a, b in zip(gaps, gaps[1:])]
    # the zero-order hold lags by Ts / 2: the gap halves with Ts
    assert all(0.75 < p < 1.25 for p in orders), (gaps, orders)
    assert gaps[-1] < 1e-12


def test_integrator_converges_as_its_step_shrinks():
    loop = tc.sampled_loop("ARSTC", "servo", road_disturbance(),
                           digital=tc.DigitalParams(rate=5000), gains=SLOW)
    runs = {s: tc.simulate_sampled(loop, T=0.3, substeps=s).states for s in (1, 2, 4)}
    coarse = np.abs(runs[1] - runs[4]).max(axis=1)
    fine = np.abs(runs[2] - runs[4]).max(axis=1)
    # fourth order: halving the step divides the error by about 16
    assert np.all(fine[2:] < coarse[2:] / 8)
    rk2 = tc.simulate_sampled(loop, T=0.3, method="rk2").states
    assert np.abs(rk2 - runs[4]).max() > 10 * coarse.max()      # RK4 is the better one


def test_discrete_adaptation_stays_in_the_box_at_any_gain():
    params = tc.AdaptationParams()
    huge = params.replace(gamma=tuple(1e12 * g for g in params.gamma))
    digital = tc.DigitalParams(rate=5000, encoder_bits=16, speed_estimator="difference")
    loop = tc.sampled_loop("ARSTC", "servo", road_disturbance(), digital=digital,
                           adaptation_params=huge, gains=SLOW)
    resp = tc.simulate_sampled(loop, T=0.5)
    theta = np.array([resp.sampled.outputs[f"thetahat[{i}]"] for i in range(6)])
    lo, hi = np.array(params.theta_min)[:, None], np.array(params.theta_max)[:, None]
    assert np.all(theta >= lo) and np.all(theta <= hi)
    assert np.any(theta == hi) and np.any((theta > lo) & (theta < hi))   # it does move


def test_voltage_limit_holds_and_is_recorded():
    digital = tc.DigitalParams(rate=5000, speed_estimator="difference", encoder_bits=16,
                               voltage_limit=(60.0, 20.0))
    loop = tc.sampled_loop("ARSC", "servo", digital=digital, gains=SLOW)
    resp = tc.simulate_sampled(loop, T=0.5)
    s = resp.sampled.outputs
    assert np.abs(s["uh"]).max() <= 60.0 and np.abs(s["ua"]).max() <= 20.0
    assert s["sat_h"].max() == 1.0 and s["sat_a"].max() == 1.0
    clipped = s["sat_a"] == 1.0
    np.testing.assert_array_equal(np.abs(s["ua"][clipped]), 20.0)
    np.testing.assert_array_equal(s["ua"][~clipped], s["ua_delayed"][~clipped])
    # the grid holds the applied voltage too
    assert np.abs(resp.outputs["ua"]).max() <= 20.0


def test_slew_limit_and_delay():
    digital = tc.DigitalParams(rate=2000, delay_samples=2, slew_limit=(1e4, 1e4))
    loop = tc.sampled_loop("ARC", "servo", digital=digital, gains=SLOW.scaled(0.2))
    s = tc.simulate_sampled(loop, T=0.2).sampled.outputs
    assert np.abs(np.diff(s["uh"])).max() <= 1e4 / 2000 * (1 + 1e-12)
    np.testing.assert_array_equal(s["uh_delayed"][2:], s["uh_cmd"][:-2])


def test_an_unstable_loop_raises_with_the_time():
    loop = tc.sampled_loop("ARSTC", "positioning", digital=tc.DigitalParams(rate=1000))
    with pytest.raises(tc.SimulationError, match=r"sampled simulation of .* at t = "):
        tc.simulate_sampled(loop, T=1.0)


def test_output_grid_between_samples():
    loop = tc.sampled_loop("ARC", "servo", digital=tc.DigitalParams(rate=3000), gains=SLOW)
    fine = tc.simulate_sampled(loop, T=0.2, dt=1e-3)       # 1 ms is not a multiple of Ts
    assert fine.time.size == 201
    ref = tc.simulate_sampled(loop, T=0.2, dt=1e-3, substeps=4)
    np.testing.assert_allclose(fine.states, ref.states, rtol=0, atol=1e-12)
    # the held voltage on the grid is the one applied since the last sample
    k = np.floor(fine.time * 3000 + 1e-9).astype(int)
    k = np.minimum(k, fine.sampled.time.size - 1)
    np.testing.assert_array_equal(fine.outputs["uh"], fine.sampled.outputs["uh"][k])


@pytest.mark.parametrize("call, error, match", [
    (lambda loop: tc.simulate_sampled(loop, T=0.0), ValueError, "T = 0.0 is not allowed"),
    (lambda loop: tc.simulate_sampled(loop, T=0.1, dt=0.03), ValueError, "whole multiple of dt"),
    (lambda loop: tc.simulate_sampled(loop, T=0.1, method="euler"), ValueError,
     "method = 'euler' is not allowed"),
    (lambda loop: tc.simulate_sampled(loop, T=0.1, substeps=0), ValueError,
     "substeps = 0 is not allowed"),
    (lambda loop: tc.simulate_sampled(loop, T=0.1, X0=([0.0] * 3, [])), ValueError,
     r"X0\[0\] \(continuous\) has shape \(3,\)"),
    (lambda loop: tc.simulate_sampled(tc.closed_loop(), T=0.1), TypeError,
     "must be a SampledLoop"),
])
def test_bad_calls_are_refused(call, error, match):
    loop = tc.sampled_loop("ARC", digital=tc.DigitalParams(rate=2000))
    with pytest.raises(error, match=match):
        call(loop)


def test_sampled_loop_refuses_a_continuous_user_reference():
    import control as ct
    ref = ct.nlsys(None, lambda t, x, u, p: [0.0] * 6, inputs=[], outputs=list(
        tc.blocks.REFERENCE_SIGNALS), name="mine")
    with pytest.raises(ValueError, match="'mine' is continuous-time"):
        tc.sampled_loop("ARC", ref)


def test_too_many_samples_are_refused_before_allocating():
    loop = tc.sampled_loop("ARC", digital=tc.DigitalParams(rate=10000.0))
    with pytest.raises(ValueError, match=r"the rate 10000 Hz over a run of 300 s gives 3000000 "
                                         r"samples, above the 2000001 allowed .*: lower the "
                                         r"rate or shorten the run"):
        tc.simulate_sampled(loop, T=300.0, dt=1.0)


def test_too_many_substeps_are_refused_by_name_before_allocating():
    loop = tc.sampled_loop("ARC", digital=tc.DigitalParams(rate=10000.0))
    with pytest.raises(ValueError, match=r"substeps = 1000000000 at 10000 Hz over 0\.1 s gives "
                                         r"\d+ stage times, above the 20000001 allowed"):
        tc.simulate_sampled(loop, T=0.1, substeps=10**9)


def test_sampled_metrics_are_converged_in_the_step():
    """The convergence rule on a sampled loop: ten times smaller steps move no metric 1 %."""
    loop = tc.sampled_loop("ARSTC", "positioning", road_disturbance(seed=0))
    default = tc.tracking_metrics(tc.simulate_sampled(loop, T=0.3))
    fine = tc.tracking_metrics(tc.simulate_sampled(loop, T=0.3, substeps=10))
    assert default.relative_change(fine) < 0.01
