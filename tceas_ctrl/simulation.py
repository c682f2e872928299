"""Nonlinear simulation of a loop: the compiled engine, or python-control's interconnect.

:func:`simulate` is a generic solver wrapper. By default it integrates the
loop compiled by :func:`tceas_ctrl.engine.compile_loop` (every block
evaluated once per call, in signal order; compiled to machine code by
:mod:`tceas_ctrl.jit_loop` where numba is installed) and reconstructs the
outputs in one vectorized pass; ``engine="interconnect"`` runs the same
diagram through :func:`control.input_output_response` instead. All return
the same :class:`control.TimeResponseData` (labels, and values to the
solver's tolerance). What a loop's blocks are (initial state, kinds of state
for the tolerances) comes from the wiring layer, :mod:`tceas_ctrl.wiring`.

The driver is one loop: the options are resolved once into a
:class:`~tceas_ctrl.solver_plan.SolverPlan`, the engine into an
:class:`~tceas_ctrl.evaluators.Evaluator`, and each attempt of the plan is
integrated in turn (:func:`tceas_ctrl.integrators.integrate`) until one
finishes; failures become a :class:`SimulationError` in one place.

Solver choice, by measurement (``benchmarks/bench_solvers.py`` prints the
figures; the user guide gives them):

* The paper's gains put the closed-loop poles at -2200, -3600, -5000 and
  -8500 rad/s while the reference moves on a time scale of a second: the
  loop is stiff. Explicit methods are held to steps of a few tenths of a
  millisecond by stability alone.
* The default, wherever numba and SUNDIALS are installed (the ``fast``
  extra) and every block has a compiled form, is SUNDIALS' CVODE (BDF,
  variable order, dense Newton) running in machine code
  (:mod:`tceas_ctrl.jit_cvode`): the right-hand side and its exact
  Jacobian, traced from the kernels by CasADi (:mod:`tceas_ctrl.symbolic`),
  are numba callbacks, and the driver calls ``CVode`` from one output point
  to the next without Python. Measured (``benchmarks/bench_solvers.py``,
  2026-12-21): the paper's twelve 10 s runs take 0.91 s with CVODE at its
  default tolerances, 1.88 s with LSODA through odeint, 4.4 s with BDF; a
  disturbance-free run about 900 evaluations and 14 Jacobians against
  13 000 evaluations for LSODA; CVODE finishes the calibrated road on which
  both LSODA drivers stall. Its default tolerances are a tenth of
  :data:`DEFAULT_SOLVER`'s (:data:`tceas_ctrl.solver_plan.CVODE_TOLERANCE_FACTOR`):
  at the shared ones the twelve 10 s runs keep the convergence rule (0.82 %
  at worst) but 1 s runs do not (2.4 %); at a tenth, tightening tenfold
  moves no metric of the twelve runs by more than 0.093 %. A run it cannot finish falls back to the next method
  (odeint, then BDF), and ``resp.solver['fallback_from']`` says why; where
  it cannot run at all, ``resp.solver['cvode_unavailable']`` says why.
* Without it, the default is LSODA driven by :func:`scipy.integrate.odeint`: the
  ODEPACK code of ``solve_ivp(method='LSODA')``, but with its step loop in
  Fortran, so a step costs a few microseconds instead of SciPy's tens of
  microseconds of Python step logic, which dominated every run once the
  right-hand side was compiled. It uses its own finite-difference Jacobian,
  refreshed as it needs (with the constant one some road runs took 40 times
  more steps). ODEPACK is not re-entrant, so odeint runs one at a time per
  process (a lock; processes run in parallel).
* LSODA's switch between its stiff and non-stiff methods can stall on large
  disturbances (the calibrated road: excess work near 0.44 s). A run with
  the default method on which LSODA fails is integrated again with BDF
  (the ``fallback``), with a finite-difference Jacobian taken once at the
  start (:func:`constant_jacobian`; the controller cancels the model, so the
  closed-loop Jacobian is nearly constant) and its Newton matrix factored
  through LAPACK directly (:class:`tceas_ctrl._compat.DirectLU`).
* The tracking errors are tiny (1e-11 to 1e-7 rad) beside angles of up to
  0.6 rad, so the tolerances must be absolute and per state kind
  (:func:`tceas_ctrl.state_kinds`): an error ``dw`` in a speed reaches the
  angle error as ``dw / k1``, so speeds get a looser tolerance than angles;
  vehicle states reach it only through the hull accelerations and get a
  much looser one; estimates get one proportional to ``Gamma``. A single
  tight tolerance on everything puts some states' tolerance below the
  roundoff of their derivative (``eps |q| k1 (k2 + k2s)``, about 4e-9
  rad/s^2 for the speeds, ``Gamma`` times that over ``M`` for the
  estimates), where the implicit solvers stall.
* With LSODA at the defaults, tightening every tolerance tenfold changes
  ``Me``, ``Ae``, ``Se`` of the paper's twelve runs (two commands, three
  controllers, with and without the road) by at most 0.23 % (2026-12-21;
  0.26 % on 2026-12-15), and they stay within 0.23 % of the 0.1 release's
  tables (the test suite checks the positioning and servo runs; the
  benchmark all of them). Tenfold looser tolerances fail that rule (a
  disturbance-free metric moves by 3.2 %).
"""

