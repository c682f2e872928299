"""The adaptive-law integrator with discontinuous projection (spec section 8)."""

from ..backend import ARRAY
from ..laws.adaptation import AdaptiveLaw, adaptation_estimate, adaptation_rate
from ._base import THETA_HAT, JitForm, Kernel, make_block

__all__ = ["adaptation_block", "adaptation_rates", "adaptation_outputs"]


def _initial_estimate(law):
    """Default initial state of an adaptation block: ``theta_hat(0)``, or the context's."""
    def initial(t0, context):
        theta_hat0 = context.get("theta_hat0")
        params = law.params if theta_hat0 is None else law.params.replace(theta_hat0=theta_hat0)
        return params.initial_estimate.tolist()
    return initial


def adaptation_rates(t, x, u, k, xp):
    """Compiled kernel of the adaptation block's state derivatives (AdaptationConstants `k`)."""
    qh, wh, wa, z2h, z2a = u
    return adaptation_rate(qh, wh, wa, z2h, z2a, x, k, xp)


def adaptation_outputs(t, x, u, k, xp):
    """Compiled kernel of the adaptation block's outputs: the estimates clipped into the box."""
    return adaptation_estimate(x, k, xp)


def adaptation_block(adaptation_params=None, controller_model=None, controller_friction=None,
                     name="adaptation"):
    """The projected adaptive law ``theta_hat' = Proj(Gamma tau)`` as a block.

    Parameters
    ----------
    adaptation_params : AdaptationParams, optional
        ``Gamma``, the box and ``theta_hat(0)``; the paper's if omitted.
    controller_model : PlantParams, optional
        The plant model the controller believes (for ``M``).
    controller_friction : FrictionParams, optional
        Shape rates of the regressor.
    name : str, optional
        Block name (default ``'adaptation'``).

    Returns
    -------
    control.NonlinearIOSystem
        Inputs ``qh, wh, wa, z2h, z2a``; states ``thetahat[0]`` ...
        ``thetahat[5]`` in the order ``fs1h, fc1h, fb1h, fs1a, fc1a, fb1a``;
        outputs the same names, clipped into ``[theta_min, theta_max]`` (an
        ODE solver may step a state slightly past a bound; the controller
        never sees that). Default initial state: ``params.initial_estimate``.

    Examples
    --------
    >>> adaptation_block().state_labels[0]
    'thetahat[0]'
    """
    law = AdaptiveLaw(adaptation_params, controller_model=controller_model,
                      controller_friction=controller_friction)
    derivative, estimate = law.derivative, law.estimate

    def update(t, x, u):
        qh, wh, wa, z2h, z2a = u
        return derivative(qh, wh, wa, z2h, z2a, x)

    def output(t, x, u):
        return estimate(x)

    def output_many(t, x, u):
        return estimate(x, xp=ARRAY)

    # the estimate is a function of the state alone: no feedthrough
    jit = JitForm(output=adaptation_outputs, update=adaptation_rates, constants=law.constants)
    return make_block(Kernel(output=output, update=update, output_many=output_many, jit=jit),
                      ("qh", "wh", "wa", "z2h", "z2a"), THETA_HAT, THETA_HAT, name,
                      "adaptation", feedthrough=False, initial_state=_initial_estimate(law),
                      state_kinds=("estimate",) * 6, tolerance_scales=law.params.gamma,
                      params=law.params, law=law)
