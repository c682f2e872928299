"""Nonlinear simulation of a loop with :func:`control.input_output_response`.

Solver choice, by measurement (``benchmarks/bench_solvers.py`` prints the
figures; the user guide discusses them):

* The paper's gains put the closed-loop poles at -2200, -3600, -5000 and
  -8500 rad/s while the reference moves on a time scale of a second: the
  loop is stiff. Explicit methods are held to steps of a few tenths of a
  millisecond by stability alone.
* The controller cancels the model, so the closed-loop Jacobian is nearly
  constant; an implicit method with a finite-difference Jacobian taken once
  at the start (:func:`constant_jacobian`) converges its Newton iterations
  at every step. BDF is the fastest without disturbance (1-2 s per 10 s run,
  Radau 2-5 s, LSODA 1-3 s); on the class E road LSODA is faster for ARSTC
  and ARSC (3-4 s against 5-6 s) and slower for ARC (7 s), Radau takes
  12-29 s. BDF is the one default: never the slowest, converged everywhere.
* The tracking errors are tiny (1e-11 to 1e-7 rad) beside angles of up to
  0.6 rad, so the tolerances must be absolute and per state kind
  (:func:`state_kinds`): an error ``dw`` in a speed reaches the angle error
  as ``dw / k1``, so speeds get a looser tolerance than angles; vehicle
  states reach it only through the hull accelerations and get a much looser
  one; estimates get one proportional to ``Gamma``. A single tight tolerance
  on everything puts some states' tolerance below the roundoff of their
  derivative (``eps |q| k1 (k2 + k2s)``, about 4e-9 rad/s^2 for the speeds,
  ``Gamma`` times that over ``M`` for the estimates), where the implicit
  solvers stall.
* With the defaults, tightening every tolerance tenfold changes ``Me``,
  ``Ae``, ``Se`` of the paper's twelve runs (two commands, three
  controllers, with and without the road) by less than 0.3 % (the test suite
  checks the positioning and servo runs; the benchmark all of them).
"""

import numpy as np
import control as ct
import scipy.integrate

from ._validation import as_real, check_range

__all__ = ["simulate", "initial_state", "constant_jacobian", "absolute_tolerances", "state_kinds",
           "SimulationError", "DEFAULT_SOLVER"]

#: Default solver settings of :func:`simulate` (chosen by measurement).
DEFAULT_SOLVER = {"method": "BDF", "rtol": 1e-12,
                  "atol": {"angle": 1e-13, "speed": 1e-10, "estimate": 1e-14, "vehicle": 1e-7,
                           "other": 1e-9},
                  "jacobian": "constant"}

_IMPLICIT = ("Radau", "BDF", "LSODA")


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


_SOLVERS = {name: type(name, (_FinishAtBound, getattr(scipy.integrate, name)), {})
            for name in ("RK23", "RK45", "DOP853", "Radau", "BDF")}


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


def _blocks(sys):
    return list(getattr(sys, "syslist", [sys]))


class _BlockReference:
    """Evaluate a static reference block that is not one of ours."""

    def __init__(self, block):
        self.block = block
        self._index = [block.output_labels.index(s) for s in ("xdh", "xda", "vdh", "vda")]

    def evaluate(self, t):
        y = np.asarray(self.block.output(t, [], []), dtype=float)
        return tuple(float(y[i]) for i in self._index)


def _reference_signal(blocks):
    """The signal of the block that provides the reference, if any."""
    for b in blocks:
        if getattr(b, "tceas_role", None) == "reference":
            return b.tceas_signal
    for b in blocks:
        if {"xdh", "xda", "vdh", "vda"} <= set(b.output_labels):
            if b.nstates or b.ninputs:
                raise ValueError(f"the reference block {b.name!r} has states or inputs, so "
                                 "the plant's initial state cannot be read from it: pass X0")
            return _BlockReference(b)
    return None


