"""One interface over the engines that evaluate a loop: Python, numba, python-control.

Both drivers go through this module: :func:`tceas_ctrl.simulate` asks
:func:`continuous_evaluator` for an :class:`Evaluator` (a right-hand side
``f(t, x)`` and the engine that runs it), and
:func:`tceas_ctrl.simulate_sampled` asks :func:`sampled_runner` for a
runner whose ``run`` integrates the sample loop and returns a
:class:`SampledTrace`, the same from either back end. The engine is chosen
in one place (:func:`choose`), and a failure inside machine code is
explained in one place (:func:`python_explains`): the Python form is called
at the same point, so the error says which block raised and why.
"""

import threading
import types
import weakref
from dataclasses import dataclass
from typing import Any, Optional

import numpy as np

from . import jit
from .engine import compile_loop
from .errors import SimulationError

__all__ = ["ENGINES", "SAMPLED_ENGINES", "choose", "python_explains", "Evaluator",
           "continuous_evaluator", "SampleSchedule", "SampledTrace", "sampled_runner",
           "python_step", "compiled_loop"]

#: Engines of :func:`tceas_ctrl.simulate`.
ENGINES = ("auto", "numba", "compiled", "interconnect")
#: Engines of :func:`tceas_ctrl.simulate_sampled`.
SAMPLED_ENGINES = ("auto", "numba", "compiled")


def choose(engine, make_numba):
    """The numba form ``make_numba()`` for `engine`, or None for the Python engine.

    ``'compiled'`` gives None without importing numba's machinery. Under
    ``'auto'`` a missing numba, or a block without a compiled form, gives
    None as well; under ``'numba'`` they raise :class:`~tceas_ctrl.jit.JitUnavailableError`
    or :class:`~tceas_ctrl.jit_loop.JitUnsupportedError`.
    """
    if engine == "compiled" or (engine == "auto" and not jit.available()):
        return None
    from .jit_loop import JitUnsupportedError
    try:
        return make_numba()
    except (jit.JitUnavailableError, JitUnsupportedError):
        if engine == "numba":
            raise
        return None


def python_explains(fast, python):
    """`fast`, but when it raises, `python` is called with the same arguments first.

    Compiled code raises without context (numba's exceptions carry no
    message of the block's); the Python form of the same loop, at the same
    point, raises the readable error. If it does not raise, the compiled
    error stands.
    """
    def call(*args):
        try:
            return fast(*args)
        except Exception as exc:
            if type(exc).__module__.startswith("numba"):
                raise            # a compilation error: the engine's, not the loop's
            python(*args)
            raise
    return call


@dataclass
class Evaluator:
    """A continuous-time loop's right-hand side on one engine.

    Attributes
    ----------
    engine : str
        ``'numba'``, ``'compiled'`` or ``'interconnect'``: what runs.
    rhs : callable
        ``f(t, x)``, the external inputs bound.
    system : control.NonlinearIOSystem
    compiled : CompiledLoop or None
        The Python form (outputs, diagnosis); None on the interconnect engine.
    """

    engine: str
    rhs: Any
    system: Any
    compiled: Optional[Any]
    inputs: Optional[np.ndarray] = None

    def cvode_unavailable(self):
        """Why the compiled CVODE solver cannot integrate this loop (None if it can)."""
        if self.engine != "numba":
            return f"the loop runs on the {self.engine!r} engine, and CVODE on the numba one"
        from . import sundials
        try:
            sundials.library()
        except sundials.SundialsUnavailableError as exc:
            return str(exc)
        in_python = self.compiled.jitted().python_sources
        if in_python:
            return f"blocks {list(in_python)} are evaluated in Python"
        return None

    def outputs(self, t, Y, inputs):
        """The diagram's outputs on the grid from the states `Y` (inputs on the grid)."""
        if self.engine == "numba" and np.all(inputs == inputs[:, :1]):
            found = self.compiled.jitted().outputs(t, Y, inputs[:, 0])
            if found is not None:
                return found
        return self.compiled.outputs(t, Y, inputs)

    def cvode(self, exact=True):
        """The loop under CVODE in machine code (:class:`~tceas_ctrl.jit_cvode.CvodeLoop`)."""
        return self.compiled.cvode(exact)

    def first_nonfinite(self, t, x, u):
        """Where a non-finite value is made at ``(t, x, u)`` (a string), or None."""
        try:
            compiled = self.compiled or compile_loop(self.system)
            return compiled.first_nonfinite(t, np.array(x, dtype=float), u)
        except Exception:         # a diagram the engine cannot compile: no diagnosis
            return None


