"""The compiled loop: a block diagram evaluated once per call, in signal order.

python-control's interconnect evaluates a diagram by sweeping every block's
output function until the signals stop changing (for the paper's loop,
three sweeps over its six blocks per right-hand side).
:func:`compile_loop` reads the same diagram as a
:class:`~tceas_ctrl.program.LoopProgram` (the ordered, typed steps of one
evaluation) and emits it as one Python right-hand-side function that

* evaluates first the blocks whose outputs do not depend on their inputs
  (the plant, the adaptation, the reference, a road), then the others
  (friction, controller, mount loads) in an order in which every input is
  computed before it is read, each exactly once;
* keeps every signal in a local variable and calls each block's
  :class:`~tceas_ctrl.blocks.Kernel` on plain floats;
* refuses a diagram whose direct-feedthrough blocks form a cycle (an
  algebraic loop), naming the blocks of the cycle.

The numba back end (:mod:`tceas_ctrl.jit_loop`) emits the same program as
machine code. A block that is not one of tceas-ctrl's (no kernel) is called
through its python-control update and output functions, and a linear
:class:`control.StateSpace` through its matrices, so any continuous-time
diagram without an algebraic loop compiles. Such a block is assumed to have
feedthrough (its outputs may depend on its inputs) unless it has no output
function or a zero ``D``; say otherwise with ``feedthrough={name: False}``.
After a simulation the outputs are reconstructed from the state trajectory
in one vectorized pass (each kernel's ``output_many``).

The generated source is kept as :attr:`CompiledLoop.source`: print it to see
what the diagram computes, in what order.
"""

import linecache
import threading
import weakref

import numpy as np

from .errors import AlgebraicLoopError  # noqa: F401  (raised by the program; kept importable here)
from .program import StateOutputs, TableRead, UpdateCall, loop_program

__all__ = ["compile_loop", "CompiledLoop", "finite_difference_jacobian", "python_source"]


def python_source(program, *, tabulated=False, with_outputs=False):
    """Emit a :class:`~tceas_ctrl.program.LoopProgram` as a Python function ``rhs``.

    Parameters
    ----------
    program : LoopProgram
    tabulated : bool
        Read the blocks of time alone from a fourth argument ``s`` (the
        function is ``rhs(t, x, u, s)``, `x` a list of floats) instead of
        calling them.
    with_outputs : bool
        Return ``(derivatives, outputs)``.

    Returns
    -------
    source : str
    namespace : dict
        The kernels the source calls, by the names it uses.
    """
    if tabulated:
        program = program.tabulated(set(program.of_time_alone))
    namespace = {}
    lines = ["def rhs(t, x, u, s):" if tabulated else "def rhs(t, x, u):"]
    if not tabulated:      # the fixed-step integrators keep their states as lists already
        lines.append("    x = list(x)" if program.discrete else "    x = x.tolist()")
    parts = []
    for step in program.steps:
        b = step.block
        block = program.blocks[b]
        ys = ", ".join(f"y{k}" for k in block.outputs) + ("," if len(block.outputs) == 1 else "")
        states = f"x[{block.states.start}:{block.states.stop}]" if block.states else "()"
        if isinstance(step, UpdateCall):
            namespace[f"upd{b}"] = block.kernel.update
            lines.append(f"    # {block.name!r}: "
                         + ("next state" if program.discrete else "state derivatives"))
            lines.append(f"    d{b} = upd{b}(t, {states}, {program.block_inputs(block)})")
            parts.append(f"*d{b}")
            continue
        lines.append(f"    # {block.name!r}: outputs"
                     + ("" if block.feedthrough else " (no feedthrough)"))
        if isinstance(step, TableRead):
            lines.append(f"    {ys} = s[{step.column}:{step.column + len(block.outputs)}]")
        elif isinstance(step, StateOutputs):
            start = block.states.start
            lines.append(f"    {ys} = x[{start}:{start + len(block.outputs)}]")
        else:
            namespace[f"out{b}"] = block.kernel.output
            if block.feedthrough:
                inputs = program.block_inputs(block)
            else:
                namespace[f"zeros{b}"] = (0.0,) * len(block.inputs)
                inputs = f"zeros{b}"
            lines.append(f"    {ys} = out{b}(t, {states}, {inputs})")
    result = f"[{', '.join(parts)}]"       # a list: solve_ivp converts it anyway
    if with_outputs:
        lines.append("    # the diagram's outputs")
        outs = ", ".join(program.output_expression(j) for j in range(len(program.outputs)))
        result = f"{result}, [{outs}]"
    lines.append(f"    return {result}")
    return "\n".join(lines) + "\n", namespace


