"""One run of the study: its specification, its execution, its stored result.

A :class:`RunSpec` is small and picklable, so runs can go to worker
processes; :func:`execute` builds the loop in the worker, simulates it, and
returns a :class:`RunResult` holding plain arrays.
"""

import time
from dataclasses import dataclass, field

import numpy as np

from ..blocks.road import road_disturbance
from ..metrics import tracking_metrics
from ..simulation import simulate
from ..wiring import closed_loop

__all__ = ["RunSpec", "RunResult", "execute"]


@dataclass(frozen=True)
class RunSpec:
    """What to run.

    Attributes
    ----------
    controller : str
        'ARSTC', 'ARSC' or 'ARC'.
    reference : str
        'positioning' or 'servo'.
    scenario : str
        'road' (the ISO 8608 road), 'ideal' (no disturbance) or 'calibrated'
        (the road with every amplitude scaled by `scale`).
    seed : int
        Road seed.
    T, dt : float
        Horizon and output grid, s.
    scale : float
        Road amplitude factor (1 except for 'calibrated').
    road_class : str
        ISO 8608 class.
    """

    controller: str
    reference: str
    scenario: str = "road"
    seed: int = 0
    T: float = 10.0
    dt: float = 1e-3
    scale: float = 1.0
    road_class: str = "E"

    @property
    def key(self):
        return (self.scenario, self.reference, self.controller)


@dataclass
class RunResult:
    """Outcome of one run: the signals, the metrics and how they were obtained."""

    spec: RunSpec
    time: np.ndarray
    signals: dict
    states: dict
    metrics: dict
    solver: dict
    wall_time: float
    extra: dict = field(default_factory=dict)

    def signal(self, name):
        return self.signals[name]


def build_loop(spec):
    """The closed loop of a run."""
    disturbance = None
    if spec.scenario in ("road", "calibrated"):
        disturbance = road_disturbance(spec.road_class, seed=spec.seed, scale=spec.scale)
    elif spec.scenario != "ideal":
        raise ValueError(f"scenario = {spec.scenario!r} is not allowed: must be 'road', "
                         "'ideal' or 'calibrated'")
    return closed_loop(spec.controller, spec.reference, disturbance)


def execute(spec):
    """Simulate one run and collect what the figures, tables and report need."""
    start = time.perf_counter()
    loop = build_loop(spec)
    resp = simulate(loop, T=spec.T, dt=spec.dt)
    wall = time.perf_counter() - start
    signals = {name: np.asarray(resp.outputs[i]) for i, name in enumerate(resp.output_labels)}
    states = {name: np.asarray(resp.states[i]) for i, name in enumerate(resp.state_labels)
              if "thetahat" in name}
    metrics = tracking_metrics(resp).to_dict()
    dt = spec.dt
    extra = {}
    for u in ("uh", "ua"):
        values = signals[u]
        extra[f"{u}_max"] = float(np.max(np.abs(values)))
        # chattering: total variation of the input per second of run
        extra[f"{u}_variation"] = float(np.sum(np.abs(np.diff(values))) / (spec.T))
        extra[f"{u}_rate_rms"] = float(np.sqrt(np.mean((np.diff(values) / dt) ** 2)))
    for d in ("dh", "da"):
        extra[f"{d}_rms"] = float(np.sqrt(np.mean(signals[d] ** 2)))
    return RunResult(spec=spec, time=np.asarray(resp.time), signals=signals, states=states,
                     metrics=metrics, solver=dict(resp.solver), wall_time=wall, extra=extra)
