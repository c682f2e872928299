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

Solver choice, by measurement (``benchmarks/bench_solvers.py`` prints the
figures; the user guide gives them):

* The paper's gains put the closed-loop poles at -2200, -3600, -5000 and
  -8500 rad/s while the reference moves on a time scale of a second: the
  loop is stiff. Explicit methods are held to steps of a few tenths of a
  millisecond by stability alone.
* The default is LSODA driven by :func:`scipy.integrate.odeint`: the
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
  through LAPACK directly (:class:`_DirectLU`).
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
* With the defaults, tightening every tolerance tenfold changes ``Me``,
  ``Ae``, ``Se`` of the paper's twelve runs (two commands, three
  controllers, with and without the road) by at most 0.26 %, and they stay
  within 0.27 % of the 0.1 release's tables (the test suite checks the
  positioning and servo runs; the benchmark all of them). Tenfold looser
  tolerances fail that rule (a disturbance-free metric moves by 3.1 %).
"""

import math
import threading
import warnings
from types import MappingProxyType

import numpy as np
import control as ct
import scipy.integrate
import scipy.linalg
import scipy.sparse

from ._validation import as_real, check_choice, check_range, uniform_grid
from .engine import compile_loop, finite_difference_jacobian
from .blocks._base import block_info
from .params import AdaptationParams
from .wiring import absolute_tolerances, blocks_of, check_initial_state, initial_state

__all__ = ["simulate", "constant_jacobian", "SimulationError", "DEFAULT_SOLVER", "ENGINES"]

#: Default solver settings of :func:`simulate` (chosen by measurement). Read-only
#: (a mapping proxy): pass ``method``, ``rtol``, ``atol`` or ``jacobian`` to
#: :func:`simulate` to change them for a run.
DEFAULT_SOLVER = MappingProxyType({
    "method": "odeint", "fallback": "BDF", "rtol": 1e-12,
    "atol": MappingProxyType({"angle": 1e-13, "speed": 1e-10, "estimate": 1e-14,
                              "vehicle": 1e-7, "other": 1e-9}),
    "jacobian": "auto"})

_IMPLICIT = ("Radau", "BDF", "LSODA", "odeint")

#: Steps odeint may take between two output points before it reports "excess work".
ODEINT_MAX_STEPS = 20_000
#: Right-hand-side evaluations per output point after which an odeint run counts as
#: stalled (a normal run needs 1 to 4; measured: one campaign draw ground on for 350 s
#: without reaching the per-interval limit). The default then falls back to BDF.
ODEINT_MAX_EVALUATIONS_PER_POINT = 50
_ODEINT_LOCK = threading.Lock()


class _FinishAtBound:
    """Finish a step that lands a few ulps short of ``t_bound``.

    SciPy's step-size logic can end a step at ``t_bound - 1 ulp`` (for
    example when halving the last step); the next step would be shorter than
    the solver's minimum and it reports "Required step size is less than
    spacing between numbers" although it has reached the end. Measured here
    with Radau on a 1 s ARSTC run.
    """

    def step(self):
        message = super().step()
        if self.status == "running":
            gap = (self.t_bound - self.t) * self.direction
            if 0 < gap <= 8 * np.spacing(abs(self.t_bound)):
                self.t = self.t_bound
                self.status = "finished"
        return message


_GETRF, _GETRS = scipy.linalg.lapack.dgetrf, scipy.linalg.lapack.dgetrs


class _DirectLU:
    """BDF's dense LU through LAPACK directly: the same factorization, less overhead.

    SciPy's BDF factors and solves with :func:`scipy.linalg.lu_factor` and
    :func:`scipy.linalg.lu_solve`, whose argument checks cost more than the
    10x10 solves themselves (measured: a disturbance-free ARSTC run takes
    0.22 s with these, 0.27 s without).
    These call the same LAPACK routines (``dgetrf``, ``dgetrs``), so the
    numbers are identical.
    """

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        if scipy.sparse.issparse(self.J) or self.y.dtype != np.float64:
            return

        def lu(A):
            self.nlu += 1
            factor, pivots, info = _GETRF(A, overwrite_a=True)
            if info < 0:
                raise ValueError(f"LAPACK dgetrf: illegal argument {-info}")
            return factor, pivots

        def solve_lu(LU, b):
            x, info = _GETRS(LU[0], LU[1], b, overwrite_b=True)
            if info < 0:
                raise ValueError(f"LAPACK dgetrs: illegal argument {-info}")
            return x

        self.lu, self.solve_lu = lu, solve_lu


_SOLVERS = {name: type(name, (_FinishAtBound, getattr(scipy.integrate, name)), {})
            for name in ("RK23", "RK45", "DOP853", "Radau")}
_SOLVERS["BDF"] = type("BDF", (_FinishAtBound, _DirectLU, scipy.integrate.BDF), {})


class SimulationError(RuntimeError):
    """A simulation failed; the message gives the solver's reason and the time reached.

    Attributes
    ----------
    t_reached : float
        Last time at which the right-hand side was evaluated, s.
    """

    def __init__(self, message, t_reached):
        super().__init__(message)
        self.t_reached = t_reached

    def __reduce__(self):
        # rebuilt with both arguments when it crosses a process pool
        return type(self), (str(self), self.t_reached)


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


def _constant_input(sys, U):
    values = np.asarray(U, dtype=float)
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
    values = np.asarray(U, dtype=float)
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


class _Watch:
    """Count right-hand-side evaluations and the time reached; one per run (thread-safe).

    ``watch.function(t, x)`` is what the solver calls; the count lives in
    this object, never on the user's system.
    """

    def __init__(self, rhs, t0):
        self.rhs, self._state = rhs, [t0, 0, None]
        state = self._state

        def function(t, x):
            state[0] = t
            state[1] += 1
            state[2] = x          # a reference only: read when a run fails
            return rhs(t, x)
        self.function = function

    @property
    def t(self):
        return self._state[0]

    @property
    def x(self):
        """The state of the last evaluation (None before the first)."""
        return self._state[2]

    @property
    def nfev(self):
        return self._state[1]


def _interconnect_system(sys, watch):
    """`sys` behind python-control's public API, its right-hand side counted by `watch`."""
    count = watch.function

    def update(t, x, u, params):
        return count(t, x)

    def output(t, x, u, params):
        return sys.output(t, x, u)

    return ct.nlsys(update, output, inputs=list(sys.input_labels),
                    outputs=list(sys.output_labels), states=list(sys.state_labels),
                    name=sys.name, params={})


