"""The gain design rule for a digital implementation, and the realistic configuration.

Scaling ``k1, k2, k2s`` by ``S`` scales the exact-cancellation loop
``L(s) = (k1 kz + (k1 + kz) s) / s^2`` in frequency by ``S`` (spec section
12). A digital implementation lags the loop by the zero-order hold (half a
sample), the computation delay (whole samples) and the speed estimator
(half a sample for the backward difference), a phase lag proportional to
``w_c Ts``. The design rule used here:

    **the largest** ``S <= 1`` **at which the linearized sampled loop keeps a
    phase margin of at least** :data:`DESIGN_PHASE_MARGIN` **(45 deg) on both
    axes**, computed exactly in discrete time
    (:func:`tceas_ctrl.linear.sampled_margins`, bisection on ``S``).

It depends on the rate, the delay and the speed estimator, not on the
encoder or the limit (the linear analysis takes exact angles). A fixed
ratio (crossover at most ``fs / 10``) is the textbook shortcut; with one
sample of delay and the backward difference it leaves only 6 deg of phase
margin on the azimuth at 10 kHz, where the loop limit-cycles against a
270 V limit, so the study uses the margin rule and reports the ratio
``fs / f_c`` it gives.

The realistic configuration (:data:`REALISTIC`) is one a servo drive of the
vehicle class would have: a 10 kHz position loop, 20-bit absolute encoders
on the axes, speeds from a tracking observer of bandwidth ``rate / 10``
(1 kHz; the rate sweep keeps that ratio) (the
backward difference turns one encoder step into 0.06 rad/s of speed noise
and, through the gains, tens of kilovolts of commanded voltage), one sample
of computation delay, and a 1200 V limit. The limit is above the vehicle
bus classes (270 V, 600 V) on purpose: in the ideal continuous loop the
paper's azimuth already needs 834 V at the start of its command (1046 V
with the road), so no 270 or 600 V amplifier can follow it; the study's
voltage sweep shows what those buses give.
"""

import math
from dataclasses import dataclass
from functools import lru_cache

from .._validation import check_range
from ..linear.analytic import analytic_loop
from ..params import ControllerGains, DigitalParams

__all__ = ["DESIGN_PHASE_MARGIN", "REALISTIC", "crossover_hz", "design_gain_scale",
           "phase_margins", "ActuatorDesign", "DesignError", "actuator_gain_scale",
           "DESIGN_HORIZON"]

#: Horizon of the runs that check a design against the actuator, s: past the servo
#: command's switch at 3 s, so both of the paper's commands are seen whole in shape.
DESIGN_HORIZON = 4.0

#: Phase margin the design rule keeps, deg.
DESIGN_PHASE_MARGIN = 45.0

#: The study's realistic implementation.
REALISTIC = DigitalParams(rate=10000.0, encoder_bits=20, speed_estimator="observer",
                          delay_samples=1, voltage_limit=(1200.0, 1200.0))


def crossover_hz(gains=None, controller="ARSTC"):
    """Crossover frequency of the faster axis of the exact-cancellation loop, Hz."""
    loop = analytic_loop(gains or ControllerGains(), controller)
    return max(axis["crossover"] for axis in loop.values()) / (2.0 * math.pi)


def phase_margins(digital, gain_scale, controller="ARSTC"):
    """Discrete phase margins ``(h, a)`` of the sampled loop at rest, deg (-inf if unstable)."""
    from ..linear.margins import is_stable
    from ..linear.sampled import sampled_margins, sampled_point, sampled_poles
    point = sampled_point(controller, digital, gains=ControllerGains().scaled(gain_scale))
    if not is_stable(sampled_poles(point)):
        return (-math.inf, -math.inf)
    return tuple(sampled_margins(point, at, points=1500).phase_margin for at in ("uh", "ua"))


@lru_cache(maxsize=64)
def _design(rate, delay, estimator, bandwidth, margin, controller, rtol):
    digital = DigitalParams(rate=rate, delay_samples=delay, speed_estimator=estimator,
                            estimator_bandwidth=bandwidth)

    def ok(scale):
        return min(phase_margins(digital, scale, controller)) >= margin

    if ok(1.0):
        return 1.0
    low, high = 1e-3, 1.0
    if not ok(low):
        raise ValueError(f"no gain scale down to {low:g} keeps a {margin:g} deg phase margin "
                         f"at {rate:g} Hz")
    while high / low > 1.0 + rtol:
        mid = math.sqrt(low * high)
        low, high = (mid, high) if ok(mid) else (low, mid)
    return low


def design_gain_scale(digital=None, phase_margin=DESIGN_PHASE_MARGIN, controller="ARSTC",
                      rtol=1e-3):
    """The largest gain scale ``S <= 1`` that keeps `phase_margin` on both axes.

    Parameters
    ----------
    digital : DigitalParams, optional
        Rate, delay and speed estimator (the encoder and the limit do not
        enter); :data:`REALISTIC` if omitted.
    phase_margin : float, optional
        deg.
    controller : str, optional
    rtol : float, optional
        Relative tolerance of the bisection on ``S``.

    Returns
    -------
    float

    Examples
    --------
    >>> s = design_gain_scale(REALISTIC)
    >>> 0.1 < s < 0.5
    True
    """
    digital = REALISTIC if digital is None else digital
    margin = check_range("phase_margin", phase_margin, 0.0, 90.0, low_open=True,
                         high_open=True, unit="deg")
    rtol = check_range("rtol", rtol, 0.0, 1.0, low_open=True)
    return _design(digital.rate, digital.delay_samples, digital.speed_estimator,
                   digital.estimator_bandwidth, margin, controller, rtol)



