"""Geometry of the electric cylinder that drives the elevation axis (spec section 3).

The cylinder joins a hinge at distance ``Ra`` from the trunnion (on the
elevating part) to a hinge at distance ``Rd`` (on the cradle). The angle at
the trunnion between the two hinge lines is ``b = qh + alpha0``, so the hinge
distance follows the law of cosines::

    s(qh) = sqrt(Ra^2 + Rd^2 - 2 Ra Rd cos b)

The rod extension is ``dR = s - R0``; the ball screw of lead ``Lc`` behind a
gear of ratio ``Nc`` turns the motor by ``theta_c = 2 pi Nc dR / Lc``, and the
kinematic ratio between motor and axis speed is

    r(qh) = d theta_c / d qh = (2 pi Nc / Lc) Ra Rd sin(b) / s

All functions accept a scalar or an array of angles and return the same shape.
"""

import numpy as np

from .._validation import instance_or_default
from ..params import PlantParams

__all__ = [
    "hinge_distance",
    "rod_extension",
    "motor_angle",
    "kinematic_ratio",
    "kinematic_ratio_derivative",
]


def _p(params):
    return instance_or_default("params", params, PlantParams)


def _angle(qh):
    qh = np.asarray(qh, dtype=float)
    if not np.all(np.isfinite(qh)):
        raise ValueError(f"qh = {qh.tolist()!r} is not allowed: must be finite (rad)")
    return qh


def hinge_distance(qh, params=None):
    """Distance ``s`` between the two cylinder hinges, m.

    Parameters
    ----------
    qh : float or array_like
        Elevation angle, rad.
    params : PlantParams, optional
        Plant parameters; the paper's values if omitted.

    Returns
    -------
    float or ndarray
        ``sqrt(Ra^2 + Rd^2 - 2 Ra Rd cos(qh + alpha0))``.

    Examples
    --------
    >>> round(float(hinge_distance(0.0)), 6)
    0.358179
    """
    p = _p(params)
    b = _angle(qh) + p.alpha0
    return np.sqrt(p.Ra**2 + p.Rd**2 - 2.0 * p.Ra * p.Rd * np.cos(b))


def rod_extension(qh, params=None):
    """Rod extension ``dR = s - R0`` of the cylinder, m."""
    p = _p(params)
    return hinge_distance(qh, p) - p.R0


def motor_angle(qh, params=None):
    """Cylinder motor angle ``theta_c = 2 pi Nc dR / Lc``, rad."""
    p = _p(params)
    return 2.0 * np.pi * p.Nc * rod_extension(qh, p) / p.Lc


def kinematic_ratio(qh, params=None):
    """Ratio ``r = d theta_c / d qh = (2 pi Nc / Lc) Ra Rd sin(b) / s``, rad/rad.

    The load torque of the cylinder is ``eta * r * Tc,o`` with ``Tc,o`` the
    motor's output torque.
    """
    p = _p(params)
    b = _angle(qh) + p.alpha0
    return 2.0 * np.pi * p.Nc / p.Lc * p.Ra * p.Rd * np.sin(b) / hinge_distance(qh, p)


def kinematic_ratio_derivative(qh, params=None):
    """Derivative ``r' = dr/dqh``, rad/rad^2.

    ``r' = (2 pi Nc / Lc) Ra Rd (cos b / s - Ra Rd sin^2 b / s^3)``, from
    ``ds/dqh = Ra Rd sin b / s``. It gives the velocity-product term
    ``eta (Jc + Jcd) r r' wh^2`` of the elevation dynamics.
    """
    p = _p(params)
    b = _angle(qh) + p.alpha0
    s = hinge_distance(qh, p)
    k = 2.0 * np.pi * p.Nc / p.Lc * p.Ra * p.Rd
    return k * (np.cos(b) / s - p.Ra * p.Rd * np.sin(b) ** 2 / s**3)
