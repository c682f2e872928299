"""Linear analysis of the sampled-data loop, exactly in discrete time.

At an operating point:

* the continuous diagram (plant, friction, disturbance) is linearized with
  :func:`control.linearize` (``copy_names=True``) at the state and the held
  voltage, and discretized with the zero-order hold at ``Ts``
  (:func:`control.sample_system`, ``method='zoh'``: the matrix exponential,
  exact for a held input);
* the digital diagram (encoder, speed estimator, controller, adaptation,
  delay, voltage limit) is linearized as the discrete-time system it is; the
  computation delay is in it as ``z**-d`` (its delay line), not as the
  ``Ts / 2`` approximation of :func:`~tceas_ctrl.linear.zoh_sample_rate`;
* the two are closed by name: the closed-loop poles are the eigenvalues of
  its state matrix (stable when all lie inside the unit circle), and
  breaking the loop at a plant input gives the discrete loop transfer whose
  margins :func:`~tceas_ctrl.linear.loop_margins` computes on the unit
  circle up to the Nyquist frequency.

The encoder's rounding and the voltage limit are not linear: the analysis
uses exact angles and an inactive limit (the limit's slope is 1 inside it).
The adaptation is linearized with its estimates inside the box (at the true
friction), where the projection is inactive.

:func:`critical_sample_rate` bisects on the rate for the lowest at which
the loop is stable; :func:`simulated_critical_rate` does the same on
nonlinear runs of :func:`tceas_ctrl.simulate_sampled`.
"""

import math
from dataclasses import dataclass, replace

import control as ct
import numpy as np

from .._validation import check_range
from ..blocks import PLANT_STATES
from ..controllers import controller_block, is_user_controller
from ..params import DigitalParams, FrictionParams
from ..wiring import blocks_by_role, sampled_initial_state, sampled_loop
from .linearize import _interconnect, _rebuild
from .margins import is_stable, loop_margins
from .points import _ramp

__all__ = ["SampledPoint", "sampled_point", "sampled_linear_loop", "sampled_poles",
           "sampled_loop_transfer", "sampled_margins", "critical_sample_rate",
           "simulated_critical_rate"]


@dataclass
class SampledPoint:
    """A sampled-data loop at a sample instant: the loop, the time, both states, the voltage.

    Attributes
    ----------
    loop : SampledLoop
    t : float
    x_continuous, x_digital : ndarray
    u : ndarray, shape (2,)
        The held voltage ``uh, ua`` at the point.
    label : str
    """

    loop: object
    t: float
    x_continuous: np.ndarray
    x_digital: np.ndarray
    u: np.ndarray
    label: str = ""


def sampled_point(controller="ARSTC", digital=None, qh=0.1, qa=0.6, wh=0.0, wa=0.0,
                  label=None, **loop_kwargs):
    """A sampled-data loop sitting on the ramp ``x1d(t) = q + qdot t`` at ``t = 0``.

    The discrete counterpart of :func:`~tceas_ctrl.linear.frozen_point`:
    zero tracking error, the estimates at the true friction (inside the
    box), the delay line holding the command.

    Parameters
    ----------
    controller : {'ARSTC', 'ARSC', 'ARC'}, str or block
        One of the paper's; yours as ``"module:function"``, a function that
        takes ``digital`` and returns a discrete-time controller block at
        ``digital.Ts`` (see :mod:`tceas_ctrl.controllers`; then
        :func:`critical_sample_rate` can vary the rate); or such a block.
    digital : DigitalParams, optional
        The encoder is taken as exact (no rounding, no noise) whatever it says.
    qh, qa : float
        Angles, rad.
    wh, wa : float
        Speeds, rad/s.
    label : str, optional
    **loop_kwargs
        Passed to :func:`tceas_ctrl.sampled_loop` (gains, parameters, ...).

    Returns
    -------
    SampledPoint
    """
    q, w, ramp = _ramp(qh, qa, wh, wa)
    # the linear analysis takes exact angles: the encoder's rounding has no derivative
    digital = replace(digital or DigitalParams(), encoder_bits=None, encoder_noise=0.0)
    if is_user_controller(controller):
        controller = controller_block(controller, digital=digital)
    loop = sampled_loop(controller, ramp, digital=digital, **loop_kwargs)
    theta = None                 # the adaptation, if any, at the true friction
    if blocks_by_role(loop.digital, "adaptation"):
        theta = (loop_kwargs.get("friction_params") or FrictionParams()).theta
    xc, xd = sampled_initial_state(loop, 0.0, theta_hat0=theta)
    digital_in = [xc[PLANT_STATES.index(s)] for s in loop.digital.input_labels]
    y = loop.digital.output(0.0, xd, digital_in)
    u = np.array([y[loop.digital.output_labels.index(s)] for s in ("uh", "ua")], dtype=float)
    label = label or (f"{loop.name} at {loop.params.rate:g} Hz, qh={q[0]:g} qa={q[1]:g} "
                      f"wh={w[0]:g} wa={w[1]:g}")
    return SampledPoint(loop, 0.0, xc, xd, u, label)


