"""Sensitivity peaks, disk margins, bandwidth and the notes of loop_margins, on closed forms."""

import math

import control as ct
import numpy as np
import pytest

from tceas_ctrl.linear import analytic_loop, analytic_loop_system
from tceas_ctrl.linear.margins import (NOISE_GAIN, disk_gain_interval, loop_margins,
                                       loop_robustness, zoh_sample_rate)


def _double_integrator_loop(a, b):
    """``L = (b s + a) / s^2``, the exact-cancellation loop's form."""
    return ct.ss(ct.tf([b, a], [1.0, 0.0, 0.0]))


def test_robustness_of_the_analytic_loop_against_its_closed_forms():
    # L = (b s + a)/s^2: |1+L|^2/|1-L|^2 = 1 - 4 a x / (x^2 + (b^2 + 2a) x + a^2), x = w^2,
    # smallest at x = a: alpha = 2 b / sqrt(b^2 + 4 a); |T|^2 = 1/2 and d|T|/dx = 0 are
    # quadratics in x
    ref = analytic_loop()["h"]
    a, b = ref["k1"] * ref["kz"], ref["k1"] + ref["kz"]
    r = loop_robustness(analytic_loop_system("h"))
    alpha = 2 * b / math.sqrt(b * b + 4 * a)
    assert r.disk_alpha == pytest.approx(alpha, rel=1e-9)
    assert r.disk_frequency == pytest.approx(math.sqrt(a), rel=1e-6)
    assert r.disk_gain == pytest.approx(((2 - alpha) / (2 + alpha), (2 + alpha) / (2 - alpha)))
    assert r.disk_phase == pytest.approx(math.degrees(2 * math.atan(alpha / 2)))
    x_bw = ((2 * a + b * b) + math.sqrt((2 * a + b * b) ** 2 + 4 * a * a)) / 2
    assert r.bandwidth == pytest.approx(math.sqrt(x_bw), rel=1e-10)
    x_mt = (-a * a + math.sqrt(a ** 4 + 2 * a ** 3 * b * b)) / (b * b)
    mt = math.sqrt((a * a + b * b * x_mt) / ((a - x_mt) ** 2 + b * b * x_mt))
    assert r.mt == pytest.approx(mt, rel=1e-9)
    assert r.mt_frequency == pytest.approx(math.sqrt(x_mt), rel=1e-4)
    # b^2 > 2a: |S| rises monotonically to its supremum 1 at w -> inf, the grid's end
    assert b * b > 2 * a and "ms" in r.at_edge and r.ms == pytest.approx(1.0, abs=1e-4)
    assert r.stable


def test_sensitivity_peak_inside_the_grid():
    # b^2 < 2a: |S|^2 = x^2 / ((a - x)^2 + b^2 x) peaks at 1/x = 1/a - b^2/(2 a^2)
    a, b = 1.0, 0.5
    r = loop_robustness(_double_integrator_loop(a, b), np.logspace(-3, 3, 2000))
    assert r.ms == pytest.approx(1 / math.sqrt(b * b / a - b ** 4 / (4 * a * a)), rel=1e-9)
    assert r.ms_frequency == pytest.approx(1 / math.sqrt(1 / a - b * b / (2 * a * a)), rel=1e-4)
    assert "ms" not in r.at_edge


def test_second_order_complementary_sensitivity():
    zeta, wn = 0.3, 50.0
    L = ct.ss(ct.tf([wn * wn], [1.0, 2 * zeta * wn, 0.0]))
    r = loop_robustness(L)
    assert r.mt == pytest.approx(1 / (2 * zeta * math.sqrt(1 - zeta * zeta)), rel=1e-9)
    assert r.mt_frequency == pytest.approx(wn * math.sqrt(1 - 2 * zeta * zeta), rel=1e-4)
    bw = wn * math.sqrt(1 - 2 * zeta ** 2 + math.sqrt(4 * zeta ** 4 - 4 * zeta ** 2 + 2))
    assert r.bandwidth == pytest.approx(bw, rel=1e-10)


def test_the_worst_disk_perturbation_reaches_the_critical_point():
    # at the worst frequency some f on the disk's boundary makes f L(j w) = -1
    for L in (analytic_loop_system("a"), ct.ss(ct.tf([2500.0], [1.0, 30.0, 0.0]))):
        r = loop_robustness(L)
        f = -1.0 / complex(np.squeeze(L(1j * r.disk_frequency)))
        delta = (2 / r.disk_alpha) * (f - 1) / (f + 1)
        assert abs(delta) == pytest.approx(1.0, rel=1e-8)


