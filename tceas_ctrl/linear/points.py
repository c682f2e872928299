"""Operating points: static equilibria and frozen-time points of the loop.

* :func:`static_equilibrium`: the voltages that hold the plant at rest at
  ``(qh, qa)``, by :func:`control.find_operating_point` on the plant with
  its friction; its result is checked (it can fail without a warning).
* :func:`frozen_point`: a point of the closed loop at any angles and
  speeds, with zero tracking error: the loop tracks a ramp through that
  point (``x1d = q + qdot (t - t0)``), so speeds need not be zero.
* :func:`points_from_response`: frozen-time points along a simulated
  trajectory.

A point holds the closed loop, the time and its state; the linearization
(:mod:`.linearize`) takes every block's inputs from the loop's own signals
at that time and state.
"""

from dataclasses import dataclass

import control as ct
import numpy as np

from .._validation import as_real, instance_or_default
from ..blocks import disturbance_block, plant_block, tanh_friction_block
from ..model.mechanics import accelerations, matrices, plant_constants
from ..params import FrictionParams, PlantParams
from ..signals.reference import CallableReference
from ..simulation import initial_state
from ..wiring import closed_loop

__all__ = ["LoopPoint", "OperatingPointError", "static_equilibrium", "frozen_point",
           "points_from_response"]


class OperatingPointError(RuntimeError):
    """An operating point could not be found or is not an equilibrium."""


@dataclass
class LoopPoint:
    """A point of a closed loop: the loop, a time and a state.

    Attributes
    ----------
    loop : control.InterconnectedSystem
    t : float
    x : ndarray
        Closed-loop state.
    label : str
    """

    loop: object
    t: float
    x: np.ndarray
    label: str = ""

    @property
    def plant_state(self):
        """``(qh, qa, wh, wa)`` at the point."""
        return tuple(float(v) for v in self.x[:4])


def static_equilibrium(qh, qa=0.0, plant_params=None, friction_params=None):
    """Inputs that hold the plant at rest at ``(qh, qa)``.

    Parameters
    ----------
    qh, qa : float
        Angles, rad.
    plant_params : PlantParams, optional
    friction_params : FrictionParams, optional

    Returns
    -------
    control.OperatingPoint
        ``states`` ``[qh, qa, 0, 0]`` and ``inputs`` ``[uh, ua]`` (V) of the
        plant with its friction and no disturbance.

    Raises
    ------
    ValueError
        If `qh` is outside the cylinder's range (see
        :func:`tceas_ctrl.model.matrices`).
    OperatingPointError
        If :func:`control.find_operating_point` reports failure or its point
        leaves a residual acceleration above 1e-9 rad/s^2.

    Examples
    --------
    >>> op = static_equilibrium(0.0)
    >>> round(float(op.inputs[0]), 3)      # G1 / K11: holds the weight
    42.678
    """
    qh, qa = as_real("qh", qh), as_real("qa", qa)
    plant_params = instance_or_default("plant_params", plant_params, PlantParams)
    matrices([qh, qa], [0.0, 0.0], plant_params)       # raises outside the cylinder's range
    friction_params = instance_or_default("friction_params", friction_params, FrictionParams)
    system = ct.interconnect(
        [plant_block(plant_params), tanh_friction_block(friction_params), disturbance_block()],
        inputs=["uh", "ua"], outputs=["qh", "qa"], name="plant_at_rest")
    x0 = [qh, qa, 0.0, 0.0]
    # square problem: 6 unknowns (4 states, 2 inputs), 6 equations (the angles given
    # as outputs, all four state derivatives zero)
    op = ct.find_operating_point(system, x0, [0.0, 0.0], outputs=[qh, qa],
                                 return_result=True)
    success = bool(op.result.success) and op.inputs is not None
    residual = float("inf") if op.inputs is None else max(abs(a) for a in accelerations(
        qh, 0.0, 0.0, float(op.inputs[0]), float(op.inputs[1]), 0.0, 0.0,
        plant_constants(plant_params)))
    if not success or not residual < 1e-9:
        raise OperatingPointError(
            f"no static equilibrium found at qh = {float(qh)!r}, qa = {float(qa)!r} rad "
            f"(find_operating_point success = {success}, residual acceleration "
            f"{residual:.3g} rad/s^2; {getattr(op.result, 'message', '')})")
    return op


def _ramp(qh, qa, wh, wa):
    """``(q, w, reference)``: the checked angles and speeds, and the ramp ``x1d = q + w t``."""
    q = (as_real("qh", qh), as_real("qa", qa))
    w = (as_real("wh", wh), as_real("wa", wa))
    return q, w, CallableReference(lambda t: ((q[0] + w[0] * t, q[1] + w[1] * t), w, (0.0, 0.0)))


def frozen_point(controller="ARSTC", qh=0.1, qa=0.6, wh=0.0, wa=0.0, label=None,
                 **loop_kwargs):
    """A closed-loop point at given angles and speeds, with zero tracking error.

    The loop tracks the ramp ``x1d(t) = q + qdot t`` (``x1d'' = 0``) and sits
    on it at ``t = 0``.

    Parameters
    ----------
    controller : {'ARSTC', 'ARSC', 'ARC'}, Variant or block
        One of the paper's controllers, or a block of yours (as for
        :func:`tceas_ctrl.closed_loop`); the loop is linearized as built.
    qh, qa : float
        Angles, rad.
    wh, wa : float
        Speeds, rad/s.
    label : str, optional
    **loop_kwargs
        Passed to :func:`tceas_ctrl.closed_loop` (gains, parameters, ...).

    Returns
    -------
    LoopPoint
    """
    q, w, ramp = _ramp(qh, qa, wh, wa)
    loop = closed_loop(controller, ramp, **loop_kwargs)
    which = controller if isinstance(controller, str) else getattr(controller, "name",
                                                                    loop.name)
    label = label or f"{which} qh={q[0]:g} qa={q[1]:g} wh={w[0]:g} wa={w[1]:g}"
    return LoopPoint(loop, 0.0, initial_state(loop), label)


def points_from_response(loop, resp, times):
    """Frozen-time points of `loop` along a simulated response at `times` (s)."""
    times = np.atleast_1d(np.asarray(times, dtype=float))
    if resp.states is None:
        raise ValueError("the response has no states: simulate with return_states (simulate "
                         "does)")
    points = []
    for t in times:
        if not resp.time[0] <= t <= resp.time[-1]:
            raise ValueError(f"time {t!r} s is outside the response [{resp.time[0]:g}, "
                             f"{resp.time[-1]:g}] s")
        k = int(np.argmin(np.abs(resp.time - t)))
        points.append(LoopPoint(loop, float(resp.time[k]), np.array(resp.states[:, k]),
                                f"{loop.name} at t={resp.time[k]:g} s"))
    return points