def _linear_parts(point, eps=1e-7):
    """``(plant, controller)``: the discretized plant and the linear digital diagram."""
    loop, Ts = point.loop, point.loop.Ts
    plant_c = ct.linearize(loop.continuous, point.x_continuous, point.u, t=point.t, eps=eps,
                           copy_names=True, name="plant")
    plant = ct.sample_system(_rebuild(plant_c, outputs=PLANT_STATES), Ts, method="zoh",
                             copy_names=True, name="plant")
    u_in = [point.x_continuous[PLANT_STATES.index(s)] for s in loop.digital.input_labels]
    controller = ct.linearize(loop.digital, point.x_digital, u_in, t=point.t, eps=eps,
                              copy_names=True, name="digital")
    return plant, _rebuild(controller, outputs=("uh", "ua"))


def _closed_matrices(plant, controller):
    """``(A, C)`` of plant and controller closed by name, no external inputs.

    The discretized plant has no feedthrough (its outputs are states), so
    ``y = Cp xp``, ``u = Cc xc + Dc y`` and the loop has no algebraic part.
    ``C`` stacks the plant's outputs, then the controller's ``uh, ua``.
    """
    select = np.array([[1.0 if p == s else 0.0 for p in plant.output_labels]
                       for s in controller.input_labels]).reshape(controller.ninputs,
                                                                  plant.noutputs)
    order = [controller.output_labels.index(s) for s in plant.input_labels]
    Ap, Bp, Cp = np.asarray(plant.A), np.asarray(plant.B), np.asarray(plant.C)
    Ac, Bc = np.asarray(controller.A), np.asarray(controller.B)
    Cc, Dc = np.asarray(controller.C)[order], np.asarray(controller.D)[order]
    if np.any(np.asarray(plant.D)):
        raise ValueError("the discretized plant has feedthrough; its outputs must be states")
    Y = select @ Cp                                   # controller inputs from the plant state
    A = np.block([[Ap + Bp @ Dc @ Y, Bp @ Cc], [Bc @ Y, Ac]])
    C = np.block([[Cp, np.zeros((Cp.shape[0], Ac.shape[0]))], [Dc @ Y, Cc]])
    return A, C


def sampled_linear_loop(point):
    """The sampled-data loop linearized at `point`: a discrete-time StateSpace.

    States: the plant's at the samples, then the digital diagram's. No
    inputs (the reference and disturbances are constants here); outputs the
    plant's ``qh qa wh wa`` and the voltages ``uh ua``.
    """
    plant, controller = _linear_parts(point)
    A, C = _closed_matrices(plant, controller)
    return ct.ss(A, np.zeros((A.shape[0], 0)), C, np.zeros((C.shape[0], 0)), plant.dt,
                 outputs=list(plant.output_labels) + list(plant.input_labels),
                 states=list(plant.state_labels) + list(controller.state_labels),
                 name=f"{point.loop.name}_linear")


def sampled_poles(point):
    """Closed-loop poles (``z``) of the linearized sampled-data loop at `point`.

    Returns
    -------
    ndarray of complex
        Stable when every ``|z| < 1``.
    """
    return np.linalg.eigvals(_closed_matrices(*_linear_parts(point))[0])


def sampled_loop_transfer(point, at="uh"):
    """The discrete loop transfer ``L(z)`` broken at the plant input `at`, other axis closed.

    Returns
    -------
    control.StateSpace
        Discrete-time SISO, input ``{at}_in``, output ``{at}``; ``1 + L = 0``
        closes the loop.
    """
    if at not in ("uh", "ua"):
        raise ValueError(f"at = {at!r} is not allowed: must be 'uh' or 'ua'")
    plant, controller = _linear_parts(point)
    return _interconnect([_rebuild(plant, inputs={at: f"{at}_in"}), controller], [f"{at}_in"],
                         [at], f"L_{at}_sampled", plant.dt, sign=-1.0)


