"""The digital controller's blocks: discrete-time python-control systems at ``dt = Ts``.

The signal chain of one sample, as :func:`tceas_ctrl.sampled_loop` wires it::

    qh qa (true, sampled) -> encoder -> qh_meas qa_meas -> speed estimator -> wh_est wa_est
    reference, measured signals, thetahat -> controller -> uh_cmd ua_cmd, z*_meas
    z2*_meas, measured signals -> adaptation (projected step) -> thetahat
    uh_cmd ua_cmd -> delay (d samples) -> uh_delayed ua_delayed
                  -> voltage limit (and slew limit) -> uh ua, sat_h sat_a

* :func:`encoder_block`: angles quantized to ``2 pi / 2**bits``, optional
  seeded noise;
* :func:`speed_estimator_block`: one of the estimators of
  :mod:`tceas_ctrl.laws.sensing`;
* :func:`digital_controller_block`: ARSTC, ARSC or ARC on the measured signals;
* :func:`digital_adaptation_block`: the adaptive law as a projected step;
* :func:`delay_block`: a computation delay of whole samples;
* :func:`voltage_limit_block`: voltage and slew limits, with saturation flags.

The zero-order hold between ``uh ua`` and the continuous plant is the
sampled-data simulation itself (:func:`tceas_ctrl.simulate_sampled`).
"""

from .._validation import instance_or_default
from ..backend import SCALAR
from ..laws.adaptation import AdaptiveLaw, adaptation_step
from ..laws.sensing import (SampleNoise, difference_step, encoder_step, filtered_step,
                            observer_step, quantized, speed_estimator)
from ..params import DigitalParams
from .adaptation import _initial_estimate
from .controller import _controller_parts
from ._base import (COMMANDED_VOLTAGES, CONTROL_INPUTS, DELAYED_VOLTAGES, ESTIMATED_SPEEDS,
                    MEASURED_ANGLES, MEASURED_ERRORS, SATURATION_FLAGS,
                    THETA_HAT, JitForm, Kernel, make_block)

__all__ = ["encoder_block", "speed_estimator_block", "digital_controller_block",
           "digital_adaptation_block", "delay_block", "voltage_limit_block"]

# --- kernels of the digital blocks: f(t, x, u, k, xp), also compiled by tceas_ctrl.jit ----

def encoder_outputs(t, x, u, k, xp):
    """Both angles rounded to the encoder's step ``k`` (rad; 0: exact angles)."""
    if k > 0.0:
        return (quantized(u[0], k, xp), quantized(u[1], k, xp))
    return (u[0], u[1])


def passthrough_outputs(t, x, u, k, xp):
    """The two inputs unchanged (exact speeds; a delay of zero samples)."""
    return (u[0], u[1])


def difference_outputs(t, x, u, k, xp):
    """Backward-difference speeds; ``x = (q_prev_h, q_prev_a)``, ``k = Ts``."""
    return (difference_step((x[0],), u[0], k)[1], difference_step((x[1],), u[1], k)[1])


def difference_next(t, x, u, k, xp):
    return difference_step((x[0],), u[0], k)[0] + difference_step((x[1],), u[1], k)[0]


def filtered_outputs(t, x, u, k, xp):
    """Filtered-difference speeds; ``k = (Ts, a)``."""
    return (filtered_step((x[0], x[1]), u[0], k[0], k[1])[1],
            filtered_step((x[2], x[3]), u[1], k[0], k[1])[1])


def filtered_next(t, x, u, k, xp):
    return (filtered_step((x[0], x[1]), u[0], k[0], k[1])[0]
            + filtered_step((x[2], x[3]), u[1], k[0], k[1])[0])


def observer_outputs(t, x, u, k, xp):
    """Tracking-observer speeds; ``k = (Ts, alpha, beta)``."""
    return (observer_step((x[0], x[1]), u[0], k[0], k[1], k[2])[1],
            observer_step((x[2], x[3]), u[1], k[0], k[1], k[2])[1])


def observer_next(t, x, u, k, xp):
    return (observer_step((x[0], x[1]), u[0], k[0], k[1], k[2])[0]
            + observer_step((x[2], x[3]), u[1], k[0], k[1], k[2])[0])


def digital_adaptation_next(t, x, u, k, xp):
    """The projected step of the estimates; ``k = (AdaptationConstants, Ts)``."""
    return adaptation_step(u[0], u[1], u[2], u[3], u[4], x, k[1], k[0], xp)


