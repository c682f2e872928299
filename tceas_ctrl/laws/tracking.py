"""The tracking control laws ARSTC, ARSC and ARC (spec section 7), as pure math.

Errors and virtual control, per axis (``k1, k2, k2s`` diagonal)::

    z1 = x1 - x1d                      alpha1  = x1d' - k1 z1
    z2 = x2 - alpha1                   alpha1' = x1d'' - k1 (x2 - x1d')

Control::

    u = K^-1 (M alpha1' + C x2 + G + phi theta_hat)  +  K^-1 M (us1 + us2)
    us1 = -k2 z2

with the nonlinear robust term ``us2`` in one of three forms
(``ControllerGains.robust``):

* ``'linear'`` (the paper's runs): ``us2 = -k2s z2``, so the closed loop is
  ``z2' = -(k2 + k2s) z2 + M^-1 phi (theta_hat - theta) + D`` when the model
  is exact;
* ``'smooth'``: ``us2 = -(h^2 / (4 eps)) z2`` with
  ``h = ||M^-1 phi||_2 * w + delta_d`` and ``w`` the largest
  ``||theta_tilde||_2`` the box allows (``||theta_max - theta_min||`` with an
  estimate in the box; ``max(|theta_min|, |theta_max|)`` per entry for ARSC,
  whose estimate is zero); then
  ``z2^T (us2 + M^-1 phi theta_tilde + D) <= eps`` (paper eq. 41);
* ``'both'``: the sum, as printed in the paper's eq. (42).

Variants (same gains otherwise):

* ARSTC: friction feed-forward, adaptation, nonlinear robust term;
* ARSC: no friction feed-forward (so nothing to adapt), robust term;
* ARC: friction feed-forward and adaptation, no nonlinear robust term
  (``k2s = 0``).
"""

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from .._validation import as_array, check_choice, instance_or_default as _typed
from ..model.friction import TanhAxisConstants, tanh_regressor
from ..model.mechanics import PlantConstants, dynamics_terms, plant_constants
from ..backend import SCALAR
from ..params import AdaptationParams, ControllerGains, FrictionParams, PlantParams

__all__ = ["Variant", "VARIANTS", "ControlLaw", "LawOutput", "LawConstants",
           "tracking_law"]


@dataclass(frozen=True)
class Variant:
    """Which parts of the ARSTC law a controller uses.

    Attributes
    ----------
    name : str
    friction_feedforward : bool
        Adds ``phi theta_hat`` to the model feed-forward.
    adaptive : bool
        Has an adaptive law (and so needs ``thetahat`` inputs).
    nonlinear_robust : bool
        Uses ``us2``; False forces ``k2s = 0`` and drops the smooth part.
    """

    name: str
    friction_feedforward: bool
    adaptive: bool
    nonlinear_robust: bool

    def __post_init__(self):
        if self.adaptive and not self.friction_feedforward:
            raise ValueError(f"Variant {self.name!r}: adaptive=True needs "
                             "friction_feedforward=True (the estimates feed only it)")


#: The three controllers compared in the paper.
VARIANTS = {
    "ARSTC": Variant("ARSTC", True, True, True),
    "ARSC": Variant("ARSC", False, False, True),
    "ARC": Variant("ARC", True, True, False),
}


@dataclass(frozen=True)
class LawOutput:
    """Result of :meth:`ControlLaw.__call__`: voltages and errors, arrays of shape (2,)."""

    u: np.ndarray
    z1: np.ndarray
    z2: np.ndarray


class LawConstants(NamedTuple):
    """Everything :func:`tracking_law` needs of a bound law, as floats (see :class:`ControlLaw`).

    ``smooth`` and ``feedforward`` are flags (booleans: they select code, so
    the symbolic backend of :mod:`tceas_ctrl.symbolic` keeps them as such);
    the smooth-term fields are zero when it is off.
    """

    model: PlantConstants
    fh: TanhAxisConstants
    fa: TanhAxisConstants
    k1h: float
    k1a: float
    kzh: float              # k2 + k2s (linear robust term) per axis
    kza: float
    smooth: bool
    feedforward: bool
    box: float              # largest ||theta_hat - theta|| over the box
    inv4eps: float
    delta_d: float


