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
from ..laws.adaptation import AdaptiveLaw
from ..laws.sensing import SampleNoise, quantize, speed_estimator
from ..laws.tracking import ControlLaw
from ..params import DigitalParams
from ._base import (COMMANDED_VOLTAGES, CONTROL_INPUTS, DELAYED_VOLTAGES, ESTIMATED_SPEEDS,
                    MEASURED_ANGLES, MEASURED_ERRORS, REFERENCE_SIGNALS, SATURATION_FLAGS,
                    THETA_HAT, Kernel, make_block)

__all__ = ["encoder_block", "speed_estimator_block", "digital_controller_block",
           "digital_adaptation_block", "delay_block", "voltage_limit_block"]

_NO_ESTIMATE = (0.0,) * 6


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

    def output(t, x, u):
        qh, qa = u
        if noise is not None:
            nh, na = noise(round(t / Ts) % 2**62)
            qh, qa = qh + nh, qa + na
        if bits is not None:
            qh, qa = quantize(qh, bits), quantize(qa, bits)
        return (qh, qa)

    return make_block(Kernel(output=output), ("qh", "qa"), MEASURED_ANGLES, (), name, "encoder",
                      feedthrough=True, params=digital, dt=Ts)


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
        kernel = Kernel(output=output)
    else:
        def output(t, x, u):
            return (step(x[:n], u[0], 0.0)[1], step(x[n:], u[1], 0.0)[1])

        def update(t, x, u):
            return step(x[:n], u[0], 0.0)[0] + step(x[n:], u[1], 0.0)[0]
        kernel = Kernel(output=output, update=update)

    def initial(t0, context):
        measured, reference = context.get("measured"), context.get("reference")
        w0 = reference.evaluate(t0)[2:4] if reference is not None else (0.0, 0.0)
        q0 = measured[:2] if measured is not None else (reference.evaluate(t0)[:2]
                                                        if reference is not None else (0.0, 0.0))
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
    law = ControlLaw(controller, gains=gains, controller_model=controller_model,
                     controller_friction=controller_friction,
                     adaptation_params=adaptation_params)
    evaluate = law.evaluate
    inputs = REFERENCE_SIGNALS + MEASURED_ANGLES + ESTIMATED_SPEEDS
    if law.variant.friction_feedforward:
        inputs += THETA_HAT

        def output(t, x, u):
            return evaluate(*u[:10], u[10:])
    else:
        def output(t, x, u):
            return evaluate(*u, _NO_ESTIMATE)

    return make_block(Kernel(output=output), inputs, COMMANDED_VOLTAGES + MEASURED_ERRORS, (),
                      name, "controller", feedthrough=True, law=law, params=digital,
                      dt=digital.Ts)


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

    def initial(t0, context):
        theta_hat0 = context.get("theta_hat0")
        if theta_hat0 is None:
            return law.params.initial_estimate.tolist()
        return law.params.replace(theta_hat0=theta_hat0).initial_estimate.tolist()

    return make_block(Kernel(update=update), ("qh_meas", "wh_est", "wa_est", "z2h_meas",
                                              "z2a_meas"), THETA_HAT, THETA_HAT, name,
                      "adaptation", feedthrough=False, initial_state=initial,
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
        return make_block(Kernel(output=output), COMMANDED_VOLTAGES, DELAYED_VOLTAGES, (), name,
                          "delay", feedthrough=True, params=digital, dt=digital.Ts)

    def update(t, x, u):
        return list(x[2:]) + [u[0], u[1]]

    def output(t, x, u):
        return (x[0], x[1])

    def initial(t0, context):
        command = context.get("command")
        return list(command if command is not None else (0.0, 0.0)) * d

    states = [f"{s}[k-{j}]" for j in range(d, 0, -1) for s in ("uh", "ua")]
    return make_block(Kernel(output=output, update=update), COMMANDED_VOLTAGES, DELAYED_VOLTAGES,
                      states, name, "delay", feedthrough=False, initial_state=initial,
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

    def clip(u, low, high):
        return low if u < low else high if u > high else u

    if slew is None:
        def output(t, x, u):
            uh, ua = clip(u[0], -vh, vh), clip(u[1], -va, va)
            return (uh, ua, float(uh != u[0]), float(ua != u[1]))
        return make_block(Kernel(output=output), DELAYED_VOLTAGES,
                          CONTROL_INPUTS + SATURATION_FLAGS, (), name, "voltage_limit",
                          feedthrough=True, params=digital, dt=Ts)

    sh, sa = slew[0] * Ts, slew[1] * Ts

    def output(t, x, u):
        uh = clip(clip(u[0], x[0] - sh, x[0] + sh), -vh, vh)
        ua = clip(clip(u[1], x[1] - sa, x[1] + sa), -va, va)
        return (uh, ua, float(uh != u[0]), float(ua != u[1]))

    def update(t, x, u):
        return list(output(t, x, u)[:2])

    def initial(t0, context):
        command = context.get("command") or (0.0, 0.0)
        return [clip(command[0], -vh, vh), clip(command[1], -va, va)]

    return make_block(Kernel(output=output, update=update), DELAYED_VOLTAGES,
                      CONTROL_INPUTS + SATURATION_FLAGS, ("uh_applied", "ua_applied"), name,
                      "voltage_limit", feedthrough=True, initial_state=initial, params=digital,
                      dt=Ts)
