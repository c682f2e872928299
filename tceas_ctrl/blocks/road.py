"""Road disturbance blocks: road profile, vehicle, and the loads it puts on the axes.

::

    +------+  road_1L ... road_4R  +---------+  hull_*  +-------------+  dh da fc fs
    | road |---------------------->| vehicle |--------->| mount_loads |------------->
    +------+                       +---------+          +-------------+
                                                          ^  qh qa (from the plant)

* :func:`road_block`: the ISO 8608 profile under each of the eight wheels
  (:class:`~tceas_ctrl.signals.road.RoadProfile`), the wheel at ``x_j``
  reading the road at ``speed * t + x_j``: rear axles see what the front
  axle saw ``(x_front - x_j) / speed`` earlier.
* :func:`vehicle_block`: the linear heave-pitch-roll model of
  :mod:`tceas_ctrl.model.vehicle` (a :class:`control.StateSpace`, which is a
  ``NonlinearIOSystem``); it starts on its periodic steady state, computed
  from the road's harmonics, so a run has no start-up transient.
* :func:`mount_load_block`: the torques of :mod:`tceas_ctrl.model.mount_loads`;
  it takes the plant's angles ``qh, qa``.

:func:`road_disturbance` builds the three consistently; pass the list to
:func:`tceas_ctrl.closed_loop` as ``disturbance``.
"""

import control as ct
import numpy as np

from .._validation import instance_or_default
from ..model.mount_loads import MountLoads
from ..model.vehicle import (HULL_SIGNALS, ROAD_SIGNALS, VEHICLE_STATES, VehicleParams,
                             vehicle_matrices, wheel_positions)
from ..params import PlantParams
from ..signals.road import RoadProfile
from .disturbance import _signal
from ._base import DISTURBANCE_TORQUES, make_block

__all__ = ["road_block", "vehicle_block", "mount_load_block", "road_disturbance"]

_HULL_INPUTS = ("hull_z_acc", "hull_pitch", "hull_pitch_acc", "hull_roll", "hull_roll_acc")


def road_block(profile=None, vehicle=None, name="road"):
    """Road heights under the eight wheels as a block with no inputs.

    Parameters
    ----------
    profile : RoadProfile, optional
        Default: class E, seed 0.
    vehicle : VehicleParams, optional
        Speed and wheel positions.
    name : str, optional

    Returns
    -------
    control.NonlinearIOSystem
        Outputs ``road_1L, road_1R, ..., road_4R`` (m). Keeps
        ``tceas_profile``, ``tceas_vehicle`` and ``tceas_harmonics(t)``
        (the complex amplitudes per wheel, used for the vehicle's steady
        state).
    """
    profile = profile if profile is not None else RoadProfile()
    if not isinstance(profile, RoadProfile):
        raise TypeError(f"profile = {profile!r} is not allowed: must be a RoadProfile")
    vehicle = instance_or_default("vehicle", vehicle, VehicleParams)
    pos = wheel_positions(vehicle)
    amps, k, _ = profile.harmonics(0)
    side = np.array([0 if y > 0 else 1 for y in pos[:, 1]])
    # phase offset of each harmonic at each wheel: k_i x_j + phi_{side(j), i}
    offsets = np.outer(pos[:, 0], k) + profile.phases[side]
    omega = k * vehicle.speed

    phasors = amps * np.exp(1j * offsets)       # (8, n): the time-independent part
    last = [None, None]          # (t, heights): python-control asks up to 3 times per t

    def output(t, x, u, _params):
        if t != last[0]:
            last[1] = (phasors @ np.exp(1j * omega * t)).real
            last[0] = t
        return last[1]

    def harmonics(t0):
        """Complex amplitudes ``U[j, i]`` with road_j(t) = Re sum_i U[j, i] e^{i w_i (t - t0)}."""
        return amps * np.exp(1j * (omega * t0 + offsets)), omega

    block = make_block(None, output, (), ROAD_SIGNALS, (), name, "road")
    block.tceas_profile, block.tceas_vehicle, block.tceas_harmonics = profile, vehicle, harmonics
    return block


