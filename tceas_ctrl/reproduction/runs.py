"""One run of the study: its specification, its execution, its stored result.

A :class:`RunSpec` is small and picklable, so runs can go to worker
processes; :func:`execute` builds the loop in the worker, simulates it, and
returns a :class:`~tceas_ctrl.execution.RunResult` holding plain arrays.
"""

import time
from dataclasses import dataclass

from ..blocks.road import road_disturbance
from ..controllers import controller_block
from ..execution import RunResult, execute_loop
from ..wiring import closed_loop

__all__ = ["RunSpec", "RunResult", "execute"]


@dataclass(frozen=True)
class RunSpec:
    """What to run.

    Attributes
    ----------
    controller, reference : str
        'ARSTC', 'ARSC', 'ARC' or yours as ``"module:function"`` (see
        :mod:`tceas_ctrl.controllers`); 'positioning' or 'servo'.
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


def build_loop(spec):
    """The closed loop of a run."""
    disturbance = None
    if spec.scenario in ("road", "calibrated"):
        disturbance = road_disturbance(spec.road_class, seed=spec.seed, scale=spec.scale)
    elif spec.scenario != "ideal":
        raise ValueError(f"scenario = {spec.scenario!r} is not allowed: must be 'road', "
                         "'ideal' or 'calibrated'")
    return closed_loop(controller_block(spec.controller), spec.reference, disturbance)


def execute(spec):
    """Simulate one run and collect what the figures, tables and report need."""
    start = time.perf_counter()
    return execute_loop(build_loop(spec), spec.T, spec.dt, spec, started=start)