def delay_next(t, x, u, k, xp):
    """The delay line shifted by one sample, the new command last."""
    return x[2:] + (u[0], u[1])


def delay_outputs(t, x, u, k, xp):
    """The oldest command of the delay line."""
    return (x[0], x[1])


# written with xp's clip and where, not with if: the code generator traces them on symbols


def limit_outputs(t, x, u, k, xp):
    """Voltages clipped to ``+-k`` and the saturation flags."""
    uh, ua = xp.clip(u[0], -k[0], k[0]), xp.clip(u[1], -k[1], k[1])
    return (uh, ua, xp.where(uh != u[0], 1.0, 0.0), xp.where(ua != u[1], 1.0, 0.0))


def slew_limit_outputs(t, x, u, k, xp):
    """Voltages within ``k[2:]`` (V per sample) of the last applied ones, then clipped."""
    uh = xp.clip(xp.clip(u[0], x[0] - k[2], x[0] + k[2]), -k[0], k[0])
    ua = xp.clip(xp.clip(u[1], x[1] - k[3], x[1] + k[3]), -k[1], k[1])
    return (uh, ua, xp.where(uh != u[0], 1.0, 0.0), xp.where(ua != u[1], 1.0, 0.0))


def slew_limit_next(t, x, u, k, xp):
    y = slew_limit_outputs(t, x, u, k, xp)
    return (y[0], y[1])


def _digital(digital):
    return instance_or_default("digital", digital, DigitalParams)


def encoder_block(digital=None, name="encoder"):
    """Absolute encoders on both axes, read at every sample.

    Parameters
    ----------
    digital : DigitalParams, optional
        ``rate``, ``encoder_bits`` (None: exact angles), ``encoder_noise``
        and ``seed``.
    name : str, optional

    Returns
    -------
    control.NonlinearIOSystem
        Discrete-time (``dt = Ts``), static. Inputs ``qh, qa`` (the true
        angles at the sample), outputs ``qh_meas, qa_meas``: the angle plus
        the noise of sample ``k = round(t / Ts)``, rounded to the nearest
        multiple of ``2 pi / 2**bits``.

    Examples
    --------
    >>> from tceas_ctrl.params import DigitalParams
    >>> enc = encoder_block(DigitalParams(encoder_bits=4))
    >>> [round(float(v), 4) for v in enc.output(0.0, [], [0.19, 0.5])]    # steps of 0.3927 rad
    [0.0, 0.3927]
    """
    digital = _digital(digital)
    Ts, bits = digital.Ts, digital.encoder_bits
    noise = SampleNoise(digital.encoder_noise, digital.seed) if digital.encoder_noise else None
    step = encoder_step(bits) if bits is not None else 0.0

    def output(t, x, u):
        if noise is not None:
            nh, na = noise(round(t / Ts) % 2**62)
            u = (u[0] + nh, u[1] + na)
        return encoder_outputs(t, x, u, step, SCALAR)

    # seeded noise is read by sample number in Python: such an encoder is not compiled
    jit = JitForm(output=encoder_outputs, constants=step) if noise is None else None
    return make_block(Kernel(output=output, jit=jit), ("qh", "qa"), MEASURED_ANGLES, (), name,
                      "encoder", feedthrough=True, params=digital, dt=Ts)


