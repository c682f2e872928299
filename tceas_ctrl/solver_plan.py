"""Solver options, checked and resolved once into a :class:`SolverPlan`.

:func:`simulate <tceas_ctrl.simulate>` takes the method, the tolerances,
the Jacobian mode and the step bound as its user gives them;
:func:`solver_plan` checks every one of them and resolves them, once, into
a frozen plan: the :class:`Attempt` to run, then the attempt that follows it
if it fails (the default's fallback from LSODA to BDF), each with its own
method, Jacobian mode, tolerances and step bound. The simulation loop runs
the attempts in turn; ``resp.solver`` is written from the plan
(:meth:`SolverPlan.record`). As SciPy's ``solve_ivp`` resolves its
``METHODS`` and ``BDF._validate_jac`` checks its Jacobian before the first
step, nothing here is decided while integrating.

Why these defaults, by measurement: see :mod:`tceas_ctrl.simulation`.
"""

from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, Optional

import numpy as np
import scipy.integrate

from ._compat import SOLVE_IVP_METHODS
from ._validation import check_range
from .wiring import absolute_tolerances

__all__ = ["solver_plan", "SolverPlan", "Attempt", "DEFAULT_SOLVER", "CVODE_TOLERANCE_FACTOR"]

#: Default solver settings of :func:`tceas_ctrl.simulate` (chosen by measurement).
#: Read-only (a mapping proxy): pass ``method``, ``rtol``, ``atol`` or ``jacobian`` to
#: :func:`tceas_ctrl.simulate` to change them for a run.
DEFAULT_SOLVER = MappingProxyType({
    "method": "cvode", "fallback": ("odeint", "BDF"), "rtol": 1e-12,
    "atol": MappingProxyType({"angle": 1e-13, "speed": 1e-10, "estimate": 1e-14,
                              "vehicle": 1e-7, "other": 1e-9}),
    "jacobian": "auto"})

#: CVODE's default tolerances are these times :data:`DEFAULT_SOLVER`'s (where the caller
#: gives none). Measured on 1 s and 10 s paper runs: at the defaults themselves a metric
#: moves by up to 2.4 % when every tolerance is tightened tenfold (LSODA: 0.26 %); at a tenth
#: of them by at most 0.22 %, for about 1.4 times the evaluations.
CVODE_TOLERANCE_FACTOR = 0.1

_IMPLICIT_NAMES = ("Radau", "BDF", "LSODA", "odeint", "cvode")
#: Methods that are not solve_ivp's.
OWN_METHODS = ("cvode", "odeint", "LSODA")
_IMPLICIT_CLASSES = (scipy.integrate.BDF, scipy.integrate.Radau, scipy.integrate.LSODA)


@dataclass(frozen=True)
class Attempt:
    """One integration the plan may run.

    Attributes
    ----------
    method : str or type
        ``'cvode'``, ``'odeint'``, a :func:`scipy.integrate.solve_ivp` method
        name, or an ``OdeSolver`` subclass, as asked.
    solver : type or None
        The ``OdeSolver`` class that solve_ivp runs (None for cvode and odeint).
    implicit : bool
        Whether it solves Newton iterations (and so uses a Jacobian).
    jacobian : str or ndarray
        ``'exact'`` (cvode: traced from the kernels), ``'constant'`` (finite
        differences at the start), ``'solver'`` (the solver's own) or the
        array to use.
    rtol : float
    atol : ndarray
        Per state.
    max_step : float or None
        s.
    """

    method: Any
    solver: Optional[type]
    implicit: bool
    jacobian: Any
    rtol: float
    atol: np.ndarray
    max_step: Optional[float]

    @property
    def constant_jacobian(self):
        """Whether a finite-difference Jacobian is taken at the start."""
        return self.implicit and isinstance(self.jacobian, str) and self.jacobian == "constant"


@dataclass(frozen=True)
class SolverPlan:
    """The attempts of a simulation, in order, and the settings they came from.

    Attributes
    ----------
    attempts : tuple of Attempt
        The first, then the fallback (if any).
    settings : mapping
        ``method, fallback, rtol, atol, jacobian`` as resolved from
        :data:`DEFAULT_SOLVER` and the caller's values.
    """

    attempts: tuple
    settings: Any

    def record(self, attempt, engine, nfev, t_reached, fallback_from=None, **details):
        """``resp.solver`` of a run that `attempt` finished.

        Keys: ``method fallback rtol atol jacobian`` (``max_step`` if set),
        ``engine nfev t_reached``, ``fallback_from`` (why each attempt
        before failed, joined by ``'; then '``) after a fallback, and the
        attempt's `details` (CVODE's ``njev``, ``nsteps``, and the Jacobian
        it used).
        """
        later = self.attempts[self.attempts.index(attempt) + 1:]
        record = {**self.settings, "method": attempt.method,
                  "fallback": tuple(a.method for a in later) or None,
                  "rtol": attempt.rtol, "atol": attempt.atol}
        if attempt.max_step is not None:
            record["max_step"] = attempt.max_step
        record.update(jacobian=attempt.jacobian if isinstance(attempt.jacobian, str)
                      else "array", engine=engine, nfev=nfev, t_reached=t_reached)
        if fallback_from is not None:
            record["fallback_from"] = fallback_from
        record.update(details)
        return record


