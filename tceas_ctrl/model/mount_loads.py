r"""Disturbance torques on the two axes from hull motion (d'Alembert).

The axes sit on a hull that heaves, pitches and rolls (:mod:`.vehicle`). In
the hull's frame (x forward, y left, z up; pitch ``theta`` positive nose
down, roll ``phi`` positive left side up) every mass point feels the
specific load ``-(a - g)`` per unit mass, with ``a`` its acceleration from
the hull's motion and ``g`` gravity. For small hull angles and the hull's
angular acceleration ``alpha = (phi'', theta'', 0)`` (straight driving, no
yaw; products of hull rates neglected):

* gravity in hull axes: ``g_h = (g theta, -g phi, -g)``;
* a hull point at ``r`` from the centre of gravity accelerates as
  ``a = (0, 0, z'') + alpha x r``;
* ``e = a - g_h`` is the effective acceleration; at rest ``e = (0, 0, g)``.

The elevating part is the plant's uniform rod (mass ``mh``, length ``Lh``,
pivoted at the trunnion), the trunnion at ``La`` from the azimuth axis in
the barrel's horizontal direction ``u = (cos qa, sin qa, 0)``, at the
height of the turret-ring centre (the mount, ``(x_m, y_m, h_m)`` from the
centre of gravity). The traversing part is taken as balanced about the
azimuth axis. With ``w = (sin qa, -cos qa, 0)`` the trunnion axis (positive
elevation turns about it) and ``v = (-sin qa, cos qa, 0)``:

**Elevation**, ``dh`` (opposes the drive, like ``G``; the plant's ``G``
already holds the static weight ``e = (0, 0, g)``)::

    dh = mh Lh/2 [cos qh (e_z - g) - sin qh (u . e)]  +  (mh Lh^2 / 3) (alpha . w)

with ``e`` at the trunnion. The first term is the unbalance of the
elevating mass under heave, pitch-induced vertical acceleration and hull
tilt (``-sin qh u . e`` holds ``mh g Lh/2 sin(qh) theta`` for a nose-down
tilt with the barrel forward); the second is the rod's inertia about the
trunnion times the hull's angular acceleration about the trunnion axis.

**Azimuth**, ``da``::

    da = mh Rc g (theta sin qa + phi cos qa)  -  (mh Rc h_m + P) (u . alpha)

with ``Rc = La + Lh cos(qh) / 2`` the horizontal distance of the elevating
mass's centre from the azimuth axis and
``P = mh sin(qh) (La Lh / 2 + Lh^2 cos(qh) / 3)`` its product of inertia
``integral of (height x radius) dm``. The first term is the unbalance of the
elevating mass on the tilted azimuth axis; the second the horizontal
inertial load of the elevating mass under the hull's angular acceleration,
from the mount's height and the elevated barrel's own height.

Neglected, with their size at the paper's angles: gyroscopic terms
(products of hull rates and axis rates, below 1 % of the terms kept for hull
rates of 0.1 rad/s), yaw (straight driving), and the cylinder's and azimuth
motor's reactions on the hull.
"""


from typing import NamedTuple

import numpy as np

from .._validation import as_array, instance_or_default
from ..backend import SCALAR
from ..params import PlantParams
from .vehicle import VehicleParams

__all__ = ["mount_torques", "MountLoads", "MountLoadConstants", "mount_load_torques"]


class MountLoadConstants(NamedTuple):
    """Plant and mount numbers folded for :func:`mount_load_torques` (SI units)."""

    g: float
    La: float
    hm: float
    half: float          # mh Lh / 2
    J: float             # mh Lh^2 / 3
    half_Lh: float
    xm: float
    ym: float
    mhg: float
    mhhm: float
    P0: float


