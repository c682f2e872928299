"""Stability margins of a loop transfer, computed on its state-space model.

:func:`control.stability_margins` converts a state-space system to a
transfer function first, and the polynomial form of a 10- to 30-state
linearized loop loses its accuracy. Here the frequency response is
evaluated from the state-space model (:func:`control.frequency_response`) on
a dense grid, :func:`control.stability_margins` is given that response, and
each crossover is then refined by root finding on the state-space response
itself.
"""

import math
from dataclasses import dataclass

import control as ct
import numpy as np
from scipy.optimize import brentq

from .._validation import check_range

__all__ = ["LoopMargins", "loop_margins", "zoh_sample_rate", "DEFAULT_OMEGA"]

#: Frequency grid of the margin search, rad/s.
DEFAULT_OMEGA = np.logspace(-1, 6, 3000)


@dataclass(frozen=True)
class LoopMargins:
    """Margins of one loop transfer.

    Attributes
    ----------
    gain_margin : float
        Upper gain margin: the factor by which the loop gain can grow before
        instability (inf if the phase never crosses -180 deg where ``|L| < 1``).
    lower_gain_margin : float
        The factor (below 1) by which the gain can *fall* before instability,
        from a phase crossover where ``|L| > 1`` (a conditionally stable
        loop); 0 if there is none.
    phase_margin : float
        deg, at the gain crossover.
    gain_crossover : float
        ``|L(j w)| = 1``, rad/s (the highest, if several).
    phase_crossovers : tuple of float
        Frequencies where the phase crosses -180 deg, rad/s.
    delay_margin : float
        ``phase_margin / gain_crossover``, s: the loop delay that makes it
        unstable.
    stability_margin : float
        ``min |1 + L(j w)|`` over the grid (the inverse of the peak
        sensitivity).
    stable : bool
        Whether the closed loop ``1 + L = 0`` is stable (its poles, from the
        state-space model). The margins of an unstable loop are not margins.
    grid : tuple of float
        ``(lowest, highest)`` frequency searched, rad/s.

    Notes
    -----
    Without a gain crossover in the grid (``|L|`` stays on one side of 1),
    `gain_crossover`, `phase_margin` and `delay_margin` are NaN and
    :attr:`note` says why; nothing is reported as an infinite margin.
    """

    gain_margin: float
    lower_gain_margin: float
    phase_margin: float
    gain_crossover: float
    phase_crossovers: tuple
    delay_margin: float
    stability_margin: float
    stable: bool = True
    grid: tuple = (math.nan, math.nan)
    above_one: bool = False

    @property
    def note(self):
        """Why the margins are not plain numbers ('' if they are)."""
        if not self.stable:
            return "the closed loop is unstable"
        if math.isnan(self.gain_crossover):
            side = "above" if self.above_one else "below"
            return (f"no gain crossover in [{self.grid[0]:g}, {self.grid[1]:g}] rad/s "
                    f"(|L| stays {side} 1)")
        return ""

    def to_dict(self):
        return dict(self.__dict__)


def _response(L, w):
    """``L`` at the frequency `w` (rad/s): ``s = j w``, or ``z = exp(j w Ts)`` in discrete time."""
    if ct.isdtime(L, strict=True):
        return complex(np.squeeze(L(np.exp(1j * w * L.dt))))
    return complex(np.squeeze(L(1j * w)))


def _refine(f, omega, k):
    lo, hi = omega[max(k - 1, 0)], omega[min(k + 1, omega.size - 1)]
    if f(lo) * f(hi) < 0:
        return brentq(f, lo, hi, xtol=1e-13 * hi, rtol=1e-14)
    return omega[k]


