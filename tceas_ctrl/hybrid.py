"""Sampled-data simulation: the digital diagram at its samples, the plant in between.

:func:`simulate_sampled` closes a :class:`~tceas_ctrl.SampledLoop`. At every
sample ``t_k = t0 + k Ts``:

1. the digital diagram (compiled by :func:`tceas_ctrl.compile_loop`) reads
   the plant's true ``qh qa wh wa``, computes its outputs and its next state;
2. its ``uh ua`` are held (zero-order hold) while the continuous diagram,
   also compiled, is integrated from ``t_k`` to ``t_k + Ts`` by a fixed-step
   explicit Runge-Kutta method, ``substeps`` steps per period.

The sample loop runs on either back end of :func:`tceas_ctrl.evaluators.sampled_runner`
(Python, or numba: the same arithmetic in the same order), which both
return a :class:`~tceas_ctrl.evaluators.SampledTrace`; the output grid, the
checks and the messages are built here, once, from that trace.

Integrator, chosen by measurement (``benchmarks/bench_sampled.py``; the user
guide gives the figures): with the voltage held the plant alone is not stiff
(the eigenvalues of its Jacobian are a few 1/s in size, set by friction
slopes and the cylinder's geometry), so an explicit method with one step per
period is stable at any rate of interest. Classical RK4 with one step per
period is the default; halving its step changes the states by far less than
the tracking errors (the user guide gives the convergence table, and a test
checks the order). The midpoint rule (``method='rk2'``) is half the cost and
second order. Both are Butcher tableaux (:mod:`tceas_ctrl.tableaux`).

Blocks of time alone (reference, road and vehicle in closed form) are
tabulated for all stage times (the digital reference for all samples) ahead
in one vectorized call
(:meth:`~tceas_ctrl.engine.CompiledLoop.source_table`), so the road costs
nothing per step.
"""

import math

import control as ct
import numpy as np

from ._validation import MAX_GRID_POINTS, check_choice, uniform_grid
from .engine import compile_loop
from .errors import SimulationError
from .evaluators import SAMPLED_ENGINES, SampleSchedule, python_step, sampled_runner
from .program import check_params
from .tableaux import TABLEAUX
from .wiring import SampledLoop, check_initial_state, sampled_initial_state

__all__ = ["simulate_sampled", "check_samples", "SAMPLED_METHODS", "SAMPLED_ENGINES",
           "MAX_STAGE_POINTS"]

#: Fixed-step integrators of the continuous side: stages per step, order.
SAMPLED_METHODS = {name: (t.stages, t.order) for name, t in TABLEAUX.items()}

# a run is stopped as unstable once an angle leaves this band (rad): the controller
# would have left the cylinder's range long before
_ANGLE_BOUND = 10.0


