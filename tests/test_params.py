"""Parameter objects: the paper's defaults, variation, dict round trips, validation."""

import dataclasses
import math

import numpy as np
import pytest

from tceas_ctrl.params import (THETA_NAMES, AdaptationParams, AxisFriction, ControllerGains,
                               FrictionParams, PlantParams)


def test_defaults_are_the_papers_values():
    p = PlantParams()
    assert (p.mh, p.Lh, p.ma, p.La, p.Nc, p.Lc, p.Ns) == (2100.0, 5.15, 5200.0, 1.15, 3.0,
                                                           0.02, 16.0)
    assert p.alpha0 == pytest.approx(math.asin(0.65))
    f = FrictionParams()
    assert f.theta.tolist() == [42.0, 23.0, 12.0, 90.0, 20.0, 20.0]
    assert (f.h.fs2, f.h.fs3, f.h.fc2, f.a.fs2, f.a.fs3, f.a.fc2) == (110, 0.5, 30, 300, 85, 160)
    g = ControllerGains()
    assert (g.k1, g.k2, g.k2s) == ((5000, 8500), (1000, 1600), (1200, 2000))
    a = AdaptationParams()
    assert a.gamma == (60, 0.5, 1.5, 110, 6.6, 4)
    assert a.theta_min == (0.0,) * 6 and a.theta_max == (500, 200, 200, 1000, 500, 500)
    assert a.initial_estimate.tolist() == [0.0] * 6
    assert THETA_NAMES == ("fs1h", "fc1h", "fb1h", "fs1a", "fc1a", "fb1a")


@pytest.mark.parametrize("obj", [PlantParams(), AxisFriction(), FrictionParams(),
                                 ControllerGains(robust="smooth", eps=0.1, delta_d=2.0),
                                 AdaptationParams(theta_hat0=[1, 2, 3, 4, 5, 6])])
def test_dict_round_trip(obj):
    data = obj.to_dict()
    assert type(obj).from_dict(data) == obj
    # plain values only (JSON-friendly)
    import json
    json.dumps(data)


def test_replace_is_checked_again():
    p = PlantParams().replace(mh=2500.0)
    assert p.mh == 2500.0
    with pytest.raises(ValueError, match="PlantParams.mh = -1.0"):
        dataclasses.replace(p, mh=-1.0)


def test_with_theta_changes_only_amplitudes():
    f = FrictionParams().with_theta([1, 2, 3, 4, 5, 6])
    assert f.theta.tolist() == [1, 2, 3, 4, 5, 6]
    assert f.a.fs2 == 300.0


@pytest.mark.parametrize("kwargs, pattern", [
    ({"mh": -2100.0}, r"PlantParams\.mh = -2100\.0 is not allowed: must be > 0 \(kg\)"),
    ({"Lc": 0.0}, r"PlantParams\.Lc = 0\.0 is not allowed: must be > 0 \(m\)"),
    ({"eta": 1.2}, r"PlantParams\.eta = 1\.2 is not allowed: must be > 0 and <= 1"),
    ({"g": float("nan")}, r"PlantParams\.g = nan is not allowed: must be a finite"),
    ({"alpha0": 4.0}, r"PlantParams\.alpha0 = 4\.0 is not allowed"),
    ({"Bs": -0.1}, r"PlantParams\.Bs = -0\.1 is not allowed: must be >= 0"),
])
def test_plant_validation(kwargs, pattern):
    with pytest.raises(ValueError, match=pattern):
        PlantParams(**kwargs)


def test_plant_rejects_non_numbers():
    with pytest.raises(TypeError, match="PlantParams.mh = '2100'"):
        PlantParams(mh="2100")


@pytest.mark.parametrize("kwargs, pattern", [
    ({"fs1": -1.0}, r"AxisFriction\.fs1 = -1\.0"),
    ({"fc2": 0.0}, r"AxisFriction\.fc2 = 0\.0 is not allowed: must be > 0"),
    ({"fs3": 200.0}, r"AxisFriction\.fs3 = 200\.0 is not allowed: must be <= fs2"),
    ({"fb1": float("inf")}, r"AxisFriction\.fb1 = inf"),
])
def test_friction_validation(kwargs, pattern):
    with pytest.raises(ValueError, match=pattern):
        AxisFriction(**kwargs)


def test_friction_params_accept_dicts_and_reject_others():
    assert FrictionParams(h={"fs1": 1.0}).h.fs1 == 1.0
    with pytest.raises(TypeError, match="FrictionParams.a"):
        FrictionParams(a=3.0)


