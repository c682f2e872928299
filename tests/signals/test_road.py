"""ISO 8608 road profiles: spectrum, RMS, seeds, class and speed."""

import numpy as np
import pytest
from scipy.signal import welch

from tceas_ctrl.blocks import road_block
from tceas_ctrl.model.vehicle import VehicleParams
from tceas_ctrl.signals import ISO8608_CLASSES, RoadProfile, iso8608_psd, iso8608_variance


@pytest.fixture(scope="module")
def long_profile():
    road = RoadProfile("E", seed=7)
    dx = 0.1
    x = np.arange(0.0, 20000.0, dx)
    return road, x, dx, road.height(x)


def test_class_values():
    assert ISO8608_CLASSES["A"] == pytest.approx(16e-6)
    assert ISO8608_CLASSES["E"] == pytest.approx(4096e-6)
    assert ISO8608_CLASSES["H"] == pytest.approx(262144e-6)


def test_rms_matches_the_analytic_value(long_profile):
    road, x, dx, (left, right) = long_profile
    analytic = np.sqrt(iso8608_variance(0.011, 2.83, "E"))
    assert analytic == pytest.approx(0.0609, abs=5e-5)
    assert road.rms == pytest.approx(analytic, rel=1e-12)   # exact bin integrals
    # 20 km hold 220 periods of the longest wave: the sample RMS is close
    assert np.std(left) == pytest.approx(analytic, rel=0.03)
    assert np.std(right) == pytest.approx(analytic, rel=0.03)


def test_psd_follows_the_iso_line_in_octave_bands(long_profile):
    """Welch PSD integrated over octave bands within 15 % of the ISO integral."""
    road, x, dx, (left, _) = long_profile
    n, psd = welch(left, fs=1.0 / dx, nperseg=2**15)           # one-sided, m^2/(cycles/m)
    edges = 0.011 * 2.0 ** np.arange(0, 9)
    edges = edges[edges <= 2.83]
    for lo, hi in zip(edges[:-1], edges[1:]):
        band = (n >= lo) & (n < hi)
        measured = np.trapezoid(psd[band], n[band]) if hasattr(np, "trapezoid") else \
            np.trapz(psd[band], n[band])
        expected = iso8608_variance(lo, hi, "E")
        assert measured == pytest.approx(expected, rel=0.15), (lo, hi)
    # and essentially nothing above the band
    above = n > 3.5
    assert np.sum(psd[above]) * (n[1] - n[0]) < 1e-4 * road.variance


def test_the_psd_line_itself():
    assert iso8608_psd(0.1, "E") == pytest.approx(4096e-6)
    assert iso8608_psd(0.2, "E") == pytest.approx(1024e-6)
    with pytest.raises(ValueError, match="n must be finite and > 0"):
        iso8608_psd(0.0)


def test_same_seed_same_profile_and_another_seed_another():
    x = np.linspace(0, 100, 501)
    a, b, c = RoadProfile(seed=3), RoadProfile(seed=3), RoadProfile(seed=4)
    np.testing.assert_array_equal(a.height(x)[0], b.height(x)[0])
    assert not np.allclose(a.height(x)[0], c.height(x)[0])


def test_class_scales_the_amplitude():
    x = np.linspace(0, 200, 1001)
    e, f = RoadProfile("E", seed=1), RoadProfile("F", seed=1)
    np.testing.assert_allclose(f.height(x)[0], 2.0 * e.height(x)[0], rtol=1e-12, atol=1e-15)


def test_coherence_between_tracks():
    x = np.linspace(0, 5000, 50001)
    same = RoadProfile(seed=2, coherence=1.0).height(x)
    np.testing.assert_array_equal(same[0], same[1])
    free = RoadProfile(seed=2, coherence=0.0).height(x)
    half = RoadProfile(seed=2, coherence=0.5).height(x)
    corr = [np.corrcoef(*p)[0, 1] for p in (free, half)]
    assert abs(corr[0]) < 0.3 and 0.2 < corr[1] < 0.8


def test_speed_and_delay_in_the_road_block():
    vehicle = VehicleParams()
    fast = VehicleParams(speed=2 * vehicle.speed)
    road = RoadProfile(seed=5)
    slow_block = road_block(road, vehicle_params=vehicle)
    fast_block = road_block(road, vehicle_params=fast)
    for t in (0.3, 1.7, 4.0):
        # twice the speed: the same road in half the time
        np.testing.assert_allclose(fast_block.output(t, [], []),
                                   slow_block.output(2 * t, [], []), atol=1e-12)
        # the rear axle sees what the front axle saw wheelbase / speed earlier
        lag = vehicle.wheelbase / vehicle.speed
        y_now, y_then = slow_block.output(t + lag, [], []), slow_block.output(t, [], [])
        assert y_now[6] == pytest.approx(y_then[0], abs=1e-12)     # 4L now = 1L then
        assert y_now[7] == pytest.approx(y_then[1], abs=1e-12)     # 4R now = 1R then


@pytest.mark.parametrize("kwargs, pattern", [
    ({"road_class": "Z"}, r"road_class = 'Z' is not allowed"),
    ({"seed": -1}, r"seed = -1 is not allowed"),
    ({"n_bins": 0}, r"n_bins = 0 is not allowed"),
    ({"coherence": 1.5}, r"coherence = 1\.5 is not allowed"),
    ({"n_low": 0.0}, r"n_low = 0\.0 is not allowed"),
    ({"n_low": 3.0}, r"n_high = 2\.83 is not allowed"),
])
def test_bad_profiles(kwargs, pattern):
    with pytest.raises(ValueError, match=pattern):
        RoadProfile(**kwargs)