_COMPILED = weakref.WeakKeyDictionary()
_COMPILED_LOCK = threading.Lock()


def _parameters(sys):
    """What a compiled loop bound of `sys` that could still change: the params dicts."""
    return repr([(block.name, sorted(block.params.items()))
                 for block in getattr(sys, "syslist", [sys])] + sorted(sys.params.items()))


def compiled_loop(sys, feedthrough=None):
    """:func:`~tceas_ctrl.engine.compile_loop` of `sys`, kept while `sys` lives.

    A second simulation of the same diagram reuses the program, the
    generated functions and their machine code (about 8 ms of a 12 ms run of
    the paper's loop); it is compiled again if `feedthrough` or a block's
    python-control ``params`` changed (the only parts of a diagram that
    python-control lets change after it is built).
    """
    key = (_parameters(sys), repr(sorted((feedthrough or {}).items())))
    with _COMPILED_LOCK:
        entry = _COMPILED.get(sys)
        if entry is None or entry[0] != key:
            entry = (key, compile_loop(sys, feedthrough))
            _COMPILED[sys] = entry
        return entry[1]


def continuous_evaluator(sys, engine, u0, u=None, feedthrough=None):
    """The :class:`Evaluator` of `sys` on `engine` (``'auto'`` chooses).

    Parameters
    ----------
    sys : control.NonlinearIOSystem
    engine : {'auto', 'numba', 'compiled', 'interconnect'}
    u0 : ndarray
        The constant inputs (the first point of the input grid).
    u : callable, optional
        ``u(t)`` for inputs that vary in time (None if constant).
    feedthrough : dict, optional
        For the compiled engines (see :func:`tceas_ctrl.compile_loop`).
    """
    if engine == "interconnect":
        if feedthrough is not None:
            raise ValueError("feedthrough is for engine='compiled'; the interconnect finds "
                             "the signals by iteration")
        if u is None:
            return Evaluator(engine, lambda t, x, _u=u0.copy(): sys.dynamics(t, x, _u), sys,
                             None)
        return Evaluator(engine, lambda t, x: sys.dynamics(t, x, u(t)), sys, None)
    compiled = compiled_loop(sys, feedthrough)
    if u is not None:
        if engine == "numba":
            raise ValueError("engine='numba' takes constant inputs U; use "
                             "engine='compiled' for inputs that vary in time")
        return Evaluator("compiled", lambda t, x: compiled.rhs(t, x, u(t)), sys, compiled)
    python = compiled.function(u0)
    fast = choose(engine, compiled.jitted) if sys.nstates else None
    if fast is None:
        return Evaluator("compiled", python, sys, compiled)
    return Evaluator("numba", python_explains(fast.function(u0), python), sys, compiled,
                     np.array(u0, dtype=float))


@dataclass(frozen=True)
class SampleSchedule:
    """What a sample loop runs: the samples, the step, the tables and where signals are.

    Attributes
    ----------
    name : str
        The loop's (for messages).
    t0, Ts, h : float
        First sample, sample period and integration step, s.
    substeps, n_samples, n_digital_outputs : int
    table_c : ndarray, shape (outputs of the continuous blocks of time alone, stage times)
        At ``t0 + (h / points) * arange(n_samples * substeps * points + 1)``.
    table_d : ndarray, shape (outputs of the digital blocks of time alone, n_samples)
    plant_index : tuple of int
        The continuous states the digital diagram reads, in its input order.
    iu : tuple of int
        The digital outputs ``uh, ua``.
    angles : tuple of int
        The continuous states ``qh, qa``, checked after every sample.
    bound : float
        An angle outside ``+-bound`` (rad) stops the run as unstable.
    """

    name: str
    t0: float
    Ts: float
    h: float
    substeps: int
    n_samples: int
    n_digital_outputs: int
    table_c: np.ndarray
    table_d: np.ndarray
    plant_index: tuple
    iu: tuple
    angles: tuple
    bound: float