def simulate_sampled(loop, T=10.0, *, dt=1e-3, t0=0.0, X0=None, theta_hat0=None,
                     method="rk4", substeps=1, engine="auto"):
    """Simulate a sampled-data loop from `t0` to `T`.

    Parameters
    ----------
    loop : SampledLoop
        From :func:`tceas_ctrl.sampled_loop`.
    T : float, optional
        End time, s (default 10).
    dt : float, optional
        Spacing of the output grid, s (default 1 ms); ``T - t0`` must be a
        whole multiple of it. Grid points between samples are reached by a
        partial step from the last sample, with the voltage held.
    t0 : float, optional
        Start time, s; the first sample.
    X0 : tuple of array_like, optional
        ``(x_continuous, x_digital)``; :func:`tceas_ctrl.sampled_initial_state`
        if omitted.
    theta_hat0 : array_like, shape (6,), optional
        Initial friction estimate, if `X0` is omitted.
    method : {'rk4', 'rk2'}, optional
        Fixed-step integrator of the continuous side (default ``'rk4'``).
    substeps : int, optional
        Steps per sample period (default 1).
    engine : {'auto', 'numba', 'compiled'}, optional
        ``'compiled'``: the sample loop in Python on the compiled diagrams;
        ``'numba'``: the whole sample loop compiled by numba
        (:class:`tceas_ctrl.jit_loop.JitSampledRun`; the same arithmetic in
        the same order, so the same numbers); ``'auto'`` (default): numba
        where it is installed and every block compiles (a seeded encoder
        noise does not). ``resp.solver['engine']`` says which ran.

    Returns
    -------
    control.TimeResponseData
        On the output grid: the continuous diagram's outputs (``qh qa wh wa``,
        friction and disturbance torques), the true tracking errors ``z1h,
        z1a`` (true angle minus the reference at that time, so that
        :func:`tceas_ctrl.tracking_metrics` reads them), the reference, and
        the digital signals as held since the last sample (``uh ua`` applied,
        ``qh_meas ... wh_est ...``, ``uh_cmd ...``, ``sat_h sat_a``,
        ``z1h_meas ...``, ``thetahat[i]``). States: the continuous ones.
        ``resp.sampled`` is a second :class:`control.TimeResponseData` with
        every digital signal at every sample (time ``t_k``). ``resp.solver`` records the method, the step, the
        number of samples and of right-hand-side evaluations.

    Raises
    ------
    SimulationError
        If a block raises, a signal becomes non-finite, or an angle (``qh``
        or ``qa``) leaves +-10 rad (an unstable loop); the message gives the
        time.
    ValueError, TypeError
        For a bad horizon, grid, initial state, method or step count.

    Examples
    --------
    >>> import tceas_ctrl as tc
    >>> loop = tc.sampled_loop("ARSTC", digital=tc.DigitalParams(rate=10000, encoder_bits=20))
    >>> resp = tc.simulate_sampled(loop, T=0.05)
    >>> resp.sampled.time.size, resp.time.size
    (500, 51)
    """
    if not isinstance(loop, SampledLoop):
        raise TypeError(f"loop = {loop!r} is not allowed: must be a SampledLoop "
                        "(tceas_ctrl.sampled_loop)")
    tableau = TABLEAUX[check_choice("method", method, tuple(TABLEAUX))]
    engine = check_choice("engine", engine, SAMPLED_ENGINES)
    if isinstance(substeps, bool) or not isinstance(substeps, (int, np.integer)) or substeps < 1:
        raise ValueError(f"substeps = {substeps!r} is not allowed: must be a whole number >= 1")
    check_params(loop.digital)
    check_params(loop.continuous)
    t0, T, grid = uniform_grid(t0, T, dt)
    n_samples = check_samples(loop.params.rate, T - t0, substeps, tableau.points)
    cont, dig = compile_loop(loop.continuous), compile_loop(loop.digital)
    xc0, xd0 = _initial_states(loop, cont, dig, t0, X0, theta_hat0)
    schedule = _schedule(loop, cont, dig, tableau, t0, n_samples, int(substeps))
    runner = sampled_runner(cont, dig, engine, tableau)
    trace = runner.run(schedule, xc0, xd0)
    _check_trace(loop, cont, schedule, trace)
    k_of = np.minimum(np.floor((grid - t0) / schedule.Ts + 1e-9).astype(int),
                      schedule.n_samples)         # the sample at or before each grid point
    X_grid, partial_evaluations = _on_grid(cont, tableau, schedule, trace, grid, k_of)
    for label, values, times in (("digital signal", trace.R.T, schedule.t0 + schedule.Ts
                                  * np.arange(schedule.n_samples)), ("state", X_grid, grid)):
        bad = ~np.all(np.isfinite(values), axis=0)
        if bad.any():
            i = int(np.argmax(bad))
            raise SimulationError(f"sampled simulation of {loop.name!r} gave a non-finite "
                                  f"{label} at t = {times[i]:.6g} s", float(times[i]))
    resp = _response(loop, cont, dig, grid, X_grid, schedule, trace.R.T,
                     np.minimum(k_of, schedule.n_samples - 1))
    resp.solver.update(method=tableau.name, substeps=schedule.substeps, engine=runner.engine,
                       nfev=schedule.n_samples * schedule.substeps * tableau.stages
                       + partial_evaluations)
    return resp