import numpy as np
import control as ct

from ._validation import as_real, check_choice, uniform_grid
from .engine import compile_loop
from .errors import SimulationError
from .evaluators import ENGINES, continuous_evaluator
from .integrators import Watch, integrate
from .program import check_params
from .params import AdaptationParams, ControllerGains
from .solver_plan import DEFAULT_SOLVER, solver_plan
from .wiring import blocks_by_role, check_initial_state, initial_state

__all__ = ["simulate", "constant_jacobian", "SimulationError", "DEFAULT_SOLVER", "ENGINES"]

#: Right-hand-side evaluations per output point after which an odeint run counts as
#: stalled (a normal run needs 1 to 4; measured: one campaign draw ground on for 350 s
#: without reaching the per-interval limit). The default then falls back to BDF.
ODEINT_MAX_EVALUATIONS_PER_POINT = 50


def constant_jacobian(sys, t0, X0, U=None):
    """Finite-difference Jacobian of the right-hand side of `sys` at ``(t0, X0)``.

    With the model cancelled by the controller the closed-loop Jacobian is
    dominated by the constant error dynamics (``-k1``, ``-(k2 + k2s)``), so
    this matrix serves the implicit solvers' Newton iterations along the
    whole run. It only steers Newton's method: the accuracy of the solution
    is set by the error control, whatever the matrix.

    Returns
    -------
    ndarray, shape (sys.nstates, sys.nstates)
    """
    u = _constant_input(sys, 0.0 if U is None else U)
    return compile_loop(sys).jacobian(as_real("t0", t0), X0, u)


def _numbers(name, value):
    """`value` as a float array, or a ValueError that names it (not numpy's bare message)."""
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise ValueError(f"{name} = {value!r} is not allowed: must be numbers (a constant, one "
                         "value per input, or values on the output grid)") from None


def _constant_input(sys, U):
    values = _numbers("U", U)
    if sys.ninputs == 0 and np.any(values != 0.0):
        raise ValueError(f"U = {U!r} is not allowed: {sys.name!r} has no inputs")
    if values.ndim == 0:
        return np.full(sys.ninputs, float(values))
    if values.shape != (sys.ninputs,) or not np.all(np.isfinite(values)):
        raise ValueError(f"U has shape {values.shape}: must be a constant, or {sys.ninputs} "
                         f"finite values (inputs {sys.input_labels})")
    return values


def _input_grid(sys, U, timepts):
    """`U` on the output grid, shape (ninputs, n): a constant, one value per input, or a grid."""
    values = _numbers("U", U)
    if values.ndim != 2:
        return np.repeat(_constant_input(sys, U).reshape(-1, 1), timepts.size, axis=1)
    if sys.ninputs == 0 and np.any(values != 0.0):
        raise ValueError(f"U = {U!r} is not allowed: {sys.name!r} has no inputs")
    if values.shape != (sys.ninputs, timepts.size) or not np.all(np.isfinite(values)):
        raise ValueError(f"U has shape {values.shape}: must be a constant, {sys.ninputs} "
                         f"finite values, or finite values of shape ({sys.ninputs}, "
                         f"{timepts.size}) on the output grid")
    return values


