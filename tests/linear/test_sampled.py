"""Linear analysis of the sampled-data loop in discrete time."""

import math

import numpy as np
import pytest

import tceas_ctrl as tc
from tceas_ctrl.linear import frozen_point, loop_margins, loop_transfer
from tceas_ctrl.linear.margins import is_stable
from tceas_ctrl.linear.sampled import (critical_sample_rate, sampled_linear_loop,
                                       sampled_margins, sampled_point, sampled_poles,
                                       simulated_critical_rate)


@pytest.mark.parametrize("controller, delay", [("ARSC", 0), ("ARC", 1)])
def test_linear_and_simulated_critical_rates_agree(controller, delay):
    linear = critical_sample_rate(controller, delay)
    simulated = simulated_critical_rate(controller, delay, rtol=0.01)
    assert math.isfinite(linear) and abs(simulated / linear - 1) < 0.05


def test_critical_rate_scales_with_the_gains():
    full = critical_sample_rate("ARSTC", 0)
    quarter = critical_sample_rate("ARSTC", 0, gains=tc.ControllerGains().scaled(0.25))
    assert quarter / full == pytest.approx(0.25, rel=0.01)


def test_discrete_margins_tend_to_the_continuous_ones():
    continuous = loop_margins(loop_transfer(frozen_point("ARSTC"), "uh"))
    fast = sampled_margins(sampled_point("ARSTC", tc.DigitalParams(rate=1e6)), "uh")
    assert fast.phase_margin == pytest.approx(continuous.phase_margin, abs=0.5)
    assert fast.gain_crossover == pytest.approx(continuous.gain_crossover, rel=0.01)


def test_a_delay_costs_the_phase_of_a_sample_at_crossover():
    rate = 20000.0
    m0 = sampled_margins(sampled_point("ARSC", tc.DigitalParams(rate=rate)), "uh")
    m1 = sampled_margins(sampled_point("ARSC", tc.DigitalParams(rate=rate, delay_samples=1)),
                         "uh")
    lost = m0.phase_margin - m1.phase_margin
    # one sample of delay is w_c Ts of phase (the crossover moves a little)
    assert lost == pytest.approx(math.degrees(m0.gain_crossover / rate), rel=0.1)


def test_poles_and_stability():
    point = sampled_point("ARC", tc.DigitalParams(rate=20000))
    assert is_stable(sampled_poles(point))
    assert not is_stable(sampled_poles(sampled_point("ARC", tc.DigitalParams(rate=2000))))
    lin = sampled_linear_loop(point)
    assert lin.dt == 1 / 20000 and lin.output_labels[:2] == ["qh", "qa"]
    np.testing.assert_allclose(np.sort(np.abs(np.linalg.eigvals(lin.A))),
                               np.sort(np.abs(sampled_poles(point))))
    assert is_stable([0.5, 1.0 + 1e-9]) and not is_stable([0.5, 1.001])
