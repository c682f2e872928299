"""Friction models of the two axes (spec section 5), as pure functions.

The paper's smooth model, per axis::

    Tf(v) = fs1 (tanh(fs2 v) - tanh(fs3 v)) + fc1 tanh(fc2 v) + fb1 v

is linear in the amplitudes ``theta = [fs1h, fc1h, fb1h, fs1a, fc1a, fb1a]``,
``Tf = phi(qdot) theta`` with the regressor
``phi = blockdiag(phi_h, phi_a)`` and
``phi_axis(v) = [tanh(fs2 v) - tanh(fs3 v), tanh(fc2 v), v]``.

Two further models let a user change the plant's friction without touching
the plant (the controller keeps its tanh regressor, so this is a model
mismatch study):

* Coulomb + viscous, ``Tc sign(v) + b v`` with the sign smoothed as
  ``tanh(v / v_reg)`` so that ODE solvers do not have to resolve a
  discontinuity; ``v_reg`` is a stated parameter, not hidden.
* LuGre (Canudas de Wit et al., IEEE TAC 40(3), 1995) with one bristle
  state ``z`` per axis:
  ``z' = v - sigma0 |v| z / g(v)``, ``g(v) = Tc + (Ts - Tc) exp(-(v/vs)^2)``,
  ``T = sigma0 z + sigma1 z' + sigma2 v``.
"""

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .._validation import as_array, as_real, check_range, instance_or_default
from ..params import AxisFriction, FrictionParams, _Params
from ..backend import SCALAR

__all__ = [
    "axis_friction_torque",
    "friction_torque",
    "friction_regressor",
    "CoulombViscousAxis",
    "CoulombViscousConstants",
    "coulomb_viscous_torque",
    "LuGreConstants",
    "LuGreAxis",
    "lugre_bristle_rate",
    "lugre_torque",
    "tanh_torque",
    "tanh_regressor",
    "TanhAxisConstants",
    "lugre_rate",
    "lugre_output",
]


# --- kernels ------------------------------------------------------------------
# No checks; floats with the default ``xp=SCALAR``, arrays with ``xp=ARRAY``. `f` is an
# AxisFriction or the same fields as a TanhAxisConstants (what compiled code reads).

class TanhAxisConstants(NamedTuple):
    """The fields of an :class:`AxisFriction` as a named tuple, for compiled kernels."""

    fs1: float
    fs2: float
    fs3: float
    fc1: float
    fc2: float
    fb1: float

    @classmethod
    def of(cls, axis):
        """The fields of the :class:`AxisFriction` `axis`."""
        return cls(*(getattr(axis, name) for name in cls._fields))


def tanh_torque(v, f, xp=SCALAR):
    """Kernel: tanh friction of one axis (:class:`AxisFriction` `f`) at speed `v`."""
    return (f.fs1 * (xp.tanh(f.fs2 * v) - xp.tanh(f.fs3 * v))
            + f.fc1 * xp.tanh(f.fc2 * v) + f.fb1 * v)


def tanh_regressor(v, f, xp=SCALAR):
    """Kernel: the three regressor entries of one axis at speed `v`."""
    return xp.tanh(f.fs2 * v) - xp.tanh(f.fs3 * v), xp.tanh(f.fc2 * v), v


# --- public functions ---------------------------------------------------------

def _friction(params):
    return instance_or_default("params", params, FrictionParams)


def axis_friction_torque(v, axis):
    """tanh friction torque of one axis, vectorised over speeds.

    Parameters
    ----------
    v : float or array_like
        Angular speed, rad/s.
    axis : AxisFriction
        Friction parameters of that axis.

    Returns
    -------
    float or ndarray
        Friction torque, N m, same shape as `v`.

    Examples
    --------
    >>> from tceas_ctrl.params import AxisFriction
    >>> round(float(axis_friction_torque(1.0, AxisFriction())), 3)
    57.591
    """
    if not isinstance(axis, AxisFriction):
        raise TypeError(f"axis = {axis!r} is not allowed: must be an AxisFriction")
    v = np.asarray(v, dtype=float)
    if not np.all(np.isfinite(v)):
        raise ValueError("v contains non-finite speeds: every entry must be finite (rad/s)")
    return (axis.fs1 * (np.tanh(axis.fs2 * v) - np.tanh(axis.fs3 * v))
            + axis.fc1 * np.tanh(axis.fc2 * v) + axis.fb1 * v)


def friction_torque(qdot, params=None):
    """Friction torques ``[Tfh, Tfa]`` at speeds `qdot`, N m.

    Parameters
    ----------
    qdot : array_like, shape (2,)
        ``[wh, wa]``, rad/s.
    params : FrictionParams, optional
        The paper's true plant values if omitted.

    Returns
    -------
    ndarray, shape (2,)
    """
    qdot = as_array("qdot", qdot, (2,))
    p = _friction(params)
    return np.array([tanh_torque(qdot[0], p.h), tanh_torque(qdot[1], p.a)])


def friction_regressor(qdot, params=None):
    """Regressor ``phi(qdot)`` with ``friction_torque = phi @ theta``.

    Only the shape rates ``fs2, fs3, fc2`` of `params` enter.

    Parameters
    ----------
    qdot : array_like, shape (2,)
        ``[wh, wa]``, rad/s.
    params : FrictionParams, optional

    Returns
    -------
    ndarray, shape (2, 6)
        ``blockdiag(phi_h, phi_a)``; columns in the order of
        :data:`tceas_ctrl.params.THETA_NAMES`.

    Examples
    --------
    >>> import numpy as np
    >>> from tceas_ctrl.params import FrictionParams
    >>> p = FrictionParams()
    >>> w = [0.2, -0.1]
    >>> bool(np.allclose(friction_regressor(w, p) @ p.theta, friction_torque(w, p)))
    True
    """
    qdot = as_array("qdot", qdot, (2,))
    p = _friction(params)
    phi = np.zeros((2, 6))
    phi[0, :3] = tanh_regressor(qdot[0], p.h)
    phi[1, 3:] = tanh_regressor(qdot[1], p.a)
    return phi


