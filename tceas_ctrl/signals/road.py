"""Random road profiles of ISO 8608 by harmonic superposition.

ISO 8608 classifies roads by the displacement power spectral density (PSD)
of their profile over the spatial frequency ``n`` (cycles/m)::

    Gd(n) = Gd(n0) (n / n0)^-2,    n0 = 0.1 cycles/m

with the class given by ``Gd(n0)`` (geometric mean of the class, 1e-6 m^3):
A 16, B 64, C 256, D 1024, E 4096, F 16384, G 65536, H 262144.

The profile is a sum of cosines (harmonic superposition)::

    q(x) = sum_i  A_i cos(2 pi n_i x + phi_i)

over ``n_bins`` logarithmically spaced bins of the band ``[n_low, n_high]``
(0.011 to 2.83 cycles/m by default). Per bin ``i``:

* ``n_i`` is drawn uniformly inside the bin, so that no common period
  exists and the profile does not repeat over a run;
* ``A_i = sqrt(2 * integral of Gd over the bin)``, so that the variance
  ``sum A_i^2 / 2`` equals the integral of the PSD over the band exactly (the
  usual ``sqrt(2 Gd(n_i) dn)`` is its midpoint approximation);
* ``phi_i`` is uniform on ``[0, 2 pi)``.

Everything is drawn once from a seeded :class:`numpy.random.Generator`; the
profile is then a fixed, smooth function of the distance, so evaluating it
several times at the same time (as python-control does) gives the same value.

Two tracks (left and right wheels) share the amplitudes and frequencies; the
right track's phases are the left's plus an offset ``delta_i`` uniform on
``[-D, D]``, with ``sin(D)/D`` equal to the chosen coherence. Coherence 1
gives identical tracks (no roll), 0 independent ones. The default 0.5 is an
assumption of this project (ISO 8608 says nothing of the cross-track
relation).
"""

import math

import numpy as np
from scipy.optimize import brentq

from .._validation import check_choice, check_range

__all__ = ["ISO8608_CLASSES", "RoadProfile", "iso8608_psd", "iso8608_variance"]

#: ``Gd(n0)`` of the ISO 8608 classes, geometric mean of each class, m^3.
ISO8608_CLASSES = {c: 16e-6 * 4**k for k, c in enumerate("ABCDEFGH")}
_N0 = 0.1


def _class_value(road_class):
    return ISO8608_CLASSES[check_choice("road_class", road_class, tuple(ISO8608_CLASSES))]


def iso8608_psd(n, road_class="E"):
    """ISO 8608 displacement PSD ``Gd(n) = Gd(n0) (n / 0.1)^-2``, m^3.

    Parameters
    ----------
    n : float or array_like
        Spatial frequency, cycles/m (> 0).
    road_class : {'A', ..., 'H'}

    Examples
    --------
    >>> float(iso8608_psd(0.1, "E"))
    0.004096
    """
    n = np.asarray(n, dtype=float)
    if np.any(~np.isfinite(n)) or np.any(n <= 0):
        raise ValueError("n must be finite and > 0 (cycles/m)")
    return _class_value(road_class) * (n / _N0) ** -2


def iso8608_variance(n_low, n_high, road_class="E"):
    """Integral of the ISO 8608 PSD over ``[n_low, n_high]``, m^2.

    ``Gd(n0) n0^2 (1/n_low - 1/n_high)``; its square root is the profile's
    RMS. Class E over 0.011-2.83 cycles/m gives about (60.9 mm)^2.

    Examples
    --------
    >>> round(1e3 * iso8608_variance(0.011, 2.83, "E") ** 0.5, 1)
    60.9
    """
    n_low = check_range("n_low", n_low, 0.0, low_open=True, unit="cycles/m")
    n_high = check_range("n_high", n_high, n_low, low_open=True, unit="cycles/m")
    return _class_value(road_class) * _N0**2 * (1.0 / n_low - 1.0 / n_high)


