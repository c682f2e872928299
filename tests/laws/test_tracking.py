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


def test_smooth_robust_term_bounds_the_uncertainty(rng):
    """z2^T (us2 + M^-1 phi theta_tilde + D) <= eps for every uncertainty in the bounds."""
    eps, delta_d = 1e-3, 0.5
    gains = ControllerGains(k2s=(0.0, 0.0), eps=eps, delta_d=delta_d)
    box = AdaptationParams()
    law = ControlLaw("ARSTC", gains=gains, adaptation=box)
    plain = ControlLaw("ARSTC", gains=ControllerGains(k2s=(0.0, 0.0)))
    width = np.subtract(box.theta_max, box.theta_min)
    worst = -np.inf
    for _ in range(200):
        q, qd, xd, vd, ad = _random_case(rng)
        theta_hat = rng.uniform(0, 1, 6) * width
        M, K = matrices(q, qd)[:2]
        out = law(q, qd, xd, vd, ad, theta_hat)
        # us2 recovered from the voltage difference to the law without it
        us2 = np.linalg.solve(M, K @ (out.u - plain(q, qd, xd, vd, ad, theta_hat).u))
        theta_tilde = (rng.uniform(0, 1, 6) * 2 - 1) * width
        D = rng.normal(size=2)
        D *= rng.uniform(0, delta_d) / np.linalg.norm(D)
        uncertainty = np.linalg.solve(M, friction_regressor(qd) @ theta_tilde) + D
        worst = max(worst, out.z2 @ (us2 + uncertainty))
    assert worst <= eps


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
    with pytest.raises(TypeError, match="model"):
        ControlLaw(model=FrictionParams())
    assert ControlLaw(model=PlantParams(mh=2000.0)).model.mh == 2000.0
