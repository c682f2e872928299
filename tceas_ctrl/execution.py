"""One run of a built loop: simulated, measured, kept as plain arrays.

The reproduction, the digital study and the campaign build their loops
differently but run them alike: :func:`execute_loop` simulates a continuous
loop (:func:`~tceas_ctrl.simulate`) or a sampled-data one
(:func:`~tceas_ctrl.simulate_sampled`) and returns a :class:`RunResult` with
the tracking metrics and the voltage statistics, computed here and nowhere
else. A result holds arrays and dicts only, so it crosses process pools and
Dask.
"""

import time
from dataclasses import dataclass, field

import numpy as np

from .hybrid import simulate_sampled
from .metrics import tracking_metrics
from .simulation import simulate
from .wiring import SampledLoop

__all__ = ["RunResult", "execute_loop", "voltage_statistics"]


@dataclass
class RunResult:
    """Outcome of one run: the signals, the metrics and how they were obtained.

    Attributes
    ----------
    spec : object
        What was run (the study's specification), or None.
    time : numpy.ndarray
        The output grid, s (empty for a run that failed).
    signals : dict
        ``{output label: values on time}``.
    states : dict
        The adaptive estimates, ``{label: values}``: the loop's ``thetahat``
        states on `time` (continuous loop) or the controller's ``thetahat``
        outputs at the samples (sampled-data loop); empty without adaptation.
    metrics : dict
        :func:`~tceas_ctrl.tracking_metrics` as ``{'h': {...}, 'a': {...}}``.
    solver : dict
        ``resp.solver`` of the simulation.
    wall_time : float
        Seconds from the start of the run (see :func:`execute_loop`) to the
        end of its statistics.
    extra : dict
        :func:`voltage_statistics`, and whatever the study adds (the digital
        study's ``status`` and ``cause``).
    """

    spec: object
    time: np.ndarray
    signals: dict
    states: dict
    metrics: dict
    solver: dict
    wall_time: float
    extra: dict = field(default_factory=dict)

    def signal(self, name):
        """The output `name` on :attr:`time`."""
        return self.signals[name]


def _by_label(data):
    """``{label: values}`` of a response's outputs."""
    return {name: np.asarray(data.outputs[i]) for i, name in enumerate(data.output_labels)}


def voltage_statistics(voltages, T):
    """Peaks and total variation of the voltages of one run.

    Parameters
    ----------
    voltages : dict
        Signals by label: ``uh``, ``ua`` (applied voltages, V); for a
        sampled-data loop also ``uh_cmd``, ``ua_cmd`` (commanded) and
        ``sat_h``, ``sat_a`` (1 where limited), at the samples.
    T : float
        The run's horizon, s.

    Returns
    -------
    dict
        ``uh_max``, ``ua_max`` (peak ``|u|``, V), ``uh_variation``,
        ``ua_variation`` (total variation per second, V/s: the chattering);
        with commanded voltages also ``uh_cmd_max``, ``ua_cmd_max`` and
        ``saturated_fraction`` (the share of samples with either axis limited).
    """
    stats = {}
    for u in ("uh", "ua"):
        stats[f"{u}_max"] = float(np.max(np.abs(voltages[u])))
        if f"{u}_cmd" in voltages:
            stats[f"{u}_cmd_max"] = float(np.max(np.abs(voltages[f"{u}_cmd"])))
        stats[f"{u}_variation"] = float(np.sum(np.abs(np.diff(voltages[u]))) / T)
    if "sat_h" in voltages:
        stats["saturated_fraction"] = float(np.mean(np.maximum(voltages["sat_h"],
                                                               voltages["sat_a"])))
    return stats


def execute_loop(loop, T, dt, spec=None, started=None):
    """Simulate a built loop and measure it.

    Parameters
    ----------
    loop : control.InterconnectedSystem or SampledLoop
        A :func:`~tceas_ctrl.closed_loop` (simulated by
        :func:`~tceas_ctrl.simulate`) or a :func:`~tceas_ctrl.sampled_loop`
        (by :func:`~tceas_ctrl.simulate_sampled`).
    T, dt : float
        Horizon and output grid, s.
    spec : object, optional
        What the run is, stored in the result.
    started : float, optional
        :func:`time.perf_counter` when the run began, so that the wall time
        counts the building of the loop; the call's start if omitted.

    Returns
    -------
    RunResult
        The voltage statistics come from the voltages the plant receives:
        the outputs on the grid for a continuous loop, the controller's
        samples for a sampled-data one.

    Raises
    ------
    SimulationError
        If the simulation fails (the studies decide what a failure becomes).
    """
    start = time.perf_counter() if started is None else started
    if isinstance(loop, SampledLoop):
        resp = simulate_sampled(loop, T=T, dt=dt)
        at_samples = _by_label(resp.sampled)
        states = {name: values for name, values in at_samples.items() if "thetahat" in name}
    else:
        resp = simulate(loop, T=T, dt=dt)
        at_samples = None
        states = {name: np.asarray(resp.states[i]) for i, name in enumerate(resp.state_labels)
                  if "thetahat" in name}
    signals = _by_label(resp)
    extra = voltage_statistics(signals if at_samples is None else at_samples, T)
    metrics = tracking_metrics(resp).to_dict()
    return RunResult(spec=spec, time=np.asarray(resp.time), signals=signals, states=states,
                     metrics=metrics, solver=dict(resp.solver),
                     wall_time=time.perf_counter() - start, extra=extra)
