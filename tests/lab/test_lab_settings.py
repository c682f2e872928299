"""The lab's settings: bounds, choices and what they build."""

import math

import pytest

from tceas_ctrl.lab.settings import BOUNDS, CHOICES, PULSES, LabSettings
from tceas_ctrl.params import AdaptationParams, ControllerGains, FrictionParams


def test_defaults_are_the_papers_setting():
    s = LabSettings()
    assert s.gains() == ControllerGains()
    assert s.friction() == FrictionParams()
    assert s.adaptation().gamma == AdaptationParams().gamma
    assert s.adaptation().theta_hat0 == (0.0,) * 6      # the paper's default start
    assert s.disturbance_blocks() is None and not s.digital


@pytest.mark.parametrize("name, bound", sorted(BOUNDS.items()))
def test_every_bound_is_refused_just_outside_and_accepted_at_its_ends(name, bound):
    for end in (bound.low, bound.high):
        assert getattr(LabSettings(**{name: end}), name) == end
    span = bound.high - bound.low
    for outside in (bound.low - 0.01 * span, bound.high + 0.01 * span):
        if bound.integer:
            outside = math.floor(outside) if outside < bound.low else math.ceil(outside)
        with pytest.raises(ValueError, match=rf"^{name} = .* is not allowed: must be >= "):
            LabSettings(**{name: outside})


@pytest.mark.parametrize("name", sorted(CHOICES))
def test_every_choice_is_refused_outside_its_options(name):
    for option in CHOICES[name]:
        LabSettings(**{name: option})
    with pytest.raises(ValueError, match=rf"^{name} = 'nonsense' is not allowed: must be one of"):
        LabSettings(**{name: "nonsense"})


def test_a_fraction_for_a_whole_number_is_refused():
    with pytest.raises(ValueError, match=r"delay_samples = 1\.5 is not allowed: must be a whole"):
        LabSettings(delay_samples=1.5)


def test_a_user_controller_is_accepted_as_module_function():
    s = LabSettings(controller="user_controllers:make_pd", compare="ARSTC")
    assert s.loop_options() == {"friction_params": FrictionParams()}   # its gains are its own


def test_per_axis_gains_and_scale():
    s = LabSettings(gain_mode="per axis", k1h=600.0, k2sa=3000.0)
    g = s.gains()
    assert g.k1 == (600.0, 8500.0) and g.k2s == (1200.0, 3000.0)
    assert LabSettings(gain_scale=0.5).gains() == ControllerGains().scaled(0.5)


def test_true_friction_and_initial_estimate():
    s = LabSettings(friction_scale=2.0, friction_rate_scale=0.5, estimate_share=1.5)
    f, paper = s.friction(), FrictionParams()
    assert f.h.fs1 == 2 * paper.h.fs1 and f.a.fb1 == 2 * paper.a.fb1
    assert f.h.fc2 == 0.5 * paper.h.fc2 and f.a.fs3 == 0.5 * paper.a.fs3
    assert s.adaptation().theta_hat0 == tuple(1.5 * t for t in paper.theta)
    # the controller's regressor keeps the paper's rates: a shape mismatch, on purpose
    assert s.loop_options()["controller_friction"] == FrictionParams()


def test_arsc_gets_no_adaptive_law():
    assert "adaptation_params" not in LabSettings().loop_options("ARSC")
    assert "adaptation_params" in LabSettings().loop_options("ARC")


def test_digital_params_and_pulses():
    s = LabSettings(implementation="digital", rate=5000.0, delay_samples=1, encoder_bits=20,
                    speed_estimator="observer", voltage_limit=600.0, disturbance="pulses",
                    pulse_torque=-800.0)
    d = s.digital_params()
    assert (d.rate, d.delay_samples, d.encoder_bits, d.speed_estimator, d.voltage_limit) == (
        5000.0, 1, 20, "observer", (600.0, 600.0))
    block = s.disturbance_blocks()
    start, width = PULSES["dh"]
    assert block.output(start + width / 2, [], [])[0] == -800.0
    assert block.output(start - 0.1, [], [])[0] == 0.0
