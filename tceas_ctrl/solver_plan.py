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

__all__ = ["solver_plan", "SolverPlan", "Attempt", "DEFAULT_SOLVER"]

#: Default solver settings of :func:`tceas_ctrl.simulate` (chosen by measurement).
#: Read-only (a mapping proxy): pass ``method``, ``rtol``, ``atol`` or ``jacobian`` to
#: :func:`tceas_ctrl.simulate` to change them for a run.
DEFAULT_SOLVER = MappingProxyType({
    "method": "odeint", "fallback": "BDF", "rtol": 1e-12,
    "atol": MappingProxyType({"angle": 1e-13, "speed": 1e-10, "estimate": 1e-14,
                              "vehicle": 1e-7, "other": 1e-9}),
    "jacobian": "auto"})

_IMPLICIT_NAMES = ("Radau", "BDF", "LSODA", "odeint")
_IMPLICIT_CLASSES = (scipy.integrate.BDF, scipy.integrate.Radau, scipy.integrate.LSODA)


@dataclass(frozen=True)
class Attempt:
    """One integration the plan may run.

    Attributes
    ----------
    method : str or type
        ``'odeint'``, a :func:`scipy.integrate.solve_ivp` method name, or an
        ``OdeSolver`` subclass, as asked.
    solver : type or None
        The ``OdeSolver`` class that solve_ivp runs (None for odeint).
    implicit : bool
        Whether it solves Newton iterations (and so uses a Jacobian).
    jacobian : str or ndarray
        ``'constant'`` (finite differences at the start), ``'solver'`` (the
        solver's own) or the array to use.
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

    def record(self, attempt, engine, nfev, t_reached, fallback_from=None):
        """``resp.solver`` of a run that `attempt` finished.

        Keys: ``method fallback rtol atol jacobian`` (``max_step`` if set),
        ``engine nfev t_reached``, and ``fallback_from`` (why the attempt
        before failed) after a fallback.
        """
        first = attempt is self.attempts[0]
        record = {**self.settings, "method": attempt.method,
                  "fallback": self.settings["fallback"] if first else None,
                  "rtol": attempt.rtol, "atol": attempt.atol}
        if attempt.max_step is not None:
            record["max_step"] = attempt.max_step
        record.update(jacobian=attempt.jacobian if isinstance(attempt.jacobian, str)
                      else "array", engine=engine, nfev=nfev, t_reached=t_reached)
        if fallback_from is not None:
            record["fallback_from"] = fallback_from
        return record


def _check_method(method, engine):
    if not (method in SOLVE_IVP_METHODS or method in ("LSODA", "odeint") or (
            isinstance(method, type) and issubclass(method, scipy.integrate.OdeSolver))):
        raise ValueError(f"method = {method!r} is not allowed: must be one of "
                         f"{sorted(SOLVE_IVP_METHODS) + ['LSODA', 'odeint']} or a scipy "
                         "OdeSolver subclass")
    if method == "odeint" and engine == "interconnect":
        raise ValueError("method = 'odeint' is not allowed with engine='interconnect' "
                         "(python-control integrates with solve_ivp): use another method")


def _check_jacobian(jacobian, nstates):
    if isinstance(jacobian, str):
        if jacobian not in ("auto", "constant", "solver"):
            raise ValueError(f"jacobian = {jacobian!r} is not allowed: must be 'auto', "
                             "'constant', 'solver' or an array")
        return jacobian
    jac = np.asarray(jacobian, dtype=float)
    if jac.shape != (nstates, nstates) or not np.all(np.isfinite(jac)):
        raise ValueError(f"jacobian has shape {jac.shape}: must be a finite "
                         f"({nstates}, {nstates}) array")
    return jac


def _attempt(method, jacobian, rtol, atol, max_step, nstates):
    implicit = bool(nstates) and (method in _IMPLICIT_NAMES or (
        isinstance(method, type) and issubclass(method, _IMPLICIT_CLASSES)))
    if isinstance(jacobian, str) and jacobian == "auto":
        # measured: LSODA with its own finite-difference Jacobian, updated as it needs,
        # takes 10 000 steps on every road run; with the constant one it can need 400 000.
        # solve_ivp's BDF does best with the constant one.
        jacobian = "solver" if method == "odeint" else "constant"
    solver = None if method == "odeint" else SOLVE_IVP_METHODS.get(method, method)
    return Attempt(method, solver, implicit, jacobian, rtol, atol, max_step)


def solver_plan(sys, engine, *, method=None, rtol=None, atol=None, max_step=None,
                jacobian=None):
    """Check the solver options of a simulation of `sys` and resolve them into a plan.

    Parameters
    ----------
    sys : control.NonlinearIOSystem
        The loop (its states set the shapes of `atol` and `jacobian`).
    engine : str
        The engine asked for: the interconnect engine integrates with
        solve_ivp, so its default method is the default's fallback.
    method, rtol, atol, max_step, jacobian : optional
        As :func:`tceas_ctrl.simulate` takes them; None means the default of
        :data:`DEFAULT_SOLVER`.

    Returns
    -------
    SolverPlan
        With the default method, two attempts (LSODA through odeint, then
        BDF); with a method asked for, or on the interconnect engine, one.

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
        # python-control integrates with solve_ivp: the default's fallback method
        settings["method"], settings["fallback"] = settings["fallback"], None
    _check_method(settings["method"], engine)
    rtol = check_range("rtol", settings["rtol"], 0.0, 0.1, low_open=True)
    atol = absolute_tolerances(sys, settings["atol"])
    if max_step is not None:
        max_step = check_range("max_step", max_step, 0.0, low_open=True, unit="s")
    jac = _check_jacobian(settings["jacobian"], sys.nstates)
    methods = [settings["method"]] + ([settings["fallback"]] if settings["fallback"] else [])
    attempts = tuple(_attempt(m, jac, rtol, atol, max_step, sys.nstates) for m in methods)
    return SolverPlan(attempts, MappingProxyType(settings))
