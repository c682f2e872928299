"""What a digital controller knows of the plant: encoder angles and estimated speeds.

Pure math, one function or class per concept; the digital blocks of
:mod:`tceas_ctrl.blocks.digital` wrap them.

* :func:`quantize`: an absolute encoder of ``bits`` bits per revolution
  rounds the angle to the nearest multiple of ``2 pi / 2**bits``.
* :class:`SampleNoise`: seeded Gaussian noise indexed by the sample number,
  so that it is a pure function of ``k`` (python-control may evaluate an
  output function more than once per sample).
* Speed estimators, each per axis with the sample time ``Ts``:

  - :class:`ExactSpeed`: the true speed at the sample (the reference case);
  - :class:`BackwardDifference`: ``w[k] = (q[k] - q[k-1]) / Ts``;
  - :class:`FilteredDifference`: that difference through the first-order
    low-pass ``w[k] = a w[k-1] + (1 - a) (q[k] - q[k-1]) / Ts``,
    ``a = exp(-2 pi fc Ts)``;
  - :class:`TrackingObserver`: an observer of the kinematic model
    ``q' = w, w' = 0`` (an alpha-beta tracker): predict
    ``q- = q^ + Ts w^``, correct with the residual ``r = q[k] - q-``:
    ``q^ = q- + alpha r``, ``w^ = w^ + (beta / Ts) r``. Its error dynamics
    have the characteristic polynomial ``z^2 - (2 - alpha - beta) z +
    (1 - alpha)``; ``alpha = 1 - p^2``, ``beta = (1 - p)^2`` put both roots
    at ``p = exp(-2 pi fb Ts)``, the discrete image of a double pole at the
    bandwidth ``fb``. It follows a constant speed without a steady error and
    a ramp of speed (acceleration ``a``) with a lag of
    ``(alpha - beta / 2) a Ts / beta`` (the price of a model that ignores
    acceleration).

  An estimator's state is a list of floats per axis; ``initial(q0, w0)``
  is the state before sample 0, as if the axis had moved at ``w0`` for ever
  and reached ``q0`` at sample 0 (no start-up kick),
  and ``step(state, q, w) -> (next state, estimate)`` is one sample (`w`,
  the true speed, is read only by :class:`ExactSpeed`).
"""

import math

import numpy as np

from .._validation import check_range
from ..backend import ARRAY, SCALAR

__all__ = ["quantize", "encoder_step", "SampleNoise", "ExactSpeed", "BackwardDifference",
           "FilteredDifference", "TrackingObserver", "speed_estimator", "quantized",
           "difference_step", "filtered_step", "observer_step"]

_TWO_PI = 2.0 * math.pi


def encoder_step(bits):
    """Angle resolution of an encoder of `bits` bits per revolution, rad."""
    return _TWO_PI / 2.0 ** bits


def quantize(angle, bits):
    """The angle an absolute encoder of `bits` bits per revolution reports, rad.

    Rounds to the nearest multiple of ``2 pi / 2**bits`` (halves upward);
    floats or arrays.

    Examples
    --------
    >>> quantize(0.1, 8) == round(0.1 / (2 * math.pi / 256)) * 2 * math.pi / 256
    True
    """
    step = encoder_step(bits)
    if isinstance(angle, float):
        return quantized(angle, step)
    return quantized(np.asarray(angle, dtype=float), step, ARRAY)


# --- kernels (floats; also compiled by tceas_ctrl.jit) ------------------------------

def quantized(angle, step, xp=SCALAR):
    """Kernel: `angle` rounded to the nearest multiple of `step` (halves upward)."""
    return xp.floor(angle / step + 0.5) * step


def difference_step(state, q, Ts):
    """Kernel of :class:`BackwardDifference`: ``((q,), (q - q[k-1]) / Ts)``."""
    return (q,), (q - state[0]) / Ts


def filtered_step(state, q, Ts, a):
    """Kernel of :class:`FilteredDifference` with pole `a`: ``((q, w), w)``."""
    estimate = a * state[1] + (1.0 - a) * (q - state[0]) / Ts
    return (q, estimate), estimate


def observer_step(state, q, Ts, alpha, beta):
    """Kernel of :class:`TrackingObserver`: ``((q^, w^), w^)`` after the correction."""
    q_hat, w_hat = state
    predicted = q_hat + Ts * w_hat
    residual = q - predicted
    w_hat = w_hat + (beta / Ts) * residual
    return (predicted + alpha * residual, w_hat), w_hat