@dataclass
class SampledTrace:
    """What a sample loop gave, from either back end.

    Attributes
    ----------
    X : ndarray, shape (samples reached + 1, continuous states)
        The continuous state at every sample, and at the end.
    R : ndarray, shape (samples, digital outputs)
        The digital outputs at every sample.
    status : int
        0 finished; 1 angle ``angles[angle]`` not finite after sample `k`;
        2 it left the band ``+-bound``.
    k, angle : int
    """

    X: np.ndarray
    R: np.ndarray
    status: int
    k: int
    angle: int


def python_step(tableau, f, h):
    """One step of `tableau` on lists of floats: ``step(t, x, u, s0, ..., s_points)``."""
    args = ", ".join(f"s{i}" for i in range(tableau.points + 1))
    lines = ([f"def step(t, x, u, {args}):"]
             + tableau.stage_source("list", "f({t}, {x}, u, s{s})") + ["    return x"])
    namespace = {"f": f, **tableau.scaled(h)}
    exec("\n".join(lines), namespace)
    return namespace["step"]


class _PythonSampledRun:
    """The sample loop in Python on the compiled diagrams (the generated functions)."""

    engine = "compiled"

    def __init__(self, cont, dig, tableau):
        self.tableau = tableau
        self.f = cont.generated(tabulated=True)
        self.d_step = dig.generated(tabulated=True, outputs=True)

    def run(self, lp, xc0, xd0, k0=0):
        """Samples ``k0 ... n - 1`` of the schedule `lp` from the states at sample ``k0``."""
        step = python_step(self.tableau, self.f, lp.h)
        m = self.tableau.points
        table = [tuple(col) for col in lp.table_c.T]
        d_table = [tuple(col) for col in lp.table_d.T]
        xc, xd, iu = list(map(float, xc0)), list(map(float, xd0)), lp.iu
        states, records = [xc], []
        for k in range(k0, lp.n_samples):
            t = lp.t0 + k * lp.Ts
            try:
                xd_next, yd = self.d_step(t, xd, tuple(xc[i] for i in lp.plant_index),
                                          d_table[k])
                records.append(yd)
                u = (yd[iu[0]], yd[iu[1]])
                x = xc
                for j in range(lp.substeps):
                    i = (k * lp.substeps + j) * m
                    x = step(t + j * lp.h, x, u, *table[i:i + m + 1])
            except Exception as exc:
                raise SimulationError(f"sampled simulation of {lp.name!r} raised "
                                      f"{type(exc).__name__} at t = {t:.6g} s: {exc}", t) from exc
            xc, xd = x, xd_next
            states.append(xc)
            for a, i in enumerate(lp.angles):
                if xc[i] != xc[i] or not -lp.bound < xc[i] < lp.bound:
                    return SampledTrace(np.array(states), np.array(records),
                                        1 if xc[i] != xc[i] else 2, k, a)
        return SampledTrace(np.array(states), np.array(records, dtype=float).reshape(
            len(records), lp.n_digital_outputs), 0, lp.n_samples, 0)


class _NumbaSampledRun:
    """The sample loop compiled by numba, explained by the Python loop where it raises."""

    engine = "numba"

    def __init__(self, fast, python):
        self.fast, self.python = fast, python

    def run(self, schedule, xc0, xd0):
        progress = types.SimpleNamespace()

        def python(*args):      # from the sample under way, where the compiled run raised
            k = int(progress.k[0])
            self.python.run(schedule, progress.X[k], progress.xd, k0=k)
        return SampledTrace(*python_explains(self.fast.run, python)(schedule, xc0, xd0,
                                                                     progress))


def sampled_runner(cont, dig, engine, tableau):
    """The sample loop of two compiled diagrams on `engine`: an object with ``run``.

    ``run(schedule, xc0, xd0)`` takes a :class:`SampleSchedule` and returns
    a :class:`SampledTrace`; ``.engine`` names the back end that runs.
    """
    python = _PythonSampledRun(cont, dig, tableau)

    def make():
        from .jit_loop import JitSampledRun
        return JitSampledRun(cont.program, dig.program, tableau)

    fast = choose(engine, make)
    return python if fast is None else _NumbaSampledRun(fast, python)