def initial_state(sys, t0=0.0, theta_hat0=None):
    """Default initial state of a loop built from tceas-ctrl blocks.

    The plant starts on the reference (``q = x1d(t0)``, ``qdot = x1d'(t0)``,
    so ``z1 = z2 = 0``), the adaptation at ``theta_hat(0)`` (its
    :class:`~tceas_ctrl.params.AdaptationParams` default, or `theta_hat0`),
    a vehicle on its periodic steady state under the loop's road (no start-up
    transient), any other state (LuGre bristles) at zero.

    Parameters
    ----------
    sys : control.NonlinearIOSystem
        A loop from :func:`tceas_ctrl.closed_loop`, or one wired by hand from
        the blocks of :mod:`tceas_ctrl.blocks`.
    t0 : float, optional
        Start time, s.
    theta_hat0 : array_like, shape (6,), optional
        Overrides the adaptation block's initial estimate.

    Returns
    -------
    ndarray, shape (sys.nstates,)

    Raises
    ------
    ValueError
        If a block with states carries no default (pass ``X0`` to
        :func:`simulate` then), the reference block has states or inputs,
        `theta_hat0` is given to a loop without an adaptation block, or lies
        outside the box.
    """
    if not isinstance(sys, ct.InputOutputSystem):
        raise TypeError(f"sys = {sys!r} is not allowed: must be a control.NonlinearIOSystem")
    t0 = as_real("t0", t0)
    blocks = _blocks(sys)
    roles = {}
    for b in blocks:
        roles.setdefault(getattr(b, "tceas_role", None), b)
    if theta_hat0 is not None and "adaptation" not in roles:
        raise ValueError(f"theta_hat0 = {theta_hat0!r} is given but {sys.name!r} has no "
                         "adaptation block (ARSC has none)")
    context = {"reference": _reference_signal(blocks), "road": roles.get("road"),
               "theta_hat0": theta_hat0}
    x0 = []
    for b in blocks:
        if b.nstates == 0:
            continue
        init = getattr(b, "tceas_initial_state", None)
        if init is None:
            raise ValueError(f"block {b.name!r} has {b.nstates} states but no default initial "
                             "state: pass X0 to simulate")
        x0 += list(init(t0, context))
    return np.array(x0, dtype=float)


_KINDS = ("angle", "speed", "estimate", "vehicle", "other")


def state_kinds(sys):
    """Kind of every state of `sys`, for per-state tolerances.

    Plant states are ``'angle'`` (``qh, qa``) or ``'speed'`` (``wh, wa``),
    adaptation states ``'estimate'``, vehicle states ``'vehicle'``, any other
    ``'other'``. Blocks are recognised by their ``tceas_role``; a system
    without tceas-ctrl blocks is classified by state names alone.
    """
    kinds = []
    for block in _blocks(sys):
        role = getattr(block, "tceas_role", None)
        for label in block.state_labels:
            base = label.rsplit("_", 1)[-1]
            if role in ("plant", None) and base in ("qh", "qa"):
                kinds.append("angle")
            elif role in ("plant", None) and base in ("wh", "wa"):
                kinds.append("speed")
            elif role == "adaptation":
                kinds.append("estimate")
            elif role == "vehicle":
                kinds.append("vehicle")
            else:
                kinds.append("other")
    return kinds


def _gamma_scales(sys):
    """Gamma_i for the estimate states, 1 for the others."""
    scales = []
    for block in _blocks(sys):
        if getattr(block, "tceas_role", None) == "adaptation":
            scales += list(block.tceas_law.params.gamma)
        else:
            scales += [1.0] * block.nstates
    return scales