@pytest.mark.parametrize("kwargs, pattern", [
    ({"k1": (5000.0, -1.0)}, r"ControllerGains\.k1\[1\] \(a axis\) = -1\.0"),
    ({"k2": (0.0, 1600.0)}, r"ControllerGains\.k2\[0\] \(h axis\) = 0\.0 .* must be > 0"),
    ({"k2s": (1200.0, float("nan"))}, r"ControllerGains\.k2s .* finite"),
    ({"k2s": (-1.0, 0.0)}, r"ControllerGains\.k2s\[0\] \(h axis\) = -1\.0 .* must be >= 0"),
    ({"k1": (1.0, 2.0, 3.0)}, r"ControllerGains\.k1 has shape \(3,\)"),
    ({"eps": 0.1}, r"eps = 0\.1 is given but robust = 'linear' does not use it"),
    ({"robust": "smooth", "eps": 0.1}, r"robust = 'smooth' needs eps .* and delta_d"),
    ({"robust": "both", "eps": -0.1, "delta_d": 1.0}, r"ControllerGains\.eps = -0\.1"),
    ({"robust": "tanh"}, r"ControllerGains\.robust = 'tanh' is not allowed"),
])
def test_gain_validation(kwargs, pattern):
    with pytest.raises(ValueError, match=pattern):
        ControllerGains(**kwargs)


def test_theorem1_rate_matches_eigenvalues():
    g = ControllerGains()
    # min eig of [[5000, -1/2], [-1/2, 1000]] is just below 1000
    assert g.theorem1_rate() == pytest.approx(2 * (1000 - 0.25 / 4000), rel=1e-9)


@pytest.mark.parametrize("kwargs, pattern", [
    ({"gamma": (60, 0.5, -1.5, 110, 6.6, 4)},
     r"gamma\[2\] \(fb1h\) = -1\.5 is not allowed: Gamma must be positive definite"),
    ({"gamma": (60, 0.5, 0.0, 110, 6.6, 4)}, r"gamma\[2\] \(fb1h\) = 0\.0"),
    ({"gamma": np.ones((6, 6))}, r"gamma is not diagonal"),
    ({"gamma": (1.0, 2.0)}, r"gamma has shape \(2,\)"),
    ({"theta_min": (0, 0, 0, 2000, 0, 0)},
     r"theta_min\[3\] \(fs1a\) = 2000\.0 is not allowed: must be <= theta_max\[3\] = 1000\.0"),
    ({"theta_max": (500, 200, float("nan"), 1000, 500, 500)}, r"theta_max .* finite"),
    ({"theta_hat0": (600, 0, 0, 0, 0, 0)},
     r"theta_hat0\[0\] \(fs1h\) = 600\.0 is not allowed: must be in \[theta_min, theta_max\]"),
])
def test_adaptation_validation(kwargs, pattern):
    with pytest.raises(ValueError, match=pattern):
        AdaptationParams(**kwargs)


@pytest.mark.parametrize("gamma", [("x",) * 6, (True,) * 6, [[True] * 6] * 6, "60"])
def test_adaptation_gains_refuse_strings_and_booleans(gamma):
    with pytest.raises(TypeError, match=r"AdaptationParams.gamma = .* is not allowed: must be "
                                        r"real numbers, not strings or booleans"):
        AdaptationParams(gamma=gamma)


def test_adaptation_accepts_a_diagonal_matrix():
    a = AdaptationParams(gamma=np.diag([1.0, 2, 3, 4, 5, 6]))
    assert a.gamma == (1.0, 2.0, 3.0, 4.0, 5.0, 6.0)


def test_from_dict_rejects_unknown_keys():
    with pytest.raises(ValueError, match=r"unknown key\(s\) \['mass'\]"):
        PlantParams.from_dict({"mass": 1.0})
    with pytest.raises(TypeError, match="needs a dict"):
        PlantParams.from_dict([1, 2])


def test_nested_parameters_are_replaced_in_one_call():
    friction = FrictionParams().replace(h={"fc1": 40.0})
    assert friction.h.fc1 == 40.0 and friction.a == FrictionParams().a
    with pytest.raises(TypeError, match=r"FrictionParams.replace: \['fc1'\] are not fields; "
                                        r"the fields are \['h', 'a'"):
        FrictionParams().replace(fc1=40.0)
    with pytest.raises(TypeError, match=r"AxisFriction.replace: \['fc9'\] are not fields"):
        FrictionParams().replace(h={"fc9": 1.0})