class SampleNoise:
    """Seeded Gaussian noise ``n[k]`` of `channels` channels, a pure function of `k`.

    Drawn in chunks of 4096 samples, chunk ``c`` from
    ``numpy.random.default_rng([seed, c])``, so any sample can be read in any
    order and the same seed always gives the same sequence.

    Parameters
    ----------
    std : float
        Standard deviation.
    seed : int
    channels : int, optional
    """

    CHUNK = 4096

    def __init__(self, std, seed, channels=2):
        self.std = check_range("std", std, 0.0)
        self.seed = int(seed)
        self.channels = int(channels)
        self._cache = (None, None)       # (chunk, its values): replaced whole, thread-safe

    def __call__(self, k):
        """The noise at sample `k`: a list of `channels` floats."""
        c, i = divmod(int(k), self.CHUNK)
        chunk, values = self._cache
        if chunk != c:
            rng = np.random.default_rng([self.seed, c])
            values = (self.std * rng.standard_normal((self.CHUNK, self.channels))).tolist()
            self._cache = (c, values)
        return values[i]


class ExactSpeed:
    """The true speed at the sample: no state."""

    nstates = 0

    def __init__(self, Ts):
        self.Ts = check_range("Ts", Ts, 0.0, low_open=True, unit="s")

    def initial(self, q0, w0):
        return []

    def step(self, state, q, w):
        return state, w


class BackwardDifference(ExactSpeed):
    """``w[k] = (q[k] - q[k-1]) / Ts``; state ``[q[k-1]]``."""

    nstates = 1

    def initial(self, q0, w0):
        return [q0 - w0 * self.Ts]

    def step(self, state, q, w):
        nxt, estimate = difference_step(state, q, self.Ts)
        return list(nxt), estimate


class FilteredDifference(ExactSpeed):
    """Backward difference through a first-order low-pass of cut-off `cutoff` Hz.

    State ``[q[k-1], w[k-1]]``.
    """

    nstates = 2

    def __init__(self, Ts, cutoff):
        super().__init__(Ts)
        self.cutoff = check_range("cutoff", cutoff, 0.0, 0.5 / self.Ts, low_open=True,
                                  high_open=True, unit="Hz, below the Nyquist frequency")
        self.a = math.exp(-_TWO_PI * self.cutoff * self.Ts)

    def initial(self, q0, w0):
        return [q0 - w0 * self.Ts, w0]

    def step(self, state, q, w):
        nxt, estimate = filtered_step(state, q, self.Ts, self.a)
        return list(nxt), estimate


class TrackingObserver(ExactSpeed):
    """Observer of ``q' = w, w' = 0`` with both error poles at ``exp(-2 pi fb Ts)``.

    State ``[q^, w^]`` after the last correction.
    """

    nstates = 2

    def __init__(self, Ts, bandwidth):
        super().__init__(Ts)
        self.bandwidth = check_range("bandwidth", bandwidth, 0.0, 0.5 / self.Ts, low_open=True,
                                     high_open=True, unit="Hz, below the Nyquist frequency")
        p = math.exp(-_TWO_PI * self.bandwidth * self.Ts)
        self.alpha = 1.0 - p * p
        self.beta = (1.0 - p) ** 2

    def initial(self, q0, w0):
        return [q0 - w0 * self.Ts, w0]     # the corrected estimate of sample -1

    def step(self, state, q, w):
        nxt, estimate = observer_step(state, q, self.Ts, self.alpha, self.beta)
        return list(nxt), estimate


def speed_estimator(kind, Ts, bandwidth=None):
    """The estimator named `kind` (:data:`tceas_ctrl.params.SPEED_ESTIMATORS`).

    Parameters
    ----------
    kind : {'exact', 'difference', 'filtered', 'observer'}
    Ts : float
        Sample time, s.
    bandwidth : float, optional
        Cut-off (``'filtered'``) or bandwidth (``'observer'``), Hz;
        ``1 / (10 Ts)`` if omitted.
    """
    Ts = check_range("Ts", Ts, 0.0, low_open=True, unit="s")
    fb = 0.1 / Ts if bandwidth is None else bandwidth
    if kind == "exact":
        return ExactSpeed(Ts)
    if kind == "difference":
        return BackwardDifference(Ts)
    if kind == "filtered":
        return FilteredDifference(Ts, fb)
    if kind == "observer":
        return TrackingObserver(Ts, fb)
    raise ValueError(f"speed_estimator = {kind!r} is not allowed: must be one of 'exact', "
                     "'difference', 'filtered', 'observer'")