def absolute_tolerances(sys, atol):
    """Per-state absolute tolerances of `sys` from a scalar, an array or a dict.

    Parameters
    ----------
    sys : control.NonlinearIOSystem
    atol : float, array_like or dict
        A dict maps the kinds of :func:`state_kinds` (``'angle'``,
        ``'speed'``, ``'estimate'``, ``'vehicle'``, ``'other'``) to
        tolerances; every kind present in `sys` must be given. The
        ``'estimate'`` entry is per unit of ``Gamma``: estimate ``i`` gets
        ``atol['estimate'] * Gamma_i``, a tolerance on the integrated
        adaptation function ``theta_hat_i / Gamma_i``. The roundoff of ``z2``
        reaches ``theta_hat'`` multiplied by ``Gamma``, so a fixed tolerance
        would fall below that noise for a large ``Gamma``.

    Returns
    -------
    ndarray, shape (sys.nstates,)
    """
    if isinstance(atol, dict):
        unknown = set(atol) - set(_KINDS)
        if unknown:
            raise ValueError(f"atol keys {sorted(unknown)} are not allowed: use "
                             + ", ".join(repr(k) for k in _KINDS))
        values = []
        for label, kind, scale in zip(sys.state_labels, state_kinds(sys), _gamma_scales(sys)):
            if kind not in atol:
                raise ValueError(f"atol has no entry {kind!r}, needed for state {label!r}")
            values.append(scale * check_range(f"atol[{kind!r}]", atol[kind], 0.0,
                                              low_open=True))
        return np.array(values)
    if np.ndim(atol) == 0:
        return np.full(sys.nstates, check_range("atol", atol, 0.0, low_open=True))
    values = np.asarray(atol, dtype=float)
    if values.shape != (sys.nstates,) or not np.all(np.isfinite(values)) or np.any(values <= 0):
        raise ValueError(f"atol has shape {values.shape}: must be a positive scalar, a dict, "
                         f"or {sys.nstates} positive values")
    return values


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
    x0 = np.asarray(X0, dtype=float)
    u = np.zeros(sys.ninputs) if U is None else np.broadcast_to(U, (sys.ninputs,))
    f0 = np.asarray(sys._rhs(t0, x0, u), dtype=float)
    jac = np.empty((x0.size, x0.size))
    for i in range(x0.size):
        step = 1.5e-8 * max(1.0, abs(x0[i]))
        x = x0.copy()
        x[i] += step
        jac[:, i] = (np.asarray(sys._rhs(t0, x, u), dtype=float) - f0) / step
    return jac