def _interpolated(timepts, grid):
    """``u(t)``, linear between the grid points, as python-control interpolates inputs.

    None if the inputs are constant (the caller binds them once).
    """
    if grid.shape[0] == 0 or np.all(grid == grid[:, :1]):
        return None
    last = timepts.size - 1

    def u(t):
        k = min(max(int(np.searchsorted(timepts, t, side="left")), 1), last)
        w = (t - timepts[k - 1]) / (timepts[k] - timepts[k - 1])
        return grid[:, k - 1] * (1.0 - w) + grid[:, k] * w
    return u


def _initial(sys, t0, X0, theta_hat0):
    """The initial state: the loop's default, or `X0` checked."""
    if X0 is None:
        return initial_state(sys, t0, theta_hat0)
    if theta_hat0 is not None:
        raise ValueError("give either X0 or theta_hat0, not both")
    try:
        X0 = np.asarray(X0, dtype=float)
    except (TypeError, ValueError):
        raise TypeError(f"X0 = {X0!r} is not allowed: must be {sys.nstates} numbers (states "
                        f"{sys.state_labels})") from None
    if X0.shape != (sys.nstates,) or not np.all(np.isfinite(X0)):
        raise ValueError(f"X0 has shape {X0.shape}: must be {sys.nstates} finite values "
                         f"(states {sys.state_labels})")
    check_initial_state(sys, X0)
    return X0


