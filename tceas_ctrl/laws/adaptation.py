"""The adaptive law with discontinuous projection (spec section 8), as pure math.

::

    theta_hat' = Proj(Gamma tau),      tau = -phi(x2)^T M(x1)^-T z2

The sign follows from ``V2 = z1'z1/2 + z2'z2/2 + theta_tilde' Gamma^-1
theta_tilde/2``: only with the minus does ``theta_tilde' Gamma^-1
theta_hat'`` cancel the cross term ``z2' M^-1 phi theta_tilde``. Sanity
check: friction under-estimated, so the plant lags, so ``z2 < 0`` while moving
forward, so ``tau > 0`` and the estimate grows.

The projection, element-wise: the update is zeroed where the estimate is at
or beyond its upper bound and the update is positive, or at or below its
lower bound and the update is negative. With a diagonal positive ``Gamma`` it
has the two properties used in the proof (paper lemma, [25]):

* P1: the estimate stays in the box ``[theta_min, theta_max]``;
* P2: ``theta_tilde^T (Gamma^-1 Proj(Gamma tau) - tau) <= 0`` for every tau.

The digital controller updates the estimate once per sample,
``theta_hat[k+1] = clip(theta_hat[k] + Ts Gamma tau[k], theta_min,
theta_max)`` (:meth:`AdaptiveLaw.discrete_step`): the Euler step projected
onto the box, which keeps every estimate in the box exactly at any ``Gamma``
and ``Ts``. The projection onto a box is the Euclidean projection onto a
convex set, which is non-expansive, so P2's discrete analogue holds:
``|theta_hat[k+1] - theta| <= |theta_hat[k] + Ts Gamma tau - theta|`` for
every ``theta`` in the box (with a diagonal ``Gamma``, in the norm weighted
by ``Gamma^-1``).

An ODE solver can step slightly past a bound; the comparison uses ``>=`` and
``<=`` so the update stays zero there, and :meth:`AdaptiveLaw.estimate`
clips the value the controller uses back into the box.
"""

from typing import NamedTuple

import numpy as np

from .._validation import as_array, instance_or_default as _typed
from ..model.friction import TanhAxisConstants, tanh_regressor
from ..model.mechanics import PlantConstants, inertia, plant_constants
from ..backend import SCALAR
from ..params import AdaptationParams, FrictionParams, PlantParams

__all__ = ["project", "adaptation_function", "AdaptiveLaw", "AdaptationConstants",
           "scaled_tau", "adaptation_rate", "adaptation_step", "adaptation_estimate"]


class AdaptationConstants(NamedTuple):
    """What the adaptation kernels need of a bound law, as floats (see :class:`AdaptiveLaw`)."""

    model: PlantConstants
    fh: TanhAxisConstants
    fa: TanhAxisConstants
    gamma: tuple
    lo: tuple
    hi: tuple


def _projected(update, th, lo, hi, xp):
    """The projection of one entry: no update pushing an estimate at a bound outward."""
    # through xp (not an ``if``), so that the symbolic backend traces both branches
    outward = xp.logical_or(xp.logical_and(th >= hi, update > 0.0),
                            xp.logical_and(th <= lo, update < 0.0))
    return xp.where(outward, 0.0, update)


def scaled_tau(qh, wh, wa, z2h, z2a, k, xp):
    """Kernel: ``Gamma tau = -Gamma phi^T M^-1 z2``, six floats (AdaptationConstants `k`)."""
    M11, M22 = inertia(qh, k.model, xp)
    gh = -z2h / M11
    ga = -z2a / M22
    ph0, ph1, ph2 = tanh_regressor(wh, k.fh, xp)
    pa0, pa1, pa2 = tanh_regressor(wa, k.fa, xp)
    g = k.gamma
    return (g[0] * (ph0 * gh), g[1] * (ph1 * gh), g[2] * (ph2 * gh),
            g[3] * (pa0 * ga), g[4] * (pa1 * ga), g[5] * (pa2 * ga))


