"""The one line of text that says what the current setting shows, computed from its numbers.

:func:`headline` reads a :class:`~tceas_ctrl.lab.runs.LabRun` (and the
compared run and the :class:`~tceas_ctrl.lab.linear_panel.LinearView`, if
any) and says the most telling thing they show, in this order:

1. the run failed or diverged: its cause, and whether the sample rate is
   below the critical rate of the linear analysis;
2. the voltage limit was reached: on what share of the samples;
3. a compared controller: whether the two coincide (their Me within
   :data:`tceas_ctrl.reporting.COINCIDE` of each other, or within what the
   solver resolves: :data:`RESOLUTION_FACTOR` times its tolerance on the
   angles; with how far the estimates moved) or by how much one is better,
   per axis;
4. a digital run: its rate against the critical rate;
5. otherwise the Me of both axes and how far the estimates moved.

No word of it is typed in for a setting: every number comes from the runs.
"""

import math

from ..reporting import COINCIDE

__all__ = ["headline", "me_gaps", "resolution", "RESOLUTION_FACTOR"]

AXES = {"h": "elevation", "a": "azimuth"}


#: Two Me closer than this many times the solver's tolerance on the angles cannot be
#: told apart: a step's local error is kept within it, the global error a few times it.
RESOLUTION_FACTOR = 10.0


def me_gaps(run, other):
    """``{axis: (Me_run - Me_other) / Me_other}`` of two runs that both ran."""
    gaps = {}
    for axis in AXES:
        a, b = run.metrics[axis]["Me"], other.metrics[axis]["Me"]
        gaps[axis] = (a - b) / b if b > 0 else (0.0 if a == b else math.inf)
    return gaps


def resolution(run, other):
    """Relative size of the smallest difference of Me the solver resolves, per axis."""
    tol = RESOLUTION_FACTOR * 1e3 * max(run.extra.get("angle_tolerance", 0.0),
                                        other.extra.get("angle_tolerance", 0.0))   # mrad
    return {a: tol / other.metrics[a]["Me"] if other.metrics[a]["Me"] > 0 else 0.0
            for a in AXES}


def _g(value):
    return f"{value:.2g}"


def _below_critical(settings, linear):
    return (settings.digital and linear is not None and linear.ok
            and settings.rate < linear.critical_rate)


def _critical_clause(settings, linear):
    if linear is None or not linear.ok:
        return ""
    crit = linear.critical_rate
    if not math.isfinite(crit):
        return "; the linear analysis finds no stable sample rate up to 1 MHz"
    side = "below" if settings.rate < crit else "above"
    return f"; {settings.rate:.0f} Hz is {side} the critical rate {crit:.0f} Hz"


def _comparison(run, other):
    gaps, floor = me_gaps(run, other), resolution(run, other)
    moved = max(run.estimate_motion(), other.estimate_motion())
    T = run.settings.T
    if all(abs(g) <= max(COINCIDE, floor[a]) for a, g in gaps.items()):
        spread = max(abs(g) for g in gaps.values())
        below = any(COINCIDE < abs(g) for g in gaps.values())
        return (f"estimates move by {_g(moved)} in {T:g} s: {run.controller} and "
                f"{other.controller} coincide (Me within {_g(100 * spread)} %"
                + (", the solver's resolution" if below else "") + ")")
    parts = [f"{_change(gap, floor[axis])} on {AXES[axis]}" for axis, gap in gaps.items()]
    return (f"{run.controller}'s Me is {parts[0]} and {parts[1]} than {other.controller}'s "
            f"(estimates move by {_g(moved)} in {T:g} s)")


def _change(gap, floor=0.0):
    """'12 % lower', '1700 times lower', 'no different' for a relative change `gap`."""
    if abs(gap) <= max(COINCIDE, floor):
        return "no different"
    if not math.isfinite(gap):
        return "infinitely higher"
    ratio = 1.0 + gap
    if ratio < 0.1:
        return f"{1.0 / ratio:.3g} times lower" if ratio > 0 else "infinitely lower"
    if ratio > 10.0:
        return f"{ratio:.3g} times higher"
    return f"{abs(100 * gap):.3g} % {'lower' if gap < 0 else 'higher'}"


def headline(run, other=None, linear=None):
    """One line: what the setting of `run` shows.

    Parameters
    ----------
    run : LabRun
    other : LabRun, optional
        The compared controller's run on the same setting.
    linear : LinearView, optional

    Returns
    -------
    str

    Examples
    --------
    >>> from tceas_ctrl.lab.settings import LabSettings
    >>> from tceas_ctrl.lab.runs import run_setting
    >>> s = LabSettings(T=1.0, compare="ARSC")
    >>> line = headline(run_setting(s), run_setting(s, "ARSC"))
    >>> line.split(": ")[1][:29]
    'ARSTC and ARSC coincide (Me w'
    """
    s = run.settings
    if not run.ran:
        if _below_critical(s, linear):
            return (f"{run.controller}: below the critical rate "
                    f"({s.rate:.0f} Hz < {linear.critical_rate:.0f} Hz): unstable: {run.cause}")
        return f"{run.controller}: {run.status}: {run.cause}" + (
            _critical_clause(s, linear) if s.digital else "")
    if run.status in ("saturated", "limit-cycle"):
        share = run.extra.get("limited_share", math.nan)
        me = max(run.metrics[a]["Me"] for a in AXES)
        return (f"{run.controller}: {run.status}: the {s.voltage_limit:g} V limit holds the "
                f"voltage on {100 * share:.0f} % of the samples; Me up to {me:.3g} mrad")
    if other is not None:
        if not other.ran:
            return f"{other.controller} (compared): {other.status}: {other.cause}"
        return _comparison(run, other)
    me = ", ".join(f"{run.metrics[a]['Me']:.3g} mrad on {AXES[a]}" for a in AXES)
    text = f"{run.controller}: Me {me}"
    if s.digital:
        return text + _critical_clause(s, linear)
    return text + f"; estimates move by {_g(run.estimate_motion())} in {s.T:g} s"
