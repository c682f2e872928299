"""Test helper: the closed loop of :func:`tceas_ctrl.closed_loop` wired by hand.

The same dynamics written without the block diagram: one Python function
that calls the kernels in the order the signals flow. The tests check that
both engines (python-control's interconnect and the compiled loop) equal it,
i.e. that the wiring by signal names connects what the spec says. It covers
the default diagram (tanh friction, a time-only disturbance).
"""

import numpy as np

from tceas_ctrl._validation import check_choice, instance_or_default
from tceas_ctrl.laws.adaptation import AdaptiveLaw
from tceas_ctrl.laws.tracking import VARIANTS, ControlLaw
from tceas_ctrl.model.friction import tanh_torque
from tceas_ctrl.model.mechanics import accelerations, plant_constants
from tceas_ctrl.params import FrictionParams, PlantParams
from tceas_ctrl.signals.reference import as_reference

__all__ = ["fused_closed_loop"]


def _zero(t):
    return 0.0


def fused_closed_loop(controller="ARSTC", reference="positioning", *, dh=None, da=None,
                      fc=None, fs=None, plant_params=None, friction_params=None, gains=None,
                      adaptation_params=None):
    """Return ``f(t, x)``, the right-hand side of the loop as one function.

    Parameters
    ----------
    controller : {'ARSTC', 'ARSC', 'ARC'}
    reference : {'positioning', 'servo'}, ReferenceSignal or callable
    dh, da, fc, fs : callable, optional
        Disturbance torques ``t -> float`` (N m); zero if omitted.
    plant_params, friction_params, gains, adaptation_params : optional
        As for :func:`tceas_ctrl.closed_loop` (the controller knows the
        true model).

    Returns
    -------
    callable
        ``f(t, x) -> ndarray`` with ``x`` ordered as the states of
        :func:`tceas_ctrl.closed_loop`: ``qh, qa, wh, wa`` then, for ARSTC
        and ARC, ``thetahat[0..5]``.
    """
    variant = VARIANTS[check_choice("controller", controller, tuple(VARIANTS))]
    plant_params = instance_or_default("plant_params", plant_params, PlantParams)
    friction_params = instance_or_default("friction_params", friction_params, FrictionParams)
    signal = as_reference(reference)
    law = ControlLaw(variant, gains=gains, controller_model=plant_params,
                     controller_friction=friction_params, adaptation_params=adaptation_params)
    adaptive = AdaptiveLaw(adaptation_params, controller_model=plant_params,
                           controller_friction=friction_params)
    c = plant_constants(plant_params)
    fh, fa = friction_params.h, friction_params.a
    dh, da, fc, fs = (f or _zero for f in (dh, da, fc, fs))
    no_estimate = (0.0,) * 6

    def rhs(t, x):
        qh, qa, wh, wa = x[0], x[1], x[2], x[3]
        if variant.adaptive:
            theta_state = x[4:10].tolist()
            theta = adaptive.estimate(theta_state)
        else:
            theta = no_estimate
        uh, ua, _, _, z2h, z2a = law.evaluate(*signal.evaluate(t), qh, qa, wh, wa, theta)
        tau_h = fc(t) - dh(t) - tanh_torque(wh, fh)
        tau_a = fs(t) - da(t) - tanh_torque(wa, fa)
        ah, aa = accelerations(qh, wh, wa, uh, ua, tau_h, tau_a, c)
        if not variant.adaptive:
            return np.array((wh, wa, ah, aa))
        return np.array([wh, wa, ah, aa] + adaptive.derivative(qh, wh, wa, z2h, z2a,
                                                               theta_state))

    return rhs