def simulate(sys, T=10.0, *, dt=1e-3, t0=0.0, X0=None, theta_hat0=None, method=None,
             rtol=None, atol=None, max_step=None, jacobian=None, U=0.0):
    """Simulate `sys` from `t0` to `T` and return the response on a uniform grid.

    Parameters
    ----------
    sys : control.NonlinearIOSystem
        Typically :func:`tceas_ctrl.closed_loop`.
    T : float, optional
        End time, s (default 10, the paper's horizon).
    dt : float, optional
        Spacing of the output grid, s (default 1 ms); ``T - t0`` must be a
        whole multiple of it. The solver's own steps are independent of it.
    t0 : float, optional
        Start time, s.
    X0 : array_like, optional
        Initial state; :func:`initial_state` if omitted.
    theta_hat0 : array_like, shape (6,), optional
        Initial friction estimate, if `X0` is omitted.
    method, rtol, atol, max_step : optional
        Solver settings passed to :func:`scipy.integrate.solve_ivp`; the
        defaults are :data:`DEFAULT_SOLVER`.
    jacobian : {'constant', 'solver'} or array_like, optional
        Newton matrix for the implicit methods (Radau, BDF, LSODA):
        ``'constant'`` uses :func:`constant_jacobian` at the start,
        ``'solver'`` lets SciPy estimate and refresh it, an array is used
        as given. Ignored by explicit methods. Default from
        :data:`DEFAULT_SOLVER`.
    U : float or array_like, optional
        External inputs, if `sys` has any (closed loops have none).

    Returns
    -------
    control.TimeResponseData
        With states. ``resp.solver`` records the settings, the number of
        right-hand-side evaluations (``nfev``) and the time reached.

    Raises
    ------
    SimulationError
        If the solver stops early, the right-hand side raises, or any output
        or state is not finite; the message names the cause and the time.
    ValueError
        For a bad horizon, grid or initial state.

    Examples
    --------
    >>> import tceas_ctrl as tc
    >>> resp = tc.simulate(tc.closed_loop("ARC", "positioning"), T=0.1)
    >>> float(resp.time[-1]), resp.outputs.shape[1]
    (0.1, 101)
    """
    if not isinstance(sys, ct.NonlinearIOSystem):
        raise TypeError(f"sys = {sys!r} is not allowed: must be a control.NonlinearIOSystem")
    t0 = as_real("t0", t0)
    T = as_real("T", T)
    if T <= t0:
        raise ValueError(f"T = {T!r} is not allowed: must be > t0 = {t0!r} (s)")
    dt = check_range("dt", dt, 0.0, low_open=True, unit="s")
    steps = (T - t0) / dt
    n = int(round(steps))
    if n < 1 or abs(steps - n) > 1e-9 * max(1.0, steps):
        raise ValueError(f"dt = {dt!r} is not allowed: T - t0 = {T - t0!r} s must be a whole "
                         "multiple of dt")
    timepts = np.linspace(t0, T, n + 1)
    if sys.ninputs == 0 and np.any(np.asarray(U, dtype=float) != 0.0):
        raise ValueError(f"U = {U!r} is not allowed: {sys.name!r} has no inputs")
    if X0 is None:
        X0 = initial_state(sys, t0, theta_hat0)
    else:
        if theta_hat0 is not None:
            raise ValueError("give either X0 or theta_hat0, not both")
        X0 = np.asarray(X0, dtype=float)
        if X0.shape != (sys.nstates,) or not np.all(np.isfinite(X0)):
            raise ValueError(f"X0 has shape {X0.shape}: must be {sys.nstates} finite values "
                             f"(states {sys.state_labels})")
    settings = dict(DEFAULT_SOLVER)
    for key, value in (("method", method), ("rtol", rtol), ("atol", atol),
                       ("jacobian", jacobian)):
        if value is not None:
            settings[key] = value
    method = settings["method"]
    if not (method in _SOLVERS or method == "LSODA" or (
            isinstance(method, type) and issubclass(method, scipy.integrate.OdeSolver))):
        raise ValueError(f"method = {method!r} is not allowed: must be one of "
                         f"{sorted(_SOLVERS) + ['LSODA']} or a scipy OdeSolver subclass")
    kwargs = {"rtol": check_range("rtol", settings["rtol"], 0.0, low_open=True),
              "atol": absolute_tolerances(sys, settings["atol"])}
    if max_step is not None:
        kwargs["max_step"] = check_range("max_step", max_step, 0.0, low_open=True, unit="s")
    jacobian = settings["jacobian"]
    implicit = method in _IMPLICIT or (isinstance(method, type) and issubclass(
        method, (scipy.integrate.BDF, scipy.integrate.Radau, scipy.integrate.LSODA)))
    if implicit and sys.nstates:
        if isinstance(jacobian, str):
            if jacobian == "constant":
                jac = constant_jacobian(sys, t0, X0)
            elif jacobian == "solver":
                jac = None
            else:
                raise ValueError(f"jacobian = {jacobian!r} is not allowed: must be 'constant', "
                                 "'solver' or an array")
        else:
            jac = np.asarray(jacobian, dtype=float)
            if jac.shape != (sys.nstates, sys.nstates) or not np.all(np.isfinite(jac)):
                raise ValueError(f"jacobian has shape {jac.shape}: must be a finite "
                                 f"({sys.nstates}, {sys.nstates}) array")
        if jac is not None:
            # LSODA wants a callable; Radau and BDF take the constant array.
            kwargs["jac"] = (lambda t, y, _j=jac: _j) if method == "LSODA" else jac

    # Watch the right-hand side: the time reached and the evaluation count.
    probe = {"t": t0, "nfev": 0}
    rhs = sys._rhs

    def watched_rhs(t, x, u):
        probe["t"] = t
        probe["nfev"] += 1
        return rhs(t, x, u)

    sys._rhs = watched_rhs
    try:
        resp = ct.input_output_response(
            sys, timepts, U, X0, solve_ivp_method=_SOLVERS.get(method, method),
            solve_ivp_kwargs=kwargs, ignore_errors=True, return_states=True)
    except SimulationError:
        raise
    except Exception as exc:
        raise SimulationError(f"simulation of {sys.name!r} raised {type(exc).__name__} at "
                              f"t = {probe['t']:.6g} s: {exc}", probe["t"]) from exc
    finally:
        del sys._rhs

    if not resp.success:
        raise SimulationError(f"simulation of {sys.name!r} failed at t = {probe['t']:.6g} s "
                              f"(of {T:g} s): {resp.message}", probe["t"])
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
                   else "array", "nfev": probe["nfev"], "t_reached": probe["t"]}
    return resp

