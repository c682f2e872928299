"""The lab's runs and linear panel give the numbers of the Python API for the same setting."""

import math

import numpy as np
import pytest

import tceas_ctrl as tc
from tceas_ctrl import linear
from tceas_ctrl.lab.linear_panel import (CRITICAL_RATE_ANGLE, CRITICAL_RATE_RTOL, linear_view,
                                         operating_point)
from tceas_ctrl.lab.runs import run_setting
from tceas_ctrl.lab.settings import LabSettings
from tceas_ctrl.params import AdaptationParams, ControllerGains, FrictionParams


def _api_metrics(loop, T):
    return tc.tracking_metrics(tc.simulate(loop, T=T)).to_dict()


def test_a_run_has_the_metrics_of_the_python_api():
    s = LabSettings(T=2.0, gain_scale=1.5, gamma_scale=100.0, estimate_share=0.5,
                    friction_scale=1.5)
    run = run_setting(s)
    loop = tc.closed_loop(
        "ARSTC", "servo", gains=ControllerGains().scaled(1.5),
        friction_params=s.friction(), controller_friction=FrictionParams(),
        adaptation_params=AdaptationParams(
            gamma=tuple(100.0 * g for g in AdaptationParams().gamma),
            theta_hat0=tuple(0.5 * t for t in FrictionParams().theta)))
    api = _api_metrics(loop, 2.0)
    assert run.status == "ok" and run.cause == ""
    for axis in ("h", "a"):
        for m in ("Me", "Ae", "Se"):
            assert run.metrics[axis][m] == pytest.approx(api[axis][m], rel=1e-9)   # both mrad
    assert run.signals["z1h"].shape == run.time.shape
    assert np.max(np.abs(run.signals["z1h"])) == pytest.approx(run.metrics["h"]["Me"])
    assert set(run.estimates) == {f"thetahat[{i}]" for i in range(6)}


def test_estimates_move_with_gamma_and_arsc_has_none():
    slow = run_setting(LabSettings(T=2.0)).estimate_motion()
    fast = run_setting(LabSettings(T=2.0, gamma_scale=1e4)).estimate_motion()
    assert 0 < slow < 1e-6 and fast == pytest.approx(1e4 * slow, rel=0.05)
    arsc = run_setting(LabSettings(T=2.0, controller="ARSC"))
    assert arsc.estimates == {} and arsc.estimate_motion() == 0.0


def test_a_digital_run_below_the_critical_rate_is_unstable_with_its_cause():
    run = run_setting(LabSettings(implementation="digital", rate=4000.0, T=1.0))
    assert run.status == "unstable" and not run.ran
    assert "unstable" in run.cause and "\n" not in run.cause
    assert run.metrics == {} and run.time.size == 0


def test_a_voltage_limit_that_is_reached_saturates():
    run = run_setting(LabSettings(implementation="digital", voltage_limit=500.0, T=2.0))
    assert run.status in ("saturated", "limit-cycle")
    assert run.extra["limited_share"] > 0.01
    assert np.max(np.abs(run.signals["ua"])) <= 500.0 * (1 + 1e-12)


def test_the_disturbances_change_the_errors():
    none = run_setting(LabSettings(T=3.0))
    pulses = run_setting(LabSettings(T=3.0, disturbance="pulses", pulse_torque=2000.0))
    road = run_setting(LabSettings(T=3.0, disturbance="road", road_class="C"))
    assert pulses.metrics["h"]["Me"] > 2 * none.metrics["h"]["Me"]
    assert road.metrics["h"]["Me"] > 2 * none.metrics["h"]["Me"]
    rougher = run_setting(LabSettings(T=3.0, disturbance="road", road_class="E"))
    assert rougher.metrics["h"]["Me"] > road.metrics["h"]["Me"]


def test_a_run_that_cannot_be_made_is_failed_not_raised():
    run = run_setting(LabSettings(T=1.0, controller="no_such_module_here:make"))
    assert run.status == "failed" and "no_such_module_here" in run.cause


def test_bad_settings_are_refused():
    with pytest.raises(TypeError, match="settings = .* must be a LabSettings"):
        run_setting({"T": 1.0})


def test_the_linear_panel_has_the_margins_of_the_linear_api():
    s = LabSettings(command="positioning", T=4.0, gain_scale=2.0)
    view = linear_view(s)
    qh, qa, wh, wa = operating_point(s)
    assert (qh, qa) == pytest.approx((0.1 * (1 - math.exp(-16)), 0.6 * (1 - math.exp(-16))))
    point = linear.frozen_point("ARSTC", qh, qa, wh, wa, **s.loop_options())
    for at in ("uh", "ua"):
        api = linear.loop_margins(linear.loop_transfer(point, at))
        lab = view.loops[at].margins
        assert lab.phase_margin == pytest.approx(api.phase_margin, abs=1e-6)
        assert lab.gain_crossover == pytest.approx(api.gain_crossover, rel=1e-9)
    # at rest, at the angles rounded to CRITICAL_RATE_ANGLE
    rqh, rqa = view.critical_point
    assert abs(rqh - qh) <= CRITICAL_RATE_ANGLE / 2 and abs(rqa - qa) <= CRITICAL_RATE_ANGLE / 2
    rate = linear.critical_sample_rate("ARSTC", 0, qh=rqh, qa=rqa, rtol=CRITICAL_RATE_RTOL,
                                       **s.loop_options())
    exact = linear.critical_sample_rate("ARSTC", 0, qh=qh, qa=qa, rtol=CRITICAL_RATE_RTOL,
                                        **s.loop_options())
    assert rate == pytest.approx(exact, rel=CRITICAL_RATE_RTOL)
    assert view.critical_rate == pytest.approx(rate, rel=1e-12)
    # twice the gains need about twice the rate
    base = linear_view(s.replace(gain_scale=1.0)).critical_rate
    assert view.critical_rate / base == pytest.approx(2.0, rel=0.1)


def test_the_linear_panel_of_a_point_it_cannot_linearize_is_failed():
    view = linear_view(LabSettings(controller="no_such_module_here:make"))
    assert view.status == "failed" and view.loops == {} and math.isnan(view.critical_rate)
