"""Simple disturbance signals for teaching: sinusoid, step, pulse, band-limited noise.

Each is a callable ``t -> float`` for :func:`tceas_ctrl.blocks.disturbance_block`
(load torques ``dh, da`` or actuator modelling errors ``fc, fs``, N m). They
are deterministic functions of time: the noise is drawn once, from a seed,
as a sum of sinusoids, so python-control can evaluate it repeatedly.

>>> from tceas_ctrl.blocks import disturbance_block
>>> blk = disturbance_block(dh=Sinusoid(2e3, 5.0), fc=Step(50.0, 1.0))
"""

import math

import numpy as np

from .._validation import check_range

__all__ = ["Sinusoid", "Step", "Pulse", "BandLimitedNoise"]


class Sinusoid:
    """``offset + amplitude sin(2 pi frequency t + phase)``.

    Parameters
    ----------
    amplitude : float
        N m (any real).
    frequency : float
        Hz, >= 0.
    phase : float, optional
        rad.
    offset : float, optional
        N m.
    """

    def __init__(self, amplitude, frequency, phase=0.0, offset=0.0):
        self.amplitude = check_range("amplitude", amplitude)
        self.frequency = check_range("frequency", frequency, 0.0, unit="Hz")
        self.phase = check_range("phase", phase)
        self.offset = check_range("offset", offset)
        self._w = 2.0 * math.pi * self.frequency

    def __call__(self, t):
        return self.offset + self.amplitude * math.sin(self._w * t + self.phase)

    def __repr__(self):
        return (f"Sinusoid(amplitude={self.amplitude}, frequency={self.frequency}, "
                f"phase={self.phase}, offset={self.offset})")


class Step:
    """A step of `amplitude` at `time`, smoothed over `rise_time`.

    The rise is the C1 "smoothstep" ``3 s^2 - 2 s^3`` over
    ``[time, time + rise_time]``: an ideal jump would force the ODE solver to
    find the discontinuity by repeated step rejection; 1 ms (the default) is
    short against the plant and long against the solver's steps.

    Parameters
    ----------
    amplitude : float
        Final value, N m.
    time : float
        Start of the rise, s.
    rise_time : float, optional
        s, > 0.
    """

    def __init__(self, amplitude, time, rise_time=1e-3):
        self.amplitude = check_range("amplitude", amplitude)
        self.time = check_range("time", time)
        self.rise_time = check_range("rise_time", rise_time, 0.0, low_open=True, unit="s")

    def __call__(self, t):
        s = (t - self.time) / self.rise_time
        if s <= 0.0:
            return 0.0
        if s >= 1.0:
            return self.amplitude
        return self.amplitude * s * s * (3.0 - 2.0 * s)

    def __repr__(self):
        return f"Step(amplitude={self.amplitude}, time={self.time}, rise_time={self.rise_time})"


class Pulse:
    """A pulse of `amplitude` from `time` for `width` seconds, with smoothed edges.

    The difference of two :class:`Step` of the same `rise_time`: it rises
    over ``[time, time + rise_time]`` and falls over ``[time + width,
    time + width + rise_time]``.

    Parameters
    ----------
    amplitude : float
        Value during the pulse, N m.
    time : float
        Start of the rise, s (>= 0).
    width : float
        From the start of the rise to the start of the fall, s; at least
        `rise_time`.
    rise_time : float, optional
        s, > 0.

    Examples
    --------
    >>> p = Pulse(500.0, 1.0, 0.2)
    >>> p(0.5), p(1.1), p(2.0)
    (0.0, 500.0, 0.0)
    """

    def __init__(self, amplitude, time, width, rise_time=1e-3):
        self.rise = Step(amplitude, time, rise_time)
        self.width = check_range("width", width, rise_time, unit="s, at least rise_time")
        self.fall = Step(amplitude, time + self.width, rise_time)

    def __call__(self, t):
        return self.rise(t) - self.fall(t)

    def __repr__(self):
        return (f"Pulse(amplitude={self.rise.amplitude}, time={self.rise.time}, "
                f"width={self.width}, rise_time={self.rise.rise_time})")


class BandLimitedNoise:
    """Gaussian-like noise with a flat spectrum over ``[f_low, f_high]``, from a seed.

    A sum of `n_harmonics` sinusoids of equal amplitude
    ``rms * sqrt(2 / n_harmonics)``, one per equal-width bin with its frequency
    drawn inside the bin and a uniform random phase: the RMS over a long run
    is exactly `rms` and there is no power outside the band.

    Parameters
    ----------
    rms : float
        N m, >= 0.
    f_low, f_high : float
        Band, Hz, ``0 <= f_low < f_high``.
    seed : int, optional
    n_harmonics : int, optional
        Default 64.
    """

    def __init__(self, rms, f_low, f_high, seed=0, n_harmonics=64):
        self.rms = check_range("rms", rms, 0.0)
        self.f_low = check_range("f_low", f_low, 0.0, unit="Hz")
        self.f_high = check_range("f_high", f_high, self.f_low, low_open=True, unit="Hz")
        if isinstance(n_harmonics, bool) or not isinstance(n_harmonics, int) or n_harmonics < 1:
            raise ValueError(f"n_harmonics = {n_harmonics!r} is not allowed: must be an "
                             "integer >= 1")
        self.seed, self.n_harmonics = seed, n_harmonics
        rng = np.random.default_rng(seed)
        edges = np.linspace(self.f_low, self.f_high, n_harmonics + 1)
        self._w = 2.0 * np.pi * rng.uniform(edges[:-1], edges[1:])
        self._phase = rng.uniform(0.0, 2.0 * np.pi, n_harmonics)
        self._amp = self.rms * math.sqrt(2.0 / n_harmonics)

    def __call__(self, t):
        return float(self._amp * np.sum(np.sin(self._w * t + self._phase)))

    def __repr__(self):
        return (f"BandLimitedNoise(rms={self.rms}, f_low={self.f_low}, f_high={self.f_high}, "
                f"seed={self.seed}, n_harmonics={self.n_harmonics})")