ENGINES = ("auto", "numba", "compiled", "interconnect")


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
        ``'odeint'`` (LSODA through :func:`scipy.integrate.odeint`, its step
        loop in Fortran: the default) or a :func:`scipy.integrate.solve_ivp`
        method (``'BDF'``, ``'Radau'``, ``'LSODA'``, ``'RK45'``, ... or an
        ``OdeSolver`` subclass). With the default method, a run on which
        LSODA reports excess work (its stiffness switch can stall on large
        disturbances) is integrated again with the default's ``fallback``
        (BDF); ``resp.solver['fallback_from']`` then says why. A method given
        here has no fallback. `atol` may be a dict per kind of state
        (:func:`tceas_ctrl.absolute_tolerances`).
    jacobian : {'auto', 'constant', 'solver'} or array_like, optional
        Newton matrix for the implicit methods (odeint, Radau, BDF, LSODA):
        ``'constant'`` uses a finite-difference Jacobian at the start,
        ``'solver'`` lets the solver estimate and refresh it, an array is used
        as given, ``'auto'`` (the default) is ``'solver'`` for odeint and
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
        reached. Nothing is set on `sys` (the counters live in the call),
        so several threads may simulate one loop at once. (The interconnect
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
    requested = {"engine": engine, "method": method, "X0": X0, "theta_hat0": theta_hat0,
                 "jacobian": jacobian}
    if ct.isdtime(sys, strict=True):
        raise ValueError(f"sys = {sys.name!r} is discrete-time (dt = {sys.dt!r}): simulate "
                         "integrates continuous-time systems; use "
                         "control.input_output_response for a discrete-time one")
    t0, T, timepts = uniform_grid(t0, T, dt)
    inputs = _input_grid(sys, U, timepts)
    u = _interpolated(timepts, inputs)
    if X0 is None:
        X0 = initial_state(sys, t0, theta_hat0)
    else:
        if theta_hat0 is not None:
            raise ValueError("give either X0 or theta_hat0, not both")
        X0 = np.asarray(X0, dtype=float)
        if X0.shape != (sys.nstates,) or not np.all(np.isfinite(X0)):
            raise ValueError(f"X0 has shape {X0.shape}: must be {sys.nstates} finite values "
                             f"(states {sys.state_labels})")
        check_initial_state(sys, X0)
    settings = dict(DEFAULT_SOLVER)
    for key, value in (("method", method), ("rtol", rtol), ("atol", atol),
                       ("jacobian", jacobian)):
        if value is not None:
            settings[key] = value
    method = settings["method"]
    if requested["method"] is not None:
        settings["fallback"] = None          # the method asked for, and no other
    elif engine == "interconnect":
        # python-control integrates with solve_ivp: the default's fallback method
        method = settings["method"] = settings["fallback"]
        settings["fallback"] = None
    if not (method in _SOLVERS or method in ("LSODA", "odeint") or (
            isinstance(method, type) and issubclass(method, scipy.integrate.OdeSolver))):
        raise ValueError(f"method = {method!r} is not allowed: must be one of "
                         f"{sorted(_SOLVERS) + ['LSODA', 'odeint']} or a scipy OdeSolver "
                         "subclass")
    if method == "odeint" and engine == "interconnect":
        raise ValueError("method = 'odeint' is not allowed with engine='interconnect' "
                         "(python-control integrates with solve_ivp): use another method")
    kwargs = {"rtol": check_range("rtol", settings["rtol"], 0.0, 0.1, low_open=True),
              "atol": absolute_tolerances(sys, settings["atol"])}
    if max_step is not None:
        kwargs["max_step"] = check_range("max_step", max_step, 0.0, low_open=True, unit="s")

    if engine in ("auto", "numba", "compiled"):
        compiled = compile_loop(sys, feedthrough)
        fast = _jitted(compiled, engine) if u is None and sys.nstates else None
        if fast is not None:
            engine = "numba"
            watch = _Watch(fast.function(inputs[:, 0]), t0)
        elif u is None:
            engine = "compiled"
            watch = _Watch(compiled.function(inputs[:, 0]), t0)
        else:
            if engine == "numba":
                raise ValueError("engine='numba' takes constant inputs U; use "
                                 "engine='compiled' for inputs that vary in time")
            engine = "compiled"
            watch = _Watch(lambda t, x: compiled.rhs(t, x, u(t)), t0)
    else:
        if feedthrough is not None:
            raise ValueError("feedthrough is for engine='compiled'; the interconnect finds "
                             "the signals by iteration")
        if u is None:
            watch = _Watch(lambda t, x, _u=inputs[:, 0].copy(): sys.dynamics(t, x, _u), t0)
        else:
            watch = _Watch(lambda t, x: sys.dynamics(t, x, u(t)), t0)

    jacobian = settings["jacobian"]
    if isinstance(jacobian, str) and jacobian == "auto":
        # measured: LSODA with its own finite-difference Jacobian, updated as it needs,
        # takes 10 000 steps on every road run; with the constant one it can need 400 000.
        # solve_ivp's BDF does best with the constant one.
        jacobian = "solver" if method == "odeint" else "constant"
    implicit = method in _IMPLICIT or (isinstance(method, type) and issubclass(
        method, (scipy.integrate.BDF, scipy.integrate.Radau, scipy.integrate.LSODA)))
    jac = None
    if implicit and sys.nstates:
        if isinstance(jacobian, str):
            if jacobian not in ("constant", "solver"):
                raise ValueError(f"jacobian = {jacobian!r} is not allowed: must be 'auto', "
                                 "'constant', "
                                 "'solver' or an array")
        else:
            jac = np.asarray(jacobian, dtype=float)
            if jac.shape != (sys.nstates, sys.nstates) or not np.all(np.isfinite(jac)):
                raise ValueError(f"jacobian has shape {jac.shape}: must be a finite "
                                 f"({sys.nstates}, {sys.nstates}) array")
    solver = _SOLVERS.get(method, method)

    try:
        if implicit and sys.nstates and isinstance(jacobian, str) and jacobian == "constant":
            jac = finite_difference_jacobian(watch.rhs, t0, X0)     # not counted in nfev
        if jac is not None:
            # LSODA wants a callable; Radau and BDF take the constant array.
            kwargs["jac"] = (lambda t, y, _j=jac: _j) if method == "LSODA" else jac
        if method == "odeint":
            resp = _solve_odeint(sys, compiled, watch, timepts, X0, inputs, jac, kwargs)
        elif engine in ("numba", "compiled"):
            resp = _solve_compiled(sys, compiled, watch, timepts, X0, inputs, solver, kwargs)
        else:
            resp = ct.input_output_response(
                _interconnect_system(sys, watch), timepts, inputs, X0, solve_ivp_method=solver,
                solve_ivp_kwargs=kwargs, ignore_errors=True, return_states=True)
    except SimulationError:
        raise
    except Exception as exc:
        raise SimulationError(f"simulation of {sys.name!r} raised {type(exc).__name__} at "
                              f"t = {watch.t:.6g} s: {exc}"
                              + _diagnosis(sys, feedthrough, watch, inputs, u), watch.t) from exc

    if (not resp.success and requested["method"] is None and settings.get("fallback")
            and method == "odeint"):
        # LSODA's stiffness switch can stall on large disturbances (measured: the calibrated
        # road, "excess work"); the default then integrates again with its fallback, BDF
        again = simulate(sys, T, dt=dt, t0=t0, X0=requested["X0"],
                         theta_hat0=requested["theta_hat0"], method=settings["fallback"],
                         rtol=rtol, atol=atol, max_step=max_step,
                         jacobian=requested["jacobian"], U=U,
                         engine=requested["engine"], feedthrough=feedthrough)
        again.solver["fallback_from"] = (f"odeint at t = {watch.t:.6g} s: {resp.message} "
                                         f"({watch.nfev} evaluations)")
        return again
    if not resp.success:
        raise SimulationError(f"simulation of {sys.name!r} failed at t = {watch.t:.6g} s "
                              f"(of {T:g} s): {resp.message}"
                              + _diagnosis(sys, feedthrough, watch, inputs, u)
                              + _stiffness_hint(sys, resp.message), watch.t)
    if resp.time.size != timepts.size:
        raise SimulationError(f"simulation of {sys.name!r} stopped at t = {resp.time[-1]:.6g} s "
                              f"of {T:g} s", float(resp.time[-1]))
    for label, values in (("output", resp.outputs), ("state", resp.states)):
        values = np.atleast_2d(values)
        bad = ~np.all(np.isfinite(values), axis=0)
        if bad.any():
            k = int(np.argmax(bad))
            names = (sys.output_labels if label == "output" else sys.state_labels)
            which = [names[i] for i in np.flatnonzero(~np.isfinite(values[:, k]))]
            raise SimulationError(f"simulation of {sys.name!r} gave a non-finite {label} "
                                  f"{which} at t = {resp.time[k]:.6g} s", float(resp.time[k]))
    kwargs.pop("jac", None)
    resp.solver = {**settings, **kwargs, "jacobian": jacobian if isinstance(jacobian, str)
                   else "array", "engine": engine, "nfev": watch.nfev, "t_reached": watch.t}
    return resp


def _jitted(compiled, engine):
    """The numba form of `compiled` for `engine` (:func:`tceas_ctrl.jit_loop.select`)."""
    if engine == "compiled":
        return None                      # no import of the numba machinery at all
    from .jit_loop import select
    return select(engine, compiled.jitted)


def _diagnosis(sys, feedthrough, watch, inputs, u):
    """``'; <where a NaN or inf was made>'`` at the last evaluation of a failed run, or ''."""
    if watch.x is None:
        return ""
    try:
        found = compile_loop(sys, feedthrough).first_nonfinite(
            watch.t, np.array(watch.x, dtype=float), inputs[:, 0] if u is None else u(watch.t))
    except Exception:         # a diagram the engine cannot compile: no diagnosis
        return ""
    return f"; the first non-finite signal: {found}" if found else ""


#: Adaptation gains this many times the paper's largest make the estimates far faster
#: than the loop (measured: 1e20 takes 6e5 evaluations for 20 ms, 1e100 fails at once).
GAMMA_HINT_RATIO = 1e3


def _stiffness_hint(sys, message):
    """Why the step size collapsed, when the loop's adaptation gains explain it."""
    if "step size" not in str(message):
        return ""
    largest = 0.0
    for block in blocks_of(sys):
        info = block_info(block)
        if info is not None and info.role == "adaptation":
            largest = max(largest, max(info.params.gamma))
    paper = max(AdaptationParams().gamma)
    if largest <= GAMMA_HINT_RATIO * paper:
        return ""
    return (f"; the adaptation gain Gamma reaches {largest:.3g}, {largest / paper:.3g} times the "
            f"paper's largest ({paper:g}): the estimates then move far faster than the loop "
            "and the solver's steps collapse; use gains within a few decades of the paper's")


class _Stalled(Exception):
    """An odeint run used up its evaluation budget."""


def _solve_odeint(sys, compiled, watch, timepts, X0, inputs, jac, kwargs):
    """LSODA through :func:`scipy.integrate.odeint`: the step loop in Fortran, not Python.

    The same ODEPACK LSODA as ``solve_ivp(method='LSODA')``, but driven from
    Fortran from one output point to the next; only the right-hand side and
    the (constant) Jacobian call back into Python.
    """
    dfun = None if jac is None else (lambda t, y, _j=jac: _j)
    rhs = watch.function
    budget = ODEINT_MAX_EVALUATIONS_PER_POINT * max(timepts.size, 100)

    def function(t, x):
        if watch.nfev >= budget:
            raise _Stalled(f"stalled: {budget} right-hand-side evaluations "
                           f"({ODEINT_MAX_EVALUATIONS_PER_POINT} per output point) by "
                           f"t = {t:.6g} s")
        dx = rhs(t, x)
        total = math.fsum(dx)
        if total != total or total in (math.inf, -math.inf):
            # LSODA carries a NaN on silently to the end: stop at the first one
            raise FloatingPointError("the state derivative is not finite")
        return dx

    # ODEPACK keeps its state in Fortran common blocks: one odeint at a time per process
    with _ODEINT_LOCK, warnings.catch_warnings():
        # a failure is reported through `info` (and as SimulationError), not as a warning
        warnings.simplefilter("ignore", scipy.integrate.ODEintWarning)
        try:
            Y, info = scipy.integrate.odeint(
                function, X0, timepts, Dfun=dfun, tfirst=True, rtol=kwargs["rtol"],
                atol=kwargs["atol"], hmax=kwargs.get("max_step", 0.0),
                mxstep=ODEINT_MAX_STEPS, tcrit=timepts[-1:],     # tcrit: no step past the end
                full_output=True)
            message = str(info["message"])
        except _Stalled as exc:
            Y, message = np.zeros((timepts.size, len(X0))), str(exc)
    success = message == "Integration successful."
    if not success:
        # odeint returns the whole grid, and its diagnostics, uninitialized past the failure:
        # keep the output points before the last evaluated time
        keep = int(np.searchsorted(timepts, watch.t, side="left"))
        timepts, Y = timepts[:keep], Y[:keep]
    return _compiled_response(sys, compiled, timepts, Y.T, inputs, success,
                              None if success else "odeint (LSODA) failed: " + message)


def _solve_compiled(sys, compiled, watch, timepts, X0, inputs, solver, kwargs):
    """solve_ivp on the compiled right-hand side; outputs in one vectorized pass."""
    soln = scipy.integrate.solve_ivp(watch.function, (timepts[0], timepts[-1]), X0, method=solver,
                                     t_eval=timepts, **kwargs)
    return _compiled_response(sys, compiled, soln.t, soln.y, inputs, soln.success,
                              None if soln.success else "solve_ivp failed: " + soln.message)


def _compiled_response(sys, compiled, t, Y, inputs, success, message):
    """The response on the solved points `t`, outputs rebuilt in one vectorized pass."""
    inputs = inputs[:, :t.size]
    outputs = compiled.outputs(t, Y, inputs) if t.size else np.zeros((sys.noutputs, 0))
    return ct.TimeResponseData(
        t, outputs, Y, inputs, issiso=sys.issiso(),
        output_labels=sys.output_labels, input_labels=sys.input_labels,
        state_labels=sys.state_labels, sysname=sys.name,
        title="Input/output response for " + sys.name, return_x=True,
        success=success, message=message)