def adaptation_rate(qh, wh, wa, z2h, z2a, theta, k, xp):
    """Kernel: ``Proj(Gamma tau)``, six floats, for the constants `k` (AdaptationConstants).

    Floats only (``xp=SCALAR``, also compiled by :mod:`tceas_ctrl.jit`).
    """
    up = scaled_tau(qh, wh, wa, z2h, z2a, k, xp)
    lo, hi = k.lo, k.hi
    return (_projected(up[0], theta[0], lo[0], hi[0], xp),
            _projected(up[1], theta[1], lo[1], hi[1], xp),
            _projected(up[2], theta[2], lo[2], hi[2], xp),
            _projected(up[3], theta[3], lo[3], hi[3], xp),
            _projected(up[4], theta[4], lo[4], hi[4], xp),
            _projected(up[5], theta[5], lo[5], hi[5], xp))


def adaptation_step(qh, wh, wa, z2h, z2a, theta, Ts, k, xp):
    """Kernel of the digital law: ``clip(theta + Ts Gamma tau, box)``, six floats."""
    up = scaled_tau(qh, wh, wa, z2h, z2a, k, xp)
    lo, hi = k.lo, k.hi
    return (xp.clip(theta[0] + Ts * up[0], lo[0], hi[0]),
            xp.clip(theta[1] + Ts * up[1], lo[1], hi[1]),
            xp.clip(theta[2] + Ts * up[2], lo[2], hi[2]),
            xp.clip(theta[3] + Ts * up[3], lo[3], hi[3]),
            xp.clip(theta[4] + Ts * up[4], lo[4], hi[4]),
            xp.clip(theta[5] + Ts * up[5], lo[5], hi[5]))


def adaptation_estimate(theta, k, xp):
    """Kernel: the six estimates clipped into the box (floats, or arrays with ``xp=ARRAY``)."""
    lo, hi = k.lo, k.hi
    return (xp.clip(theta[0], lo[0], hi[0]), xp.clip(theta[1], lo[1], hi[1]),
            xp.clip(theta[2], lo[2], hi[2]), xp.clip(theta[3], lo[3], hi[3]),
            xp.clip(theta[4], lo[4], hi[4]), xp.clip(theta[5], lo[5], hi[5]))


def project(theta_hat, update, theta_min, theta_max):
    """Discontinuous projection ``Proj_theta_hat(update)``, element-wise.

    Parameters
    ----------
    theta_hat : array_like, shape (n,)
        Current estimate.
    update : array_like, shape (n,)
        Unprojected update ``Gamma tau``.
    theta_min, theta_max : array_like, shape (n,)
        The box.

    Returns
    -------
    ndarray, shape (n,)
        `update` with the entries zeroed that would push the estimate out of
        the box.

    Examples
    --------
    >>> project([0.0, 5.0, 10.0], [-1.0, -1.0, 1.0], [0.0] * 3, [10.0] * 3)
    array([ 0., -1.,  0.])
    """
    theta_hat = np.asarray(theta_hat, dtype=float)
    if theta_hat.ndim != 1:
        raise ValueError(f"theta_hat has shape {theta_hat.shape}: must be one-dimensional")
    n = theta_hat.shape
    theta_hat = as_array("theta_hat", theta_hat, n)
    theta_min = as_array("theta_min", theta_min, n)
    theta_max = as_array("theta_max", theta_max, n)
    update = as_array("update", update, n)
    if np.any(theta_min > theta_max):
        i = int(np.argmax(theta_min > theta_max))
        raise ValueError(f"theta_min[{i}] = {float(theta_min[i])!r} is not allowed: must be "
                         f"<= theta_max[{i}] = {float(theta_max[i])!r}")
    blocked = ((theta_hat >= theta_max) & (update > 0.0)) | ((theta_hat <= theta_min)
                                                             & (update < 0.0))
    return np.where(blocked, 0.0, update)