class RoadProfile:
    """A seeded ISO 8608 road profile for two tracks, a smooth function of distance.

    Parameters
    ----------
    road_class : {'A', ..., 'H'}, optional
        ISO 8608 class (default 'E', the paper's).
    seed : int, optional
        Seed of the random phases and frequencies (default 0).
    n_low, n_high : float, optional
        Spatial band, cycles/m (default 0.011 to 2.83).
    n_bins : int, optional
        Number of harmonics per track (default 200).
    coherence : float, optional
        Cross-track coherence in [0, 1] (default 0.5, an assumption).
    scale : float, optional
        Factor on every amplitude (default 1). Used only by the
        reproduction's labelled "calibrated" scenario.

    Attributes
    ----------
    frequencies : ndarray
        ``n_i``, cycles/m.
    amplitudes : ndarray
        ``A_i``, m.
    phases : ndarray, shape (2, n_bins)
        Left and right phases, rad.

    Examples
    --------
    >>> road = RoadProfile("E", seed=1)
    >>> left, right = road.height([0.0, 10.0])
    >>> left.shape
    (2,)
    >>> round(road.rms, 4)          # class E over 0.011-2.83 cycles/m
    0.0609
    """

    def __init__(self, road_class="E", seed=0, n_low=0.011, n_high=2.83, n_bins=200,
                 coherence=0.5, scale=1.0):
        gd0 = _class_value(road_class)
        self.road_class = road_class.upper()
        self.variance = iso8608_variance(n_low, n_high, road_class)
        if isinstance(n_bins, bool) or not isinstance(n_bins, (int, np.integer)) or n_bins < 1:
            raise ValueError(f"n_bins = {n_bins!r} is not allowed: must be an integer >= 1")
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or seed < 0:
            raise ValueError(f"seed = {seed!r} is not allowed: must be an integer >= 0")
        self.coherence = check_range("coherence", coherence, 0.0, 1.0)
        self.scale = check_range("scale", scale, 0.0)
        self.seed, self.n_low, self.n_high, self.n_bins = int(seed), n_low, n_high, int(n_bins)

        rng = np.random.default_rng(seed)
        edges = np.geomspace(n_low, n_high, n_bins + 1)
        self.frequencies = rng.uniform(edges[:-1], edges[1:])
        bin_variance = gd0 * _N0**2 * (1.0 / edges[:-1] - 1.0 / edges[1:])
        self.amplitudes = self.scale * np.sqrt(2.0 * bin_variance)
        left = rng.uniform(0.0, 2.0 * np.pi, n_bins)
        spread = _phase_spread(self.coherence)
        right = left + rng.uniform(-spread, spread, n_bins)
        self.phases = np.vstack([left, right])
        self._k = 2.0 * np.pi * self.frequencies

    @property
    def rms(self):
        """RMS height over an infinite distance, ``sqrt(sum A_i^2 / 2)``, m."""
        return float(np.sqrt(0.5 * np.sum(self.amplitudes**2)))

    def height(self, x):
        """Heights of the left and right tracks at distances `x` (m).

        Parameters
        ----------
        x : float or array_like
            Distance along the road, m.

        Returns
        -------
        left, right : float or ndarray
            Heights, m, of the shape of `x`.
        """
        x = np.asarray(x, dtype=float)
        if not np.all(np.isfinite(x)):
            raise ValueError("x must be finite (m)")
        flat = x.ravel()
        left, right = np.empty(flat.size), np.empty(flat.size)
        step = max(1, 2**21 // self.n_bins)          # bound the temporary (x, n_bins) array
        for start in range(0, flat.size, step):
            arg = np.multiply.outer(flat[start:start + step], self._k)
            left[start:start + step] = np.cos(arg + self.phases[0]) @ self.amplitudes
            right[start:start + step] = np.cos(arg + self.phases[1]) @ self.amplitudes
        if x.ndim == 0:
            return float(left[0]), float(right[0])
        return left.reshape(x.shape), right.reshape(x.shape)

    def harmonics(self, track):
        """``(A_i, k_i, phi_i)`` of one track (0 left, 1 right); ``k = 2 pi n`` in rad/m."""
        return self.amplitudes, self._k, self.phases[track]

    def __repr__(self):
        return (f"RoadProfile(road_class={self.road_class!r}, seed={self.seed}, "
                f"n_low={self.n_low}, n_high={self.n_high}, n_bins={self.n_bins}, "
                f"coherence={self.coherence}, scale={self.scale})")


def _phase_spread(coherence):
    """Half-width D of the phase offset with sinc(D) = sin(D)/D = coherence."""
    if coherence >= 1.0:
        return 0.0
    if coherence <= 0.0:
        return math.pi
    # sin(D)/D falls from 1 at 0 to 0 at pi: one root in (0, pi)
    return brentq(lambda d: math.sin(d) / d - coherence, 1e-12, math.pi)
