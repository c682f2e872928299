"""One run of the lab: settings -> loop -> :class:`LabRun` (the numbers the page shows).

The loop is built from :class:`~tceas_ctrl.lab.settings.LabSettings` by
:func:`build_loop` and run by :func:`tceas_ctrl.execution.execute_loop`, as
every study of the toolbox runs it, so the lab's metrics are those of
``tceas-ctrl reproduce`` and ``digital`` for the same setting. A run that
fails is a :class:`LabRun` too, with its status and one-line cause: the page
shows it, and the app goes on.
"""

from dataclasses import dataclass, field

import numpy as np

from .settings import LabSettings

__all__ = ["LabRun", "build_loop", "run_setting", "MRAD"]

#: Errors are shown in mrad, as the paper's tables give them.
MRAD = 1e3


@dataclass
class LabRun:
    """What one run shows.

    Attributes
    ----------
    controller : str
    settings : LabSettings
    status : str
        'ok', 'saturated', 'limit-cycle' (:mod:`tceas_ctrl.outcomes`), 'unstable'
        (the simulation diverged) or 'failed' (the loop could not be built or run).
    cause : str
        Why, in one line ('' for 'ok').
    time : numpy.ndarray
        s, the output grid (empty for a failed run).
    signals : dict
        ``z1h, z1a`` (mrad), ``uh, ua`` (V, as applied), ``qh qa wh wa``
        (rad, rad/s) and the command ``xdh, xda`` (rad) on `time`.
    estimates_time : numpy.ndarray
        s: the loop's output grid, or the digital controller's samples.
    estimates : dict
        ``thetahat[i]`` (keys without the block's prefix) over `estimates_time`
        (empty without adaptation).
    metrics : dict
        ``{'h': {'Me', 'Ae', 'Se'}, 'a': {...}}``, mrad.
    extra : dict
        :class:`~tceas_ctrl.execution.RunResult` ``extra`` (peak voltages,
        limited share, ...) and ``angle_tolerance``: the solver's absolute
        tolerance on the angles, rad (0 for a digital run's fixed step).
    wall_time : float
        s, building and running.
    """

    controller: str
    settings: LabSettings
    status: str
    cause: str
    time: np.ndarray = field(default_factory=lambda: np.zeros(0))
    signals: dict = field(default_factory=dict)
    estimates_time: np.ndarray = field(default_factory=lambda: np.zeros(0))
    estimates: dict = field(default_factory=dict)
    metrics: dict = field(default_factory=dict)
    extra: dict = field(default_factory=dict)
    wall_time: float = 0.0

    @property
    def ran(self):
        """True if the run has signals (it may still be saturated)."""
        return self.status not in ("unstable", "failed")

    def estimate_motion(self):
        """The largest ``|thetahat_i(t) - thetahat_i(0)|`` of the run (0 without estimates)."""
        moves = [float(np.max(np.abs(v - v[0]))) for v in self.estimates.values() if v.size]
        return max(moves, default=0.0)


SHOWN = ("z1h", "z1a", "uh", "ua", "qh", "qa", "wh", "wa", "xdh", "xda")


def build_loop(settings, controller=None):
    """The loop of `settings` for `controller` (``settings.controller`` if None).

    Returns
    -------
    control.InterconnectedSystem or SampledLoop
        :func:`~tceas_ctrl.closed_loop`, or :func:`~tceas_ctrl.sampled_loop`
        for the digital implementation.
    """
    from ..controllers import controller_block, is_user_controller
    from ..wiring import closed_loop, sampled_loop

    controller = settings.controller if controller is None else controller
    options = settings.loop_options(controller)
    digital = settings.digital_params() if settings.digital else None
    block = (controller_block(controller, digital=digital) if is_user_controller(controller)
             else controller)
    disturbance = settings.disturbance_blocks()
    if digital is None:
        return closed_loop(block, settings.command, disturbance, **options)
    return sampled_loop(block, settings.command, disturbance, digital=digital, **options)


def run_setting(settings, controller=None, dt=1e-3):
    """Build and run the loop of `settings`; never raises for a run that fails.

    Parameters
    ----------
    settings : LabSettings
    controller : str, optional
        ``settings.controller`` if omitted (the second, compared controller
        is run with ``controller=settings.compare``).
    dt : float, optional
        Output grid, s.

    Returns
    -------
    LabRun
        With status 'unstable' and the solver's cause for a simulation that
        diverged, 'failed' and the error for one that could not be made.

    Examples
    --------
    >>> run = run_setting(LabSettings(T=1.0))
    >>> run.status, sorted(run.metrics)
    ('ok', ['a', 'h'])
    """
    import time

    from ..errors import SimulationError
    from ..execution import execute_loop
    from ..outcomes import failed, unstable

    if not isinstance(settings, LabSettings):
        raise TypeError(f"settings = {settings!r} is not allowed: must be a LabSettings")
    controller = settings.controller if controller is None else controller
    start = time.perf_counter()
    try:
        result = execute_loop(build_loop(settings, controller), settings.T, dt)
    except SimulationError as exc:
        outcome = unstable(exc)
        return LabRun(controller, settings, outcome.status, outcome.reason,
                      wall_time=time.perf_counter() - start)
    except (ValueError, TypeError, ArithmeticError) as exc:
        outcome = failed(exc)
        return LabRun(controller, settings, outcome.status, outcome.reason,
                      wall_time=time.perf_counter() - start)
    signals = {name: np.asarray(result.signals[name], dtype=float) for name in SHOWN
               if name in result.signals}
    for name in ("z1h", "z1a"):
        signals[name] = signals[name] * MRAD
    metrics = result.metrics              # mrad already (tceas_ctrl.tracking_metrics)
    extra = dict(result.extra)
    atol = np.atleast_1d(result.solver.get("atol", 0.0))
    # the solver's absolute tolerance on the angles (the first two plant states), rad: the
    # resolution of the errors (0 for the digital runs' fixed step)
    extra["angle_tolerance"] = float(np.max(atol[:2])) if atol.size >= 2 else 0.0
    return LabRun(controller, settings, result.extra["status"], result.extra["cause"],
                  time=result.time, signals=signals, estimates_time=result.states_time,
                  estimates={"thetahat" + k.split("thetahat", 1)[1]: np.asarray(v, dtype=float)
                             for k, v in result.states.items()},
                  metrics=metrics, extra=extra,
                  wall_time=time.perf_counter() - start)