def _initial_states(loop, cont, dig, t0, X0, theta_hat0):
    """``(xc0, xd0)``: the default, or `X0` checked."""
    if X0 is None:
        return sampled_initial_state(loop, t0, theta_hat0)
    if theta_hat0 is not None:
        raise ValueError("give either X0 or theta_hat0, not both")
    try:
        xc0, xd0 = X0
    except (TypeError, ValueError):
        raise ValueError("X0 must be a pair (x_continuous, x_digital)") from None
    xc0, xd0 = np.asarray(xc0, dtype=float), np.asarray(xd0, dtype=float)
    for label, x, n in (("X0[0] (continuous)", xc0, cont.nstates),
                        ("X0[1] (digital)", xd0, dig.nstates)):
        if x.shape != (n,) or not np.all(np.isfinite(x)):
            raise ValueError(f"{label} has shape {x.shape}: must be {n} finite values")
    check_initial_state(loop.digital, xd0, name="X0[1]")
    return xc0, xd0


#: Stage times a sampled run may tabulate its sources at (samples x substeps x the
#: method's points): 8 bytes each per source signal.
MAX_STAGE_POINTS = 20_000_001


def check_samples(rate, duration, substeps=1, points=1):
    """Check that a sampled run of `duration` s at `rate` Hz can be held; its samples.

    Parameters
    ----------
    rate : float
        Sample rate, Hz.
    duration : float
        The run's length, s.
    substeps, points : int, optional
        Integration steps per sample period, and points per step of the
        method (its stage times).

    Returns
    -------
    int
        The number of samples.

    Raises
    ------
    ValueError
        If a sample period is longer than the run, if the run has more than
        :data:`~tceas_ctrl._validation.MAX_GRID_POINTS` samples (every sample
        of the digital signals is kept), or more than
        :data:`MAX_STAGE_POINTS` stage times; the message names the rate or
        the substeps.

    Examples
    --------
    >>> check_samples(10000.0, 1.0)
    10000
    """
    Ts = 1.0 / rate
    if Ts > duration:            # one step of Ts would integrate the plant past the end
        raise ValueError(f"the sample time {Ts:g} s (rate {rate:g} Hz) is longer than the run "
                         f"({duration:g} s): a run must hold a sample period; raise the rate "
                         "or the horizon")
    n_samples = max(1, math.ceil(duration / Ts - 1e-9))
    if n_samples > MAX_GRID_POINTS:
        raise ValueError(f"the rate {rate:g} Hz over a run of {duration:g} s gives {n_samples} "
                         f"samples, above the {MAX_GRID_POINTS} allowed (every sample of the "
                         "digital signals is kept): lower the rate or shorten the run")
    stages = n_samples * substeps * points
    if stages > MAX_STAGE_POINTS:
        raise ValueError(f"substeps = {substeps!r} at {rate:g} Hz over {duration:g} s gives "
                         f"{stages} stage times, above the {MAX_STAGE_POINTS} allowed (the "
                         "sources are tabulated at every one): use fewer substeps")
    return n_samples


def _schedule(loop, cont, dig, tableau, t0, n_samples, substeps):
    """The :class:`SampleSchedule` of a run: samples, step, tables and signal indices."""
    Ts = loop.Ts
    h, points = Ts / substeps, tableau.points
    stage_times = t0 + (h / points) * np.arange(n_samples * substeps * points + 1)
    return SampleSchedule(
        name=loop.name, t0=t0, Ts=Ts, h=h, substeps=substeps, n_samples=n_samples,
        n_digital_outputs=dig.noutputs, table_c=cont.source_table(stage_times),
        table_d=dig.source_table(t0 + Ts * np.arange(n_samples)),
        plant_index=tuple(cont.state_labels.index(f"plant_{s}") for s in dig.input_labels),
        iu=tuple(dig.output_labels.index(s) for s in ("uh", "ua")),
        angles=tuple(cont.state_labels.index(f"plant_{s}") for s in ("qh", "qa")),
        bound=_ANGLE_BOUND)


