"""The gain design rule of the digital study."""

from dataclasses import replace

import pytest

import tceas_ctrl as tc
from tceas_ctrl.digital import REALISTIC, design_gain_scale, phase_margins


def test_design_rule_keeps_the_margin_and_no_more():
    scale = design_gain_scale(REALISTIC)
    assert 0.0 < scale < 1.0
    assert min(phase_margins(REALISTIC, scale)) >= 45.0
    assert min(phase_margins(REALISTIC, scale * 1.01)) < 45.0


def test_design_rule_scales_with_the_rate():
    slow = design_gain_scale(replace(REALISTIC, rate=5000.0))
    assert slow / design_gain_scale(REALISTIC) == pytest.approx(0.5, rel=0.02)


def test_paper_gains_are_allowed_where_the_loop_is_fast_enough():
    assert design_gain_scale(tc.DigitalParams(rate=200000.0)) == 1.0


def test_bad_margin_is_refused():
    with pytest.raises(ValueError, match="phase_margin = 95.0 is not allowed"):
        design_gain_scale(REALISTIC, phase_margin=95.0)