def sampled_margins(point, at="uh", points=4000):
    """Discrete-time margins of the loop broken at `at`, on the unit circle up to Nyquist.

    Returns
    -------
    LoopMargins
        As :func:`~tceas_ctrl.linear.loop_margins`; the delay margin is in
        seconds (``phase_margin / gain_crossover``).
    """
    L = sampled_loop_transfer(point, at)
    nyquist = math.pi / L.dt
    omega = np.logspace(-1, math.log10(nyquist * (1 - 1e-6)), int(points))
    return loop_margins(L, omega)


def _bisect(stable, low, high, rtol):
    """Lowest rate in ``[low, high]`` at which ``stable(rate)``, by bisection on log(rate)."""
    low = check_range("low", low, 0.0, low_open=True, unit="Hz")
    high = check_range("high", high, low, low_open=True, unit="Hz")
    rtol = check_range("rtol", rtol, 0.0, 1.0, low_open=True)
    if not stable(high):
        return math.inf
    if stable(low):
        return low
    while high / low > 1.0 + rtol:
        mid = math.sqrt(low * high)
        if stable(mid):
            high = mid
        else:
            low = mid
    return high


def critical_sample_rate(controller="ARSTC", delay_samples=0, *, qh=0.1, qa=0.6, low=100.0,
                         high=1e6, rtol=1e-3, **loop_kwargs):
    """The lowest sample rate at which the linearized sampled-data loop is stable, Hz.

    Exact sampled angles and speeds, no voltage limit, the given delay;
    stability from the closed-loop poles in discrete time, bisected on the
    rate to the relative tolerance `rtol`.

    Parameters
    ----------
    controller : {'ARSTC', 'ARSC', 'ARC'} or str
        One of the paper's, or yours as ``"module:function"`` (see
        :func:`sampled_point`: the function makes the block at each rate).
    delay_samples : int, optional
    qh, qa : float, optional
        Operating angles, rad (at rest).
    low, high : float, optional
        The bracket, Hz.
    rtol : float, optional
    **loop_kwargs
        Passed to :func:`tceas_ctrl.sampled_loop` (e.g. ``gains``).

    Returns
    -------
    float
        Hz; ``low`` if stable there already, inf if unstable even at ``high``.

    Notes
    -----
    Assumes the loop, once stable, stays stable at every higher rate (true
    of these loops: they are stable in continuous time).
    """
    def stable(rate):
        point = sampled_point(controller, DigitalParams(rate=rate, delay_samples=delay_samples),
                              qh=qh, qa=qa, **loop_kwargs)
        adaptation = blocks_by_role(point.loop.digital, "adaptation")
        return is_stable(sampled_poles(point), integrators=sum(b.nstates for b, *_ in adaptation))

    return _bisect(stable, low, high, rtol)


def simulated_critical_rate(controller="ARSTC", delay_samples=0, *, reference="positioning",
                            low=1000.0, high=1e5, rtol=0.01, samples=3000, kick=1e-5,
                            **loop_kwargs):
    """The lowest sample rate at which nonlinear sampled runs stay stable, Hz.

    Each probe runs :func:`tceas_ctrl.simulate_sampled` on `reference` for
    `samples` periods from the reference's start with both angles kicked by
    `kick` rad; the loop counts as stable if the run completes and the
    tracking error over its last quarter is below the kick (it has decayed),
    unstable if it grows or the run fails (:class:`~tceas_ctrl.SimulationError`).

    Returns
    -------
    float
        Hz, to the relative tolerance `rtol`; inf if unstable at `high`.
    """
    from ..hybrid import simulate_sampled
    from ..simulation import SimulationError

    kick = check_range("kick", kick, 0.0, low_open=True, unit="rad")
    samples = int(check_range("samples", samples, 400.0, unit="samples"))

    def stable(rate):
        loop = sampled_loop(controller, reference,
                            digital=DigitalParams(rate=rate, delay_samples=delay_samples),
                            **loop_kwargs)
        xc, xd = sampled_initial_state(loop)
        xc = xc.copy()
        xc[:2] += kick
        T = samples / rate
        try:
            resp = simulate_sampled(loop, T=T, dt=T / 400, X0=(xc, xd))
        except SimulationError:
            return False
        tail = slice(300, None)
        error = max(np.abs(resp.outputs["z1h"][tail]).max(),
                    np.abs(resp.outputs["z1a"][tail]).max())
        return bool(error < kick)

    return _bisect(stable, low, high, rtol)
