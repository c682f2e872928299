"""Mechanics: reference numbers, first-principles Lagrangian, power balance."""

import math

import control as ct
import numpy as np
import pytest
from scipy.integrate import cumulative_trapezoid, trapezoid

from tceas_ctrl.blocks import disturbance_block, plant_block, tanh_friction_block
from tceas_ctrl.model import (damping_power, forward_dynamics, friction_torque,
                              kinetic_energy, matrices, potential_energy)
from tceas_ctrl.params import PlantParams


def test_reference_numbers_at_rest():
    """Spec section 6, at q = 0, qdot = 0."""
    M, K, C, G = matrices([0.0, 0.0], [0.0, 0.0])
    assert M[0, 0] == pytest.approx(27282.36, abs=0.005)
    assert M[1, 1] == pytest.approx(37224.38, abs=0.005)
    assert K[0, 0] == pytest.approx(1241.714, abs=5e-4)
    assert K[1, 1] == pytest.approx(53.6, abs=1e-12)
    assert C[0, 0] == pytest.approx(3316.699, abs=5e-4)
    assert C[1, 1] == pytest.approx(465.6128, abs=5e-5)
    assert G[0] == pytest.approx(52993.5, abs=0.05)
    assert M[0, 1] == M[1, 0] == K[0, 1] == K[1, 0] == G[1] == 0.0


def _lagrangian_parts(p):
    """Kinetic and potential energy written from first principles (spec section 2).

    Independent of the package: rigid bodies of spec section 2, the cylinder
    motor spinning at theta_c' = d/dt theta_c(qh) (law of cosines) with its
    inertia seen through the efficiency eta, and the azimuth motor at Ns qa'.
    """
    def theta_c(qh):
        s = math.sqrt(p.Ra**2 + p.Rd**2 - 2 * p.Ra * p.Rd * math.cos(qh + p.alpha0))
        return 2 * math.pi * p.Nc * (s - p.R0) / p.Lc

    def kinetic(q, qd):
        qh, _ = q
        wh, wa = qd
        Eh = p.mh / 6 * wa**2 * (3 * p.La**2 + 3 * p.La * p.Lh * math.cos(qh)
                                 + p.Lh**2 * math.cos(qh) ** 2) + p.mh * p.Lh**2 * wh**2 / 6
        Ea = p.ma * p.La**2 * wa**2 / 4
        h = 1e-6
        r = (theta_c(qh + h) - theta_c(qh - h)) / (2 * h)
        cylinder = 0.5 * p.eta * (p.Jc + p.Jcd) * (r * wh) ** 2
        azimuth_motor = 0.5 * p.Js * (p.Ns * wa) ** 2
        return Eh + Ea + cylinder + azimuth_motor

    def potential(q):
        return p.mh * p.g * p.Lh * math.sin(q[0]) / 2

    return kinetic, potential


def _grad(f, x, h):
    g = np.zeros(2)
    for i in range(2):
        e = np.zeros(2)
        e[i] = h
        g[i] = (f(x + e) - f(x - e)) / (2 * h)
    return g


@pytest.mark.parametrize("params", [PlantParams(), PlantParams(mh=1500.0, La=0.8, eta=0.9)])
def test_euler_lagrange_recovers_M_and_velocity_products(params, rng):
    kinetic, potential = _lagrangian_parts(params)
    for _ in range(10):
        q = np.array([rng.uniform(-0.2, 1.0), rng.uniform(-np.pi, np.pi)])
        qd = rng.uniform(-1.0, 1.0, 2)
        M, _, C, G = matrices(q, qd, params)
        # M: Hessian of the kinetic energy in qdot (exact for a quadratic form)
        hv = 1e-3
        M_fd = np.zeros((2, 2))
        for i in range(2):
            ei = np.zeros(2)
            ei[i] = hv
            M_fd[:, i] = (_grad(lambda v: kinetic(q, v), qd + ei, hv)
                          - _grad(lambda v: kinetic(q, v), qd - ei, hv)) / (2 * hv)
        np.testing.assert_allclose(M_fd, M, rtol=1e-5, atol=1e-3 * M.max() * 1e-5)
        # velocity products: (d/dq dT/dqdot) qdot - dT/dq
        hq = 1e-5
        Jq = np.zeros((2, 2))
        for j in range(2):
            ej = np.zeros(2)
            ej[j] = hq
            Jq[:, j] = (_grad(lambda v: kinetic(q + ej, v), qd, hv)
                        - _grad(lambda v: kinetic(q - ej, v), qd, hv)) / (2 * hq)
        products = Jq @ qd - _grad(lambda x: kinetic(x, qd), q, hq)
        Cx2_products = C @ qd - np.array([_viscous_h(q, params) * qd[0],
                                          (params.Kse + params.Bs) * params.Ns**2 * qd[1]])
        np.testing.assert_allclose(products, Cx2_products, rtol=2e-5,
                                   atol=2e-5 * np.abs(Cx2_products).max() + 1e-6)
        np.testing.assert_allclose(_grad(potential, q, 1e-6), G, rtol=1e-8, atol=1e-6)


