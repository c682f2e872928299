"""The integrations a solver plan's :class:`~tceas_ctrl.solver_plan.Attempt` runs.

Four kinds: SUNDIALS' CVODE in machine code (:mod:`tceas_ctrl.jit_cvode`),
LSODA through odeint, solve_ivp, and python-control's
input_output_response (the interconnect engine).

:func:`integrate` does one attempt's work on an
:class:`~tceas_ctrl.evaluators.Evaluator` and returns an :class:`Outcome`
(the solved points, whether the solver finished, its message); it raises
only what the right-hand side raises. Turning a failure into a
:class:`~tceas_ctrl.simulation.SimulationError`, and falling back to the
next attempt, is the simulation loop's job.
"""

import math
import threading
import warnings
from dataclasses import dataclass
from typing import Any, Optional

import control as ct
import numpy as np
import scipy.integrate

from .engine import finite_difference_jacobian

__all__ = ["integrate", "Outcome", "Watch", "Budget", "ODEINT_MAX_STEPS", "CVODE_MAX_STEPS",
           "STALL_POINTS", "SOLVE_IVP_BUDGET_FACTOR"]

#: Steps odeint may take between two output points before it reports "excess work".
ODEINT_MAX_STEPS = 20_000
#: The same bound for CVODE (it then returns CV_TOO_MUCH_WORK).
CVODE_MAX_STEPS = 20_000
_ODEINT_LOCK = threading.Lock()


class Watch:
    """Count right-hand-side evaluations and the time reached; one per attempt (thread-safe).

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

    def settle(self, t, nfev, x=None):
        """Record where a solver that does not call :attr:`function` got (CVODE)."""
        self._state[:] = [t, nfev, x]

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


@dataclass
class Outcome:
    """What one attempt gave.

    Attributes
    ----------
    t : ndarray
        The output points solved (all of them if `success`).
    Y : ndarray, shape (nstates, len(t))
    success : bool
    message : str or None
        The solver's reason if it failed.
    watch : Watch
    response : control.TimeResponseData or None
        The interconnect engine's own response (its outputs are python-control's).
    details : dict or None
        What the attempt adds to ``resp.solver`` (CVODE: ``njev``, ``nsteps``,
        the Jacobian it used).
    """

    t: np.ndarray
    Y: np.ndarray
    success: bool
    message: Optional[str]
    watch: Watch
    response: Any = None
    details: Any = None


class _Stalled(Exception):
    """An odeint run used up its evaluation budget."""


#: A run that spends this many output points' worth of its budget without reaching the
#: next output point has stalled.
STALL_POINTS = 100


class Budget:
    """An evaluation budget: ``per_point`` evaluations per output point, and no stall.

    A run stops as stalled when its evaluations reach ``per_point`` times the
    output points (at least 100), or when ``per_point * STALL_POINTS`` of them
    pass without reaching the next output point: a loop made far too stiff
    (steps of 1e-13 s) then stops after a few seconds of work whatever its
    horizon, where the whole-grid budget alone let a 10 s run grind for 37 s
    at 0.15 s. A normal run needs 1 to 4 evaluations per output point, one at
    tight tolerances up to about 70 at its start.
    """

    def __init__(self, timepts, per_point, stall_points=STALL_POINTS):
        self.timepts, self.per_point = timepts, per_point
        self.total = per_point * max(timepts.size, 100)
        self.window = per_point * stall_points
        self.next = 1                   # the next output point to reach
        self.since = 0                  # evaluations when the last one was reached

    def check(self, nfev, t):
        """Raise `_Stalled` if `nfev` evaluations by time `t` are over the budget."""
        timepts = self.timepts
        if self.next < timepts.size and t >= timepts[self.next]:
            while self.next < timepts.size and timepts[self.next] <= t:
                self.next += 1
            self.since = nfev
        if nfev >= self.total:
            raise _Stalled(f"stalled: {nfev} right-hand-side evaluations by t = {t:.6g} s "
                           f"({self.per_point} per output point)")
        if nfev - self.since >= self.window:
            raise _Stalled(f"stalled: {nfev} right-hand-side evaluations by t = {t:.6g} s, "
                           f"the last {nfev - self.since} without reaching the next output "
                           f"point (t = {timepts[self.next]:.6g} s)")


def _odeint(attempt, watch, timepts, X0, jac, budget_per_point):
    """LSODA through :func:`scipy.integrate.odeint`: the step loop in Fortran, not Python.

    The same ODEPACK LSODA as ``solve_ivp(method='LSODA')``, but driven from
    Fortran from one output point to the next; only the right-hand side and
    the (constant) Jacobian call back into Python.
    """
    dfun = None if jac is None else (lambda t, y, _j=jac: _j)
    rhs = watch.function
    budget = Budget(timepts, budget_per_point)

    def function(t, x):
        budget.check(watch.nfev, t)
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
                function, X0, timepts, Dfun=dfun, tfirst=True, rtol=attempt.rtol,
                atol=attempt.atol, hmax=attempt.max_step or 0.0, mxstep=ODEINT_MAX_STEPS,
                tcrit=timepts[-1:], full_output=True)     # tcrit: no step past the end
            message = str(info["message"])
        except _Stalled as exc:
            Y, message = np.zeros((timepts.size, len(X0))), str(exc)
    if message == "Integration successful.":
        return Outcome(timepts, Y.T, True, None, watch)
    # odeint returns the whole grid, and its diagnostics, uninitialized past the failure:
    # keep the output points before the last evaluated time
    keep = int(np.searchsorted(timepts, watch.t, side="left"))
    return Outcome(timepts[:keep], Y[:keep].T, False, "odeint (LSODA) failed: " + message,
                   watch)


def _cvode(attempt, evaluator, watch, timepts, X0, budget_per_point):
    """CVODE (BDF, dense Newton) on the loop compiled by numba, from output point to point."""
    try:
        loop = evaluator.cvode(exact=attempt.jacobian == "exact")
    except Exception as exc:          # cannot be built for this loop: the next attempt runs
        return Outcome(timepts[:1], X0.reshape(-1, 1), False,
                       f"CVODE could not be built: {type(exc).__name__}: {exc}", watch)
    run = loop.integrate(timepts, X0, evaluator.inputs, rtol=attempt.rtol, atol=attempt.atol,
                         max_step=attempt.max_step, max_steps=CVODE_MAX_STEPS,
                         budget=Budget(timepts, budget_per_point))
    x = run.Y[:, -1] if run.nonfinite is None else run.nonfinite[1]
    details = {"njev": run.njev, "nsteps": run.nsteps, "jacobian": loop.jacobian}
    if loop.jacobian_note:
        details["jacobian_note"] = loop.jacobian_note
    message = run.message
    if not run.success and run.nonfinite is not None and "raised" not in message:
        message += f" (a non-finite state derivative at t = {run.nonfinite[0]:.6g} s)"
    watch.settle(run.t_reached, run.nfev, x)
    return Outcome(run.t, run.Y, run.success, message, watch, details=details)


def _solve_ivp_kwargs(attempt, jac):
    kwargs = {"rtol": attempt.rtol, "atol": attempt.atol}
    if attempt.max_step is not None:
        kwargs["max_step"] = attempt.max_step
    if jac is not None:
        # LSODA wants a callable; Radau and BDF take the constant array.
        kwargs["jac"] = (lambda t, y, _j=jac: _j) if attempt.method == "LSODA" else jac
    return kwargs


#: solve_ivp (the last fallback) gets this many times the odeint budget per output point:
#: it has no step limit of its own, and a loop made too stiff (gains of 1e5 times the
#: paper's) would run on for hours at steps of 1e-13 s.
SOLVE_IVP_BUDGET_FACTOR = 4


def _solve_ivp(attempt, watch, timepts, X0, jac, budget_per_point):
    """solve_ivp on the evaluator's right-hand side, within an evaluation budget."""
    rhs = watch.function
    budget = Budget(timepts, SOLVE_IVP_BUDGET_FACTOR * budget_per_point)

    def function(t, x):
        budget.check(watch.nfev, t)
        return rhs(t, x)

    try:
        soln = scipy.integrate.solve_ivp(function, (timepts[0], timepts[-1]), X0,
                                         method=attempt.solver, t_eval=timepts,
                                         **_solve_ivp_kwargs(attempt, jac))
    except _Stalled as exc:
        keep = int(np.searchsorted(timepts, watch.t, side="left"))
        return Outcome(timepts[:keep], np.zeros((len(X0), keep)), False,
                       f"solve_ivp ({attempt.method}) failed: {exc}", watch)
    return Outcome(soln.t, soln.y, bool(soln.success),
                   None if soln.success else "solve_ivp failed: " + soln.message, watch)