# --- alternative plant friction models ----------------------------------------------

@dataclass(frozen=True)
class CoulombViscousAxis(_Params):
    """Coulomb plus viscous friction of one axis, ``Tc tanh(v / v_reg) + b v``.

    Attributes
    ----------
    Tc : float
        Coulomb level, N m.
    b : float
        Viscous coefficient, N m s/rad.
    v_reg : float
        Speed below which the sign is smoothed, rad/s. 1e-3 by default: a
        hundred times narrower than the paper's Stribeck hump.
    """

    Tc: float = 23.0
    b: float = 12.0
    v_reg: float = 1e-3

    def __post_init__(self):
        object.__setattr__(self, "Tc", check_range("CoulombViscousAxis.Tc", self.Tc, 0.0))
        object.__setattr__(self, "b", check_range("CoulombViscousAxis.b", self.b, 0.0))
        object.__setattr__(self, "v_reg", check_range("CoulombViscousAxis.v_reg", self.v_reg,
                                                      0.0, low_open=True, unit="rad/s"))

    def torque(self, v, xp=SCALAR):
        """Friction torque at speed `v`, N m (a kernel: floats, or arrays with ``xp=ARRAY``)."""
        return coulomb_viscous_torque(v, self, xp)


class CoulombViscousConstants(NamedTuple):
    """The fields of a :class:`CoulombViscousAxis` as a named tuple, for compiled kernels."""

    Tc: float
    b: float
    v_reg: float

    @classmethod
    def of(cls, axis):
        """The fields of the :class:`CoulombViscousAxis` `axis`."""
        return cls(*(getattr(axis, name) for name in cls._fields))


def coulomb_viscous_torque(v, k, xp=SCALAR):
    """Kernel: ``Tc tanh(v / v_reg) + b v`` for `k` a CoulombViscousAxis or its constants."""
    return k.Tc * xp.tanh(v / k.v_reg) + k.b * v


@dataclass(frozen=True)
class LuGreAxis(_Params):
    """LuGre friction of one axis (one bristle state).

    The defaults are assumptions of this project (the paper has no LuGre
    model): ``Tc``, ``sigma2`` are the paper's Coulomb amplitude and viscous
    coefficient of the elevation axis, ``Ts`` adds the peak of its Stribeck
    hump, ``vs`` is the speed where the paper's hump has decayed by about
    half, and ``sigma0``, ``sigma1`` are typical bristle values for a
    geared drive scaled to the axis inertia.

    Attributes
    ----------
    sigma0 : float
        Bristle stiffness, N m/rad.
    sigma1 : float
        Bristle damping, N m s/rad.
    sigma2 : float
        Viscous coefficient, N m s/rad.
    Tc : float
        Coulomb level, N m.
    Ts : float
        Static (breakaway) level, N m, ``Ts >= Tc``.
    vs : float
        Stribeck speed, rad/s.
    """

    sigma0: float = 1.0e5
    sigma1: float = 300.0
    sigma2: float = 12.0
    Tc: float = 23.0
    Ts: float = 65.0
    vs: float = 1.0

    def __post_init__(self):
        for name, low_open in (("sigma0", True), ("sigma1", False), ("sigma2", False),
                               ("Tc", True), ("Ts", True), ("vs", True)):
            object.__setattr__(self, name, check_range(f"LuGreAxis.{name}",
                                                       getattr(self, name), 0.0,
                                                       low_open=low_open))
        if self.Ts < self.Tc:
            raise ValueError(f"LuGreAxis.Ts = {self.Ts!r} is not allowed: must be >= Tc = "
                             f"{self.Tc!r}")


class LuGreConstants(NamedTuple):
    """The fields of a :class:`LuGreAxis` as a named tuple, for compiled kernels."""

    sigma0: float
    sigma1: float
    sigma2: float
    Tc: float
    Ts: float
    vs: float

    @classmethod
    def of(cls, axis):
        """The fields of the :class:`LuGreAxis` `axis`."""
        return cls(*(getattr(axis, name) for name in cls._fields))


def lugre_rate(z, v, axis, xp=SCALAR):
    """Kernel: LuGre bristle rate (no checks; see :func:`lugre_bristle_rate`)."""
    g = axis.Tc + (axis.Ts - axis.Tc) * xp.exp(-(v / axis.vs) ** 2)
    return v - axis.sigma0 * xp.abs(v) * z / g


def lugre_output(z, v, axis, xp=SCALAR):
    """Kernel: LuGre friction torque (no checks; see :func:`lugre_torque`)."""
    return axis.sigma0 * z + axis.sigma1 * lugre_rate(z, v, axis, xp) + axis.sigma2 * v


def lugre_bristle_rate(z, v, axis):
    """Bristle rate ``z' = v - sigma0 |v| z / g(v)`` of the LuGre model, rad/s.

    Parameters
    ----------
    z : float
        Bristle deflection, rad.
    v : float
        Speed, rad/s.
    axis : LuGreAxis
    """
    return lugre_rate(as_real("z", z), as_real("v", v), _lugre(axis))


def lugre_torque(z, v, axis):
    """LuGre friction torque ``sigma0 z + sigma1 z' + sigma2 v``, N m (arguments as above)."""
    return lugre_output(as_real("z", z), as_real("v", v), _lugre(axis))


def _lugre(axis):
    if not isinstance(axis, LuGreAxis):
        raise TypeError(f"axis = {axis!r} is not allowed: must be a LuGreAxis")
    return axis