class CompiledLoop:
    """A block diagram compiled to one right-hand-side (or next-state) function.

    Made by :func:`compile_loop`. It keeps no state between calls, so one
    compiled loop may serve several threads.

    Attributes
    ----------
    system : control.NonlinearIOSystem or None
        The diagram it was compiled from (not modified; held weakly, so None
        once the diagram is gone).
    program : LoopProgram
        What one evaluation does, step by step (:mod:`tceas_ctrl.program`):
        what every back end emits.
    order : tuple of str
        Block names in the order their outputs are evaluated.
    source : str
        The generated right-hand side, as Python source.
    discrete : bool
        Whether the diagram is discrete-time; then :meth:`rhs` is the next
        state and `dt` the sample time (0 for continuous time).
    sources : tuple of str
        Blocks without inputs or states (reference, road): functions of time
        alone, which :meth:`source_table` evaluates ahead on many times.
    nstates, ninputs, noutputs : int
    state_labels, input_labels, output_labels : list of str
        Those of `system`.
    """

    _serial = 0
    _serial_lock = threading.Lock()

    def __init__(self, sys, feedthrough=None):
        self.program = program = loop_program(sys, feedthrough)
        # weakly: a compiled loop may be kept while its system lives
        # (tceas_ctrl.evaluators.compiled_loop), and must not keep it alive
        self._system = weakref.ref(sys)
        self.name = sys.name
        self.discrete, self.dt = program.discrete, program.dt
        self.nstates, self.ninputs, self.noutputs = sys.nstates, sys.ninputs, sys.noutputs
        self.state_labels = list(sys.state_labels)
        self.input_labels = list(sys.input_labels)
        self.output_labels = list(sys.output_labels)
        self._block_output_labels = [label for block in getattr(sys, "syslist", [sys])
                                     for label in block.output_labels]
        self.order = program.order
        # blocks without inputs or states: functions of time alone, which a fixed-step
        # integrator can tabulate ahead for all its stage times in one vectorized call
        self.sources = tuple(program.blocks[b].name for b in program.of_time_alone)
        self._generated = {}
        self.source, self._rhs = self._generate(False, False)
        self._jitted, self._jit_lock = None, threading.Lock()
        self._cvode = {}

    @property
    def system(self):
        """The python-control system compiled (None once it is gone)."""
        return self._system()

    def jitted(self):
        """This loop compiled by numba: a :class:`~tceas_ctrl.jit_loop.JitLoop` (made once).

        Raises
        ------
        JitUnavailableError
            If numba is not installed.
        JitUnsupportedError
            If a block that depends on states or inputs has no compiled form.
        """
        with self._jit_lock:
            if self._jitted is None:
                from .jit_loop import JitLoop      # numba is optional: imported on demand
                self._jitted = JitLoop(self.program)
            return self._jitted

    def cvode(self, exact=True):
        """This loop under SUNDIALS' CVODE in machine code (made once per `exact`).

        A :class:`~tceas_ctrl.jit_cvode.CvodeLoop`; `exact` traces the exact
        Jacobian from the kernels (:mod:`tceas_ctrl.symbolic`).
        """
        with self._jit_lock:
            if exact not in self._cvode:
                from .jit_cvode import CvodeLoop   # numba and SUNDIALS are optional
                self._cvode[exact] = CvodeLoop(self.program, exact)
            return self._cvode[exact]

    def _generate(self, tabulated, with_outputs):
        source, namespace = python_source(self.program, tabulated=tabulated,
                                          with_outputs=with_outputs)
        with CompiledLoop._serial_lock:
            CompiledLoop._serial += 1
            filename = f"<tceas-ctrl compiled loop {CompiledLoop._serial}>"
        # so that a traceback through the generated function shows its lines (until the
        # compiled loop is gone)
        linecache.cache[filename] = (len(source), None, source.splitlines(True), filename)
        weakref.finalize(self, linecache.cache.pop, filename, None)
        exec(compile(source, filename, "exec"), namespace)
        return source, namespace["rhs"]

    def generated(self, *, tabulated=False, outputs=False):
        """The generated function itself, for a hot loop (a fixed-step integrator).

        Parameters
        ----------
        tabulated : bool, optional
            If True the function takes a fourth argument `s`, the outputs of
            the :attr:`sources` at `t` (a column of :meth:`source_table`),
            instead of evaluating those blocks.
        outputs : bool, optional
            If True the function returns ``(derivative, outputs)``: the
            diagram's outputs as well (for a discrete-time diagram the first
            item is the next state).

        Returns
        -------
        callable
            ``f(t, x, u)`` or ``f(t, x, u, s)``, with `x` a float array (a
            sequence for a discrete-time diagram, a list of floats with
            ``tabulated=True``) and `u` a tuple of floats,
            returning lists of floats. No argument checks: :meth:`rhs` and
            :meth:`step` are the checked forms.
        """
        key = (bool(tabulated), bool(outputs))
        if key not in self._generated:
            self._generated[key] = self._generate(*key)[1]
        return self._generated[key]

    def source_table(self, t):
        """Outputs of the :attr:`sources` (blocks of time alone) at the times `t`.

        Returns
        -------
        ndarray, shape (outputs of the sources, len(t))
            Column ``i`` is the `s` argument of ``generated(tabulated=True)``
            at time ``t[i]``.
        """
        t = np.asarray(t, dtype=float).reshape(-1)
        rows = []
        for b in self.program.of_time_alone:
            block = self.program.blocks[b]
            if block.kernel.output_many is not None:
                values = block.kernel.output_many(t, [], [])
                rows += [np.broadcast_to(np.asarray(v, dtype=float), t.shape) for v in values]
            else:
                rows += list(np.array([block.kernel.output(float(ti), [], []) for ti in t],
                                      dtype=float).reshape(t.size, -1).T)
        return np.array(rows, dtype=float).reshape(len(rows), t.size)

    def step(self, t, x, u=None):
        """One evaluation with the diagram's outputs: ``(dx, y)``.

        For a continuous-time diagram `dx` is the state derivative at `t`;
        for a discrete-time one it is the next state ``x[k+1]``. `y` is the
        diagram's outputs at ``(t, x, u)``.

        Returns
        -------
        dx : ndarray, shape (nstates,)
        y : ndarray, shape (noutputs,)
        """
        dx, y = self.generated(outputs=True)(t, self._state(x), self._inputs(u))
        return np.array(dx, dtype=float), np.array(y, dtype=float)

    def _state(self, x):
        """`x` as a float array of the loop's size."""
        x = np.asarray(x, dtype=float).reshape(-1)
        if x.size != self.nstates:
            raise ValueError(f"x has {x.size} values: {self.name!r} has {self.nstates} states "
                             f"{self.state_labels}")
        return x

    def _inputs(self, u):
        """Constant inputs as a tuple of floats (zeros if None)."""
        if u is None:
            return (0.0,) * self.ninputs
        values = np.asarray(u, dtype=float).reshape(-1)
        if values.size != self.ninputs:
            raise ValueError(f"u has {values.size} values: {self.name!r} has {self.ninputs} "
                             f"inputs {self.input_labels}")
        return tuple(values.tolist())

    # --- evaluation ------------------------------------------------------------------

    def rhs(self, t, x, u=None):
        """State derivative ``dx/dt`` at time `t`, state `x` and inputs `u` (zero if omitted).

        Returns
        -------
        ndarray, shape (nstates,)
        """
        return np.array(self._rhs(t, self._state(x), self._inputs(u)), dtype=float)

    def function(self, u=None):
        """``f(t, x)``: the right-hand side with constant inputs `u`, for an ODE solver.

        `x` must be a float array; the derivative is returned as a list of
        floats (an ODE solver converts it; :meth:`rhs` returns an array).
        """
        rhs, u = self._rhs, self._inputs(u)

        def f(t, x):
            return rhs(t, x, u)
        return f

    def jacobian(self, t, x, u=None):
        """Finite-difference Jacobian ``d rhs / dx`` at ``(t, x)``, shape (nstates, nstates)."""
        return finite_difference_jacobian(self.function(u), t, x)

    def signals(self, t, X, U=None):
        """Every block's inputs and outputs along a trajectory, in one vectorized pass.

        Parameters
        ----------
        t : array_like, shape (n,)
        X : array_like, shape (nstates, n)
        U : array_like, shape (ninputs, n), optional
            External inputs (zero if omitted).

        Returns
        -------
        block_inputs : ndarray, shape (sum of block inputs, n)
        block_outputs : ndarray, shape (sum of block outputs, n)
            Stacked in the order of the diagram's blocks, as python-control
            stacks them.
        """
        t = np.asarray(t, dtype=float).reshape(-1)
        n = t.size
        X = np.asarray(X, dtype=float).reshape(self.nstates, n)
        U = np.zeros((self.ninputs, n)) if U is None else np.asarray(
            U, dtype=float).reshape(self.ninputs, n)
        program = self.program
        Y = np.zeros((sum(len(b.outputs) for b in program.blocks), n))
        UB = np.zeros((len(program.feeds), n))
        filled = set()       # blocks whose inputs UB already holds

        def block_inputs(block):
            filled.add(block.name)
            for i in block.inputs:
                UB[i] = sum(((Y if kind == "y" else U)[k] * g for kind, k, g in
                             program.feeds[i]), np.zeros(n))
            return UB[block.inputs.start:block.inputs.stop]

        for step in program.steps:
            if isinstance(step, UpdateCall):
                continue
            block = program.blocks[step.block]
            xs = X[block.states.start:block.states.stop]
            kernel = block.kernel
            if isinstance(step, StateOutputs):
                Y[block.outputs.start:block.outputs.stop] = xs[:len(block.outputs)]
                continue
            us = block_inputs(block) if block.feedthrough else np.zeros((len(block.inputs), n))
            if kernel.output_many is not None:
                values = kernel.output_many(t, list(xs), list(us))
                for j, k in enumerate(block.outputs):
                    Y[k] = np.broadcast_to(np.asarray(values[j], dtype=float), (n,))
            else:    # point by point, for blocks that have no vectorized form
                for p in range(n):
                    Y[block.outputs.start:block.outputs.stop, p] = kernel.output(
                        float(t[p]), xs[:, p].tolist(), us[:, p].tolist())
        for block in program.blocks:
            if block.name not in filled:
                block_inputs(block)
        return UB, Y

    def first_nonfinite(self, t, x, u=None):
        """Where a non-finite value first appears in the diagram at ``(t, x, u)``.

        Evaluates every block once, in signal order, and returns the first
        block whose outputs (or, failing that, state derivatives) are NaN or
        infinite although its states and inputs are finite: the block that
        made the value, not one it reached.

        Returns
        -------
        str or None
            For example ``"output 'dh' of block 'mydist' = nan at t = 0.0054 s
            (its states and inputs are finite)"``; None if every signal is finite.
        """
        x = np.asarray(x, dtype=float).reshape(-1)
        U = None if u is None else np.asarray(u, dtype=float).reshape(-1, 1)
        with np.errstate(all="ignore"):
            UB, Y = self.signals([t], x.reshape(-1, 1), U)
        UB, Y = UB[:, 0], Y[:, 0]
        labels = self._block_output_labels
        blocks = self.program.blocks

        def finite(values):
            return bool(np.all(np.isfinite(values)))

        for name in self.order:
            block = next(b for b in blocks if b.name == name)
            ys = Y[block.outputs.start:block.outputs.stop]
            if finite(ys):
                continue
            ins = UB[block.inputs.start:block.inputs.stop]
            if not (finite(ins) and finite(x[block.states.start:block.states.stop])):
                continue
            k = block.outputs.start + int(np.flatnonzero(~np.isfinite(ys))[0])
            return (f"output {labels[k]!r} of block {block.name!r} = {float(Y[k])!r} at "
                    f"t = {t:.6g} s "
                    "(its states and inputs are finite)")
        if not (finite(Y) and finite(UB) and finite(x)):
            return None                       # non-finite states: made earlier in the run
        for block in blocks:
            if not block.states:
                continue
            ins = UB[block.inputs.start:block.inputs.stop]
            with np.errstate(all="ignore"):
                dx = np.array(block.kernel.update(
                    t, x[block.states.start:block.states.stop].tolist(), ins.tolist()),
                    dtype=float)
            if not finite(dx):
                label = self.state_labels[block.states.start + int(
                    np.flatnonzero(~np.isfinite(dx))[0])]
                what = "next value" if self.discrete else "derivative"
                return (f"{what} of state {label!r} of block {block.name!r} is not finite "
                        f"at t = {t:.6g} s (its states and inputs are finite)")
        return None

    def outputs(self, t, X, U=None):
        """The diagram's outputs along a trajectory: shape (noutputs, n), one vectorized pass."""
        UB, Y = self.signals(t, X, U)
        return self.program.output_map @ np.vstack([Y, UB])

    def output(self, t, x, u=None):
        """The diagram's outputs at one time and state, shape (noutputs,)."""
        U = None if u is None else np.asarray(u, dtype=float).reshape(-1, 1)
        return self.outputs([t], np.asarray(x, dtype=float).reshape(-1, 1), U)[:, 0]

    def __repr__(self):
        return f"<CompiledLoop {self.name!r}: {' -> '.join(self.order)}>"


