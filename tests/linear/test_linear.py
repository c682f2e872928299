"""Linear analysis: linearized plant, analytic loop, delay margin in the time domain."""

import json
import math
import shutil
import subprocess
import sys

import numpy as np
import pytest

import tceas_ctrl as tc
from tceas_ctrl.linear import (OperatingPointError, analytic_loop,
                               analytic_loop_system, frozen_point, linear_blocks, linear_loop,
                               linear_plant, loop_margins, loop_transfer,
                               loop_transfer_matrix, points_from_response,
                               static_equilibrium, zoh_sample_rate)
from tceas_ctrl.linear.maps import friction_slope, margin_map
from tceas_ctrl.model import forward_dynamics, matrices
from tceas_ctrl.model.cylinder import kinematic_ratio


def _plant(point):
    return next(b for b in linear_blocks(point) if b.name == "plant")


def test_linearized_plant_equals_finite_differences_of_the_model(rng):
    for _ in range(3):
        q = [rng.uniform(-0.1, 0.6), rng.uniform(-1, 1)]
        w = list(rng.uniform(-0.3, 0.3, 2))
        point = frozen_point("ARSTC", *q, *w)
        P = _plant(point)
        # the plant's eight inputs at the point: uh ua Tfh Tfa dh da fc fs
        u0 = tc.compile_loop(point.loop).signals([0.0], point.x.reshape(-1, 1))[0][:8, 0]
        h = 1e-6

        def f(x, u):
            return np.r_[x[2:], forward_dynamics(x[:2], x[2:], u[:2], u[2:4], u[4:6], u[6:8])]
        x0 = np.r_[q, w]
        A = np.column_stack([(f(x0 + h * e, u0) - f(x0 - h * e, u0)) / (2 * h)
                             for e in np.eye(4)])
        B = np.column_stack([(f(x0, u0 + h * e) - f(x0, u0 - h * e)) / (2 * h)
                             for e in np.eye(8)])
        np.testing.assert_allclose(P.A, A, rtol=1e-5, atol=1e-7)
        np.testing.assert_allclose(P.B, B, rtol=1e-5, atol=1e-10)
        assert P.input_labels[:4] == ["uh", "ua", "Tfh", "Tfa"]
        assert P.state_labels == ["qh", "qa", "wh", "wa"]


def test_linearized_plant_at_rest_against_hand_derived_entries():
    p = tc.PlantParams()
    q = 0.3
    op = static_equilibrium(q, 0.2)
    point = frozen_point("ARSTC", q, 0.2, 0.0, 0.0)
    P = linear_plant(point)                 # plant with its friction
    M, K, C, G = matrices([q, 0.2], [0.0, 0.0])
    slope = friction_slope([0.0])[:, 0]
    # d qh''/d wh = -(viscous + friction slope) / M11, and so on
    assert P.A[2, 2] == pytest.approx(-(C[0, 0] + slope[0]) / M[0, 0], rel=1e-6)
    assert P.A[3, 3] == pytest.approx(-(C[1, 1] + slope[1]) / M[1, 1], rel=1e-6)
    assert P.B[2, 0] == pytest.approx(K[0, 0] / M[0, 0], rel=1e-6)
    assert P.B[3, 1] == pytest.approx(p.Ks * p.Ns / M[1, 1], rel=1e-6)
    # d qh''/d qh at rest: (K11' uh - G1') / M11, with K11 = eta r Kc and G1' = -mh g Lh sin/2
    dq = 1e-6
    dK11 = p.eta * p.Kc * (kinematic_ratio(q + dq) - kinematic_ratio(q - dq)) / (2 * dq)
    expected = (dK11 * op.inputs[0] + p.mh * p.g * p.Lh * math.sin(q) / 2) / M[0, 0]
    assert P.A[2, 0] == pytest.approx(expected, rel=1e-5)
    assert P.A[3, 1] == pytest.approx(0.0, abs=1e-9)       # no gravity on the azimuth


def test_static_equilibrium():
    op = static_equilibrium(0.2, 0.5)
    M, K, C, G = matrices([0.2, 0.5], [0, 0])
    assert op.inputs[0] == pytest.approx(G[0] / K[0, 0], rel=1e-9)
    assert op.inputs[1] == pytest.approx(0.0, abs=1e-9)
    np.testing.assert_allclose(op.states, [0.2, 0.5, 0.0, 0.0], atol=1e-12)
    with pytest.raises(ValueError, match="cylinder has leverage"):
        static_equilibrium(2.5)
    with pytest.raises(ValueError, match="qh = nan"):
        static_equilibrium(float("nan"))
    assert issubclass(OperatingPointError, RuntimeError)


