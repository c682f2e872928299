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
from scipy.optimize import brentq, minimize_scalar

from .._validation import check_range

__all__ = ["LoopMargins", "loop_margins", "zoh_sample_rate", "DEFAULT_OMEGA", "NOISE_GAIN",
           "LoopRobustness", "loop_robustness", "disk_gain_interval", "is_stable",
           "INTEGRATOR_TOLERANCE"]

#: Frequency grid of the margin search, rad/s.
DEFAULT_OMEGA = np.logspace(-1, 6, 3000)

#: Gain factors below this are not margins: a lower gain margin of 1e-8 (the
#: loop gain would have to fall 160 dB) comes from a phase that grazes
#: -180 deg where ``|L|`` is 1e8, and the finite-difference linearization
#: (relative step 1e-7) does not resolve the loop to that level.
NOISE_GAIN = 1e-6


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
    above_one : bool
        Whether ``|L|`` is above 1 at the grid's lowest frequency.
    noise_gains : tuple of float
        Lower gain margins below :data:`NOISE_GAIN` that were set aside as
        numerical noise (not counted in `lower_gain_margin`).
    unstable_pole : float
        Largest real part (1/s) of the closed-loop poles, or largest ``|z|``
        in discrete time, when the closed loop is unstable; NaN otherwise.
    discrete : bool
        Whether `L` was a discrete-time loop.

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
    noise_gains: tuple = ()
    unstable_pole: float = math.nan
    discrete: bool = False

    @property
    def note(self):
        """Why the margins are not plain numbers ('' if they are).

        An unstable closed loop comes first (its margins, e.g. a negative
        delay margin, are not margins), then a gain crossover outside the
        frequency grid.
        """
        if not self.stable:
            where = ""
            if math.isfinite(self.unstable_pole):
                where = (f" (a pole at |z| = {self.unstable_pole:.3g})" if self.discrete else
                         f" (a pole at Re s = {self.unstable_pole:+.3g} 1/s)")
            return "the closed loop is unstable" + where
        if math.isnan(self.gain_crossover):
            side = "above" if self.above_one else "below"
            return (f"no gain crossover in the grid [{self.grid[0]:g}, {self.grid[1]:g}] rad/s "
                    f"(the loop gain stays {side} 1)")
        return ""

    @property
    def lower_gain_margin_note(self):
        """'' if `lower_gain_margin` is a margin, else why there is none."""
        if self.lower_gain_margin > 0.0:
            return ""
        if self.noise_gains:
            values = ", ".join(f"{g:.2g}" for g in self.noise_gains)
            verb = "is" if len(self.noise_gains) == 1 else "are"
            return f"none: {values} {verb} numerical noise (below {NOISE_GAIN:g})"
        return "none: no phase crossover with the loop gain above 1"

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


def _siso_response(L, omega):
    """``(omega, L(j omega))`` of a SISO state-space loop on `omega` (the default grid if None)."""
    if not isinstance(L, ct.StateSpace) or not L.issiso():
        raise TypeError(f"L = {L!r} is not allowed: must be a SISO control.StateSpace")
    omega = DEFAULT_OMEGA if omega is None else np.asarray(omega, dtype=float)
    resp = ct.frequency_response(L, omega)
    return omega, np.squeeze(resp.magnitude) * np.exp(1j * np.squeeze(resp.phase))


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
    omega, H = _siso_response(L, omega)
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
    noise = tuple(sorted(float(g) for g in gains if g < NOISE_GAIN))
    lower = max([g for g in gains if NOISE_GAIN <= g < 1.0], default=0.0)
    sm = float(np.min(np.abs(1.0 + H)))
    if np.isfinite(pm):
        window = (omega > wgc / 10) & (omega < wgc * 10)      # one decade either side
        check = ct.stability_margins((mag[window], np.degrees(np.unwrap(np.angle(H[window]))),
                                      omega[window]), returnall=True)[1]
        if len(check) and np.min(np.abs(np.asarray(check) - pm)) > 0.1:
            raise ArithmeticError(f"phase margin {pm:.4f} deg disagrees with "
                                  f"control.stability_margins ({check}): refine omega")
    stable, worst = _closed_loop_stability(L)
    return LoopMargins(gain_margin=float(upper), lower_gain_margin=float(lower),
                       phase_margin=float(pm), gain_crossover=float(wgc),
                       phase_crossovers=wpc, delay_margin=float(delay),
                       stability_margin=sm, stable=stable,
                       grid=(float(omega[0]), float(omega[-1])),
                       above_one=bool(mag[0] > 1.0), noise_gains=noise,
                       unstable_pole=worst, discrete=bool(ct.isdtime(L, strict=True)))


