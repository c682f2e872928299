"""DigitalParams: the checks of every field."""

import pytest

import tceas_ctrl as tc


@pytest.mark.parametrize("kwargs, error, match", [
    ({"rate": 0.0}, ValueError, r"DigitalParams.rate = 0.0 is not allowed: must be >= 0.001"),
    ({"rate": -5.0}, ValueError, r"DigitalParams.rate = -5.0"),
    ({"rate": float("inf")}, ValueError, r"DigitalParams.rate = inf .* finite"),
    ({"encoder_bits": 0}, ValueError, r"DigitalParams.encoder_bits = 0 is not allowed: must be >= 1"),
    ({"encoder_bits": 2.5}, TypeError, r"DigitalParams.encoder_bits = 2.5 .* whole number"),
    ({"delay_samples": -1}, ValueError, r"DigitalParams.delay_samples = -1 is not allowed"),
    ({"voltage_limit": (0.0, 10.0)}, ValueError, r"voltage_limit\[0\] \(h axis\) = 0.0"),
    ({"voltage_limit": (10.0, -1.0)}, ValueError, r"voltage_limit\[1\] \(a axis\) = -1.0"),
    ({"slew_limit": (1e5,)}, ValueError, r"slew_limit has shape \(1,\)"),
    ({"encoder_noise": -1e-6}, ValueError, r"encoder_noise = -1e-06"),
    ({"speed_estimator": "kalman"}, ValueError, r"speed_estimator = 'kalman' is not allowed"),
    ({"rate": 1000.0, "speed_estimator": "observer", "estimator_bandwidth": 500.0}, ValueError,
     r"estimator_bandwidth = 500.0 is not allowed: must be > 0 and < 500"),
    ({"estimator_bandwidth": 100.0}, ValueError,
     r"estimator_bandwidth = 100.0 is given but speed_estimator = 'exact' has no bandwidth"),
    ({"seed": -1}, ValueError, r"DigitalParams.seed = -1"),
])
def test_bad_values_are_refused_by_name(kwargs, error, match):
    with pytest.raises(error, match=match):
        tc.DigitalParams(**kwargs)


def test_defaults_and_round_trip():
    d = tc.DigitalParams(rate=4000, encoder_bits=18, voltage_limit=(270, 270))
    assert d.Ts == 1 / 4000 and d.bandwidth == 400.0
    assert tc.DigitalParams.from_dict(d.to_dict()) == d
