"""A linear model of the carrying vehicle: road heights in, hull motion out.

A heavy 8x8 wheeled vehicle drives straight at constant speed. Its hull is a
rigid sprung mass with three degrees of freedom, heave ``z`` (up), pitch
``theta`` (about the left-pointing y axis, positive **nose down**) and roll
``phi`` (about the forward x axis, positive **left side up**); each of the
eight wheels is an unsprung mass on a tyre spring, under a suspension spring
and damper. Axes: x forward, y left, z up, origin at the hull's centre of
gravity. All displacements are from the static equilibrium, so gravity does
not appear.

Wheel station ``j`` at ``(x_j, y_j)``: the hull point above it moves by
``z - x_j theta + y_j phi``; with the wheel at ``zu_j`` and the road at
``r_j`` the suspension pushes the hull up with
``F_j = -ks (z - x_j theta + y_j phi - zu_j) - cs (d/dt of the same)``::

    ms z''       = sum F_j
    Iy theta''   = -sum x_j F_j
    Ix phi''     = sum y_j F_j
    mu zu_j''    = -F_j - kt (zu_j - r_j)

(The tyre's damping is neglected, so the road enters through its height
only.) 22 states: ``z, theta, phi, zu_1L ... zu_4R`` and their rates.

Parameter sources (:class:`VehicleParams`): the total mass of about 31 t,
the pitch inertia of about 1.8e5 kg m^2 and the axles at +-0.95 m and
+-2.5 m come from the project's issue text, as a reasonable heavy 8x8. All
other values are assumptions of this project, stated with their reasoning
in the docstring; the paper gives no vehicle data.
"""

import math
from dataclasses import dataclass

import numpy as np

from .._validation import as_vector, check_range
from ..params import _Params

__all__ = ["VehicleParams", "WHEEL_STATIONS", "ROAD_SIGNALS", "HULL_SIGNALS",
           "VEHICLE_STATES", "vehicle_matrices", "wheel_positions"]

#: Wheel stations, front axle first, left then right.
WHEEL_STATIONS = tuple(f"{axle}{side}" for axle in range(1, 5) for side in "LR")
#: Road heights under the wheels (m), inputs of the vehicle.
ROAD_SIGNALS = tuple(f"road_{w}" for w in WHEEL_STATIONS)
#: Hull motion at its centre of gravity, outputs of the vehicle.
HULL_SIGNALS = ("hull_z", "hull_pitch", "hull_roll", "hull_z_acc", "hull_pitch_acc",
                "hull_roll_acc")
#: States of the vehicle model.
VEHICLE_STATES = (("z", "theta", "phi") + tuple(f"zu_{w}" for w in WHEEL_STATIONS)
                  + ("z_rate", "theta_rate", "phi_rate")
                  + tuple(f"zu_{w}_rate" for w in WHEEL_STATIONS))


@dataclass(frozen=True)
class VehicleParams(_Params):
    """Parameters of the vehicle model; SI units.

    Attributes
    ----------
    speed : float
        Forward speed, m/s. Default 30 km/h (the paper's).
    sprung_mass : float
        Hull mass, kg. Default 27 800, assumed: a heavy 8x8 of 31 t in all,
        less eight unsprung masses (neither the paper nor the spec gives it).
    pitch_inertia : float
        About the hull's y axis, kg m^2. Default 1.8e5, assumed.
    roll_inertia : float
        About the hull's x axis, kg m^2. Default 3.1e4, assumed: a uniform
        box of the sprung mass, 2.9 m wide and 2.2 m high.
    axle_positions : tuple of 4 float
        Longitudinal axle positions from the centre of gravity, front first,
        m. Default (2.5, 0.95, -0.95, -2.5), assumed.
    half_track : float
        Lateral wheel position, m. Default 1.25, assumed (a 2.5 m track).
    unsprung_mass : float
        Per wheel, kg. Default 400, assumed (wheel, hub, half shaft).
    suspension_stiffness : float
        Per wheel, N/m. Default 2.3e5, assumed: a static deflection of
        0.15 m under an eighth of the hull's weight.
    suspension_damping : float
        Per wheel, N s/m. Default 1.7e4, assumed: a damping ratio of about
        0.3 on the heave mode.
    tire_stiffness : float
        Per wheel, N/m. Default 1.0e6, assumed (large off-road tyre); with
        the values above the heave mode is at 1.2 Hz, pitch at 0.9 Hz and
        wheel hop near 9 Hz.
    mount : tuple of 3 float
        Centre of the turret ring (on the azimuth axis, at trunnion height)
        from the centre of gravity, ``(x, y, h)`` in m. Default
        (0.0, 0.0, 1.2), assumed: turret over the centre of gravity, 1.2 m
        above it.
    """

    speed: float = 30.0 / 3.6
    sprung_mass: float = 27800.0
    pitch_inertia: float = 1.8e5
    roll_inertia: float = 3.1e4
    axle_positions: tuple = (2.5, 0.95, -0.95, -2.5)
    half_track: float = 1.25
    unsprung_mass: float = 400.0
    suspension_stiffness: float = 2.3e5
    suspension_damping: float = 1.7e4
    tire_stiffness: float = 1.0e6
    mount: tuple = (0.0, 0.0, 1.2)

    def __post_init__(self):
        for name in ("speed", "sprung_mass", "pitch_inertia", "roll_inertia", "half_track",
                     "unsprung_mass", "suspension_stiffness", "tire_stiffness"):
            object.__setattr__(self, name, check_range(f"VehicleParams.{name}",
                                                       getattr(self, name), 0.0,
                                                       low_open=True))
        object.__setattr__(self, "suspension_damping", check_range(
            "VehicleParams.suspension_damping", self.suspension_damping, 0.0))
        axles = as_vector("VehicleParams.axle_positions", self.axle_positions, 4)
        if any(b >= a for a, b in zip(axles, axles[1:])):
            raise ValueError(f"VehicleParams.axle_positions = {axles!r} is not allowed: must "
                             "be strictly decreasing (front axle first)")
        object.__setattr__(self, "axle_positions", axles)
        object.__setattr__(self, "mount", as_vector("VehicleParams.mount", self.mount, 3))

    @property
    def wheelbase(self):
        """Front to rear axle, m."""
        return self.axle_positions[0] - self.axle_positions[-1]


