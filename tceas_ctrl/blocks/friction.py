"""Friction blocks: the paper's tanh model and two drop-in alternatives.

Each takes the speeds ``wh, wa`` and gives the torques ``Tfh, Tfa`` that the
plant subtracts, so any of them can be wired to the plant unchanged. The
controller keeps its tanh regressor whichever one drives the plant.
"""

from .._validation import instance_or_default
from ..backend import ARRAY, SCALAR
from ..model.friction import (CoulombViscousAxis, CoulombViscousConstants, LuGreAxis,
                              LuGreConstants, TanhAxisConstants, coulomb_viscous_torque,
                              lugre_output, lugre_rate, tanh_torque)
from ..params import FrictionParams
from ._base import FRICTION_TORQUES, JitForm, Kernel, make_block

__all__ = ["tanh_friction_block", "coulomb_viscous_friction_block", "lugre_friction_block",
           "tanh_friction_torques", "coulomb_viscous_torques", "lugre_friction_rates",
           "lugre_friction_torques"]


def tanh_friction_torques(t, x, u, k, xp):
    """Kernel of the tanh friction block: ``(Tfh, Tfa)``; `k` holds both axes' constants."""
    wh, wa = u
    return (tanh_torque(wh, k[0], xp), tanh_torque(wa, k[1], xp))

_SPEEDS = ("wh", "wa")


def tanh_friction_block(friction_params=None, name="friction"):
    """The paper's smooth tanh friction (spec section 5) as a static block.

    Parameters
    ----------
    friction_params : FrictionParams, optional
        True plant friction; the paper's values if omitted.
    name : str, optional
        Block name (default ``'friction'``).

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``wh, wa`` (rad/s), outputs ``Tfh, Tfa`` (N m).

    Examples
    --------
    >>> blk = tanh_friction_block()
    >>> [round(float(v), 3) for v in blk.output(0.0, [], [1.0, 0.0])]
    [57.591, 0.0]
    """
    p = instance_or_default("friction_params", friction_params, FrictionParams)
    k = (TanhAxisConstants.of(p.h), TanhAxisConstants.of(p.a))

    def output(t, x, u):
        return tanh_friction_torques(t, x, u, k, SCALAR)

    def output_many(t, x, u):
        return tanh_friction_torques(t, x, u, k, ARRAY)

    return make_block(Kernel(output=output, output_many=output_many,
                             jit=JitForm(output=tanh_friction_torques, constants=k)),
                      _SPEEDS, FRICTION_TORQUES, (), name, "friction", feedthrough=True,
                      params=p)


def coulomb_viscous_torques(t, x, u, k, xp):
    """Kernel of the Coulomb-viscous friction block: ``(Tfh, Tfa)`` (CoulombViscousConstants)."""
    return (coulomb_viscous_torque(u[0], k[0], xp), coulomb_viscous_torque(u[1], k[1], xp))


def lugre_friction_rates(t, x, u, k, xp):
    """Kernel of the LuGre block's bristle rates ``(zh', za')`` (LuGreConstants per axis)."""
    return (lugre_rate(x[0], u[0], k[0], xp), lugre_rate(x[1], u[1], k[1], xp))


def lugre_friction_torques(t, x, u, k, xp):
    """Kernel of the LuGre block's torques ``(Tfh, Tfa)``."""
    return (lugre_output(x[0], u[0], k[0], xp), lugre_output(x[1], u[1], k[1], xp))


def coulomb_viscous_friction_block(h=None, a=None, name="friction"):
    """Coulomb plus viscous friction, ``Tc tanh(v / v_reg) + b v``, per axis.

    Parameters
    ----------
    h, a : CoulombViscousAxis, optional
        Parameters of each axis. Defaults: the paper's Coulomb and viscous
        amplitudes (23, 12) for h and (20, 20) for a, no Stribeck hump.
    name : str, optional

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``wh, wa``, outputs ``Tfh, Tfa``.
    """
    h = instance_or_default("h", h, CoulombViscousAxis)
    a = a if a is not None else CoulombViscousAxis(Tc=20.0, b=20.0)
    a = instance_or_default("a", a, CoulombViscousAxis)

    def output(t, x, u):
        return (h.torque(u[0]), a.torque(u[1]))

    def output_many(t, x, u):
        return (h.torque(u[0], ARRAY), a.torque(u[1], ARRAY))

    jit = JitForm(output=coulomb_viscous_torques,
                  constants=(CoulombViscousConstants.of(h), CoulombViscousConstants.of(a)))
    return make_block(Kernel(output=output, output_many=output_many, jit=jit), _SPEEDS,
                      FRICTION_TORQUES, (), name, "friction", feedthrough=True, params=(h, a))


def lugre_friction_block(h=None, a=None, name="friction"):
    """LuGre friction with one bristle state per axis.

    Parameters
    ----------
    h, a : LuGreAxis, optional
        Parameters of each axis (defaults are documented assumptions, see
        :class:`~tceas_ctrl.model.friction.LuGreAxis`; for ``a`` the static
        level is the paper's azimuth Coulomb amplitude plus its hump).
    name : str, optional

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``wh, wa``; states ``zh, za`` (bristle deflection, rad,
        starting at zero); outputs ``Tfh, Tfa``.

    Notes
    -----
    The bristle dynamics are fast (time constant ``g(v) / (sigma0 |v|)``),
    so use a stiff solver (the default of :func:`tceas_ctrl.simulate` is).
    """
    h = instance_or_default("h", h, LuGreAxis)
    a = a if a is not None else LuGreAxis(sigma2=20.0, Tc=20.0, Ts=70.0, vs=0.05)
    a = instance_or_default("a", a, LuGreAxis)

    def update(t, x, u):
        return (lugre_rate(x[0], u[0], h), lugre_rate(x[1], u[1], a))

    def output(t, x, u):
        return (lugre_output(x[0], u[0], h), lugre_output(x[1], u[1], a))

    def output_many(t, x, u):
        return (lugre_output(x[0], u[0], h, ARRAY), lugre_output(x[1], u[1], a, ARRAY))

    # the torque has the damping term sigma1 z', which depends on the speed: feedthrough
    jit = JitForm(output=lugre_friction_torques, update=lugre_friction_rates,
                  constants=(LuGreConstants.of(h), LuGreConstants.of(a)))
    return make_block(Kernel(output=output, update=update, output_many=output_many, jit=jit),
                      _SPEEDS, FRICTION_TORQUES, ("zh", "za"), name, "friction",
                      feedthrough=True, params=(h, a))