def _interconnect(attempt, watch, timepts, X0, jac, sys, inputs):
    """python-control's input_output_response, its right-hand side counted by `watch`."""
    count = watch.function
    counted = ct.nlsys(lambda t, x, u, params: count(t, x),
                       lambda t, x, u, params: sys.output(t, x, u),
                       inputs=list(sys.input_labels), outputs=list(sys.output_labels),
                       states=list(sys.state_labels), name=sys.name, params={})
    resp = ct.input_output_response(
        counted, timepts, inputs, X0, solve_ivp_method=attempt.solver,
        solve_ivp_kwargs=_solve_ivp_kwargs(attempt, jac), ignore_errors=True,
        return_states=True)
    return Outcome(resp.time, np.atleast_2d(resp.states), bool(resp.success), resp.message,
                   watch, resp)


def integrate(attempt, evaluator, watch, timepts, X0, inputs, *, budget_per_point):
    """Run one attempt from ``X0`` over the output grid `timepts`.

    Parameters
    ----------
    attempt : Attempt
    evaluator : Evaluator
    watch : Watch
        Counts the evaluations of ``evaluator.rhs`` (the caller reads how far
        the solver got from it, also when this raises).
    timepts : ndarray
    X0 : ndarray
    inputs : ndarray, shape (ninputs, len(timepts))
        The external inputs on the grid (the interconnect engine reads them).
    budget_per_point : int
        Right-hand-side evaluations per output point after which an odeint or
        CVODE run counts as stalled (solve_ivp: :data:`SOLVE_IVP_BUDGET_FACTOR`
        times as many).

    Returns
    -------
    Outcome
    """
    jac = attempt.jacobian if isinstance(attempt.jacobian, np.ndarray) else None
    if attempt.constant_jacobian and attempt.method != "cvode":
        jac = finite_difference_jacobian(evaluator.rhs, timepts[0], X0)   # not in nfev
    if not attempt.implicit:
        jac = None
    if attempt.method == "cvode":
        return _cvode(attempt, evaluator, watch, timepts, X0, budget_per_point)
    if attempt.method == "odeint":
        return _odeint(attempt, watch, timepts, X0, jac, budget_per_point)
    if evaluator.engine == "interconnect":
        return _interconnect(attempt, watch, timepts, X0, jac, evaluator.system, inputs)
    return _solve_ivp(attempt, watch, timepts, X0, jac, budget_per_point)