def wheel_positions(vehicle_params):
    """``(x_j, y_j)`` of the eight wheel stations, in :data:`WHEEL_STATIONS` order, m."""
    return np.array([(x, side * vehicle_params.half_track)
                     for x in vehicle_params.axle_positions for side in (1.0, -1.0)])


def vehicle_matrices(vehicle_params=None):
    """State-space matrices ``(A, B, C, D)`` of the vehicle model.

    Parameters
    ----------
    vehicle_params : VehicleParams, optional

    Returns
    -------
    A : ndarray, shape (22, 22)
    B : ndarray, shape (22, 8)
        Inputs :data:`ROAD_SIGNALS` (m).
    C : ndarray, shape (6, 22)
        Outputs :data:`HULL_SIGNALS`: heave (m), pitch and roll (rad), and
        their accelerations (m/s^2, rad/s^2).
    D : ndarray, shape (6, 8)
        Zero: the road reaches the hull only through the wheels.

    Examples
    --------
    >>> A, B, C, D = vehicle_matrices()
    >>> bool(np.all(np.linalg.eigvals(A).real < 0))
    True
    """
    p = vehicle_params if vehicle_params is not None else VehicleParams()
    if not isinstance(p, VehicleParams):
        raise TypeError(f"vehicle_params = {p!r} is not allowed: must be a VehicleParams or "
                        "None")
    pos = wheel_positions(p)
    # Hull point above each wheel: T @ [z, theta, phi]
    T = np.column_stack([np.ones(8), -pos[:, 0], pos[:, 1]])
    ks, cs, kt = p.suspension_stiffness, p.suspension_damping, p.tire_stiffness
    M_body = np.diag([p.sprung_mass, p.pitch_inertia, p.roll_inertia])
    mu = p.unsprung_mass
    # Stiffness and damping matrices on q = [z, theta, phi, zu_1..zu_8]
    K = np.zeros((11, 11))
    K[:3, :3] = ks * T.T @ T
    K[:3, 3:] = -ks * T.T
    K[3:, :3] = -ks * T
    K[3:, 3:] = (ks + kt) * np.eye(8)
    Cd = np.zeros((11, 11))
    Cd[:3, :3] = cs * T.T @ T
    Cd[:3, 3:] = -cs * T.T
    Cd[3:, :3] = -cs * T
    Cd[3:, 3:] = cs * np.eye(8)
    Minv = np.diag(np.r_[1.0 / np.diag(M_body), np.full(8, 1.0 / mu)])
    A = np.zeros((22, 22))
    A[:11, 11:] = np.eye(11)
    A[11:, :11] = -Minv @ K
    A[11:, 11:] = -Minv @ Cd
    B = np.zeros((22, 8))
    B[14:, :] = kt / mu * np.eye(8)
    C = np.zeros((6, 22))
    C[0, 0] = C[1, 1] = C[2, 2] = 1.0
    C[3:, :] = A[11:14, :]
    D = np.zeros((6, 8))
    return A, B, C, D


def _modal_frequencies(vehicle_params=None):
    """Undamped natural frequencies of the vehicle model, Hz (quoted in the docs, tested)."""
    A = vehicle_matrices(vehicle_params)[0]
    K = -A[11:, :11]
    return np.sort(np.sqrt(np.abs(np.linalg.eigvals(K)))) / (2 * math.pi)