def _check_method(method, engine, cvode):
    if not (method in SOLVE_IVP_METHODS or method in OWN_METHODS or (
            isinstance(method, type) and issubclass(method, scipy.integrate.OdeSolver))):
        raise ValueError(f"method = {method!r} is not allowed: must be one of "
                         f"{sorted(SOLVE_IVP_METHODS) + list(OWN_METHODS)} or a scipy "
                         "OdeSolver subclass")
    if method in ("odeint", "cvode") and engine == "interconnect":
        raise ValueError(f"method = {method!r} is not allowed with engine='interconnect' "
                         "(python-control integrates with solve_ivp): use another method")
    if method == "cvode" and cvode is not None:
        raise ValueError(f"method = 'cvode' is not allowed here: {cvode}")


def _check_jacobian(jacobian, nstates, methods):
    if isinstance(jacobian, str):
        if jacobian not in ("auto", "exact", "constant", "solver"):
            raise ValueError(f"jacobian = {jacobian!r} is not allowed: must be 'auto', "
                             "'exact', 'constant', 'solver' or an array")
        if jacobian == "exact" and methods[0] != "cvode":
            raise ValueError(f"jacobian = 'exact' is not allowed with method = "
                             f"{methods[0]!r}: only 'cvode' traces the exact Jacobian")
        if jacobian == "constant" and methods[0] == "cvode":
            raise ValueError("jacobian = 'constant' is not allowed with method = 'cvode': "
                             "use 'exact' (the default) or 'solver' (CVODE's difference "
                             "quotients)")
        return jacobian
    if methods[0] == "cvode":
        raise ValueError("jacobian = <array> is not allowed with method = 'cvode': use "
                         "'exact' (the default) or 'solver'")
    jac = np.asarray(jacobian, dtype=float)
    if jac.shape != (nstates, nstates) or not np.all(np.isfinite(jac)):
        raise ValueError(f"jacobian has shape {jac.shape}: must be a finite "
                         f"({nstates}, {nstates}) array")
    return jac


def _attempt(method, jacobian, rtol, atol, max_step, nstates):
    implicit = bool(nstates) and (method in _IMPLICIT_NAMES or (
        isinstance(method, type) and issubclass(method, _IMPLICIT_CLASSES)))
    if isinstance(jacobian, str) and (jacobian == "auto" or (
            jacobian == "exact" and method != "cvode")):
        # measured: LSODA with its own finite-difference Jacobian, updated as it needs,
        # takes 10 000 steps on every road run; with the constant one it can need 400 000.
        # solve_ivp's BDF does best with the constant one. CVODE gets the exact one.
        jacobian = {"cvode": "exact", "odeint": "solver"}.get(method, "constant")
    solver = None if method in ("odeint", "cvode") else SOLVE_IVP_METHODS.get(method, method)
    return Attempt(method, solver, implicit, jacobian, rtol, atol, max_step)


def solver_plan(sys, engine, *, method=None, rtol=None, atol=None, max_step=None,
                jacobian=None, cvode=None):
    """Check the solver options of a simulation of `sys` and resolve them into a plan.

    Parameters
    ----------
    sys : control.NonlinearIOSystem
        The loop (its states set the shapes of `atol` and `jacobian`).
    engine : str
        The engine that evaluates the loop: the interconnect engine
        integrates with solve_ivp, so its default method is the default's
        last fallback.
    method, rtol, atol, max_step, jacobian : optional
        As :func:`tceas_ctrl.simulate` takes them; None means the default of
        :data:`DEFAULT_SOLVER`.
    cvode : str, optional
        Why the compiled CVODE solver cannot run this loop (None: it can).
        The default plan then starts at its first fallback.

    Returns
    -------
    SolverPlan
        With the default method, three attempts (CVODE, then LSODA through
        odeint, then BDF), or the last two where CVODE cannot run; with a
        method asked for, or on the interconnect engine, one.

    Raises
    ------
    ValueError
        Naming the option, its value and what is allowed.
    """
    settings = dict(DEFAULT_SOLVER)
    given = {"method": method, "rtol": rtol, "atol": atol, "jacobian": jacobian}
    settings.update({key: value for key, value in given.items() if value is not None})
    if method is not None:
        settings["fallback"] = None          # the method asked for, and no other
    elif engine == "interconnect":
        # python-control integrates with solve_ivp: the default's last fallback method
        settings["method"], settings["fallback"] = settings["fallback"][-1], None
    elif not isinstance(settings["jacobian"], str) or settings["jacobian"] == "constant":
        # a Newton matrix that CVODE does not take, with the default method: the methods
        # that take it
        cvode = cvode or ("jacobian = 'constant' or an array is for odeint and solve_ivp's "
                          "methods (CVODE takes 'exact' or 'solver')")
    if method is None and settings["method"] == "cvode" and cvode is not None:
        settings["method"], *rest = settings["fallback"]
        settings["fallback"] = tuple(rest) or None
        settings["cvode_unavailable"] = cvode
    _check_method(settings["method"], engine, cvode)
    rtol = check_range("rtol", settings["rtol"], 0.0, 0.1, low_open=True)
    atol = absolute_tolerances(sys, settings["atol"])
    if max_step is not None:
        max_step = check_range("max_step", max_step, 0.0, low_open=True, unit="s")
    methods = [settings["method"]] + list(settings["fallback"] or ())
    jac = _check_jacobian(settings["jacobian"], sys.nstates, methods)

    def scale(m, option):
        # CVODE's defaults are tighter (CVODE_TOLERANCE_FACTOR); a tolerance given is used as is
        return CVODE_TOLERANCE_FACTOR if m == "cvode" and given[option] is None else 1.0

    attempts = tuple(_attempt(m, jac, rtol * scale(m, "rtol"), atol * scale(m, "atol"),
                              max_step, sys.nstates) for m in methods)
    return SolverPlan(attempts, MappingProxyType(settings))