def test_frozen_point_sits_on_its_ramp():
    point = frozen_point("ARC", 0.2, 0.4, 0.1, -0.2)
    out = point.loop.output(0.0, point.x, [])
    labels = point.loop.output_labels
    for name in ("z1h", "z1a", "z2h", "z2a"):
        assert out[labels.index(name)] == pytest.approx(0.0, abs=1e-15)
    assert point.plant_state == (0.2, 0.4, 0.1, -0.2)


@pytest.mark.parametrize("controller", ["ARSTC", "ARC"])
@pytest.mark.parametrize("state", [(0.1, 0.6, 0.0, 0.0), (0.5, -1.0, 0.3, 0.5)])
def test_linearized_loop_matches_the_analytic_loop(controller, state):
    point = frozen_point(controller, *state)
    analytic = analytic_loop(controller=controller)
    for at, axis in (("uh", "h"), ("ua", "a")):
        m = loop_margins(loop_transfer(point, at))
        assert m.gain_crossover == pytest.approx(analytic[axis]["crossover"], rel=1e-3)
        assert m.phase_margin == pytest.approx(analytic[axis]["phase_margin"], abs=0.02)
        assert m.delay_margin == pytest.approx(analytic[axis]["delay_margin"], rel=1e-3)


def test_analytic_formula_against_its_own_frequency_response():
    for axis in "ha":
        L = analytic_loop_system(axis)
        a = analytic_loop()[axis]
        assert abs(complex(L(1j * a["crossover"]))) == pytest.approx(1.0, rel=1e-9)
        assert 180 + math.degrees(np.angle(complex(L(1j * a["crossover"])))) == \
            pytest.approx(a["phase_margin"], rel=1e-9)


def _delayed_loop_peak_ratio(L, delay, periods=40):
    """Close u = -y(t - delay) on the state-space L; ratio of late to early peak |y|."""
    A, B, C = L.A, L.B[:, 0], L.C[0]
    wc = loop_margins(L).gain_crossover
    dt = delay / 40
    n_delay = 40
    steps = int(periods * 2 * math.pi / wc / dt)
    x = np.zeros(A.shape[0])
    x[:4] = 1e-6          # the plant states; the estimates are decoupled integrators
    history = np.zeros(steps + n_delay + 1)        # y(t) for the delayed feedback
    y = np.empty(steps)
    for k in range(steps):
        u0, u1 = -history[k], -history[k + 1]      # u at t and t + dt (delayed samples)
        um = 0.5 * (u0 + u1)
        k1 = A @ x + B * u0
        k2 = A @ (x + 0.5 * dt * k1) + B * um
        k3 = A @ (x + 0.5 * dt * k2) + B * um
        k4 = A @ (x + dt * k3) + B * u1
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        y[k] = C @ x
        history[k + n_delay + 1] = y[k]
    quarter = steps // 4
    return np.max(np.abs(y[-quarter:])) / np.max(np.abs(y[quarter:2 * quarter]))


def test_delay_margin_is_the_edge_of_stability_in_the_time_domain():
    point = frozen_point("ARSTC", 0.1, 0.6, 0.0, 0.0)
    for at in ("uh", "ua"):
        L = loop_transfer(point, at)
        # keep the plant's two states and drop the estimates' (decoupled integrators)
        dm = loop_margins(L).delay_margin
        assert _delayed_loop_peak_ratio(L, 0.9 * dm) < 0.5
        assert _delayed_loop_peak_ratio(L, 1.1 * dm) > 2.0


def test_closed_loop_poles_are_the_designed_ones():
    poles = np.linalg.eigvals(linear_loop(frozen_point("ARSTC", 0.1, 0.6, 0, 0)).A).real
    for expected in (-2200, -3600, -5000, -8500):
        assert np.min(np.abs(poles - expected)) < 0.01 * abs(expected)


def test_mimo_loop_and_points_from_a_response():
    loop = tc.closed_loop("ARSTC", "servo")
    resp = tc.simulate(loop, T=1.0)
    points = points_from_response(loop, resp, [0.5, 1.0])
    assert points[0].t == 0.5 and points[0].x[2] > 0.01        # moving
    Lm = loop_transfer_matrix(points[0])
    assert Lm.ninputs == Lm.noutputs == 2
    with pytest.raises(ValueError, match="outside the response"):
        points_from_response(loop, resp, [2.0])


def test_zoh_sample_rate_formula():
    m = loop_margins(analytic_loop_system("h"))
    rate = zoh_sample_rate(m, 45.0)
    Ts = 1 / rate
    assert m.gain_crossover * Ts / 2 == pytest.approx(math.radians(m.phase_margin - 45.0))
    assert zoh_sample_rate(m, 85.0) == math.inf
    with pytest.raises(ValueError, match="remaining_phase_margin = -1.0"):
        zoh_sample_rate(m, -1.0)


