"""The gain design rule of the digital study."""

from dataclasses import replace

import pytest

import tceas_ctrl as tc
from tceas_ctrl.digital import (REALISTIC, DesignError, DigitalRunSpec, actuator_gain_scale,
                                design_gain_scale, execute_digital, phase_margins)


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


def test_the_actuator_design_keeps_the_voltage_inside_its_limit_and_the_margin():
    design = actuator_gain_scale(REALISTIC, T=2.0, rtol=0.05)
    assert design.phase_scale == design_gain_scale(REALISTIC)
    # the base's observer passes the encoder's steps to the voltage: the limit, not the
    # phase margin, sets its gains
    assert design.limited_by == "voltage limit" and design.scale < design.phase_scale
    assert min(design.margins) >= 45.0
    assert min(phase_margins(REALISTIC, design.scale)) == pytest.approx(min(design.margins))
    for reference in ("positioning", "servo"):          # rerun: the check is what it says
        run = execute_digital(DigitalRunSpec("ARSTC", reference, digital=REALISTIC,
                                             gain_scale=design.scale, T=2.0))
        assert run.extra["status"] == "ok", run.extra["cause"]
        assert run.extra["limited_share"] <= 0.01
    # 5 % above the design's scale, the runs are no longer all ok (it is the largest)
    above = [execute_digital(DigitalRunSpec("ARSTC", r, digital=REALISTIC, T=2.0,
                                            gain_scale=design.scale * 1.05 ** 2))
             for r in ("positioning", "servo")]
    assert any(run.extra["status"] != "ok" for run in above)


def test_an_impossible_actuator_is_a_design_error():
    # 300 V cannot give the 830 V the azimuth's command needs at its start, at any gains
    with pytest.raises(DesignError, match=r"no gain scale down to 0\.001 keeps the"):
        actuator_gain_scale(replace(REALISTIC, voltage_limit=(300.0, 300.0)), T=0.5)