_NO_LEVERAGE = ("qh is outside the cylinder's range (-alpha0, pi - alpha0): the cylinder has "
                "no leverage there")


def tracking_law(xdh, xda, vdh, vda, adh, ada, qh, qa, wh, wa, theta, k, xp):
    """Kernel: ``(uh, ua, z1h, z1a, z2h, z2a)`` of the law with constants `k` (LawConstants).

    Floats with ``xp=SCALAR`` (also compiled by :mod:`tceas_ctrl.jit`),
    arrays of equal shape with ``xp=ARRAY``. `theta` holds six estimates,
    ignored without friction feed-forward. :meth:`ControlLaw.evaluate` is
    the documented entry point.
    """
    c = k.model
    M11, M22, K11, C11, C12, C21, C22, G1 = dynamics_terms(qh, wh, wa, c, xp)
    if xp.any(K11 <= 0.0):
        raise ValueError(_NO_LEVERAGE)
    z1h = qh - xdh
    z1a = qa - xda
    z2h = wh - vdh + k.k1h * z1h
    z2a = wa - vda + k.k1a * z1a
    d_alpha_h = adh - k.k1h * (wh - vdh)
    d_alpha_a = ada - k.k1a * (wa - vda)
    kzh, kza = k.kzh, k.kza
    ph = tanh_regressor(wh, k.fh, xp)
    pa = tanh_regressor(wa, k.fa, xp)
    if k.smooth:
        norm_h = xp.sqrt(ph[0] ** 2 + ph[1] ** 2 + ph[2] ** 2) / M11
        norm_a = xp.sqrt(pa[0] ** 2 + pa[1] ** 2 + pa[2] ** 2) / M22
        h = xp.maximum(norm_h, norm_a) * k.box + k.delta_d
        extra = h * h * k.inv4eps
        kzh = kzh + extra
        kza = kza + extra
    torque_h = M11 * (d_alpha_h - kzh * z2h) + C11 * wh + C12 * wa + G1
    torque_a = M22 * (d_alpha_a - kza * z2a) + C21 * wh + C22 * wa
    if k.feedforward:
        torque_h = torque_h + ph[0] * theta[0] + ph[1] * theta[1] + ph[2] * theta[2]
        torque_a = torque_a + pa[0] * theta[3] + pa[1] * theta[4] + pa[2] * theta[5]
    return torque_h / K11, torque_a / c.K22, z1h, z1a, z2h, z2a