def mount_load_torques(qh, qa, z_acc, pitch, pitch_acc, roll, roll_acc, k, xp):
    """Kernel: ``(dh, da)`` in N m, for the constants `k` (MountLoadConstants).

    Floats with ``xp=SCALAR`` (also compiled), arrays with ``xp=ARRAY``.
    """
    g, La, hm = k.g, k.La, k.hm
    sh, ch = xp.sin(qh), xp.cos(qh)
    sa, ca = xp.sin(qa), xp.cos(qa)
    # effective acceleration at the trunnion, e = a - g_h
    e_x = pitch_acc * hm - g * pitch
    e_y = -roll_acc * hm + g * roll
    e_z_extra = z_acc + roll_acc * (k.ym + La * sa) - pitch_acc * (k.xm + La * ca)
    u_e = ca * e_x + sa * e_y
    alpha_w = roll_acc * sa - pitch_acc * ca
    dh = k.half * (ch * e_z_extra - sh * u_e) + k.J * alpha_w
    Rc = La + k.half_Lh * ch
    P = sh * (k.P0 + k.J * ch)
    u_alpha = ca * roll_acc + sa * pitch_acc
    da = k.mhg * Rc * (pitch * sa + roll * ca) - (k.mhhm * Rc + P) * u_alpha
    return dh, da


class MountLoads:
    """The torque formulas bound to plant and vehicle parameters (fast scalar path)."""

    def __init__(self, plant_params=None, vehicle_params=None):
        p = instance_or_default("plant_params", plant_params, PlantParams)
        v = instance_or_default("vehicle_params", vehicle_params, VehicleParams)
        self.plant_params, self.vehicle_params = p, v
        self._g, self._La = p.g, p.La
        self._half = 0.5 * p.mh * p.Lh         # mh Lh / 2
        self._J = p.mh * p.Lh**2 / 3.0
        self._half_Lh = 0.5 * p.Lh
        self._xm, self._ym, self._hm = v.mount
        # folded once: mh g, mh h_m, and P = sin(qh) (P0 + J cos(qh))
        self._mhg, self._mhhm = p.mh * p.g, p.mh * self._hm
        self._P0 = p.mh * p.La * p.Lh / 2.0
        #: the folded numbers, as :func:`mount_load_torques` reads them
        self.constants = MountLoadConstants(
            g=self._g, La=self._La, hm=self._hm, half=self._half, J=self._J,
            half_Lh=self._half_Lh, xm=self._xm, ym=self._ym, mhg=self._mhg, mhhm=self._mhhm,
            P0=self._P0)

    def torques(self, qh, qa, z_acc, pitch, pitch_acc, roll, roll_acc, xp=SCALAR):
        """``(dh, da)`` in N m for the plant's angles and the hull's motion.

        A kernel: floats, or arrays with ``xp=ARRAY``.
        """
        return mount_load_torques(qh, qa, z_acc, pitch, pitch_acc, roll, roll_acc,
                                  self.constants, xp)


def mount_torques(q, hull, *, plant_params=None, vehicle_params=None):
    """Disturbance torques ``[dh, da]`` from hull motion, N m.

    Parameters
    ----------
    q : array_like, shape (2,)
        Plant angles ``[qh, qa]``, rad.
    hull : array_like, shape (5,)
        ``[z'', theta, theta'', phi, phi'']``: heave acceleration (m/s^2),
        pitch (rad, nose down), its acceleration, roll (rad, left up), its
        acceleration.
    plant_params : PlantParams, optional
    vehicle_params : VehicleParams, optional
        Only the mount position is used.

    Returns
    -------
    ndarray, shape (2,)

    Examples
    --------
    A nose-down tilt with the barrel forward adds ``mh g Lh/2 sin(qh) theta``:

    >>> import math
    >>> dh, da = mount_torques([0.1, 0.0], [0, 0.01, 0, 0, 0])
    >>> round(float(dh) / (2100 * 9.8 * 5.15 / 2 * math.sin(0.1) * 0.01), 12)
    1.0
    """
    q = as_array("q", q, (2,))
    hull = as_array("hull", hull, (5,))
    return np.array(MountLoads(plant_params, vehicle_params).torques(q[0], q[1], *hull.tolist()))

