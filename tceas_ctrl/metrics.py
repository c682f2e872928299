"""Tracking metrics of the paper's tables 1-4 (spec section 11).

For the tracking error ``e = x1 - x1d`` of each axis, in mrad:

* ``Me = max |e|`` (worst deviation),
* ``Ae = mean |e|`` (average accuracy),
* ``Se = std(e)`` (population standard deviation, ``ddof = 0``: spread),

on the response's uniform time grid, over the whole run or a window.
"""

from dataclasses import dataclass

import control as ct
import numpy as np

from ._validation import as_real

__all__ = ["tracking_metrics", "TrackingMetrics", "AxisMetrics"]


@dataclass(frozen=True)
class AxisMetrics:
    """``Me``, ``Ae``, ``Se`` of one axis, mrad."""

    Me: float
    Ae: float
    Se: float

    def to_dict(self):
        """``{'Me': ..., 'Ae': ..., 'Se': ...}``."""
        return {"Me": self.Me, "Ae": self.Ae, "Se": self.Se}


@dataclass(frozen=True)
class TrackingMetrics:
    """Metrics of both axes.

    Attributes
    ----------
    h, a : AxisMetrics
        Vertical (elevation) and horizontal (azimuth) axis, mrad.
    window : tuple of float
        Time interval used, s.
    dt : float
        Grid spacing, s.
    """

    h: AxisMetrics
    a: AxisMetrics
    window: tuple
    dt: float

    def to_dict(self):
        """``{'h': {...}, 'a': {...}}`` of plain floats (mrad)."""
        return {"h": self.h.to_dict(), "a": self.a.to_dict()}

    def relative_change(self, other):
        """Largest ``|self - other| / |other|`` over the six numbers."""
        pairs = [(getattr(getattr(self, axis), key), getattr(getattr(other, axis), key))
                 for axis in ("h", "a") for key in ("Me", "Ae", "Se")]
        return max([0.0] + [abs(new - ref) / abs(ref) if ref else abs(new - ref)
                            for new, ref in pairs])

    def __str__(self):
        lines = [f"tracking metrics (mrad), t in [{self.window[0]:g}, {self.window[1]:g}] s, "
                 f"dt = {self.dt:g} s", f"{'axis':<6}{'Me':>13}{'Ae':>13}{'Se':>13}"]
        lines += [f"{axis:<6}{m.Me:13.6g}{m.Ae:13.6g}{m.Se:13.6g}"
                  for axis, m in (("h", self.h), ("a", self.a))]
        return "\n".join(lines)


def _signal(resp, name):
    labels = list(resp.output_labels or [])
    if name not in labels:
        raise ValueError(f"the response has no output {name!r}: tracking_metrics needs the "
                         f"tracking errors z1h, z1a (outputs: {labels})")
    return np.asarray(resp.outputs)[labels.index(name)]


def tracking_metrics(resp, window=None):
    """Return ``Me``, ``Ae``, ``Se`` per axis in mrad (paper tables 1-4).

    Parameters
    ----------
    resp : control.TimeResponseData
        A response of a loop with outputs ``z1h``, ``z1a`` (every loop of
        :func:`tceas_ctrl.closed_loop`) on a uniform grid (as
        :func:`tceas_ctrl.simulate` gives).
    window : pair of float, optional
        ``(t_start, t_end)`` in s; the whole run if omitted.

    Returns
    -------
    TrackingMetrics

    Raises
    ------
    ValueError
        If the outputs are missing or not finite, the grid is not uniform, or
        the window holds fewer than two points.

    Examples
    --------
    >>> import tceas_ctrl as tc
    >>> m = tc.tracking_metrics(tc.simulate(tc.closed_loop("ARC"), T=0.2))
    >>> sorted(m.to_dict()["h"])
    ['Ae', 'Me', 'Se']
    """
    if not isinstance(resp, ct.TimeResponseData):
        raise TypeError(f"resp = {resp!r} is not allowed: must be a control.TimeResponseData "
                        "(as simulate returns)")
    t = np.asarray(resp.time, dtype=float)
    e = np.vstack([_signal(resp, "z1h"), _signal(resp, "z1a")])
    if t.size < 2:
        raise ValueError(f"the response has {t.size} time point(s): need at least 2")
    steps = np.diff(t)
    dt = float(steps[0])
    if dt <= 0 or not np.allclose(steps, dt, rtol=1e-6, atol=0.0):
        raise ValueError("the response's time grid is not uniform: metrics are defined on "
                         "a uniform grid (simulate gives one)")
    if window is None:
        lo, hi = float(t[0]), float(t[-1])
    else:
        try:
            lo, hi = window
        except (TypeError, ValueError):
            raise ValueError(f"window = {window!r} is not allowed: must be a pair "
                             "(t_start, t_end) in s") from None
        lo, hi = as_real("window[0]", lo), as_real("window[1]", hi)
        if hi <= lo:
            raise ValueError(f"window = {window!r} is not allowed: t_end must be > t_start")
        if lo < t[0] - 1e-9 * dt or hi > t[-1] + 1e-9 * dt:
            raise ValueError(f"window = ({lo:g}, {hi:g}) s is not allowed: must lie in the "
                             f"run [{t[0]:g}, {t[-1]:g}] s")
    mask = (t >= lo - 1e-9 * dt) & (t <= hi + 1e-9 * dt)
    if mask.sum() < 2:
        raise ValueError(f"window = ({lo:g}, {hi:g}) s holds {int(mask.sum())} grid point(s) "
                         f"of the run [{t[0]:g}, {t[-1]:g}] s: need at least 2")
    e = e[:, mask] * 1e3
    if not np.all(np.isfinite(e)):
        raise ValueError("the tracking errors contain non-finite values")
    axes = [AxisMetrics(Me=float(np.max(np.abs(x))), Ae=float(np.mean(np.abs(x))),
                        Se=float(np.std(x))) for x in e]
    return TrackingMetrics(h=axes[0], a=axes[1], window=(lo, hi), dt=dt)
