"""Adaptive law: the projection's properties P1 and P2, and the sign of tau."""

import numpy as np
import pytest

from tceas_ctrl.laws import AdaptiveLaw, adaptation_function, project
from tceas_ctrl.model import friction_regressor, matrices
from tceas_ctrl.params import AdaptationParams


def _estimates_near_bounds(rng, lo, hi, n):
    """Inside, exactly on, and slightly past the bounds."""
    choices = []
    for _ in range(n):
        th = rng.uniform(lo, hi)
        for i in range(len(lo)):
            pick = rng.integers(5)
            if pick == 1:
                th[i] = lo[i]
            elif pick == 2:
                th[i] = hi[i]
            elif pick == 3:
                th[i] = lo[i] - rng.uniform(0, 1e-6)
            elif pick == 4:
                th[i] = hi[i] + rng.uniform(0, 1e-6)
        choices.append(th)
    return choices


def test_p1_estimate_cannot_leave_the_box(rng):
    """On or beyond a bound, the projected update never points further out."""
    p = AdaptationParams()
    lo, hi, gamma = map(np.array, (p.theta_min, p.theta_max, p.gamma))
    for th in _estimates_near_bounds(rng, lo, hi, 500):
        update = project(th, gamma * rng.normal(size=6), lo, hi)
        assert np.all(update[th >= hi] <= 0)
        assert np.all(update[th <= lo] >= 0)


def test_p1_along_an_euler_integration(rng):
    """Integrating the projected law keeps the estimate in the box (up to one step)."""
    p = AdaptationParams()
    lo, hi, gamma = map(np.array, (p.theta_min, p.theta_max, p.gamma))
    th = rng.uniform(lo, hi)
    dt = 1e-3
    biggest_step = 0.0
    for _ in range(5000):
        update = project(th, gamma * rng.normal(scale=50, size=6), lo, hi)
        biggest_step = max(biggest_step, np.abs(update).max() * dt)
        th = th + dt * update
        assert np.all(th >= lo - biggest_step) and np.all(th <= hi + biggest_step)


def test_p2_over_random_inputs(rng):
    p = AdaptationParams()
    lo, hi, gamma = map(np.array, (p.theta_min, p.theta_max, p.gamma))
    for th_hat in _estimates_near_bounds(rng, lo, hi, 500):
        theta = rng.uniform(lo, hi)             # the truth lies in the box (assumption 2)
        tau = rng.normal(scale=10, size=6)
        value = (th_hat - theta) @ (project(th_hat, gamma * tau, lo, hi) / gamma - tau)
        assert value <= 1e-12


def test_the_blocks_scalar_projection_equals_project(rng):
    """AdaptiveLaw.derivative (the block's fast path) projects exactly as `project`."""
    law = AdaptiveLaw()
    p = law.params
    lo, hi, gamma = map(np.array, (p.theta_min, p.theta_max, p.gamma))
    for th in _estimates_near_bounds(rng, lo, hi, 300):
        qh, wh, wa = rng.uniform(-0.2, 0.6), rng.normal(scale=0.05), rng.normal(scale=0.05)
        z2h, z2a = rng.normal(size=2)
        tau = np.array(law.tau(qh, wh, wa, z2h, z2a))
        np.testing.assert_array_equal(law.derivative(qh, wh, wa, z2h, z2a, list(th)),
                                      project(th, gamma * tau, lo, hi))


def test_projection_is_identity_inside():
    np.testing.assert_array_equal(project([1.0, 2.0], [-3.0, 4.0], [0, 0], [5, 5]), [-3, 4])


def test_tau_formula_and_sign(rng):
    for _ in range(10):
        q = np.array([rng.uniform(-0.5, 2.0), rng.normal()])
        qd, z2 = rng.normal(size=2), rng.normal(size=2)
        M = matrices(q, qd)[0]
        expected = -friction_regressor(qd).T @ np.linalg.solve(M.T, z2)
        np.testing.assert_allclose(adaptation_function(q, qd, z2), expected, rtol=1e-13)
    # friction under-estimated -> plant lags (z2 < 0) while moving forward -> estimates grow
    tau = adaptation_function([0.1, 0.2], [0.05, 0.01], [-1e-4, -1e-4])  # in the hump
    assert np.all(tau > 0)


def test_law_clips_the_estimate_the_controller_uses():
    law = AdaptiveLaw()
    assert law.estimate([-1e-9, 250, 201, 1000.5, 0, 500]) == [0.0, 200.0, 200.0, 1000.0, 0.0,
                                                               500.0]


def test_law_derivative_is_projected():
    law = AdaptiveLaw()
    # at the lower bound with z2 > 0 (tau < 0 while moving forward): no update
    d = law.derivative(0.1, 0.2, 0.2, 1e-3, 1e-3, [0.0] * 6)
    assert d == [0.0] * 6
    d = law.derivative(0.1, 0.2, 0.2, -1e-3, -1e-3, [0.0] * 6)
    assert all(v > 0 for v in d)


def test_bad_arguments():
    with pytest.raises(ValueError, match=r"theta_min has shape \(2,\)"):
        project([0, 0, 0], [0, 0, 0], [0, 0], [1, 1, 1])
    with pytest.raises(ValueError, match=r"z2 has shape"):
        adaptation_function([0, 0], [0, 0], [0, 0, 0])
    with pytest.raises(ValueError, match=r"theta_hat = .* finite"):
        project([np.nan, 0.0], [0, 0], [0, 0], [1, 1])
    with pytest.raises(ValueError, match=r"theta_min\[1\] = 2\.0 is not allowed"):
        project([0.0, 0.0], [0, 0], [0, 2], [1, 1])
    with pytest.raises(ValueError, match="one-dimensional"):
        project(0.0, 0.0, 0.0, 1.0)
