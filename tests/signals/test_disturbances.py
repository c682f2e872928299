"""Teaching disturbances: values, RMS and band of the noise."""

import numpy as np
import pytest

from tceas_ctrl.signals import BandLimitedNoise, Sinusoid, Step


def test_sinusoid():
    s = Sinusoid(2.0, 0.25, offset=1.0)
    assert s(1.0) == pytest.approx(3.0)
    assert s(0.0) == pytest.approx(1.0)


def test_step_is_smooth_and_reaches_its_amplitude():
    s = Step(10.0, 1.0, rise_time=0.1)
    assert s(0.99) == 0.0 and s(1.1) == 10.0 and s(1.05) == pytest.approx(5.0)
    h = 1e-6
    assert (s(1.0 + h) - s(1.0)) / h == pytest.approx(0.0, abs=1e-2)   # C1 at the start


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
    (lambda: BandLimitedNoise(1.0, 10.0, 5.0), r"f_high = 5\.0 is not allowed"),
    (lambda: BandLimitedNoise(-1.0, 1.0, 5.0), r"rms = -1\.0 is not allowed"),
    (lambda: BandLimitedNoise(1.0, 1.0, 5.0, n_harmonics=0), r"n_harmonics = 0"),
])
def test_bad_arguments(build, pattern):
    with pytest.raises(ValueError, match=pattern):
        build()