def _viscous_h(q, p):
    b = q[0] + p.alpha0
    s2 = p.Ra**2 + p.Rd**2 - 2 * p.Ra * p.Rd * math.cos(b)
    A = 4 * math.pi**2 * p.eta * p.Nc**2 * p.Ra**2 * p.Rd**2 / p.Lc**2
    return A * (p.Bc + p.Bcd) * math.sin(b) ** 2 / s2


def test_forward_dynamics_matches_matrices(rng):
    for _ in range(5):
        q = np.array([rng.uniform(-0.5, 2.0), rng.normal()])
        qd, u = rng.normal(size=2), rng.normal(size=2) * 30
        tf, d, f = rng.normal(size=2) * 50, rng.normal(size=2) * 100, rng.normal(size=2) * 10
        M, K, C, G = matrices(q, qd)
        expected = np.linalg.solve(M, K @ u - C @ qd - G - tf + f - d)
        np.testing.assert_allclose(forward_dynamics(q, qd, u, tf, d, f), expected, rtol=1e-12)


def test_power_balance_on_open_loop_trajectory():
    """d/dt (kinetic + potential) = input power - friction and damping losses."""
    plant = plant_block()
    hold = matrices([0, 0], [0, 0])[3][0] / matrices([0, 0], [0, 0])[1][0, 0]
    loop = ct.interconnect([plant, tanh_friction_block(), disturbance_block()],
                           inputs=["uh", "ua"], outputs=["qh", "qa", "wh", "wa", "Tfh", "Tfa"])
    t = np.linspace(0.0, 2.0, 20001)
    u = np.vstack([hold + 15 * np.sin(3 * t), 200 * np.sin(2 * t)])
    resp = ct.input_output_response(loop, t, u, [0.0, 0.0, 0.0, 0.0],
                                    solve_ivp_method="DOP853",
                                    solve_ivp_kwargs={"rtol": 1e-11, "atol": 1e-13})
    qh, qa, wh, wa, Tfh, Tfa = resp.outputs
    assert np.ptp(wa) > 0.1 and np.ptp(wh) > 0.01     # the trajectory really moves
    assert -0.5 < qh.min() and qh.max() < 1.5          # ... within the cylinder's range
    energy = np.array([kinetic_energy([a, b], [c, d]) + potential_energy([a, b])
                       for a, b, c, d in zip(qh, qa, wh, wa)])
    K11 = np.array([matrices([a, 0.0], [0.0, 0.0])[1][0, 0] for a in qh])
    power = (K11 * u[0] * wh + 53.6 * u[1] * wa - Tfh * wh - Tfa * wa
             - np.array([damping_power([a, b], [c, d]) for a, b, c, d in zip(qh, qa, wh, wa)]))
    work = cumulative_trapezoid(power, t, initial=0.0)
    swing = np.ptp(energy)
    np.testing.assert_allclose(energy - energy[0], work, atol=1e-6 * swing)
    # and friction really dissipated something measurable
    assert trapezoid(Tfh * wh + Tfa * wa, t) > 1e-3 * swing


def test_friction_torque_enters_with_its_sign():
    w = [0.3, -0.2]
    tf = friction_torque(w)
    free = forward_dynamics([0, 0], w, [0, 0])
    with_friction = forward_dynamics([0, 0], w, [0, 0], friction_torque=tf)
    M = matrices([0, 0], w)[0]
    np.testing.assert_allclose(free - with_friction, tf / np.diag(M), rtol=1e-12)


@pytest.mark.parametrize("bad, pattern", [
    (dict(q=[0.0], qdot=[0.0, 0.0]), r"q has shape \(1,\)"),
    (dict(q=[0.0, np.nan], qdot=[0.0, 0.0]), r"q = .* every entry must be finite"),
    (dict(q=[0.0, 0.0], qdot=[[0.0, 0.0]]), r"qdot has shape \(1, 2\)"),
])
def test_bad_state_is_rejected(bad, pattern):
    with pytest.raises(ValueError, match=pattern):
        matrices(**bad)


def test_angle_outside_the_cylinders_leverage_is_rejected():
    alpha0 = PlantParams().alpha0
    with pytest.raises(ValueError, match=r"qh = .* is not allowed: the cylinder has leverage"):
        matrices([-alpha0 - 0.01, 0.0], [0.0, 0.0])
    with pytest.raises(ValueError, match="leverage"):
        forward_dynamics([np.pi, 0.0], [0.0, 0.0], [0.0, 0.0])
    assert matrices([-alpha0 + 0.01, 0.0], [0.0, 0.0])[1][0, 0] > 0


def test_bad_params_type():
    with pytest.raises(TypeError, match="PlantParams"):
        matrices([0, 0], [0, 0], params={"mh": 1.0})
