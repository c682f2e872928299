"""One run of the digital study: its specification, its execution, its metrics.

A :class:`DigitalRunSpec` is small and picklable (it goes to worker
processes); :func:`execute_digital` builds the sampled-data loop in the
worker and runs it as the reproduction does (so that the paper's claims can
be checked on it), adding the status of the run and its cause if it failed.
"""

import time
from dataclasses import dataclass, field

import numpy as np

from ..blocks.road import road_disturbance
from ..controllers import controller_block, is_user_controller
from ..execution import RunResult, execute_loop
from ..model.vehicle import VehicleParams
from ..outcomes import unstable
from ..params import ControllerGains, DigitalParams
from ..simulation import SimulationError
from ..wiring import sampled_loop

__all__ = ["DigitalRunSpec", "execute_digital", "metrics_rows", "METRICS_COLUMNS"]

#: Columns of ``metrics.csv``.
METRICS_COLUMNS = ("controller", "reference", "axis", "Me", "Ae", "Se", "umax",
                   "saturated_fraction", "status", "peak_command", "cause")


@dataclass(frozen=True)
class DigitalRunSpec:
    """What to run.

    Attributes
    ----------
    controller, reference : str
        'ARSTC', 'ARSC', 'ARC', or yours as ``"module:function"`` (a function
        of ``digital`` that returns the discrete-time block, see
        :mod:`tceas_ctrl.controllers`); 'positioning' or 'servo'.
    digital : DigitalParams
    gain_scale : float
        ``k1, k2, k2s`` of the paper's controllers multiplied by it.
    road : bool
        The ISO 8608 road (class `road_class`, seed `seed`, driven at
        `road_speed` km/h) or no disturbance.
    T, dt : float
        Horizon and output grid, s.
    study : str
        Which part of the study the run belongs to (a sweep's name); not
        compared, so equal configurations of two sweeps are one run.
    value : object
        The swept value (not compared either).
    """

    controller: str
    reference: str = "servo"
    digital: DigitalParams = field(default_factory=DigitalParams)
    gain_scale: float = 1.0
    road: bool = True
    road_class: str = "E"
    seed: int = 0
    road_speed: float = 30.0
    T: float = 10.0
    dt: float = 1e-3
    # labels only: two sweeps that reach the same configuration share one run
    study: str = field(default="", compare=False)
    value: object = field(default=None, compare=False)

    @property
    def key(self):
        """``(scenario, reference, controller)``, as the reproduction's results are keyed."""
        return ("digital" if self.road else "digital_ideal", self.reference, self.controller)

    def label(self):
        return f"{self.study} {self.value} {self.controller}".strip()


def execute_digital(spec):
    """Simulate one run; an unstable run is returned with its cause, not raised.

    Returns
    -------
    RunResult
        ``extra`` holds the voltage statistics and the outcome of
        :func:`~tceas_ctrl.execution.execute_loop` (``status`` 'ok',
        'saturated' or 'limit-cycle', see :mod:`tceas_ctrl.outcomes`, and
        ``cause``); a run whose simulation diverged has ``status``
        'unstable', its ``cause`` and ``t_failed``, and no metrics.
    """
    start = time.perf_counter()
    disturbance = road_disturbance(spec.road_class, seed=spec.seed, vehicle_params=VehicleParams(
        speed=spec.road_speed / 3.6)) if spec.road else None
    if is_user_controller(spec.controller):
        # yours: its function makes the block at this rate; the gain scale is the paper's
        loop = sampled_loop(controller_block(spec.controller, digital=spec.digital),
                            spec.reference, disturbance, digital=spec.digital)
    else:
        loop = sampled_loop(spec.controller, spec.reference, disturbance, digital=spec.digital,
                            gains=ControllerGains().scaled(spec.gain_scale))
    try:
        return execute_loop(loop, spec.T, spec.dt, spec, started=start)
    except SimulationError as exc:
        outcome = unstable(exc).to_dict()
        outcome["cause"] = outcome.pop("reason")
        return RunResult(spec=spec, time=np.zeros(0), signals={}, states={}, metrics={},
                         solver={}, wall_time=time.perf_counter() - start,
                         extra={**outcome, "t_failed": exc.t_reached})


def metrics_rows(result):
    """Rows of ``metrics.csv`` for one result: one per axis.

    ``status`` is the run's outcome (:mod:`tceas_ctrl.outcomes`), ``cause``
    why; ``peak_command`` the axis' largest commanded voltage (before the
    limit). An unstable run has empty (NaN) metrics, never numbers.
    """
    spec, extra, nan = result.spec, result.extra, float("nan")
    return [{"controller": spec.controller, "reference": spec.reference, "axis": axis,
             **{k: result.metrics.get(axis, {}).get(k, nan) for k in ("Me", "Ae", "Se")},
             "umax": extra.get(f"u{axis}_max", nan),
             "saturated_fraction": extra.get("saturated_fraction", nan),
             "status": extra["status"], "peak_command": extra.get(f"peak_command_{axis}", nan),
             "cause": extra.get("cause", "")} for axis in ("h", "a")]