def speed_estimator_block(digital=None, name="speed_estimator"):
    """The controller's speed estimates from the measured angles.

    Parameters
    ----------
    digital : DigitalParams, optional
        ``rate``, ``speed_estimator`` and ``estimator_bandwidth``.
    name : str, optional

    Returns
    -------
    control.NonlinearIOSystem
        Discrete-time. Inputs ``qh_meas, qa_meas`` (``'exact'``: the true
        sampled speeds ``wh, wa``), outputs ``wh_est, wa_est``. States per
        axis as the estimator of :mod:`tceas_ctrl.laws.sensing` keeps them,
        named ``<state>_h``, ``<state>_a``. The default initial state takes
        the first measured angle and the reference's speed (context keys
        ``'measured'`` and ``'reference'``), so the first estimate is the
        reference's speed up to the encoder's rounding.

    Examples
    --------
    >>> from tceas_ctrl.params import DigitalParams
    >>> speed_estimator_block(DigitalParams(speed_estimator="observer")).state_labels
    ['q_hat_h', 'w_hat_h', 'q_hat_a', 'w_hat_a']
    """
    digital = _digital(digital)
    kind = digital.speed_estimator
    estimator = speed_estimator(kind, digital.Ts, digital.bandwidth)
    n = estimator.nstates
    step = estimator.step
    names = {0: (), 1: ("q_prev",), 2: ("q_prev", "w_prev") if kind == "filtered"
             else ("q_hat", "w_hat")}[n]
    states = [f"{s}_{axis}" for axis in "ha" for s in names]
    inputs = ("wh", "wa") if kind == "exact" else MEASURED_ANGLES

    if kind == "exact":
        def output(t, x, u):
            return (u[0], u[1])
        kernel = Kernel(output=output, jit=JitForm(output=passthrough_outputs))
    else:
        def output(t, x, u):
            return (step(x[:n], u[0], 0.0)[1], step(x[n:], u[1], 0.0)[1])

        def update(t, x, u):
            return step(x[:n], u[0], 0.0)[0] + step(x[n:], u[1], 0.0)[0]
        compiled = {"difference": (difference_outputs, difference_next, estimator.Ts),
                    "filtered": (filtered_outputs, filtered_next,
                                 (estimator.Ts, getattr(estimator, "a", 0.0))),
                    "observer": (observer_outputs, observer_next,
                                 (estimator.Ts, getattr(estimator, "alpha", 0.0),
                                  getattr(estimator, "beta", 0.0)))}[kind]
        kernel = Kernel(output=output, update=update, jit=JitForm(*compiled))

    def initial(t0, context):
        measured, reference = context.get("measured"), context.get("reference")
        r = reference.evaluate(t0) if reference is not None else (0.0,) * 4
        q0, w0 = measured[:2] if measured is not None else r[:2], r[2:4]
        return estimator.initial(q0[0], w0[0]) + estimator.initial(q0[1], w0[1])

    return make_block(kernel, inputs, ESTIMATED_SPEEDS, states, name, "estimator",
                      feedthrough=True, initial_state=initial, params=digital,
                      law=estimator, dt=digital.Ts)


def digital_controller_block(controller="ARSTC", gains=None, controller_model=None,
                             controller_friction=None, adaptation_params=None, digital=None,
                             name="controller"):
    """ARSTC, ARSC or ARC evaluated at the samples on the measured signals.

    The same law as :func:`tceas_ctrl.blocks.controller_block` (same
    parameters), read with the encoder's angles and the estimated speeds.

    Returns
    -------
    control.NonlinearIOSystem
        Discrete-time, static. Inputs the reference ``xdh ... ada``,
        ``qh_meas, qa_meas, wh_est, wa_est`` and, for ARSTC and ARC,
        ``thetahat[0..5]``; outputs ``uh_cmd, ua_cmd`` (V) and the errors
        the controller sees, ``z1h_meas, z1a_meas, z2h_meas, z2a_meas``.
    """
    digital = _digital(digital)
    law, inputs, output, jit = _controller_parts(
        controller, gains, controller_model, controller_friction, adaptation_params,
        MEASURED_ANGLES + ESTIMATED_SPEEDS)
    return make_block(Kernel(output=output, jit=jit), inputs,
                      COMMANDED_VOLTAGES + MEASURED_ERRORS, (), name, "controller",
                      feedthrough=True, law=law, params=digital, dt=digital.Ts)


def digital_adaptation_block(adaptation_params=None, controller_model=None,
                             controller_friction=None, digital=None, name="adaptation"):
    """The adaptive law as one projected step per sample.

    ``theta_hat[k+1] = clip(theta_hat[k] + Ts Gamma tau[k], theta_min,
    theta_max)`` with ``tau`` from the measured angle, the estimated speeds
    and the controller's ``z2`` (:meth:`tceas_ctrl.laws.AdaptiveLaw.discrete_step`):
    every estimate stays in the box exactly, at any ``Gamma``.

    Returns
    -------
    control.NonlinearIOSystem
        Discrete-time. Inputs ``qh_meas, wh_est, wa_est, z2h_meas,
        z2a_meas``; states and outputs ``thetahat[0..5]``.
    """
    digital = _digital(digital)
    law = AdaptiveLaw(adaptation_params, controller_model=controller_model,
                      controller_friction=controller_friction)
    step, Ts = law.discrete_step, digital.Ts

    def update(t, x, u):
        return step(u[0], u[1], u[2], u[3], u[4], x, Ts)

    jit = JitForm(update=digital_adaptation_next, constants=(law.constants, Ts))
    return make_block(Kernel(update=update, jit=jit), ("qh_meas", "wh_est", "wa_est", "z2h_meas",
                                                       "z2a_meas"), THETA_HAT, THETA_HAT, name,
                      "adaptation", feedthrough=False, initial_state=_initial_estimate(law),
                      state_kinds=("estimate",) * 6, tolerance_scales=law.params.gamma,
                      params=law.params, law=law, dt=Ts)


