"""One run of a built loop, as the reproduction, the digital study and the campaign run it.

:func:`execute_loop` simulates a continuous loop (:func:`~tceas_ctrl.simulate`)
or a sampled-data one (:func:`~tceas_ctrl.simulate_sampled`) and measures it
here, and only here. Its :class:`RunResult` holds arrays and dicts, so it
crosses process pools and Dask.
"""

import time
from dataclasses import dataclass, field

import numpy as np

from .hybrid import simulate_sampled
from .metrics import tracking_metrics
from .outcomes import classify_samples, continuous_ok
from .simulation import simulate
from .wiring import SampledLoop

__all__ = ["RunResult", "execute_loop"]


@dataclass
class RunResult:
    """Outcome of one run: the signals, the metrics and how they were obtained.

    ``signals`` are the outputs on ``time``; ``states`` the estimates
    ``thetahat``: the loop's states on ``time``, or the digital controller's
    outputs at its samples, at ``states_time`` (s) either way; ``metrics``
    :func:`~tceas_ctrl.tracking_metrics` as a dict; ``wall_time`` s from the start of the run to the end of its
    statistics. ``extra`` holds ``uh_max``, ``ua_max`` (peak applied voltage,
    V), ``uh_variation``, ``ua_variation`` (its total variation per second:
    the chattering) and, for a sampled-data loop (from its samples),
    ``uh_cmd_max``, ``ua_cmd_max`` (commanded) and ``saturated_fraction``
    (share of the samples with either axis limited); and what happened
    (:func:`tceas_ctrl.outcomes.classify_samples`): ``status`` ('ok',
    'saturated', 'limit-cycle'), ``cause`` (why, one line) and the numbers
    it was decided on (``limited_share``, ``tail_limited_share``,
    ``samples_per_reversal``, ``peak_command_h``, ``peak_command_a``); a
    study may add to it.
    """

    spec: object
    time: np.ndarray
    signals: dict
    states: dict
    metrics: dict
    solver: dict
    wall_time: float
    extra: dict = field(default_factory=dict)
    states_time: np.ndarray = None

    def signal(self, name):
        return self.signals[name]


def _by_label(values, labels):
    return {name: np.asarray(values[i]) for i, name in enumerate(labels)}


def _voltage_statistics(u, T):
    stats = {}
    for v in ("uh", "ua"):
        stats[f"{v}_max"] = float(np.max(np.abs(u[v])))
        if f"{v}_cmd" in u:             # a sampled-data loop's
            stats[f"{v}_cmd_max"] = float(np.max(np.abs(u[f"{v}_cmd"])))
        stats[f"{v}_variation"] = float(np.sum(np.abs(np.diff(u[v]))) / T)
    if "sat_h" in u:
        stats["saturated_fraction"] = float(np.mean(np.maximum(u["sat_h"], u["sat_a"])))
    return stats


def execute_loop(loop, T, dt, spec=None, started=None):
    """Simulate a built loop and measure it.

    Parameters
    ----------
    loop : control.InterconnectedSystem or SampledLoop
        A :func:`~tceas_ctrl.closed_loop` or a :func:`~tceas_ctrl.sampled_loop`.
    T, dt : float
        Horizon and output grid, s.
    spec : object, optional
        Stored in the result.
    started : float, optional
        :func:`time.perf_counter` at the start of the run (before its loop
        was built); the call's if omitted.

    Returns
    -------
    RunResult

    Raises
    ------
    SimulationError
        If the simulation fails: what a failure becomes is the study's choice.
    """
    start = time.perf_counter() if started is None else started
    sampled = isinstance(loop, SampledLoop)
    resp = (simulate_sampled if sampled else simulate)(loop, T=T, dt=dt)
    signals = _by_label(resp.outputs, resp.output_labels)
    # a sampled-data loop's voltages and estimates: at its samples, as held for the plant
    samples = _by_label(resp.sampled.outputs, resp.sampled.output_labels) if sampled else signals
    states = samples if sampled else _by_label(resp.states, resp.state_labels)
    outcome = (classify_samples(samples) if sampled and "sat_h" in samples
               else continuous_ok()).to_dict()
    outcome["cause"] = outcome.pop("reason")
    return RunResult(spec=spec, time=np.asarray(resp.time), signals=signals,
                     states={name: v for name, v in states.items() if "thetahat" in name},
                     metrics=tracking_metrics(resp).to_dict(), solver=dict(resp.solver),
                     extra={**_voltage_statistics(samples, T), **outcome},
                     wall_time=time.perf_counter() - start,
                     states_time=np.asarray(resp.sampled.time if sampled else resp.time))
