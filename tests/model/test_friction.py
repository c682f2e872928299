"""Friction models: linear in theta, odd, and the LuGre steady state."""

import numpy as np
import pytest

from tceas_ctrl.model import (CoulombViscousAxis, LuGreAxis, axis_friction_torque,
                              friction_regressor, friction_torque, lugre_bristle_rate,
                              lugre_torque)
from tceas_ctrl.params import AxisFriction, FrictionParams


def test_torque_is_regressor_times_theta(rng):
    for _ in range(50):
        params = FrictionParams().with_theta(rng.uniform(0, 300, 6))
        w = rng.normal(scale=0.5, size=2)
        np.testing.assert_allclose(friction_regressor(w, params) @ params.theta,
                                   friction_torque(w, params), rtol=1e-13, atol=1e-12)


def test_regressor_is_block_diagonal():
    phi = friction_regressor([0.4, -0.7])
    assert phi.shape == (2, 6)
    assert np.all(phi[0, 3:] == 0) and np.all(phi[1, :3] == 0)
    assert phi[0, 2] == 0.4 and phi[1, 5] == -0.7


def test_friction_is_odd_and_dissipative():
    v = np.linspace(-2, 2, 401)
    for axis in (FrictionParams().h, FrictionParams().a):
        tf = axis_friction_torque(v, axis)
        np.testing.assert_allclose(tf, -axis_friction_torque(-v, axis), atol=1e-12)
        assert np.all(tf * v >= 0)


def test_stribeck_hump_peaks_above_coulomb_level():
    """The hump: torque rises above the Coulomb + viscous level at low speed."""
    a = AxisFriction(fs1=90.0, fs2=300.0, fs3=85.0, fc1=20.0, fc2=160.0, fb1=20.0)
    v = np.linspace(1e-4, 0.2, 2000)
    tf = axis_friction_torque(v, a)
    peak = v[np.argmax(tf)]
    assert 0.001 < peak < 0.05
    assert tf.max() > a.fc1 + a.fb1 * peak + 30


def test_lugre_steady_state_is_stribeck_curve():
    p = LuGreAxis()
    for v in (-1.0, 0.05, 0.5, 2.0):
        g = p.Tc + (p.Ts - p.Tc) * np.exp(-(v / p.vs) ** 2)
        z_ss = np.sign(v) * g / p.sigma0
        assert lugre_bristle_rate(z_ss, v, p) == pytest.approx(0.0, abs=1e-12)
        assert lugre_torque(z_ss, v, p) == pytest.approx(np.sign(v) * g + p.sigma2 * v)


def test_coulomb_viscous_torque():
    p = CoulombViscousAxis(Tc=10.0, b=2.0, v_reg=1e-3)
    assert p.torque(1.0) == pytest.approx(12.0)
    assert p.torque(0.0) == 0.0


@pytest.mark.parametrize("build, pattern", [
    (lambda: LuGreAxis(Ts=1.0, Tc=2.0), r"LuGreAxis\.Ts = 1\.0 is not allowed: must be >= Tc"),
    (lambda: LuGreAxis(sigma0=0.0), r"LuGreAxis\.sigma0 = 0\.0"),
    (lambda: CoulombViscousAxis(v_reg=0.0), r"CoulombViscousAxis\.v_reg = 0\.0"),
    (lambda: friction_regressor([0.0, 0.0, 0.0]), r"qdot has shape \(3,\)"),
    (lambda: axis_friction_torque([np.nan], AxisFriction()), r"non-finite"),
    (lambda: lugre_bristle_rate(0.0, np.nan, LuGreAxis()), r"v = nan is not allowed"),
])
def test_bad_inputs(build, pattern):
    with pytest.raises(ValueError, match=pattern):
        build()


def test_bad_types():
    with pytest.raises(TypeError, match="FrictionParams"):
        friction_torque([0, 0], params=AxisFriction())
    with pytest.raises(TypeError, match="AxisFriction"):
        axis_friction_torque(0.0, FrictionParams())
    with pytest.raises(TypeError, match="LuGreAxis"):
        lugre_torque(0.0, 0.0, AxisFriction())
