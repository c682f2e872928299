"""The controller blocks ARSTC, ARSC and ARC (spec section 7)."""

from ..backend import ARRAY, SCALAR
from ..laws.tracking import ControlLaw, tracking_law
from ._base import (CONTROL_INPUTS, ERRORS, PLANT_STATES, REFERENCE_SIGNALS, THETA_HAT, JitForm,
                    Kernel, make_block)

__all__ = ["controller_block", "controller_outputs", "controller_outputs_without_estimates",
           "tracking_error_block", "tracking_errors"]

_NO_ESTIMATE = (0.0,) * 6


def controller_outputs(t, x, u, k, xp):
    """Compiled kernel of ARSTC and ARC: inputs reference, plant states, six estimates."""
    return tracking_law(u[0], u[1], u[2], u[3], u[4], u[5], u[6], u[7], u[8], u[9], u[10:], k,
                        xp)


def controller_outputs_without_estimates(t, x, u, k, xp):
    """Compiled kernel of ARSC: inputs reference and plant states (no estimates)."""
    return tracking_law(u[0], u[1], u[2], u[3], u[4], u[5], u[6], u[7], u[8], u[9],
                        (0.0, 0.0, 0.0, 0.0, 0.0, 0.0), k, xp)


def _controller_parts(controller, gains, controller_model, controller_friction,
                      adaptation_params, measured):
    """``(law, inputs, output, jit)`` of a controller block reading `measured` ``q, w``.

    ``output(t, x, u, xp=SCALAR)`` evaluates the law on floats, or arrays with ``ARRAY``.
    """
    law = ControlLaw(controller, gains=gains, controller_model=controller_model,
                     controller_friction=controller_friction,
                     adaptation_params=adaptation_params)
    evaluate, feedforward = law.evaluate, law.variant.friction_feedforward
    if feedforward:
        def output(t, x, u, xp=SCALAR):
            return evaluate(*u[:10], u[10:], xp=xp)
    else:
        def output(t, x, u, xp=SCALAR):
            return evaluate(*u, _NO_ESTIMATE, xp=xp)
    jit = JitForm(output=controller_outputs if feedforward
                  else controller_outputs_without_estimates, constants=law.constants)
    return law, REFERENCE_SIGNALS + measured + (THETA_HAT if feedforward else ()), output, jit


def controller_block(controller="ARSTC", gains=None, controller_model=None,
                     controller_friction=None, adaptation_params=None, name="controller"):
    """A tracking controller as a static python-control block.

    Parameters
    ----------
    controller : {'ARSTC', 'ARSC', 'ARC'}
        Which controller (see :mod:`tceas_ctrl.laws.tracking`).
    gains : ControllerGains, optional
        The paper's gains if omitted.
    controller_model : PlantParams, optional
        The plant model the controller believes; the true plant's default
        values if omitted (exact model knowledge, as in the paper).
    controller_friction : FrictionParams, optional
        Source of the regressor's shape rates (known to the controller).
    adaptation_params : AdaptationParams, optional
        Only used for the box width of the optional smooth robust term.
    name : str, optional
        Block name (default ``'controller'``).

    Returns
    -------
    control.NonlinearIOSystem
        Inputs: the reference ``xdh, xda, vdh, vda, adh, ada``, the measured
        ``qh, qa, wh, wa`` and, for ARSTC and ARC, the estimates
        ``thetahat[0]`` ... ``thetahat[5]``. Outputs: ``uh, ua`` (V) and the
        errors ``z1h, z1a`` (rad), ``z2h, z2a`` (rad/s). The bound law is
        ``block.tceas.law``.

    Examples
    --------
    >>> len(controller_block("ARSTC").input_labels), len(controller_block("ARSC").input_labels)
    (16, 10)
    """
    law, inputs, output, jit = _controller_parts(
        controller, gains, controller_model, controller_friction, adaptation_params, PLANT_STATES)

    def output_many(t, x, u):
        return output(t, x, u, ARRAY)

    return make_block(Kernel(output=output, output_many=output_many, jit=jit), inputs,
                      CONTROL_INPUTS + ERRORS, (), name, "controller", feedthrough=True,
                      law=law)


def tracking_errors(t, x, u, k, xp):
    """Compiled kernel of the tracking-error block: ``z1 = q - x1d`` from ``xdh, xda, qh, qa``."""
    return (u[2] - u[0], u[3] - u[1])


def tracking_error_block(name="tracking_error"):
    """The tracking errors ``z1h, z1a`` of a loop whose controller does not provide them.

    :func:`tceas_ctrl.closed_loop` adds it beside a user's controller that
    has no ``z1h, z1a`` outputs, so the loop's metrics
    (:func:`tceas_ctrl.tracking_metrics`) read the same signals for every
    controller.

    Returns
    -------
    control.NonlinearIOSystem
        Static. Inputs ``xdh, xda, qh, qa``; outputs ``z1h = qh - xdh``,
        ``z1a = qa - xda`` (rad).

    Examples
    --------
    >>> tracking_error_block().output(0.0, [], [0.1, 0.2, 0.15, 0.2]).round(12).tolist()
    [0.05, 0.0]
    """
    def output(t, x, u, xp=SCALAR):
        return tracking_errors(t, x, u, (), xp)

    def output_many(t, x, u):
        return tracking_errors(t, x, u, (), ARRAY)

    return make_block(Kernel(output=output, output_many=output_many,
                             jit=JitForm(output=tracking_errors)),
                      ("xdh", "xda", "qh", "qa"), ERRORS[:2], (), name, "tracking_error",
                      feedthrough=True)
