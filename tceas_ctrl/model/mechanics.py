r"""Rigid-body dynamics of the two-axis plant in state-space form (spec sections 2-6).

With ``x1 = q = [qh, qa]`` and ``x2 = qdot = [wh, wa]``::

    M(q) qddot = K(q) u - C(q, qdot) qdot - G(q) - Tf(qdot) + [fc - dh, fs - da]

``M`` and ``K`` are diagonal. ``M`` is the Lagrangian inertia of spec section
2 plus the actuator inertias reflected through the cylinder (``eta (Jc + Jcd)
r^2``) and the azimuth gear (``Js Ns^2``). ``C qdot`` holds the velocity
products (Coriolis and centrifugal) and the viscous actuator damping.

Two layers live here:

* kernels (:func:`inertia`, :func:`dynamics_terms`, :func:`accelerations`)
  that run inside every right-hand-side evaluation: no argument checks,
  constants folded once per parameter set (:func:`plant_constants`), on
  floats or, with ``xp=ARRAY`` (:mod:`tceas_ctrl.model.backend`), on arrays;
* the public array functions (:func:`matrices`, :func:`forward_dynamics`,
  energies) built on them, with argument checks.
"""

import functools
import math
from typing import NamedTuple

import numpy as np

from .._validation import as_array
from ..params import PlantParams
from ..backend import SCALAR

__all__ = [
    "plant_constants",
    "inertia",
    "dynamics_terms",
    "accelerations",
    "matrices",
    "forward_dynamics",
    "kinetic_energy",
    "potential_energy",
    "damping_power",
]


class PlantConstants(NamedTuple):
    """Parameter combinations folded once, for the kernels (floats only).

    A named tuple, so that the compiled kernels of :mod:`tceas_ctrl.jit`
    read the same fields; see :func:`plant_constants`.
    """

    alpha0: float
    s2_0: float
    two_RaRd: float
    RaRd: float
    AJ: float                 # reflected inertia factor
    AB: float                 # reflected damping factor
    K11_0: float
    M11_0: float
    M22_0: float
    mhLaLh: float
    half_mhLaLh: float
    mhLh2_3: float
    mhLh2_6: float
    K22: float
    C22_0: float
    G1_0: float

    @classmethod
    def of(cls, p):
        """Fold the :class:`PlantParams` `p`."""
        RaRd = p.Ra * p.Rd
        A = 4.0 * math.pi**2 * p.eta * p.Nc**2 * RaRd**2 / p.Lc**2
        mhLaLh = p.mh * p.La * p.Lh
        return cls(
            alpha0=p.alpha0, s2_0=p.Ra**2 + p.Rd**2, two_RaRd=2.0 * RaRd, RaRd=RaRd,
            AJ=A * (p.Jc + p.Jcd), AB=A * (p.Bc + p.Bcd),
            K11_0=2.0 * math.pi * p.eta * p.Nc * RaRd * p.Kc / p.Lc,
            M11_0=p.mh * p.Lh**2 / 3.0,
            M22_0=p.ma * p.La**2 / 2.0 + p.mh * p.La**2 + p.Js * p.Ns**2,
            mhLaLh=mhLaLh, half_mhLaLh=0.5 * mhLaLh, mhLh2_3=p.mh * p.Lh**2 / 3.0,
            mhLh2_6=p.mh * p.Lh**2 / 6.0, K22=p.Ks * p.Ns, C22_0=(p.Kse + p.Bs) * p.Ns**2,
            G1_0=0.5 * p.mh * p.g * p.Lh)


@functools.lru_cache(maxsize=128)
def _cached_constants(params):
    return PlantConstants.of(params)


def plant_constants(params=None):
    """Return the folded constants of `params` (cached per parameter set).

    Parameters
    ----------
    params : PlantParams, optional
        Plant parameters; the paper's values if omitted.

    Returns
    -------
    PlantConstants
    """
    if params is None:
        params = PlantParams()
    if not isinstance(params, PlantParams):
        raise TypeError(f"params = {params!r} is not allowed: must be a PlantParams or None")
    return _cached_constants(params)