def simulate(sys, T=10.0, *, dt=1e-3, t0=0.0, X0=None, theta_hat0=None, method=None,
             rtol=None, atol=None, max_step=None, jacobian=None, U=0.0, engine="auto",
             feedthrough=None):
    """Simulate `sys` from `t0` to `T` and return the response on a uniform grid.

    Parameters
    ----------
    sys : control.NonlinearIOSystem
        Typically :func:`tceas_ctrl.closed_loop`; any continuous-time
        python-control system or diagram.
    T : float, optional
        End time, s (default 10, the paper's horizon).
    dt : float, optional
        Spacing of the output grid, s (default 1 ms); ``T - t0`` must be a
        whole multiple of it. The solver's own steps are independent of it.
    t0 : float, optional
        Start time, s.
    X0 : array_like, optional
        Initial state; :func:`tceas_ctrl.initial_state` if omitted.
    theta_hat0 : array_like, shape (6,), optional
        Initial friction estimate, if `X0` is omitted.
    method, rtol, atol, max_step : optional
        Solver settings; the defaults are :data:`DEFAULT_SOLVER`. `method` is
        ``'cvode'`` (SUNDIALS' CVODE in machine code, the default where the
        ``fast`` extra is installed and the loop compiles), ``'odeint'``
        (LSODA through :func:`scipy.integrate.odeint`, its step loop in
        Fortran: the default otherwise) or a :func:`scipy.integrate.solve_ivp`
        method (``'BDF'``, ``'Radau'``, ``'LSODA'``, ``'RK45'``, ... or an
        ``OdeSolver`` subclass). With the default method, a run that CVODE
        cannot finish is integrated again with the default's ``fallback``
        methods in turn (odeint, then BDF, on which LSODA's stiffness switch
        stalls); ``resp.solver['fallback_from']`` then says why. A method
        given here has no fallback. `atol` may be a dict per kind of state
        (:func:`tceas_ctrl.absolute_tolerances`).
    jacobian : {'auto', 'exact', 'constant', 'solver'} or array_like, optional
        Newton matrix for the implicit methods (cvode, odeint, Radau, BDF,
        LSODA): ``'exact'`` is traced from the kernels (cvode only; where a
        kernel cannot be traced, CVODE's difference quotients, and
        ``resp.solver['jacobian_note']`` says why), ``'constant'`` uses a
        finite-difference Jacobian at the start, ``'solver'`` lets the solver
        estimate and refresh it, an array is used as given, ``'auto'`` (the
        default) is ``'exact'`` for cvode, ``'solver'`` for odeint and
        ``'constant'`` for the others (chosen by measurement). Ignored by
        explicit methods.
    U : float or array_like, optional
        External inputs, if `sys` has any (closed loops have none): a
        constant, one constant per input, or an array of shape
        ``(ninputs, len(grid))`` on the output grid, linear in between (as
        :func:`control.input_output_response` takes it).
    feedthrough : dict, optional
        For the compiled engine: ``{block name: bool}``, whether a block that
        is not tceas-ctrl's has outputs that depend on its inputs (see
        :func:`tceas_ctrl.compile_loop`).
    engine : {'auto', 'numba', 'compiled', 'interconnect'}, optional
        ``'compiled'``: :func:`tceas_ctrl.engine.compile_loop`, every block
        once per evaluation in Python, outputs in one vectorized pass.
        ``'numba'``: the same loop compiled to machine code
        (:mod:`tceas_ctrl.jit_loop`; needs ``pip install "tceas-ctrl[fast]"``
        and a compiled form of every block that depends on states or inputs).
        ``'auto'`` (default): ``'numba'`` where it is installed and the loop
        compiles, else ``'compiled'``; ``resp.solver['engine']`` says which
        ran. ``'interconnect'``: python-control's own evaluation through
        :func:`control.input_output_response` (slower; the reference the
        compiled loop is tested against). All give the same result to
        rounding.

    Returns
    -------
    control.TimeResponseData
        With states. ``resp.solver`` records the settings, the engine, the
        number of right-hand-side evaluations (``nfev``) and the time
        reached; after CVODE also ``njev`` and ``nsteps``. Nothing is set
        on `sys` (the counters live in the call), so several threads may
        simulate one loop at once. (The interconnect
        engine goes through python-control, which refreshes each block's
        current parameters on every call, as it always does.)

    Raises
    ------
    SimulationError
        If the solver stops early, the right-hand side raises, or any output
        or state is not finite; the message names the cause and the time.
    tceas_ctrl.AlgebraicLoopError
        If the compiled engine finds an algebraic loop (the message names the
        blocks of the cycle).
    ValueError
        For a bad horizon, grid, initial state, engine, or a discrete-time
        system.

    Examples
    --------
    >>> import tceas_ctrl as tc
    >>> resp = tc.simulate(tc.closed_loop("ARC", "positioning"), T=0.1)
    >>> float(resp.time[-1]), resp.outputs.shape[1]
    (0.1, 101)
    """
    if not isinstance(sys, ct.NonlinearIOSystem):
        raise TypeError(f"sys = {sys!r} is not allowed: must be a control.NonlinearIOSystem")
    engine = check_choice("engine", engine, ENGINES)
    if ct.isdtime(sys, strict=True):
        raise ValueError(f"sys = {sys.name!r} is discrete-time (dt = {sys.dt!r}): simulate "
                         "integrates continuous-time systems; use "
                         "control.input_output_response for a discrete-time one")
    check_params(sys)        # compiled loops are kept: a later params change is checked here
    t0, T, timepts = uniform_grid(t0, T, dt)
    inputs = _input_grid(sys, U, timepts)
    u = _interpolated(timepts, inputs)
    X0 = _initial(sys, t0, X0, theta_hat0)
    evaluator = continuous_evaluator(sys, engine, inputs[:, 0], u, feedthrough)
    plan = solver_plan(sys, evaluator.engine, method=method, rtol=rtol, atol=atol,
                       max_step=max_step, jacobian=jacobian,
                       cvode=evaluator.cvode_unavailable())
    fallback_from = []
    for attempt in plan.attempts:
        watch = Watch(evaluator.rhs, t0)
        try:
            outcome = integrate(attempt, evaluator, watch, timepts, X0, inputs,
                                budget_per_point=ODEINT_MAX_EVALUATIONS_PER_POINT)
        except Exception as exc:
            raise _failure(sys, evaluator, watch, inputs, u, f"raised {type(exc).__name__} "
                           f"at t = {watch.t:.6g} s: {exc}") from exc
        if outcome.success:
            break
        if attempt is plan.attempts[-1]:
            raise _failure(sys, evaluator, watch, inputs, u, f"failed at t = {watch.t:.6g} s "
                           f"(of {T:g} s): {outcome.message}", _stiffness_hint(sys, outcome))
        # LSODA's stiffness switch can stall on large disturbances (measured: the calibrated
        # road, "excess work"); the default then integrates again with its next fallback
        fallback_from.append(f"{attempt.method} at t = {watch.t:.6g} s: {outcome.message} "
                             f"({watch.nfev} evaluations)")
    resp = _response(sys, evaluator, outcome, inputs, timepts)
    resp.solver = plan.record(attempt, evaluator.engine, watch.nfev, watch.t,
                              "; then ".join(fallback_from) or None, **(outcome.details or {}))
    return resp