class DesignError(ValueError):
    """No gain scale in the searched range gives a working configuration."""


@dataclass(frozen=True)
class ActuatorDesign:
    """The gains a digital configuration allows, with the voltage limit and the noise in.

    Attributes
    ----------
    scale : float
        The gain scale chosen: the largest that keeps the phase margin and
        every check run ``ok``.
    phase_scale : float
        The phase-margin rule's (:func:`design_gain_scale`), an upper bound.
    limited_by : str
        ``'phase margin'`` (the runs are ok at `phase_scale`) or
        ``'voltage limit'`` (they are not: the scale was lowered).
    margins : tuple of float
        Discrete phase margins ``(h, a)`` at `scale`, deg.
    runs : tuple of dict
        The check runs at `scale`: ``reference``, ``status``,
        ``limited_share``, ``peak_command_h``, ``peak_command_a``, ``Me_h``,
        ``Me_a`` (mrad).
    T : float
        Their horizon, s.
    """

    scale: float
    phase_scale: float
    limited_by: str
    margins: tuple
    runs: tuple
    T: float


def _check_runs(digital, scale, controller, T, seed, road_class, run_many, road_speed=30.0):
    from .runs import DigitalRunSpec, execute_digital
    specs = [DigitalRunSpec(controller, reference, digital=digital, gain_scale=scale, T=T,
                            seed=seed, road_class=road_class, road_speed=road_speed,
                            study="design", value=scale)
             for reference in ("positioning", "servo")]
    results = run_many(execute_digital, specs) if run_many else [execute_digital(s)
                                                                  for s in specs]
    return tuple({"reference": spec.reference, "status": r.extra["status"],
                  "limited_share": r.extra.get("limited_share", math.nan),
                  "peak_command_h": r.extra.get("peak_command_h", math.nan),
                  "peak_command_a": r.extra.get("peak_command_a", math.nan),
                  **{f"Me_{a}": r.metrics[a]["Me"] if r.metrics else math.nan for a in "ha"}}
                 for spec, r in zip(specs, results))


def actuator_gain_scale(digital=None, phase_margin=DESIGN_PHASE_MARGIN, controller="ARSTC",
                        T=DESIGN_HORIZON, seed=0, road_class="E", rtol=0.02, low=1e-3,
                        run_many=None, road_speed=30.0):
    """The largest gain scale that keeps the phase margin and the voltage inside its limit.

    The phase-margin rule (:func:`design_gain_scale`) bounds the scale from
    above; then both of the paper's commands run on the road (horizon `T`)
    with the encoder, the speed estimator, its noise and the voltage limit
    of `digital`, and the scale is lowered (bisection, geometric, to `rtol`)
    until both runs are ``ok`` (:mod:`tceas_ctrl.outcomes`: at the limit on
    at most 1 % of the samples, no limit cycle). A lower scale keeps more
    phase margin, so the margin holds on the way down.

    Parameters
    ----------
    digital : DigitalParams, optional
        :data:`REALISTIC` if omitted.
    phase_margin : float, optional
        deg.
    controller : str, optional
    T : float, optional
        Horizon of the check runs, s.
    seed : int, optional
        Road seed.
    road_class : str, optional
    rtol : float, optional
        Relative tolerance of the bisection.
    low : float, optional
        The lowest scale tried.
    run_many : callable, optional
        ``run_many(function, specs) -> results``, to run the two check runs
        of a step in parallel (a study's pool); in turn if omitted.
    road_speed : float, optional
        The vehicle's speed on the road, km/h (the paper's 30).

    Returns
    -------
    ActuatorDesign

    Raises
    ------
    DesignError
        If the runs are not ok even at `low`: no gains of this form make the
        configuration work (the estimator's noise, or the command, needs more
        voltage than the limit).
    """
    digital = REALISTIC if digital is None else digital
    T = check_range("T", T, 0.0, low_open=True, unit="s")
    top = design_gain_scale(digital, phase_margin, controller)

    def check(scale):
        runs = _check_runs(digital, scale, controller, T, seed, road_class, run_many,
                           road_speed)
        return all(r["status"] == "ok" for r in runs), runs

    ok, runs = check(top)
    if ok:
        return ActuatorDesign(top, top, "phase margin", phase_margins(digital, top, controller),
                              runs, T)
    ok_low, runs_low = check(low)
    if not ok_low:
        worst = max(runs_low, key=lambda r: r["limited_share"])
        raise DesignError(
            f"no gain scale down to {low:g} keeps the {worst['reference']} run ok at "
            f"{digital.rate:g} Hz with {digital.speed_estimator} speeds and a "
            f"{digital.voltage_limit} V limit: it is {worst['status']}, "
            f"{100 * worst['limited_share']:.3g} % of the samples at the limit")
    lo, hi, best = low, top, runs_low
    while hi / lo > 1.0 + rtol:
        mid = math.sqrt(lo * hi)
        ok, runs = check(mid)
        if ok:
            lo, best = mid, runs
        else:
            hi = mid
    return ActuatorDesign(lo, top, "voltage limit", phase_margins(digital, lo, controller),
                          best, T)