#: Poles this close to ``z = 1`` are the adaptive law's integrators (see :func:`is_stable`).
INTEGRATOR_TOLERANCE = 1e-6


def is_stable(poles, integrators=None):
    """Whether discrete closed-loop poles are stable: ``|z| < 1`` but for ``z = 1`` modes.

    At rest the friction regressor vanishes (``phi(0) = 0``), so the six
    estimates of the adaptive law are integrators the loop neither excites
    nor observes: poles at ``z = 1`` (``s = 0``) up to the finite
    differences of the linearization. Poles within
    :data:`INTEGRATOR_TOLERANCE` of ``z = 1`` are therefore not counted;
    every other pole must lie strictly inside the unit circle.
    `integrators`, if given, caps how many poles may be set aside (the
    number of adaptation states), so that no other mode near ``z = 1`` is
    hidden.
    """
    poles = np.asarray(poles, dtype=complex)
    near = np.abs(poles - 1.0)
    skip = near <= INTEGRATOR_TOLERANCE
    if integrators is not None:      # at most that many, the nearest to z = 1
        order = np.argsort(near)
        skip = np.zeros(poles.size, dtype=bool)
        skip[order[:int(integrators)]] = True
        skip &= near <= INTEGRATOR_TOLERANCE
    rest = poles[~skip]
    return bool(rest.size == 0 or np.max(np.abs(rest)) < 1.0)


def _closed_loop_stability(L):
    """``(stable, worst)`` of ``1 + L = 0`` from the state-space model of the SISO `L`.

    `worst` is the largest real part (or ``|z|``) of the poles that make it
    unstable, NaN if it is stable.
    """
    A, B, C, D = (np.asarray(m, dtype=float) for m in (L.A, L.B, L.C, L.D))
    if A.size == 0:
        return True, math.nan
    closed = A - B @ C / (1.0 + D[0, 0])
    poles = np.linalg.eigvals(closed)
    if ct.isdtime(L, strict=True):
        stable = is_stable(poles)
        return stable, (math.nan if stable else float(np.max(np.abs(poles))))
    # the adaptive law's integrators sit at s = 0 (see is_stable)
    rest = poles.real[np.abs(poles) > INTEGRATOR_TOLERANCE]
    stable = bool(np.all(rest < 0.0))
    return stable, (math.nan if stable else float(np.max(rest)))


@dataclass(frozen=True)
class LoopRobustness:
    """Sensitivity peaks, balanced disk margin and bandwidth of one SISO loop.

    With ``S = 1 / (1 + L)`` and ``T = L / (1 + L)``:

    Attributes
    ----------
    ms, ms_frequency : float
        ``||S||_inf`` and where it is reached, rad/s.
    mt, mt_frequency : float
        ``||T||_inf`` and where it is reached, rad/s.
    disk_alpha, disk_frequency : float
        The balanced (skew 0) disk margin ``alpha = 1 / ||S - 1/2||_inf``
        and the frequency of the worst disk, rad/s.
    disk_gain : tuple of float
        The gain interval it guarantees, see :func:`disk_gain_interval`.
    disk_phase : float
        The phase it guarantees, ``+- 2 atan(alpha / 2)``, deg.
    bandwidth : float
        Closed-loop bandwidth, rad/s: the lowest frequency at which ``|T|``
        falls below ``1/sqrt(2)`` (-3 dB); NaN if it does not in the grid,
        or if ``|T|`` is below -3 dB already at the grid's first frequency.
    at_edge : tuple of str
        Names of the peaks (``'ms'``, ``'mt'``, ``'disk'``) found at an end
        of the grid: the supremum is then approached there (e.g. ``|S| -> 1``
        as ``w -> inf`` for a strictly proper loop), not reached inside.
    stable : bool
        Whether the closed loop is stable; if not, none of these is a margin.
    grid : tuple of float
        ``(lowest, highest)`` frequency searched, rad/s.
    """

    ms: float
    ms_frequency: float
    mt: float
    mt_frequency: float
    disk_alpha: float
    disk_frequency: float
    disk_gain: tuple
    disk_phase: float
    bandwidth: float
    at_edge: tuple = ()
    stable: bool = True
    grid: tuple = (math.nan, math.nan)

    def to_dict(self):
        return dict(self.__dict__)


