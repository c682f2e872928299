"""Control laws: exact cancellation gives the designed error dynamics."""

import numpy as np
import pytest

from tceas_ctrl.laws import ControlLaw
from tceas_ctrl.model import forward_dynamics, friction_regressor, friction_torque, matrices
from tceas_ctrl.params import AdaptationParams, ControllerGains, FrictionParams, PlantParams


def _random_case(rng):
    q = np.array([rng.uniform(-0.1, 0.7), rng.uniform(-1, 1)])
    qd = rng.normal(scale=0.5, size=2)
    xd = q + rng.normal(scale=1e-3, size=2)
    vd = qd + rng.normal(scale=1e-2, size=2)
    ad = rng.normal(size=2)
    return q, qd, xd, vd, ad


def _z2_rate(law, q, qd, xd, vd, ad, theta_hat, friction, disturbance=(0.0, 0.0)):
    out = law(q, qd, xd, vd, ad, theta_hat)
    qdd = forward_dynamics(q, qd, out.u, friction_torque(qd, friction), disturbance)
    k1 = np.array(law.gains.k1)
    alpha1_dot = ad - k1 * (qd - vd)
    return qdd - alpha1_dot, out


@pytest.mark.parametrize("variant, k2s_on", [("ARSTC", True), ("ARC", False)])
def test_cancellation_with_exact_estimates(variant, k2s_on, rng):
    friction = FrictionParams()
    gains = ControllerGains()
    law = ControlLaw(variant, gains=gains)
    k2 = np.array(gains.k2) + (np.array(gains.k2s) if k2s_on else 0.0)
    for _ in range(25):
        q, qd, xd, vd, ad = _random_case(rng)
        z2_rate, out = _z2_rate(law, q, qd, xd, vd, ad, friction.theta, friction)
        np.testing.assert_allclose(z2_rate, -k2 * out.z2, rtol=1e-8, atol=1e-9)


def test_cancellation_with_wrong_estimates_leaves_the_friction_error(rng):
    """z2' = -(k2 + k2s) z2 + M^-1 phi (theta_hat - theta)."""
    friction = FrictionParams()
    law = ControlLaw("ARSTC")
    k2 = np.add(law.gains.k2, law.gains.k2s)
    for _ in range(10):
        q, qd, xd, vd, ad = _random_case(rng)
        theta_hat = rng.uniform(0, 200, 6)
        z2_rate, out = _z2_rate(law, q, qd, xd, vd, ad, theta_hat, friction)
        M = matrices(q, qd)[0]
        expected = -k2 * out.z2 + np.linalg.solve(M, friction_regressor(qd) @
                                                  (theta_hat - friction.theta))
        np.testing.assert_allclose(z2_rate, expected, rtol=1e-8, atol=1e-9)


def test_arsc_has_no_friction_feedforward(rng):
    friction = FrictionParams()
    law = ControlLaw("ARSC")
    k2 = np.add(law.gains.k2, law.gains.k2s)
    q, qd, xd, vd, ad = _random_case(rng)
    a = law(q, qd, xd, vd, ad, [0] * 6).u
    b = law(q, qd, xd, vd, ad, [100] * 6).u
    np.testing.assert_array_equal(a, b)
    z2_rate, out = _z2_rate(law, q, qd, xd, vd, ad, None, friction)
    M = matrices(q, qd)[0]
    np.testing.assert_allclose(z2_rate, -k2 * out.z2 - friction_torque(qd) / np.diag(M),
                               rtol=1e-8, atol=1e-9)


def test_errors_are_defined_as_in_the_spec():
    law = ControlLaw("ARSTC")
    out = law([0.11, 0.5], [0.2, -0.1], [0.1, 0.6], [0.25, 0.0], [0, 0])
    np.testing.assert_allclose(out.z1, [0.01, -0.1])
    np.testing.assert_allclose(out.z2, [0.2 - 0.25 + 5000 * 0.01, -0.1 - 0.0 + 8500 * -0.1])


@pytest.mark.parametrize("variant", ["ARSTC", "ARSC"])
def test_smooth_robust_term_bounds_the_uncertainty(variant, rng):
    """z2^T (us2 + M^-1 phi theta_tilde + D) <= eps, and nearly = eps at the worst case.

    The worst case: |z2| = 2 eps / h, D of norm delta_d along z2, and the
    friction error at the corner of its box that pushes along z2.
    """
    eps, delta_d = 1e-3, 0.5
    box = AdaptationParams()
    law = ControlLaw(variant, gains=ControllerGains(robust="smooth", eps=eps, delta_d=delta_d),
                     adaptation_params=box)
    none = ControlLaw(variant, gains=ControllerGains(k2s=(0.0, 0.0)))
    lo, hi = np.array(box.theta_min), np.array(box.theta_max)
    width = hi - lo if variant == "ARSTC" else np.maximum(abs(lo), abs(hi))
    worst = []
    for _ in range(100):
        q = np.array([rng.uniform(-0.1, 0.7), rng.uniform(-1, 1)])
        qd = rng.normal(scale=0.05, size=2)
        M, K = matrices(q, qd)[:2]
        phi = friction_regressor(qd)
        gain = np.linalg.norm(np.linalg.solve(M, phi), 2)
        h = gain * np.linalg.norm(width) + delta_d
        direction = rng.normal(size=2)
        direction /= np.linalg.norm(direction)
        z2 = direction * 2 * eps / h * rng.uniform(0.5, 1.5)
        vd = qd - z2                                       # z1 = 0, so z2 = qd - vd
        out = law(q, qd, q, vd, [0.0, 0.0], np.zeros(6))
        np.testing.assert_allclose(out.z2, z2, rtol=1e-9)
        us2 = np.linalg.solve(M, K @ (out.u - none(q, qd, q, vd, [0, 0], np.zeros(6)).u))
        push = phi.T @ np.linalg.solve(M.T, z2)              # d/dtheta_tilde of z2^T M^-1 phi theta_tilde
        theta_tilde = np.sign(push) * width
        D = delta_d * direction
        value = z2 @ (us2 + np.linalg.solve(M, phi @ theta_tilde) + D)
        assert value <= eps * (1 + 1e-9)
        worst.append(value)
    assert max(worst) > 0.9 * eps              # the bound is nearly attained: the test can fail


def test_unknown_controller_name():
    with pytest.raises(ValueError, match=r"controller = 'PID' is not allowed: must be one of "
                                         r"'ARSTC', 'ARSC', 'ARC'"):
        ControlLaw("PID")


def test_bad_arguments():
    law = ControlLaw()
    with pytest.raises(ValueError, match=r"theta_hat has shape \(5,\)"):
        law([0, 0], [0, 0], [0, 0], [0, 0], [0, 0], [0] * 5)
    with pytest.raises(ValueError, match=r"xd = .* finite"):
        law([0, 0], [0, 0], [np.nan, 0], [0, 0], [0, 0])
    with pytest.raises(TypeError, match="gains"):
        ControlLaw(gains={"k1": 1})
    with pytest.raises(TypeError, match="controller_model = FrictionParams"):
        ControlLaw(controller_model=FrictionParams())
    assert ControlLaw(controller_model=PlantParams(mh=2000.0)).model.mh == 2000.0