# --- kernels ------------------------------------------------------------------
# No checks, constants folded (:func:`plant_constants`); floats with the default
# ``xp=SCALAR``, arrays element-wise with ``xp=ARRAY``.

def inertia(qh, c, xp=SCALAR):
    """Kernel: ``(M11, M22)`` at elevation `qh`."""
    sb = xp.sin(qh + c.alpha0)
    s2 = c.s2_0 - c.two_RaRd * xp.cos(qh + c.alpha0)
    cq = xp.cos(qh)
    return (c.M11_0 + c.AJ * sb * sb / s2,
            c.M22_0 + c.mhLaLh * cq + c.mhLh2_3 * cq * cq)


def dynamics_terms(qh, wh, wa, c, xp=SCALAR):
    """Kernel: ``M11, M22, K11, C11, C12, C21, C22, G1`` (spec section 6)."""
    b = qh + c.alpha0
    sb = xp.sin(b)
    cb = xp.cos(b)
    s2 = c.s2_0 - c.two_RaRd * cb
    sin2_s2 = sb * sb / s2
    sq = xp.sin(qh)
    cq = xp.cos(qh)
    s2q = 2.0 * sq * cq                                   # sin(2 qh)
    M11 = c.M11_0 + c.AJ * sin2_s2
    M22 = c.M22_0 + c.mhLaLh * cq + c.mhLh2_3 * cq * cq
    K11 = c.K11_0 * sb / xp.sqrt(s2)
    C11 = c.AJ * (sb * cb / s2 - c.RaRd * sb * sin2_s2 / s2) * wh + c.AB * sin2_s2
    C12 = (c.half_mhLaLh * sq + c.mhLh2_6 * s2q) * wa
    C21 = -c.mhLh2_3 * s2q * wa
    C22 = c.C22_0 - c.mhLaLh * sq * wh
    G1 = c.G1_0 * cq
    return M11, M22, K11, C11, C12, C21, C22, G1


def accelerations(qh, wh, wa, uh, ua, tau_h, tau_a, c, xp=SCALAR):
    """Kernel: ``(qh'', qa'')`` for voltages `uh, ua` and external torques `tau`.

    ``tau_h = fc - dh - Tfh`` and ``tau_a = fs - da - Tfa`` (N m) collect
    everything that is not the motor or the rigid body.
    """
    M11, M22, K11, C11, C12, C21, C22, G1 = dynamics_terms(qh, wh, wa, c, xp)
    ah = (K11 * uh - C11 * wh - C12 * wa - G1 + tau_h) / M11
    aa = (c.K22 * ua - C21 * wh - C22 * wa + tau_a) / M22
    return ah, aa


# --- public array functions ---------------------------------------------------

def _state(q, qdot, params=None, check_range=False):
    q = as_array("q", q, (2,))
    qdot = as_array("qdot", qdot, (2,))
    if check_range:
        alpha0 = plant_constants(params).alpha0
        if not -alpha0 < q[0] < math.pi - alpha0:
            raise ValueError(f"qh = {float(q[0])!r} rad is not allowed: the cylinder has leverage "
                             f"only for qh in (-alpha0, pi - alpha0) = ({-alpha0:.4f}, "
                             f"{math.pi - alpha0:.4f}) rad")
    return q, qdot