def _failure(sys, evaluator, watch, inputs, u, what, hint=""):
    """The :class:`SimulationError` of a failed run, with where a NaN or inf was made."""
    found = None if watch.x is None else evaluator.first_nonfinite(
        watch.t, watch.x, inputs[:, 0] if u is None else u(watch.t))
    where = f"; the first non-finite signal: {found}" if found else ""
    return SimulationError(f"simulation of {sys.name!r} {what}{where}{hint}", watch.t)


def _response(sys, evaluator, outcome, inputs, timepts):
    """The response on the output grid, checked complete and finite."""
    t, Y = outcome.t, outcome.Y
    if t.size != timepts.size:
        raise SimulationError(f"simulation of {sys.name!r} stopped at t = {t[-1]:.6g} s "
                              f"of {timepts[-1]:g} s", float(t[-1]))
    resp = outcome.response or ct.TimeResponseData(
        t, evaluator.outputs(t, Y, inputs), Y, inputs, issiso=sys.issiso(),
        output_labels=sys.output_labels, input_labels=sys.input_labels,
        state_labels=sys.state_labels, sysname=sys.name,
        title="Input/output response for " + sys.name, return_x=True, success=True)
    if not sys.ninputs:
        # python-control's resp.plot() asks for the inputs a closed loop has not
        resp.plot_inputs = False
    for label, values in (("output", resp.outputs), ("state", resp.states)):
        values = np.atleast_2d(values)
        bad = ~np.all(np.isfinite(values), axis=0)
        if bad.any():
            k = int(np.argmax(bad))
            names = (sys.output_labels if label == "output" else sys.state_labels)
            which = [names[i] for i in np.flatnonzero(~np.isfinite(values[:, k]))]
            raise SimulationError(f"simulation of {sys.name!r} gave a non-finite {label} "
                                  f"{which} at t = {resp.time[k]:.6g} s", float(resp.time[k]))
    return resp


#: Adaptation gains this many times the paper's largest make the estimates far faster
#: than the loop (measured: 1e20 takes 6e5 evaluations for 20 ms, 1e100 fails at once).
GAMMA_HINT_RATIO = 1e3

#: Controller gains this many times the paper's make the loop's fastest modes as many times
#: faster (measured: 1e5 x the paper's ran over 2 minutes for a 0.1 s run before the budget).
GAIN_HINT_RATIO = 1e2


def _stiffness_hint(sys, outcome):
    """Why the steps collapsed or the budget ran out, when the loop's gains explain it.

    Names the adaptation gain ``Gamma`` or the controller gains ``k1 k2 k2s``
    of the paper's blocks when they exceed the paper's by :data:`GAMMA_HINT_RATIO`
    or :data:`GAIN_HINT_RATIO`.
    """
    message = str(outcome.message)
    if not any(word in message for word in ("step size", "stalled", "excess work",
                                            "too much work")):
        return ""
    hints = []
    largest = max((max(info.params.gamma) for _, info, _ in blocks_by_role(sys, "adaptation")
                   if info is not None and isinstance(info.params, AdaptationParams)),
                  default=0.0)
    paper = max(AdaptationParams().gamma)
    if largest > GAMMA_HINT_RATIO * paper:
        hints.append(f"the adaptation gain Gamma reaches {largest:.3g}, {largest / paper:.3g} "
                     f"times the paper's largest ({paper:g}): the estimates then move far "
                     "faster than the loop")
    ratio = 0.0
    for _, info, _ in blocks_by_role(sys, "controller"):
        gains = getattr(getattr(info, "law", None), "gains", None)
        if isinstance(gains, ControllerGains):
            paper_gains = ControllerGains()
            ratio = max([ratio] + [k / p for name in ("k1", "k2", "k2s")
                                   for k, p in zip(getattr(gains, name),
                                                   getattr(paper_gains, name)) if p > 0])
    if ratio > GAIN_HINT_RATIO:
        hints.append(f"the controller gains k1 k2 k2s reach {ratio:.3g} times the paper's: the "
                     "loop's fastest modes are as many times faster")
    if not hints:
        return ""
    return ("; " + "; ".join(hints) + "; the solver's steps collapse: use gains within a few "
            "decades of the paper's")
