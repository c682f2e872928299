"""Mount loads against a direct sum of d'Alembert forces over the discretised rod."""

import numpy as np
import pytest

from tceas_ctrl.model.mount_loads import MountLoads, mount_torques
from tceas_ctrl.params import PlantParams
from tceas_ctrl.model.vehicle import VehicleParams


def _direct(qh, qa, z_acc, pitch, pitch_acc, roll, roll_acc, p, v, n=4000):
    """Sum -dm (a - g) over mass points of the rod; independent of the formulas."""
    mount = np.array(v.mount)
    u = np.array([np.cos(qa), np.sin(qa), 0.0])
    w = np.array([np.sin(qa), -np.cos(qa), 0.0])
    trunnion = mount + p.La * u
    s = (np.arange(n) + 0.5) / n * p.Lh
    d = np.cos(qh) * u + np.array([0.0, 0.0, np.sin(qh)])
    r = trunnion + np.outer(s, d)                       # points, hull frame from the CG
    dm = p.mh / n
    alpha = np.array([roll_acc, pitch_acc, 0.0])

    def loads(acc_cg, alpha, g_h):
        a = acc_cg + np.cross(alpha, r)
        force = -dm * (a - g_h)
        tau_w = np.sum(np.cross(r - trunnion, force) @ w)
        tau_z = np.sum(np.cross(r - mount, force)[:, 2])
        return tau_w, tau_z

    g = p.g
    moving = loads(np.array([0, 0, z_acc]), alpha, np.array([g * pitch, -g * roll, -g]))
    still = loads(np.zeros(3), np.zeros(3), np.array([0.0, 0.0, -g]))
    # positive elevation turns about w; the loads oppose the drive: d = -(tau - tau_static)
    return -(moving[0] - still[0]), -(moving[1] - still[1])


def test_formulas_equal_the_direct_sum(rng):
    p, v = PlantParams(), VehicleParams(mount=(0.4, -0.2, 1.2))
    loads = MountLoads(p, v)
    for _ in range(20):
        qh, qa = rng.uniform(-0.2, 1.0), rng.uniform(-np.pi, np.pi)
        hull = (rng.normal(scale=2.0), rng.normal(scale=0.02), rng.normal(scale=2.0),
                rng.normal(scale=0.02), rng.normal(scale=2.0))
        expected = _direct(qh, qa, *hull, p, v)
        got = loads.torques(qh, qa, *hull)
        scale = np.max(np.abs(expected))
        np.testing.assert_allclose(got, expected, atol=1e-5 * scale)


def test_pure_heave_loads_only_the_elevation():
    p = PlantParams()
    dh, da = mount_torques([0.3, 1.0], [2.0, 0.0, 0.0, 0.0, 0.0])
    assert dh == pytest.approx(p.mh * p.Lh / 2 * np.cos(0.3) * 2.0)
    assert da == pytest.approx(0.0, abs=1e-9)


def test_roll_with_the_barrel_to_the_left():
    """Left side up, barrel to the left: the barrel rises by phi, gravity's torque falls."""
    p = PlantParams()
    dh, _ = mount_torques([0.3, np.pi / 2], [0.0, 0.0, 0.0, 0.01, 0.0])
    assert dh == pytest.approx(-p.mh * p.g * p.Lh / 2 * np.sin(0.3) * 0.01, rel=1e-9)


def test_bad_arguments():
    with pytest.raises(ValueError, match=r"hull has shape \(4,\)"):
        mount_torques([0, 0], [0, 0, 0, 0])
    with pytest.raises(TypeError, match="must be a PlantParams"):
        MountLoads(plant_params=VehicleParams())