def loop_margins(L, omega=None):
    """Gain, phase and delay margins of the SISO loop transfer `L`.

    The crossings are found on the state-space frequency response over
    `omega`, then refined by root finding on ``L(j w)``;
    :func:`control.stability_margins` computes the same from that response
    and is used as a cross-check of the phase margin.

    Parameters
    ----------
    L : control.StateSpace
        SISO loop transfer (negative feedback), e.g. from
        :func:`~tceas_ctrl.linear.loop_transfer`.
    omega : array_like, optional
        Search grid, rad/s (:data:`DEFAULT_OMEGA` by default).

    Returns
    -------
    LoopMargins

    Raises
    ------
    ArithmeticError
        If the phase margin from the refined crossing and from
        :func:`control.stability_margins` on the same response disagree by
        more than 0.1 deg (a grid too coarse for this loop).

    Examples
    --------
    >>> from tceas_ctrl.linear import analytic_loop_system
    >>> m = loop_margins(analytic_loop_system("h"))
    >>> round(m.gain_crossover), round(m.phase_margin, 1)
    (7354, 78.3)
    """
    if not isinstance(L, ct.StateSpace) or not L.issiso():
        raise TypeError(f"L = {L!r} is not allowed: must be a SISO control.StateSpace")
    omega = DEFAULT_OMEGA if omega is None else np.asarray(omega, dtype=float)
    resp = ct.frequency_response(L, omega)
    H = np.squeeze(resp.magnitude) * np.exp(1j * np.squeeze(resp.phase))
    mag = np.abs(H)
    # gain crossovers: |L| - 1 changes sign; take the highest
    up = np.flatnonzero(np.diff(np.sign(mag - 1.0)))
    if up.size:
        wgc = _refine(lambda w: abs(_response(L, w)) - 1.0, omega, int(up[-1]))
        pm = 180.0 + math.degrees(np.angle(_response(L, wgc)))
        pm = (pm + 180.0) % 360.0 - 180.0
        delay = math.radians(pm) / wgc
    else:
        wgc, pm, delay = math.nan, math.nan, math.nan
    # phase crossovers: L(j w) crosses the negative real axis
    cross = np.flatnonzero((np.diff(np.sign(H.imag)) != 0) & (H.real[:-1] < 0))
    wpc = tuple(float(_refine(lambda w: _response(L, w).imag, omega, int(k)))
                for k in cross)
    gains = [1.0 / abs(_response(L, w)) for w in wpc]
    upper = min([g for g in gains if g > 1.0], default=math.inf)
    lower = max([g for g in gains if g < 1.0], default=0.0)
    sm = float(np.min(np.abs(1.0 + H)))
    if np.isfinite(pm):
        window = (omega > wgc / 10) & (omega < wgc * 10)      # one decade either side
        check = ct.stability_margins((mag[window], np.degrees(np.unwrap(np.angle(H[window]))),
                                      omega[window]), returnall=True)[1]
        if len(check) and np.min(np.abs(np.asarray(check) - pm)) > 0.1:
            raise ArithmeticError(f"phase margin {pm:.4f} deg disagrees with "
                                  f"control.stability_margins ({check}): refine omega")
    return LoopMargins(gain_margin=float(upper), lower_gain_margin=float(lower),
                       phase_margin=float(pm), gain_crossover=float(wgc),
                       phase_crossovers=wpc, delay_margin=float(delay),
                       stability_margin=sm, stable=_closed_loop_stable(L),
                       grid=(float(omega[0]), float(omega[-1])),
                       above_one=bool(mag[0] > 1.0))


def _closed_loop_stable(L):
    """Stability of ``1 + L = 0`` from the state-space model of the SISO `L`."""
    A, B, C, D = (np.asarray(m, dtype=float) for m in (L.A, L.B, L.C, L.D))
    if A.size == 0:
        return True
    closed = A - B @ C / (1.0 + D[0, 0])
    poles = np.linalg.eigvals(closed)
    if ct.isdtime(L, strict=True):
        from .sampled import is_stable
        return is_stable(poles)
    # the adaptive law's integrators sit at s = 0 (see tceas_ctrl.linear.sampled)
    return bool(np.all(poles.real[np.abs(poles) > 1e-6] < 0.0))


def zoh_sample_rate(margins, remaining_phase_margin=45.0):
    """Sample rate a zero-order-hold implementation needs to keep a phase margin.

    A sampler with a zero-order hold delays the loop by about half a period,
    a phase lag of ``w_c Ts / 2`` at the crossover; keeping
    `remaining_phase_margin` needs ``Ts <= 2 (PM - PM_r) / w_c``.

    Parameters
    ----------
    margins : LoopMargins
    remaining_phase_margin : float, optional
        deg, below the loop's phase margin.

    Returns
    -------
    float
        Minimum sample rate, Hz (inf if no margin is left to spend; NaN if
        the loop has no crossover in the grid or is unstable, see
        :attr:`LoopMargins.note`).
    """
    pm_r = check_range("remaining_phase_margin", remaining_phase_margin, 0.0, 180.0,
                       unit="deg")
    if margins.note:
        return math.nan         # no crossover, or an unstable loop: no rate keeps a margin
    spare = math.radians(margins.phase_margin - pm_r)
    if spare <= 0:
        return math.inf
    return margins.gain_crossover / (2.0 * spare)