class ControlLaw:
    """One of ARSTC, ARSC, ARC bound to its gains and to the model it believes.

    Parameters
    ----------
    controller : {'ARSTC', 'ARSC', 'ARC'} or Variant
        Which controller.
    gains : ControllerGains, optional
        The paper's gains if omitted.
    controller_model : PlantParams, optional
        Plant parameters the controller uses for ``M, K, C, G``; the paper's
        (exact model knowledge) if omitted. Stored as ``law.model``.
    controller_friction : FrictionParams, optional
        Source of the regressor's shape rates ``fs2, fs3, fc2``, which the
        controller knows. Its amplitudes are not used. Stored as ``law.friction``.
    adaptation_params : AdaptationParams, optional
        Needed only for the box width in the smooth robust term.

    Examples
    --------
    >>> law = ControlLaw("ARSTC")
    >>> out = law(q=[0.0, 0.0], qdot=[0.0, 0.0], xd=[0.0, 0.0], vd=[0.0, 0.0],
    ...           ad=[0.0, 0.0], theta_hat=[0.0] * 6)
    >>> round(float(out.u[0]), 3)    # holds the elevating mass against gravity
    42.678
    """

    def __init__(self, controller="ARSTC", gains=None, controller_model=None,
                 controller_friction=None, adaptation_params=None):
        if isinstance(controller, Variant):
            self.variant = controller
        else:
            self.variant = VARIANTS[check_choice("controller", controller, tuple(VARIANTS))]
        self.gains = _typed("gains", gains, ControllerGains)
        self.model = _typed("controller_model", controller_model, PlantParams)
        self.friction = _typed("controller_friction", controller_friction, FrictionParams)
        self.adaptation = _typed("adaptation_params", adaptation_params, AdaptationParams)
        g, v = self.gains, self.variant
        linear = v.nonlinear_robust and g.robust in ("linear", "both")
        k2s = g.k2s if linear else (0.0, 0.0)
        smooth = v.nonlinear_robust and g.robust in ("smooth", "both")
        box = inv4eps = delta_d = 0.0
        if smooth:
            lo = np.asarray(self.adaptation.theta_min)
            hi = np.asarray(self.adaptation.theta_max)
            # largest |theta_hat - theta| over the box (ARSC: theta_hat = 0)
            width = hi - lo if v.friction_feedforward else np.maximum(abs(lo), abs(hi))
            box, inv4eps, delta_d = float(np.linalg.norm(width)), 1.0 / (4.0 * g.eps), g.delta_d
        #: the law's numbers, as :func:`tracking_law` reads them
        self.constants = LawConstants(
            model=plant_constants(self.model), fh=TanhAxisConstants.of(self.friction.h),
            fa=TanhAxisConstants.of(self.friction.a), k1h=float(g.k1[0]), k1a=float(g.k1[1]),
            kzh=float(g.k2[0] + k2s[0]), kza=float(g.k2[1] + k2s[1]), smooth=bool(smooth),
            feedforward=bool(v.friction_feedforward), box=box, inv4eps=inv4eps,
            delta_d=float(delta_d))

    @property
    def name(self):
        """Name of the variant (``'ARSTC'``, ``'ARSC'`` or ``'ARC'``)."""
        return self.variant.name

    def evaluate(self, xdh, xda, vdh, vda, adh, ada, qh, qa, wh, wa, theta, xp=SCALAR):
        """The law as a kernel: ``(uh, ua, z1h, z1a, z2h, z2a)``.

        Floats with the default ``xp=SCALAR`` (the controller block's fast
        path); arrays of equal shape with ``xp=ARRAY``. `theta` is a sequence
        of six estimates (floats or arrays), ignored without friction
        feed-forward.

        Raises
        ------
        ValueError
            If ``qh`` leaves the cylinder's range, where ``K11 <= 0``.
        """
        try:
            return tracking_law(xdh, xda, vdh, vda, adh, ada, qh, qa, wh, wa, theta,
                                self.constants, xp)
        except ValueError as exc:
            if str(exc) != _NO_LEVERAGE:
                raise
            raise ValueError(f"qh = {np.asarray(qh).tolist()!r} rad is outside the cylinder's "
                             "range (-alpha0, pi - alpha0): the cylinder has no leverage there"
                             ) from None

    def __call__(self, q, qdot, xd, vd, ad, theta_hat=None):
        """Evaluate the law on arrays.

        Parameters
        ----------
        q, qdot : array_like, shape (2,)
            Measured angles (rad) and speeds (rad/s).
        xd, vd, ad : array_like, shape (2,)
            Reference angle, speed and acceleration.
        theta_hat : array_like, shape (6,), optional
            Friction estimates; zeros if omitted. Required shape even when
            the variant ignores it.

        Returns
        -------
        LawOutput
        """
        q = as_array("q", q, (2,))
        qdot = as_array("qdot", qdot, (2,))
        xd = as_array("xd", xd, (2,))
        vd = as_array("vd", vd, (2,))
        ad = as_array("ad", ad, (2,))
        theta = np.zeros(6) if theta_hat is None else as_array("theta_hat", theta_hat, (6,))
        r = self.evaluate(xd[0], xd[1], vd[0], vd[1], ad[0], ad[1], q[0], q[1], qdot[0],
                          qdot[1], theta.tolist())
        return LawOutput(u=np.array(r[0:2]), z1=np.array(r[2:4]), z2=np.array(r[4:6]))