def _check_trace(loop, cont, schedule, trace):
    """Raise for a run stopped by a non-finite angle or one that left the band."""
    if not trace.status:
        return
    i = schedule.angles[trace.angle]
    name = cont.state_labels[i].split("_", 1)[1]
    t_fail = schedule.t0 + (trace.k + 1) * schedule.Ts
    if trace.status == 1:
        raise SimulationError(f"sampled simulation of {loop.name!r} gave a non-finite {name} "
                              f"at t = {t_fail:.6g} s", t_fail)
    raise SimulationError(f"sampled simulation of {loop.name!r} is unstable: {name} = "
                          f"{trace.X[trace.k + 1, i]:.3g} rad at t = {t_fail:.6g} s", t_fail)


def _on_grid(cont, tableau, schedule, trace, grid, k_of):
    """The continuous states on the output grid, and the evaluations of the partial steps.

    A grid point between samples is reached by a partial step from the last
    sample with the voltage held: the same stepper, steps of at most ``h``,
    the sources tabulated for its stage times.
    """
    t0, Ts, h = schedule.t0, schedule.Ts, schedule.h
    lag = grid - (t0 + k_of * Ts)
    lag[np.abs(lag) < 1e-9 * Ts] = 0.0
    X_grid, evaluations = np.empty((cont.nstates, grid.size)), 0
    f, steps = cont.generated(tabulated=True), {}      # one stepper per partial step length
    for g, (k, tau) in enumerate(zip(k_of, lag)):
        x = trace.X[k].tolist()
        if tau != 0.0:
            t, n = t0 + k * Ts, max(1, math.ceil(tau / h - 1e-9))
            step_h = tau / n
            if step_h not in steps:
                steps[step_h] = python_step(tableau, f, step_h)
            step = steps[step_h]
            table = [tuple(c) for c in cont.source_table(
                t + (step_h / tableau.points) * np.arange(n * tableau.points + 1)).T]
            u = tuple(trace.R[k, i] for i in schedule.iu)
            try:
                for j in range(n):
                    m = j * tableau.points
                    x = step(t + j * step_h, x, u, *table[m:m + tableau.points + 1])
            except Exception as exc:
                raise SimulationError(f"sampled simulation of {schedule.name!r} raised "
                                      f"{type(exc).__name__} at t = {t:.6g} s: {exc}", t) from exc
            evaluations += n * tableau.stages
        X_grid[:, g] = x
    return X_grid, evaluations


def _response(loop, cont, dig, grid, X_grid, schedule, sampled, k_of):
    held = sampled[:, k_of]
    labels = dig.output_labels
    U_grid = held[[labels.index("uh"), labels.index("ua")]]
    Y_cont = cont.outputs(grid, X_grid, U_grid)
    reference = loop.reference
    xdh, xda, vdh, vda, adh, ada = (np.broadcast_to(np.asarray(v, dtype=float), grid.shape)
                                    for v in reference.evaluate_many(grid))
    reference_values = {"xdh": xdh, "xda": xda, "vdh": vdh, "vda": vda, "adh": adh, "ada": ada}
    c_labels = cont.output_labels
    z1 = [Y_cont[c_labels.index("qh")] - xdh, Y_cont[c_labels.index("qa")] - xda]
    out_labels = list(c_labels) + ["z1h", "z1a"]
    rows = list(Y_cont) + z1
    for i, label in enumerate(labels):
        out_labels.append(label)
        rows.append(reference_values[label] if label in reference_values else held[i])
    resp = ct.TimeResponseData(
        grid, np.array(rows), X_grid, None, issiso=False, output_labels=out_labels,
        state_labels=cont.state_labels, sysname=loop.name, return_x=True,
        title="Sampled-data response for " + loop.name, plot_inputs=False)
    sample_times = schedule.t0 + schedule.Ts * np.arange(schedule.n_samples)
    resp.sampled = ct.TimeResponseData(
        sample_times, sampled, None, None, issiso=False, output_labels=list(labels),
        sysname=loop.name, title="Digital signals of " + loop.name, plot_inputs=False)
    resp.solver = {"step": schedule.h, "Ts": schedule.Ts, "samples": schedule.n_samples}
    return resp