def matrices(q, qdot, params=None):
    """Return the state-space matrices ``(M, K, C, G)`` of spec section 6.

    Parameters
    ----------
    q : array_like, shape (2,)
        Angles ``[qh, qa]``, rad.
    qdot : array_like, shape (2,)
        Angular speeds ``[wh, wa]``, rad/s.
    params : PlantParams, optional
        Plant parameters; the paper's values if omitted.

    Returns
    -------
    M : ndarray, shape (2, 2)
        Inertia, kg m^2 (diagonal).
    K : ndarray, shape (2, 2)
        Input gain, N m/V (diagonal).
    C : ndarray, shape (2, 2)
        Velocity-product and viscous matrix, N m s/rad, such that ``C @ qdot``
        is the torque.
    G : ndarray, shape (2,)
        Gravity torque, N m.

    Raises
    ------
    ValueError
        If `q` or `qdot` has the wrong shape or a non-finite entry, or ``qh``
        is outside ``(-alpha0, pi - alpha0)``, where ``K11 > 0`` (outside it
        the cylinder's hinge angle leaves ``(0, pi)`` and it loses leverage).

    Examples
    --------
    >>> M, K, C, G = matrices([0.0, 0.0], [0.0, 0.0])
    >>> round(float(M[0, 0]), 2), round(float(K[1, 1]), 2), round(float(G[0]), 1)
    (27282.36, 53.6, 52993.5)
    """
    q, qdot = _state(q, qdot, params, check_range=True)
    c = plant_constants(params)
    M11, M22, K11, C11, C12, C21, C22, G1 = dynamics_terms(q[0], qdot[0], qdot[1], c)
    return (np.array([[M11, 0.0], [0.0, M22]]),
            np.array([[K11, 0.0], [0.0, c.K22]]),
            np.array([[C11, C12], [C21, C22]]),
            np.array([G1, 0.0]))


def forward_dynamics(q, qdot, u, friction_torque=(0.0, 0.0), disturbance=(0.0, 0.0),
                     actuator_error=(0.0, 0.0), params=None):
    """Return the angular accelerations ``qddot`` of the plant.

    Parameters
    ----------
    q, qdot : array_like, shape (2,)
        Angles (rad) and speeds (rad/s).
    u : array_like, shape (2,)
        Voltages ``[uh, ua]``, V.
    friction_torque : array_like, shape (2,)
        ``[Tfh, Tfa]``, N m, opposing the motion when positive with the speed.
    disturbance : array_like, shape (2,)
        Load disturbance torques ``[dh, da]``, N m.
    actuator_error : array_like, shape (2,)
        Actuator modelling errors ``[fc, fs]``, N m.
    params : PlantParams, optional

    Returns
    -------
    ndarray, shape (2,)
        ``M^-1 (K u - C qdot - G - Tf + f - d)``, rad/s^2.
    """
    q, qdot = _state(q, qdot, params, check_range=True)
    u = as_array("u", u, (2,))
    tf = as_array("friction_torque", friction_torque, (2,))
    d = as_array("disturbance", disturbance, (2,))
    f = as_array("actuator_error", actuator_error, (2,))
    c = plant_constants(params)
    return np.array(accelerations(q[0], qdot[0], qdot[1], u[0], u[1],
                                   f[0] - d[0] - tf[0], f[1] - d[1] - tf[1], c))


def kinetic_energy(q, qdot, params=None):
    """Kinetic energy ``qdot^T M(q) qdot / 2`` including reflected actuator inertia, J."""
    q, qdot = _state(q, qdot)
    M11, M22 = inertia(q[0], plant_constants(params))
    return 0.5 * (M11 * qdot[0] ** 2 + M22 * qdot[1] ** 2)


def potential_energy(q, params=None):
    """Potential energy ``mh g Lh sin(qh) / 2`` (zero at the horizontal plane), J."""
    q = as_array("q", q, (2,))
    p = PlantParams() if params is None else params
    plant_constants(p)                   # checks the type
    return 0.5 * p.mh * p.g * p.Lh * math.sin(q[0])


def damping_power(q, qdot, params=None):
    """Power dissipated in the actuators' viscous damping and back-EMF, W.

    ``A (Bc + Bcd) sin^2 b / s^2 * wh^2 + (Kse + Bs) Ns^2 * wa^2``: the
    viscous parts of ``C11`` and ``C22``. Velocity products do no work.
    """
    q, qdot = _state(q, qdot)
    c = plant_constants(params)
    b = q[0] + c.alpha0
    s2 = c.s2_0 - c.two_RaRd * math.cos(b)
    return c.AB * math.sin(b) ** 2 / s2 * qdot[0] ** 2 + c.C22_0 * qdot[1] ** 2
