"""What happened in a run: ok, saturated, in a limit cycle, or unstable.

A sampled-data run with a voltage limit can finish, with finite metrics,
and still be no working configuration: held at the limit most of the time,
or bang-banging between the limits in a sustained oscillation that the
limit alone keeps bounded (a loop sampled below its critical rate does
that). :func:`classify_samples` tells these apart from the digital
controller's own samples, by stated rules:

* ``'unstable'``: the simulation diverged (a
  :class:`~tceas_ctrl.SimulationError`); no metrics.
* ``'limit-cycle'``: over the last :data:`CYCLE_TAIL` of the run, an axis is
  at its limit on at least :data:`CYCLE_SHARE` of the samples, and its
  limited voltage reverses sign at least once per :data:`CYCLE_SAMPLES`
  samples on average: an oscillation at the limit, far faster than the
  commands and the road (one reversal per 50 samples is 200 Hz at 10 kHz;
  the road's loads are below 50 Hz).
* ``'saturated'``: any axis at its limit on more than :data:`SATURATED_SHARE`
  of the samples.
* ``'ok'``: otherwise (and every continuous run that finishes: it has no
  limit).

A run that could not be made at all (a bad argument, an import error) is
``'failed'``, with its cause.

Examples
--------
>>> import numpy as np
>>> n = 1000
>>> chatter = {"sat_h": np.zeros(n), "sat_a": np.ones(n), "uh": np.zeros(n),
...            "ua": 1200.0 * (-1.0) ** np.arange(n), "uh_cmd": np.zeros(n),
...            "ua_cmd": 3e4 * (-1.0) ** np.arange(n)}
>>> classify_samples(chatter).status
'limit-cycle'
"""

from dataclasses import asdict, dataclass

import numpy as np

__all__ = ["OUTCOMES", "WITH_METRICS", "SATURATED_SHARE", "CYCLE_TAIL", "CYCLE_SHARE",
           "CYCLE_SAMPLES", "RunOutcome", "classify_samples", "unstable", "failed",
           "continuous_ok"]

#: Every status a run can have, from best to worst.
OUTCOMES = ("ok", "saturated", "limit-cycle", "unstable", "failed")
#: The statuses of runs that finished, so have metrics.
WITH_METRICS = ("ok", "saturated", "limit-cycle")
#: A run is saturated with more than this share of its samples at the limit (either axis).
SATURATED_SHARE = 0.01
#: The share of the run, at its end, in which a limit cycle is looked for.
CYCLE_TAIL = 0.25
#: In that tail, an axis at its limit on at least this share of the samples ...
CYCLE_SHARE = 0.5
#: ... whose limited voltage reverses sign at least once per this many samples.
CYCLE_SAMPLES = 50


@dataclass(frozen=True)
class RunOutcome:
    """The status of a run and the numbers it was decided on.

    Attributes
    ----------
    status : str
        One of :data:`OUTCOMES`.
    limited_share : float
        Share of the samples with either axis at its voltage limit (NaN for
        a continuous run or one that did not finish).
    tail_limited_share : float
        The largest share of one axis at its limit over the run's last
        :data:`CYCLE_TAIL`.
    samples_per_reversal : float
        Of that axis, the limited samples per sign reversal of its voltage
        in the tail (inf without reversals).
    peak_command_h, peak_command_a : float
        The largest commanded voltage of each axis, before the limit, V.
    reason : str
        One line: why this status.
    """

    status: str
    limited_share: float = float("nan")
    tail_limited_share: float = float("nan")
    samples_per_reversal: float = float("nan")
    peak_command_h: float = float("nan")
    peak_command_a: float = float("nan")
    reason: str = ""

    def to_dict(self):
        return asdict(self)


def _tail_cycle(at_limit, u):
    """``(share at the limit, limited samples per sign reversal)`` over the run's tail."""
    n = at_limit.size
    tail = slice(n - max(1, int(round(CYCLE_TAIL * n))), n)
    limited = at_limit[tail] > 0.5
    share = float(np.mean(limited)) if n else 0.0
    signs = np.sign(u[tail][limited])
    reversals = int(np.count_nonzero(np.diff(signs)))
    return share, (limited.sum() / reversals if reversals else float("inf"))


def classify_samples(samples):
    """The :class:`RunOutcome` of a sampled-data run, from its digital samples.

    Parameters
    ----------
    samples : dict
        The digital diagram's outputs at its samples: ``sat_h, sat_a``
        (1 where the limiter acted), the applied ``uh, ua`` and the
        commanded ``uh_cmd, ua_cmd`` (V).

    Returns
    -------
    RunOutcome
    """
    sat_h, sat_a = (np.asarray(samples[k], dtype=float) for k in ("sat_h", "sat_a"))
    share = float(np.mean(np.maximum(sat_h, sat_a))) if sat_h.size else 0.0
    tails = {axis: _tail_cycle(np.asarray(samples[f"sat_{axis}"], dtype=float),
                               np.asarray(samples[f"u{axis}"], dtype=float)) for axis in "ha"}
    cycling = [a for a in "ha" if tails[a][0] >= CYCLE_SHARE and tails[a][1] <= CYCLE_SAMPLES]
    # the axis in a limit cycle, if one is (the other may be pinned at its limit); else the
    # axis most at its limit
    worst = cycling[0] if cycling else max("ha", key=lambda axis: tails[axis][0])
    tail_share, per_reversal = tails[worst]
    peaks = {axis: float(np.max(np.abs(samples[f"u{axis}_cmd"]))) for axis in "ha"}
    numbers = dict(limited_share=share, tail_limited_share=tail_share,
                   samples_per_reversal=float(per_reversal), peak_command_h=peaks["h"],
                   peak_command_a=peaks["a"])
    name = {"h": "vertical", "a": "horizontal"}[worst]
    if cycling:
        return RunOutcome("limit-cycle", **numbers, reason=(
            f"the {name} voltage is at its limit on {100 * tail_share:.0f} % of the last "
            f"{100 * CYCLE_TAIL:.0f} % of the samples and reverses every "
            f"{per_reversal:.3g} samples: an oscillation held by the limit"))
    if share > SATURATED_SHARE:
        return RunOutcome("saturated", **numbers, reason=(
            f"a voltage is at its limit on {100 * share:.3g} % of the samples (more than "
            f"{100 * SATURATED_SHARE:g} %)"))
    return RunOutcome("ok", **numbers, reason="")


def unstable(cause):
    """The outcome of a run whose simulation diverged (`cause`: the error's message)."""
    return RunOutcome("unstable", reason=str(cause).replace("\n", " "))


def failed(error):
    """The outcome of a run that could not be made (`error`: the exception)."""
    return RunOutcome("failed", reason=f"{type(error).__name__}: {error}".replace("\n", " "))


def continuous_ok():
    """The outcome of a continuous run that finished: it has no limit to sit at."""
    return RunOutcome("ok")
