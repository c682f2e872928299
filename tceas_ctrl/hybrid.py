"""Sampled-data simulation: the digital diagram at its samples, the plant in between.

:func:`simulate_sampled` closes a :class:`~tceas_ctrl.SampledLoop`. At every
sample ``t_k = t0 + k Ts``:

1. the digital diagram (compiled by :func:`tceas_ctrl.compile_loop`) reads
   the plant's true ``qh qa wh wa``, computes its outputs and its next state;
2. its ``uh ua`` are held (zero-order hold) while the continuous diagram,
   also compiled, is integrated from ``t_k`` to ``t_k + Ts`` by a fixed-step
   explicit Runge-Kutta method, ``substeps`` steps per period.

Integrator, chosen by measurement (``benchmarks/bench_sampled.py``; the user
guide gives the figures): with the voltage held the plant alone is not stiff
(the eigenvalues of its Jacobian are a few 1/s in size, set by friction
slopes and the cylinder's geometry), so an explicit method with one step per
period is stable at any rate of interest. Classical RK4 with one step per
period is the default; halving its step changes the states by far less than
the tracking errors (the user guide gives the convergence table, and a test
checks the order). The midpoint rule (``method='rk2'``) is half the cost and
second order.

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
from .simulation import SimulationError
from .wiring import SampledLoop, check_initial_state, sampled_initial_state

__all__ = ["simulate_sampled", "SAMPLED_METHODS", "SAMPLED_ENGINES"]

#: Fixed-step integrators of the continuous side: stages per step, order.
SAMPLED_METHODS = {"rk4": (4, 4), "rk2": (2, 2)}

# a run is stopped as unstable once an angle leaves this band (rad): the controller
# would have left the cylinder's range long before
_ANGLE_BOUND = 10.0


def _stepper(f, method, h):
    """One fixed step ``x -> x(t + h)`` with held inputs ``u`` and tabulated sources."""
    half = 0.5 * h
    sixth = h / 6.0
    if method == "rk4":
        def step(t, x, u, s0, s1, s2):
            k1 = f(t, x, u, s0)
            k2 = f(t + half, [a + half * b for a, b in zip(x, k1)], u, s1)
            k3 = f(t + half, [a + half * b for a, b in zip(x, k2)], u, s1)
            k4 = f(t + h, [a + h * b for a, b in zip(x, k3)], u, s2)
            return [a + sixth * (b + 2.0 * (c + d) + e)
                    for a, b, c, d, e in zip(x, k1, k2, k3, k4)]
    else:
        def step(t, x, u, s0, s1, s2):
            k1 = f(t, x, u, s0)
            k2 = f(t + half, [a + half * b for a, b in zip(x, k1)], u, s1)
            return [a + h * b for a, b in zip(x, k2)]
    return step


#: Engines of :func:`simulate_sampled`.
SAMPLED_ENGINES = ("auto", "numba", "compiled")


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
    method = check_choice("method", method, tuple(SAMPLED_METHODS))
    engine = check_choice("engine", engine, SAMPLED_ENGINES)
    if isinstance(substeps, bool) or not isinstance(substeps, (int, np.integer)) or substeps < 1:
        raise ValueError(f"substeps = {substeps!r} is not allowed: must be a whole number >= 1")
    substeps = int(substeps)
    t0, T, grid = uniform_grid(t0, T, dt)
    Ts = loop.Ts
    n_samples = max(1, math.ceil((T - t0) / Ts - 1e-9))
    if n_samples > MAX_GRID_POINTS:
        raise ValueError(f"T - t0 = {T - t0!r} s at {1.0 / Ts:g} Hz gives {n_samples} samples, "
                         f"above the {MAX_GRID_POINTS} allowed (every sample of the digital "
                         "signals is kept, and the sources are tabulated for every stage): "
                         "split the run")

    cont, dig = compile_loop(loop.continuous), compile_loop(loop.digital)
    if X0 is None:
        xc0, xd0 = sampled_initial_state(loop, t0, theta_hat0)
    else:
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

    # which continuous outputs the digital diagram reads, and where u h/a come from
    plant_index = [cont.state_labels.index(f"plant_{s}") for s in dig.input_labels]
    iu = [dig.output_labels.index(s) for s in ("uh", "ua")]
    angles = [(s, cont.state_labels.index(f"plant_{s}")) for s in ("qh", "qa")]
    f = cont.generated(tabulated=True)
    d_step = dig.generated(tabulated=True, outputs=True)
    h = Ts / substeps
    step = _stepper(f, method, h)
    stages = 2 * substeps          # half-steps per period
    stage_times = t0 + (0.5 * h) * np.arange(n_samples * stages + 1)
    stage_table = cont.source_table(stage_times)             # (outputs, stage times)
    sample_table = dig.source_table(t0 + Ts * np.arange(n_samples))

    # sample index at or before each grid point (n_samples: the end state), and the
    # time since that sample
    k_of = np.minimum(np.floor((grid - t0) / Ts + 1e-9).astype(int), n_samples)
    lag = grid - (t0 + k_of * Ts)
    lag[np.abs(lag) < 1e-9 * Ts] = 0.0
    partial_evaluations = [0]
    X_grid = np.empty((cont.nstates, grid.size))
    g = 0                         # next grid point to fill

    fast = _jitted_run(cont, dig, engine)
    if fast is not None:
        try:
            X_samples, records, status, k_stop, a_stop = fast.run(
                xc0, xd0, t0, Ts, h, substeps, method == "rk4", stage_table.T, sample_table.T,
                plant_index, iu,
                [i for _, i in angles], _ANGLE_BOUND, n_samples, dig.noutputs)
        except Exception as exc:
            if type(exc).__module__.startswith("numba"):
                raise                # a compilation error: the engine's, not the loop's
            # compiled code raises without context: the Python loop says where and why
            simulate_sampled(loop, T, dt=dt, t0=t0, X0=(xc0, xd0), method=method,
                             substeps=substeps, engine="compiled")
            raise                    # the Python loop ran: report the compiled one's error
        if status:
            name, i = angles[a_stop]
            t_fail = t0 + (k_stop + 1) * Ts
            value = X_samples[k_stop + 1, i]
            if status == 1:
                raise SimulationError(f"sampled simulation of {loop.name!r} gave a "
                                      f"non-finite {name} at t = {t_fail:.6g} s", t_fail)
            raise SimulationError(f"sampled simulation of {loop.name!r} is unstable: {name} = "
                                  f"{value:.3g} rad at t = {t_fail:.6g} s", t_fail)
        for g in range(grid.size):
            k = k_of[g]
            if lag[g] == 0.0:
                X_grid[:, g] = X_samples[k]
            else:
                u = (records[k, iu[0]], records[k, iu[1]])
                X_grid[:, g] = _partial(cont, f, method, t0 + k * Ts, X_samples[k].tolist(), u,
                                        lag[g], h, partial_evaluations)
        return _finish(loop, cont, dig, grid, X_grid, k_of, records.T, t0, Ts, method,
                       substeps, n_samples, partial_evaluations[0], "numba")

    table = [tuple(col) for col in stage_table.T]
    d_table = [tuple(col) for col in sample_table.T]
    xc, xd = xc0.tolist(), xd0.tolist()
    records = []
    t = t0
    try:
        for k in range(n_samples):
            t = t0 + k * Ts
            xd_next, yd = d_step(t, xd, tuple(xc[i] for i in plant_index), d_table[k])
            records.append(yd)
            u = (yd[iu[0]], yd[iu[1]])
            while g < grid.size and k_of[g] == k:      # grid points in this period
                X_grid[:, g] = xc if lag[g] == 0.0 else _partial(
                    cont, f, method, t, xc, u, lag[g], h, partial_evaluations)
                g += 1
            base = k * stages
            x = xc
            for j in range(substeps):
                i = base + 2 * j
                x = step(t + j * h, x, u, table[i], table[i + 1], table[i + 2])
            xc, xd = x, xd_next
            for name, i in angles:
                if xc[i] != xc[i]:
                    raise SimulationError(f"sampled simulation of {loop.name!r} gave a "
                                          f"non-finite {name} at t = {t + Ts:.6g} s", t + Ts)
                if not -_ANGLE_BOUND < xc[i] < _ANGLE_BOUND:
                    raise SimulationError(
                        f"sampled simulation of {loop.name!r} is unstable: {name} = "
                        f"{xc[i]:.3g} rad at t = {t + Ts:.6g} s", t + Ts)
        t = t0 + n_samples * Ts
        while g < grid.size:            # the end point, on the last sample
            X_grid[:, g] = xc
            g += 1
    except SimulationError:
        raise
    except Exception as exc:
        raise SimulationError(f"sampled simulation of {loop.name!r} raised "
                              f"{type(exc).__name__} at t = {t:.6g} s: {exc}", t) from exc

    return _finish(loop, cont, dig, grid, X_grid, k_of, np.array(records, dtype=float).T, t0,
                   Ts, method, substeps, n_samples, partial_evaluations[0], "compiled")


def _jitted_run(cont, dig, engine):
    """The numba sample loop for `engine` (:func:`tceas_ctrl.jit_loop.select`)."""
    if engine == "compiled":
        return None                      # no import of the numba machinery at all
    from .jit_loop import JitSampledRun, select
    return select(engine, lambda: JitSampledRun(cont, dig))


def _finish(loop, cont, dig, grid, X_grid, k_of, sampled, t0, Ts, method, substeps, n_samples,
            partial_evaluations, engine):
    """Check the signals for NaN and make the response."""
    for label, values, times in (("digital signal", sampled, t0 + Ts * np.arange(n_samples)),
                                 ("state", X_grid, grid)):
        bad = ~np.all(np.isfinite(values), axis=0)
        if bad.any():
            i = int(np.argmax(bad))
            raise SimulationError(f"sampled simulation of {loop.name!r} gave a non-finite "
                                  f"{label} at t = {times[i]:.6g} s", float(times[i]))
    resp = _response(loop, cont, dig, grid, X_grid, np.minimum(k_of, n_samples - 1), sampled,
                     t0, Ts, method, substeps, n_samples)
    resp.solver["nfev"] += partial_evaluations
    resp.solver["engine"] = engine
    return resp


def _partial(cont, f, method, t, x, u, tau, h, counter):
    """State at ``t + tau`` (``0 < tau < Ts``) by the same steps, of at most `h`.

    The sources are tabulated for these stage times only; `f` is the
    tabulated right-hand side the periods use.
    """
    n = max(1, math.ceil(tau / h - 1e-9))
    counter[0] += n * SAMPLED_METHODS[method][0]
    step_h = tau / n
    step = _stepper(f, method, step_h)
    table = [tuple(col) for col in cont.source_table(t + 0.5 * step_h * np.arange(2 * n + 1)).T]
    for j in range(n):
        x = step(t + j * step_h, x, u, table[2 * j], table[2 * j + 1], table[2 * j + 2])
    return x


def _response(loop, cont, dig, grid, X_grid, k_of, sampled, t0, Ts, method, substeps,
              n_samples):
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
        title="Sampled-data response for " + loop.name)
    sample_times = t0 + Ts * np.arange(n_samples)
    resp.sampled = ct.TimeResponseData(
        sample_times, sampled, None, None, issiso=False, output_labels=list(labels),
        sysname=loop.name, title="Digital signals of " + loop.name)
    resp.solver = {"method": method, "substeps": substeps, "step": Ts / substeps, "Ts": Ts,
                   "samples": n_samples,
                   "nfev": n_samples * substeps * SAMPLED_METHODS[method][0]}
    return resp
