"""Teaching disturbances: values, RMS and band of the noise."""

import numpy as np
import pytest

from tceas_ctrl.signals import BandLimitedNoise, Pulse, Sinusoid, Step


def test_sinusoid():
    s = Sinusoid(2.0, 0.25, offset=1.0)
    assert s(1.0) == pytest.approx(3.0)
    assert s(0.0) == pytest.approx(1.0)


def test_step_is_smooth_and_reaches_its_amplitude():
    s = Step(10.0, 1.0, rise_time=0.1)
    assert s(0.99) == 0.0 and s(1.1) == 10.0 and s(1.05) == pytest.approx(5.0)
    h = 1e-6
    assert (s(1.0 + h) - s(1.0)) / h == pytest.approx(0.0, abs=1e-2)   # C1 at the start


def test_pulse_rises_holds_and_falls_back_to_zero():
    p = Pulse(-300.0, 1.0, 0.5, rise_time=0.01)
    assert p(0.999) == 0.0 and p(1.2) == -300.0 and p(1.505) == pytest.approx(-150.0)
    assert p(1.52) == 0.0 and p(5.0) == 0.0
    # the area is amplitude x width: the rise and the fall have the same shape
    dt = 1e-5
    assert sum(p(k * dt) for k in range(300000)) * dt == pytest.approx(-150.0, rel=1e-4)


def test_noise_rms_and_band():
    n = BandLimitedNoise(rms=100.0, f_low=5.0, f_high=20.0, seed=1)
    t = np.arange(0.0, 200.0, 1e-3)
    y = np.array([n(ti) for ti in t])
    assert np.std(y) == pytest.approx(100.0, rel=0.03)
    spectrum = np.abs(np.fft.rfft(y)) ** 2
    f = np.fft.rfftfreq(t.size, 1e-3)
    outside = (f < 4.5) | (f > 20.5)
    assert spectrum[outside].sum() < 1e-3 * spectrum.sum()
    assert n(0.37) == BandLimitedNoise(rms=100.0, f_low=5.0, f_high=20.0, seed=1)(0.37)


@pytest.mark.parametrize("build, pattern", [
    (lambda: Sinusoid(1.0, -1.0), r"frequency = -1\.0 is not allowed"),
    (lambda: Step(1.0, 0.0, rise_time=0.0), r"rise_time = 0\.0 is not allowed"),
    (lambda: Pulse(1.0, 0.0, 1e-4), r"width = 0\.0001 is not allowed: must be >= 0\.001"),
    (lambda: BandLimitedNoise(1.0, 10.0, 5.0), r"f_high = 5\.0 is not allowed"),
    (lambda: BandLimitedNoise(-1.0, 1.0, 5.0), r"rms = -1\.0 is not allowed"),
    (lambda: BandLimitedNoise(1.0, 1.0, 5.0, n_harmonics=0), r"n_harmonics = 0"),
])
def test_bad_arguments(build, pattern):
    with pytest.raises(ValueError, match=pattern):
        build()