def test_disk_margin_of_an_integrator_loop_and_the_gain_interval():
    # L = k/s: S - 1/2 = (s - k) / (2 (s + k)) has modulus 1/2 at every w: alpha = 2
    r = loop_robustness(ct.ss(ct.tf([100.0], [1.0, 0.0])))
    assert r.disk_alpha == pytest.approx(2.0, rel=1e-9)
    assert r.disk_gain[0] == pytest.approx(0.0, abs=1e-12) and r.disk_gain[1] > 1e12
    assert r.disk_phase == pytest.approx(90.0)
    assert disk_gain_interval(2.0) == (0.0, math.inf)
    assert r.bandwidth == pytest.approx(100.0, rel=1e-10)
    assert disk_gain_interval(1.0) == pytest.approx((1 / 3, 3.0))
    with pytest.raises(ValueError, match="alpha = -1"):
        disk_gain_interval(-1.0)
    with pytest.raises(TypeError, match="must be a SISO"):
        loop_robustness(ct.ss(np.zeros((1, 1)), np.zeros((1, 2)), np.zeros((1, 1)),
                              np.zeros((1, 2))))


def test_a_lower_gain_margin_below_the_noise_level_is_none():
    # L = K (s + 1) / (s (s - 1)): closed loop s^2 + (K - 1) s + K, stable for K > 1;
    # L(j1) = -K: a phase crossover with lower gain margin 1/K
    omega = np.logspace(-2, 9, 4000)
    m = loop_margins(ct.ss(ct.tf([10.0, 10.0], [1.0, -1.0, 0.0])), omega)
    assert m.stable and m.lower_gain_margin == pytest.approx(0.1, rel=1e-9)
    assert m.lower_gain_margin_note == "" and m.noise_gains == ()
    K = 1e7
    m = loop_margins(ct.ss(ct.tf([K, K], [1.0, -1.0, 0.0])), omega)
    assert m.stable and 1 / K < NOISE_GAIN
    assert m.lower_gain_margin == 0.0 and m.noise_gains == pytest.approx((1 / K,), rel=1e-9)
    assert m.lower_gain_margin_note == "none: 1e-07 is numerical noise (below 1e-06)"
    m = loop_margins(analytic_loop_system("h"))
    assert m.lower_gain_margin_note == "none: no phase crossover with the loop gain above 1"


def test_crossover_outside_the_grid_is_no_margin():
    L = analytic_loop_system("h")
    m = loop_margins(L, np.logspace(-1, 2, 500))        # the crossover is at 7354 rad/s
    assert math.isnan(m.gain_crossover) and math.isnan(m.phase_margin)
    assert math.isnan(m.delay_margin)
    assert m.note == ("no gain crossover in the grid [0.1, 100] rad/s (the loop gain stays "
                      "above 1)")
    assert math.isnan(zoh_sample_rate(m))


def test_an_unstable_discrete_loop_is_said_so():
    # L = -2.5 / (z - 1): 1 + L = 0 at z = 3.5, outside the unit circle
    m = loop_margins(ct.ss(ct.tf([-2.5], [1.0, -1.0], 1e-3)),
                     np.logspace(-1, math.log10(math.pi / 1e-3 * 0.999), 500))
    assert not m.stable and m.discrete
    assert m.note == "the closed loop is unstable (a pole at |z| = 3.5)"


def test_no_bandwidth_when_the_closed_loop_starts_below_3_db():
    """|T(0)| = 1/3 here: a resonance lifting |T| above -3 dB later is no bandwidth."""
    L = ct.ss(ct.tf([50.0], [1.0, 0.2, 100.0]))
    r = loop_robustness(L)
    assert math.isnan(r.bandwidth)


def test_disk_gain_interval_of_an_infinite_alpha():
    assert disk_gain_interval(math.inf) == (0.0, math.inf)


def test_a_disk_margin_of_two_or_more_renders_in_db():
    import math

    import control as ct

    from tceas_ctrl.linear.margins import loop_robustness
    from tceas_ctrl.linear.report import _db
    r = loop_robustness(ct.ss(ct.tf(50, [1, 1])))
    assert r.disk_alpha >= 2.0
    assert _db(r.disk_gain[0]) == -math.inf and _db(r.disk_gain[1]) == math.inf
    assert _db(10.0) == 20.0