def disk_gain_interval(alpha):
    """The gain interval of a balanced disk margin `alpha`: ``[(2-a)/(2+a), (2+a)/(2-a)]``.

    Parameters
    ----------
    alpha : float
        Balanced (skew 0) disk margin, >= 0.

    Returns
    -------
    tuple of float
        ``(low, high)``; ``(0, inf)`` for ``alpha >= 2`` (the disk is then a
        half-plane or its outside: no positive gain change destabilises).

    Examples
    --------
    >>> disk_gain_interval(1.0)
    (0.3333333333333333, 3.0)
    """
    if not (isinstance(alpha, float) and alpha == math.inf):
        alpha = check_range("alpha", alpha, 0.0)
    if alpha >= 2.0:
        return 0.0, math.inf
    return (2.0 - alpha) / (2.0 + alpha), (2.0 + alpha) / (2.0 - alpha)


def _peak(f, omega, values):
    """``(sup, w, at_edge)`` of ``f(w)`` sampled as `values` on `omega`, refined at the maximum."""
    k = int(np.argmax(values))
    if k == 0 or k == omega.size - 1:
        return float(values[k]), float(omega[k]), True
    lo, hi = math.log(omega[k - 1]), math.log(omega[k + 1])
    best = minimize_scalar(lambda x: -f(math.exp(x)), bounds=(lo, hi), method="bounded",
                           options={"xatol": 1e-10})
    if -best.fun > values[k]:
        return float(-best.fun), float(math.exp(best.x)), False
    return float(values[k]), float(omega[k]), False


def loop_robustness(L, omega=None):
    """Sensitivity peaks, balanced disk margin and bandwidth of the SISO loop `L`.

    All on the state-space frequency response over `omega`, each peak then
    refined by a bounded search between the grid's neighbours, the
    bandwidth by root finding. The balanced disk margin follows Seiler,
    Packard and Gahinet, "An introduction to disk margins", IEEE Control
    Systems Magazine 40(5), 2020: for skew ``sigma = 0``,
    ``alpha = 1 / ||S - 1/2||_inf``; the loop stays stable for any gain and
    phase change ``f`` inside the disk ``(2 + alpha d) / (2 - alpha d)``,
    ``|d| <= 1``, which holds the gains :func:`disk_gain_interval` and the
    phases ``+- 2 atan(alpha / 2)``.

    Parameters
    ----------
    L : control.StateSpace
        SISO loop transfer (negative feedback), continuous or discrete time.
    omega : array_like, optional
        Grid, rad/s (:data:`DEFAULT_OMEGA` by default; up to Nyquist in
        discrete time).

    Returns
    -------
    LoopRobustness

    Examples
    --------
    >>> from tceas_ctrl.linear import analytic_loop_system
    >>> r = loop_robustness(analytic_loop_system("h"))
    >>> round(r.disk_alpha, 3), round(r.disk_phase, 1)
    (1.471, 72.7)
    """
    omega, H = _siso_response(L, omega)
    S = 1.0 / (1.0 + H)
    T = H * S

    def t_of(w):
        h = _response(L, w)
        return abs(h / (1.0 + h))

    ms, wms, edge_s = _peak(lambda w: abs(1.0 / (1.0 + _response(L, w))), omega, np.abs(S))
    mt, wmt, edge_t = _peak(t_of, omega, np.abs(T))
    dmax, wd, edge_d = _peak(lambda w: abs(1.0 / (1.0 + _response(L, w)) - 0.5), omega,
                             np.abs(S - 0.5))
    alpha = 1.0 / dmax
    below = np.flatnonzero((np.abs(T[:-1]) >= math.sqrt(0.5)) & (np.abs(T[1:]) < math.sqrt(0.5)))
    if abs(T[0]) < math.sqrt(0.5):
        below = below[:0]        # |T| starts below -3 dB: no bandwidth to speak of
    if below.size:
        k = int(below[0])
        bandwidth = brentq(lambda w: t_of(w) - math.sqrt(0.5), omega[k], omega[k + 1],
                           xtol=1e-13 * omega[k + 1], rtol=1e-14)
    else:
        bandwidth = math.nan
    edges = tuple(name for name, e in (("ms", edge_s), ("mt", edge_t), ("disk", edge_d)) if e)
    return LoopRobustness(ms=ms, ms_frequency=wms, mt=mt, mt_frequency=wmt, disk_alpha=alpha,
                          disk_frequency=wd, disk_gain=disk_gain_interval(alpha),
                          disk_phase=math.degrees(2.0 * math.atan(alpha / 2.0)),
                          bandwidth=float(bandwidth), at_edge=edges,
                          stable=_closed_loop_stability(L)[0],
                          grid=(float(omega[0]), float(omega[-1])))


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