def vehicle_block(vehicle=None, name="vehicle"):
    """The vehicle model as a linear block: road heights in, hull motion out.

    Parameters
    ----------
    vehicle : VehicleParams, optional
    name : str, optional

    Returns
    -------
    control.StateSpace
        Inputs :data:`~tceas_ctrl.model.vehicle.ROAD_SIGNALS`, outputs
        ``hull_z, hull_pitch, hull_roll, hull_z_acc, hull_pitch_acc,
        hull_roll_acc``, 22 states.
    """
    vehicle = instance_or_default("vehicle", vehicle, VehicleParams)
    A, B, C, D = vehicle_matrices(vehicle)
    block = ct.ss(A, B, C, D, inputs=list(ROAD_SIGNALS), outputs=list(HULL_SIGNALS),
                  states=list(VEHICLE_STATES), name=name)

    def initial(t0, context):
        road = context.get("road")
        if road is None:
            return [0.0] * A.shape[0]
        U, omega = road.tceas_harmonics(t0)             # (8, n), (n,)
        x0 = np.zeros(A.shape[0])
        eye = np.eye(A.shape[0])
        for i, w in enumerate(omega):
            x0 += np.real(np.linalg.solve(1j * w * eye - A, B @ U[:, i]))
        return x0.tolist()

    block.tceas_role = "vehicle"
    block.tceas_initial_state = initial
    block.tceas_params = vehicle
    return block


def mount_load_block(plant=None, vehicle=None, fc=0.0, fs=0.0, name="mount_loads"):
    """Disturbance torques on the axes from the hull's motion.

    Parameters
    ----------
    plant : PlantParams, optional
        The true plant (masses and lengths of the elevating part).
    vehicle : VehicleParams, optional
        Mount position.
    fc, fs : float or callable, optional
        Actuator modelling errors passed through (N m), constants or
        ``t -> float``; zero by default.
    name : str, optional

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``qh, qa, hull_z_acc, hull_pitch, hull_pitch_acc, hull_roll,
        hull_roll_acc``; outputs ``dh, da, fc, fs``.
    """
    loads = MountLoads(instance_or_default("plant", plant, PlantParams),
                       instance_or_default("vehicle", vehicle, VehicleParams))
    torques = loads.torques
    f_fc, f_fs = _signal("fc", fc), _signal("fs", fs)

    def output(t, x, u, _params):
        qh, qa, z_acc, pitch, pitch_acc, roll, roll_acc = u.tolist()
        dh, da = torques(qh, qa, z_acc, pitch, pitch_acc, roll, roll_acc)
        return (dh, da, f_fc(t), f_fs(t))

    block = make_block(None, output, ("qh", "qa") + _HULL_INPUTS, DISTURBANCE_TORQUES, (),
                       name, "disturbance")
    block.tceas_loads = loads
    return block


def road_disturbance(road_class="E", seed=0, vehicle=None, plant_params=None, n_bins=200,
                     coherence=0.5, scale=1.0, fc=0.0, fs=0.0):
    """The three road blocks, consistent with one another.

    Parameters
    ----------
    road_class : {'A', ..., 'H'}, optional
        ISO 8608 class; default 'E' (the paper's).
    seed : int, optional
        Seed of the road profile.
    vehicle : VehicleParams, optional
        Default: the documented heavy 8x8 at 30 km/h.
    plant_params : PlantParams, optional
        The true plant (must match the loop's).
    n_bins, coherence, scale : optional
        See :class:`~tceas_ctrl.signals.road.RoadProfile`.
    fc, fs : float or callable, optional
        Actuator modelling errors.

    Returns
    -------
    list of control.NonlinearIOSystem
        ``[road, vehicle, mount_loads]``, for
        ``closed_loop(..., disturbance=road_disturbance())``.

    Examples
    --------
    >>> import tceas_ctrl as tc
    >>> loop = tc.closed_loop("ARSTC", "positioning", tc.blocks.road_disturbance(seed=3))
    >>> loop.nstates
    32
    """
    vehicle = instance_or_default("vehicle", vehicle, VehicleParams)
    profile = RoadProfile(road_class, seed=seed, n_bins=n_bins, coherence=coherence,
                          scale=scale)
    return [road_block(profile, vehicle), vehicle_block(vehicle),
            mount_load_block(plant_params, vehicle, fc=fc, fs=fs)]