def delay_block(digital=None, name="delay"):
    """A computation delay of ``digital.delay_samples`` whole samples.

    Returns
    -------
    control.NonlinearIOSystem
        Discrete-time. Inputs ``uh_cmd, ua_cmd``, outputs ``uh_delayed,
        ua_delayed``: the command of ``d`` samples before (``d = 0``: the
        same sample, a static pass-through). States ``u{h,a}[k-d] ...
        u{h,a}[k-1]``, oldest first; by default filled with the first
        command (context key ``'command'``), as if the controller had held
        it before the start.
    """
    digital = _digital(digital)
    d = digital.delay_samples
    if d == 0:
        def output(t, x, u):
            return (u[0], u[1])
        return make_block(Kernel(output=output, jit=JitForm(output=passthrough_outputs)),
                          COMMANDED_VOLTAGES, DELAYED_VOLTAGES, (), name, "delay",
                          feedthrough=True, params=digital, dt=digital.Ts)

    def update(t, x, u):
        return list(x[2:]) + [u[0], u[1]]

    def output(t, x, u):
        return (x[0], x[1])
    jit = JitForm(output=delay_outputs, update=delay_next)

    def initial(t0, context):
        command = context.get("command")
        return list(command if command is not None else (0.0, 0.0)) * d

    states = [f"{s}[k-{j}]" for j in range(d, 0, -1) for s in ("uh", "ua")]
    return make_block(Kernel(output=output, update=update, jit=jit), COMMANDED_VOLTAGES,
                      DELAYED_VOLTAGES, states, name, "delay", feedthrough=False, initial_state=initial,
                      params=digital, dt=digital.Ts)


def voltage_limit_block(digital=None, name="voltage_limit"):
    """The amplifier's voltage limit (and slew limit) per axis.

    Returns
    -------
    control.NonlinearIOSystem
        Discrete-time. Inputs ``uh_delayed, ua_delayed``; outputs the applied
        ``uh, ua`` (V), held by the zero-order hold until the next sample,
        and ``sat_h, sat_a``: 1.0 where a limit changed the voltage, else
        0.0. With a slew limit ``S`` the voltage moves at most ``S Ts`` per
        sample; its states are the last applied voltages ``uh_applied,
        ua_applied`` (default: the first command, clipped).
    """
    digital = _digital(digital)
    limit, slew, Ts = digital.voltage_limit, digital.slew_limit, digital.Ts
    vh, va = limit if limit is not None else (float("inf"),) * 2
    if slew is None:
        k = (vh, va)

        def output(t, x, u):
            return limit_outputs(t, x, u, k, SCALAR)
        return make_block(Kernel(output=output, jit=JitForm(output=limit_outputs, constants=k)),
                          DELAYED_VOLTAGES, CONTROL_INPUTS + SATURATION_FLAGS, (), name,
                          "voltage_limit", feedthrough=True, params=digital, dt=Ts)

    k = (vh, va, slew[0] * Ts, slew[1] * Ts)

    def output(t, x, u):
        return slew_limit_outputs(t, x, u, k, SCALAR)

    def update(t, x, u):
        return list(output(t, x, u)[:2])
    jit = JitForm(output=slew_limit_outputs, update=slew_limit_next, constants=k)

    def initial(t0, context):
        command = context.get("command") or (0.0, 0.0)
        return [SCALAR.clip(command[0], -vh, vh), SCALAR.clip(command[1], -va, va)]

    return make_block(Kernel(output=output, update=update, jit=jit), DELAYED_VOLTAGES,
                      CONTROL_INPUTS + SATURATION_FLAGS, ("uh_applied", "ua_applied"), name,
                      "voltage_limit", feedthrough=True, initial_state=initial, params=digital,
                      dt=Ts)