def adaptation_function(q, qdot, z2, controller_model=None, controller_friction=None):
    """The unprojected adaptation function ``tau = -phi^T M^-T z2``.

    Parameters
    ----------
    q, qdot : array_like, shape (2,)
        Angles and speeds (``M`` depends on ``qh``, ``phi`` on the speeds).
    z2 : array_like, shape (2,)
        Second error ``x2 - alpha1``, rad/s.
    controller_model : PlantParams, optional
    controller_friction : FrictionParams, optional
        Shape rates of the regressor.

    Returns
    -------
    ndarray, shape (6,)
    """
    q = as_array("q", q, (2,))
    qdot = as_array("qdot", qdot, (2,))
    z2 = as_array("z2", z2, (2,))
    law = AdaptiveLaw(controller_model=controller_model, controller_friction=controller_friction)
    return np.array(law.tau(q[0], qdot[0], qdot[1], z2[0], z2[1]))


class AdaptiveLaw:
    """The projected adaptive law bound to its parameters and model.

    Parameters
    ----------
    adaptation_params : AdaptationParams, optional
        ``Gamma``, the box and ``theta_hat(0)``; the paper's if omitted.
        Stored as ``law.params``.
    controller_model : PlantParams, optional
        Plant parameters the controller believes (for ``M``).
    controller_friction : FrictionParams, optional
        Shape rates of the regressor.
    """

    def __init__(self, adaptation_params=None, controller_model=None, controller_friction=None):
        self.params = _typed("adaptation_params", adaptation_params, AdaptationParams)
        self.model = _typed("controller_model", controller_model, PlantParams)
        self.friction = _typed("controller_friction", controller_friction, FrictionParams)
        self._c = plant_constants(self.model)
        self._gamma = self.params.gamma
        self._fh, self._fa = self.friction.h, self.friction.a
        self._lo = self.params.theta_min
        self._hi = self.params.theta_max
        #: the law's numbers, as the kernels read them
        self.constants = AdaptationConstants(
            model=self._c, fh=TanhAxisConstants.of(self._fh), fa=TanhAxisConstants.of(self._fa),
            gamma=tuple(float(v) for v in self._gamma), lo=tuple(float(v) for v in self._lo),
            hi=tuple(float(v) for v in self._hi))

    def tau(self, qh, wh, wa, z2h, z2a):
        """Scalar ``tau = -phi^T M^-1 z2`` (``M`` is diagonal): six floats."""
        M11, M22 = inertia(qh, self._c)
        gh = -z2h / M11
        ga = -z2a / M22
        ph = tanh_regressor(wh, self._fh)
        pa = tanh_regressor(wa, self._fa)
        return (ph[0] * gh, ph[1] * gh, ph[2] * gh, pa[0] * ga, pa[1] * ga, pa[2] * ga)

    def derivative(self, qh, wh, wa, z2h, z2a, theta_hat):
        """Scalar fast path: ``Proj(Gamma tau)`` as a list of six floats."""
        return list(adaptation_rate(qh, wh, wa, z2h, z2a, theta_hat, self.constants, SCALAR))

    def discrete_step(self, qh, wh, wa, z2h, z2a, theta_hat, Ts):
        """One sample of the digital law: ``clip(theta_hat + Ts Gamma tau, box)``.

        Parameters
        ----------
        qh, wh, wa, z2h, z2a : float
            The measured angle and speeds and the controller's ``z2`` at the sample.
        theta_hat : sequence of six floats
            The estimate at sample ``k``.
        Ts : float
            Sample time, s.

        Returns
        -------
        list of six floats
            The estimate at sample ``k + 1``, inside the box exactly.
        """
        return list(adaptation_step(qh, wh, wa, z2h, z2a, theta_hat, Ts, self.constants, SCALAR))

    def estimate(self, theta_hat, xp=SCALAR):
        """The estimate the controller uses: `theta_hat` clipped into the box.

        A kernel: six floats, or six arrays with ``xp=ARRAY``.
        """
        if xp is SCALAR:      # the hot path: adaptation_estimate without a call per entry
            return [lo if th < lo else hi if th > hi else th
                    for th, lo, hi in zip(theta_hat, self._lo, self._hi)]
        return list(adaptation_estimate(theta_hat, self.constants, xp))