def test_friction_slope_at_rest():
    f = tc.FrictionParams()
    s = friction_slope([0.0])[:, 0]
    for value, a in zip(s, (f.h, f.a)):
        assert value == pytest.approx(a.fs1 * (a.fs2 - a.fs3) + a.fc1 * a.fc2 + a.fb1,
                                      rel=1e-6)


def test_margin_map_shape():
    mmap = margin_map(qh=[0.0, 0.3], speeds=[0.0, 0.2])
    assert mmap.field("uh", "phase_margin").shape == (2, 2)
    assert len(mmap.rows()) == 8


def test_bad_arguments():
    point = frozen_point()
    with pytest.raises(ValueError, match="at = 'u' is not allowed"):
        loop_transfer(point, "u")
    with pytest.raises(ValueError, match="other = 'half' is not allowed"):
        loop_transfer(point, "uh", "half")
    with pytest.raises(TypeError, match="must be a SISO"):
        loop_margins(loop_transfer_matrix(point))
    with pytest.raises(ValueError, match="inputs: 'xdh' is not a plant input"):
        linear_loop(point, inputs=["xdh"])


def test_report_files(report_dir):
    for name in ("report.html", "report.md", "margins.csv", "margin_map.csv",
                 "operating_points.csv", "friction_slope.csv", "bode.png", "config.json"):
        assert (report_dir / name).stat().st_size > 100
    page = (report_dir / "report.html").read_text()
    assert page.count("data:image/png;base64,") == 6
    assert "src=\"http" not in page and "href=" not in page     # nothing to fetch: offline
    assert "Interpretation" in page


def test_report_opens_in_headless_chromium(report_dir, tmp_path):
    browser = shutil.which("chromium") or shutil.which("chromium-browser")
    if browser is None:
        pytest.skip("Chromium is not installed")
    shot = tmp_path / "report.png"
    done = subprocess.run(
        [browser, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
         "--no-first-run", "--disable-background-networking", "--disable-component-update",
         "--disable-sync", f"--user-data-dir={tmp_path / 'profile'}",
         "--window-size=1200,3000", f"--screenshot={shot}",
         (report_dir / "report.html").as_uri()], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert shot.stat().st_size > 50_000                # a rendered page, not a blank one
    assert "Uncaught" not in done.stderr


def test_cli_linear_report_with_config(tmp_path, small_config):
    config = tmp_path / "config.json"
    config.write_text(json.dumps({**small_config, "controller": "ARC",
                                  "gains": {"k1": [4000, 7000]}}))
    out = tmp_path / "out"
    done = subprocess.run([sys.executable, "-m", "tceas_ctrl", "linear-report", "--out",
                           str(out), "--config", str(config), "--k2", "900", "1500"],
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    written = json.loads((out / "config.json").read_text())
    assert written["controller"] == "ARC" and written["gains"]["k1"] == [4000.0, 7000.0]
    assert written["gains"]["k2"] == [900.0, 1500.0]


def test_cli_linear_report_rejects_a_bad_config(tmp_path):
    config = tmp_path / "bad.json"
    config.write_text(json.dumps({"gain": {}}))
    done = subprocess.run([sys.executable, "-m", "tceas_ctrl", "linear-report", "--out",
                           str(tmp_path), "--config", str(config)], capture_output=True,
                          text=True)
    assert done.returncode == 2 and "unknown key(s) ['gain']" in done.stderr




def test_no_crossover_and_unstable_loops_are_said_so():
    import control as ct
    from tceas_ctrl.linear import loop_margins, zoh_sample_rate
    small = ct.ss(ct.tf([1.0], [1.0, 1.0]) * 0.1)        # |L| < 1 everywhere
    m = loop_margins(small)
    assert math.isnan(m.gain_crossover) and math.isnan(m.phase_margin)
    assert m.note == ("no gain crossover in the grid [0.1, 1e+06] rad/s (the loop gain stays "
                      "below 1)")
    assert math.isnan(zoh_sample_rate(m))
    unstable = ct.ss(ct.tf([10.0], [1.0, -1.0, 0.0]))   # closed loop s^2 - s + 10: Re s = 0.5
    m = loop_margins(unstable)
    assert not m.stable and m.note == "the closed loop is unstable (a pole at Re s = +0.5 1/s)"
    assert m.unstable_pole == pytest.approx(0.5)
    assert math.isnan(zoh_sample_rate(m))