def finite_difference_jacobian(f, t, x, step=1.5e-8):
    """Forward-difference Jacobian of ``f(t, x)`` with respect to `x`.

    Each state is perturbed by ``step * max(1, |x_i|)`` (about the square
    root of the float spacing, relative to the state's size).

    Returns
    -------
    ndarray, shape (len(x), len(x))
    """
    x0 = np.asarray(x, dtype=float)
    f0 = np.asarray(f(t, x0), dtype=float)
    jac = np.empty((f0.size, x0.size))
    for i in range(x0.size):
        h = step * max(1.0, abs(x0[i]))
        xi = x0.copy()
        xi[i] += h
        jac[:, i] = (np.asarray(f(t, xi), dtype=float) - f0) / h
    return jac


def compile_loop(sys, feedthrough=None):
    """Compile a block diagram into one right-hand-side (or next-state) function.

    A continuous-time diagram gives the state derivative; a discrete-time
    one (every block at one ``dt``, as :func:`control.interconnect` requires)
    gives the next state ``x[k+1]``, in the same signal order (the digital
    controllers of :func:`tceas_ctrl.sampled_loop` run this way).

    Parameters
    ----------
    sys : control.NonlinearIOSystem
        Usually a diagram from :func:`control.interconnect` (for example
        :func:`tceas_ctrl.closed_loop`); a lone block also compiles.
    feedthrough : dict, optional
        ``{block name: bool}``: whether a block's outputs depend on its
        inputs at the same instant, for blocks that are not tceas-ctrl's
        (those are assumed to, unless they have no output function or a
        zero ``D``). Overrides a block's own declaration too.

    Returns
    -------
    CompiledLoop

    Raises
    ------
    AlgebraicLoopError
        If blocks with direct feedthrough form a cycle; the message names them.
    ValueError
        For a discrete-time block in a continuous-time diagram, or a
        `feedthrough` entry that names no block.
    TypeError
        If `sys` is not a python-control system, or the installed
        python-control lays out interconnections differently from the
        supported version.

    Examples
    --------
    >>> import tceas_ctrl as tc
    >>> loop = tc.closed_loop("ARSTC", "positioning")
    >>> compiled = compile_loop(loop)
    >>> compiled.order
    ('plant', 'adaptation', 'disturbance', 'reference', 'friction', 'controller')
    >>> x = tc.initial_state(loop, t0=1.0)
    >>> bool(abs(compiled.rhs(1.0, x) - loop.dynamics(1.0, x, [])).max() < 1e-9)
    True
    """
    return CompiledLoop(sys, feedthrough)
