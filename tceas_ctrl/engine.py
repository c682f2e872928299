"""The compiled loop: a block diagram evaluated once per call, in signal order.

python-control's interconnect evaluates a diagram by sweeping every block's
output function until the signals stop changing (for the paper's loop,
three sweeps over its six blocks per right-hand side).
:func:`compile_loop` reads the same diagram (the blocks and the connection
matrices of a :func:`control.interconnect` system) and writes one
right-hand-side function that

* evaluates first the blocks whose outputs do not depend on their inputs
  (the plant, the adaptation, the reference, a road), then the others
  (friction, controller, mount loads) in an order in which every input is
  computed before it is read, each exactly once;
* keeps every signal in a local variable and calls each block's
  :class:`~tceas_ctrl.blocks.Kernel` on plain floats;
* refuses a diagram whose direct-feedthrough blocks form a cycle (an
  algebraic loop), naming the blocks of the cycle.

A block that is not one of tceas-ctrl's (no kernel) is called through its
python-control update and output functions, and a linear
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
from dataclasses import dataclass

import control as ct
import numpy as np

from ._compat import block_functions, interconnect_layout
from .blocks._base import Kernel, block_info, state_space_form

__all__ = ["compile_loop", "CompiledLoop", "AlgebraicLoopError", "finite_difference_jacobian"]


class AlgebraicLoopError(ValueError):
    """The diagram has a cycle of blocks whose outputs depend on their inputs.

    Attributes
    ----------
    cycle : list of str
        Names of the blocks on the cycle, the first repeated at the end.
    """

    def __init__(self, cycle, assumed=()):
        self.cycle = list(cycle)
        message = ("algebraic loop: the outputs of " + " -> ".join(
            repr(name) for name in self.cycle) + " depend on each other at the same instant "
            "(every block on the cycle has direct feedthrough)")
        assumed = [name for name in dict.fromkeys(self.cycle) if name in assumed]
        if assumed:
            message += (f"; {assumed} are not tceas-ctrl blocks and were assumed to have "
                        "feedthrough: if their outputs depend only on their states, say so with "
                        f"feedthrough={{{assumed[0]!r}: False}} (compile_loop or simulate), or "
                        "use simulate(..., engine='interconnect')")
        else:
            message += "; break it with a block that has states"
        super().__init__(message)


@dataclass(frozen=True)
class _Block:
    """One block of the compiled diagram: its kernel and where its signals live."""

    name: str
    kernel: Kernel
    feedthrough: bool
    states: range           # indices in the diagram's state vector
    inputs: range           # indices in the stacked block inputs
    outputs: range          # indices in the stacked block outputs


def _kernel_of(block, params):
    """``(kernel, feedthrough, declared)`` of a block: its own, or from python-control's API."""
    info = block_info(block)
    if info is not None:
        return info.kernel, info.feedthrough, True
    if isinstance(block, ct.StateSpace):
        A, B, C, D = (np.asarray(m, dtype=float) for m in (block.A, block.B, block.C, block.D))

        def update(t, x, u):
            return (A @ np.asarray(x, dtype=float) + B @ np.asarray(u, dtype=float)).tolist()

        def output(t, x, u):
            return (C @ np.asarray(x, dtype=float) + D @ np.asarray(u, dtype=float)).tolist()

        def output_many(t, x, u):
            return C @ np.asarray(x, dtype=float).reshape(-1, t.size) + D @ np.asarray(
                u, dtype=float).reshape(-1, t.size)

        return Kernel(output, update, output_many, state_space_form(A, B, C, D)), bool(
            np.any(D)), True
    local = dict(block.params)
    local.update(params)
    update, output = block_functions(block, local)
    if output is None:
        # python-control's convention: no output function means y = x
        return Kernel(None, update, None), False, True
    # unknown: assume the outputs may depend on the inputs
    return Kernel(output, update if block.nstates else None, None), True, False


def _order(blocks, connect_map, assumed=()):
    """Evaluation order of the outputs; raises AlgebraicLoopError for a cycle."""
    owner = np.empty(connect_map.shape[1], dtype=int)
    for b, block in enumerate(blocks):
        owner[list(block.outputs)] = b
    feeds = {b: sorted({int(owner[k]) for i in block.inputs
                        for k in np.flatnonzero(connect_map[i])})
             for b, block in enumerate(blocks)}
    order = [b for b, block in enumerate(blocks) if not block.feedthrough]
    state = {b: "done" for b in order}      # feedthrough blocks: absent, "open" or "done"

    def visit(b, path):
        state[b] = "open"
        for a in feeds[b]:
            if state.get(a) == "open":
                cycle = path[path.index(a):] + [a]
                raise AlgebraicLoopError([blocks[i].name for i in cycle], assumed)
            if a not in state:
                visit(a, path + [a])
        state[b] = "done"
        order.append(b)

    for b, block in enumerate(blocks):
        if block.feedthrough and b not in state:
            visit(b, [b])
    return order


def _terms(row):
    """Nonzero entries of a connection row: ``[(index, gain), ...]``."""
    return [(int(k), float(row[k])) for k in np.flatnonzero(row)]


class CompiledLoop:
    """A block diagram compiled to one right-hand-side (or next-state) function.

    Made by :func:`compile_loop`. It keeps no state between calls, so one
    compiled loop may serve several threads.

    Attributes
    ----------
    system : control.NonlinearIOSystem
        The diagram it was compiled from (not modified).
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
        if not isinstance(sys, ct.NonlinearIOSystem):
            raise TypeError(f"sys = {sys!r} is not allowed: must be a control.NonlinearIOSystem")
        self.discrete = bool(ct.isdtime(sys, strict=True))
        self.dt = sys.dt if self.discrete else 0
        layout = interconnect_layout(sys)
        self.system = sys
        self.name = sys.name
        self.nstates, self.ninputs, self.noutputs = sys.nstates, sys.ninputs, sys.noutputs
        self.state_labels = list(sys.state_labels)
        self.input_labels = list(sys.input_labels)
        self.output_labels = list(sys.output_labels)
        self._layout = layout
        overrides = dict(feedthrough or {})
        unknown = set(overrides) - {b.name for b in layout.blocks}
        if unknown:
            raise ValueError(f"feedthrough names {sorted(unknown)}, which are not blocks of "
                             f"{sys.name!r}; its blocks: {[b.name for b in layout.blocks]}")
        blocks, assumed, xi, ui, yi = [], [], 0, 0, 0
        for block in layout.blocks:
            if ct.isdtime(block, strict=True) and not self.discrete:
                raise ValueError(f"block {block.name!r} is discrete-time (dt = {block.dt!r}) in "
                                 f"the continuous-time diagram {sys.name!r}")
            kernel, through, declared = _kernel_of(block, layout.params)
            if block.name in overrides:
                through = bool(overrides[block.name])
                if not through and kernel.output is None and not block.nstates:
                    raise ValueError(f"feedthrough[{block.name!r}] = False is not allowed for "
                                     "a block without states or output function")
            elif not declared:
                assumed.append(block.name)
            blocks.append(_Block(block.name, kernel, through,
                                 range(xi, xi + block.nstates), range(ui, ui + block.ninputs),
                                 range(yi, yi + block.noutputs)))
            xi, ui, yi = xi + block.nstates, ui + block.ninputs, yi + block.noutputs
        self._blocks = blocks
        self._n_block_inputs, self._n_block_outputs = ui, yi
        self._feeds = [(_terms(layout.connect_map[i]), _terms(layout.input_map[i]))
                       for i in range(ui)]
        self._order = _order(blocks, layout.connect_map, assumed)
        self.order = tuple(blocks[b].name for b in self._order)
        # blocks without inputs or states: functions of time alone, which a fixed-step
        # integrator can tabulate ahead for all its stage times in one vectorized call
        self._sources = [b for b in self._order if not blocks[b].inputs and not blocks[b].states
                         and blocks[b].outputs and blocks[b].kernel.output is not None]
        self.sources = tuple(blocks[b].name for b in self._sources)
        self._generated = {}
        self.source, self._rhs = self._generate(False, False)
        self._jitted, self._jit_lock = None, threading.Lock()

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
                self._jitted = JitLoop(self)
            return self._jitted

    # --- the generated right-hand side -------------------------------------------------

    def _input_expression(self, i):
        from_outputs, from_inputs = self._feeds[i]
        terms = [f"y{k}" if g == 1.0 else f"{g!r} * y{k}" for k, g in from_outputs]
        terms += [f"u[{m}]" if g == 1.0 else f"{g!r} * u[{m}]" for m, g in from_inputs]
        if not terms:
            return "0.0"
        return terms[0] if len(terms) == 1 else "(" + " + ".join(terms) + ")"

    def _inputs_tuple(self, block):
        items = [self._input_expression(i) for i in block.inputs]
        return "(" + "".join(f"{e}, " for e in items) + ")"

    def _output_expression(self, j):
        """Diagram output `j` as an expression of the block outputs and inputs."""
        row = self._layout.output_map[j]
        terms = []
        for k, g in _terms(row):
            expr = (f"y{k}" if k < self._n_block_outputs
                    else self._input_expression(k - self._n_block_outputs))
            terms.append(expr if g == 1.0 else f"{g!r} * {expr}")
        if not terms:
            return "0.0"
        return terms[0] if len(terms) == 1 else "(" + " + ".join(terms) + ")"

    def _generate(self, tabulated, with_outputs):
        namespace = {}
        head = "def rhs(t, x, u, s):" if tabulated else "def rhs(t, x, u):"
        # the fixed-step integrators keep their states as lists of floats already
        lines = [head] + ([] if tabulated else [
            "    x = x.tolist()" if not self.discrete else "    x = list(x)"])
        column = 0
        for b in self._order:
            block = self._blocks[b]
            lines.append(f"    # {block.name!r}: outputs"
                         + ("" if block.feedthrough else " (no feedthrough)"))
            ys = [f"y{k}" for k in block.outputs]
            if not ys:
                continue
            target = ", ".join(ys) + ("," if len(ys) == 1 else "")
            if tabulated and b in self._sources:      # read from the table
                lines.append(f"    {target} = s[{column}:{column + len(ys)}]")
                column += len(ys)
                continue
            xs = f"x[{block.states.start}:{block.states.stop}]" if block.states else "()"
            if block.kernel.output is None:          # outputs are the first states
                start = block.states.start
                lines.append(f"    {target} = x[{start}:{start + len(ys)}]")
                continue
            namespace[f"out{b}"] = block.kernel.output
            if block.feedthrough:
                inputs = self._inputs_tuple(block)
            else:
                namespace[f"zeros{b}"] = (0.0,) * len(block.inputs)
                inputs = f"zeros{b}"
            lines.append(f"    {target} = out{b}(t, {xs}, {inputs})")
        parts = []
        for b, block in enumerate(self._blocks):
            if not block.states:
                continue
            if block.kernel.update is None:
                raise ValueError(f"block {block.name!r} has {len(block.states)} states but its "
                                 "kernel has no update function")
            namespace[f"upd{b}"] = block.kernel.update
            lines.append(f"    # {block.name!r}: " + ("next state" if self.discrete
                                                      else "state derivatives"))
            lines.append(f"    d{b} = upd{b}(t, x[{block.states.start}:{block.states.stop}], "
                         f"{self._inputs_tuple(block)})")
            parts.append(f"*d{b}")
        # a list: solve_ivp converts it (np.asarray) anyway
        result = f"[{', '.join(parts)}]"
        if with_outputs:
            outs = ", ".join(self._output_expression(j) for j in range(self.noutputs))
            lines.append("    # the diagram's outputs")
            result = f"{result}, [{outs}]"
        lines.append(f"    return {result}")
        source = "\n".join(lines) + "\n"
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
        for b in self._sources:
            block = self._blocks[b]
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
        x = np.asarray(x, dtype=float).reshape(-1)
        if x.size != self.nstates:
            raise ValueError(f"x has {x.size} values: {self.name!r} has {self.nstates} states "
                             f"{self.state_labels}")
        dx, y = self.generated(outputs=True)(t, x, self._inputs(u))
        return np.array(dx, dtype=float), np.array(y, dtype=float)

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
        x = np.asarray(x, dtype=float).reshape(-1)
        if x.size != self.nstates:
            raise ValueError(f"x has {x.size} values: {self.name!r} has {self.nstates} states "
                             f"{self.state_labels}")
        return np.array(self._rhs(t, x, self._inputs(u)), dtype=float)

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
        Y = np.zeros((self._n_block_outputs, n))
        UB = np.zeros((self._n_block_inputs, n))

        filled = set()       # blocks whose inputs UB already holds

        def block_inputs(block):
            filled.add(block.name)
            for i in block.inputs:
                from_outputs, from_inputs = self._feeds[i]
                UB[i] = sum((g * Y[k] for k, g in from_outputs), np.zeros(n)) + sum(
                    (g * U[m] for m, g in from_inputs), np.zeros(n))
            return UB[block.inputs.start:block.inputs.stop]

        for b in self._order:
            block = self._blocks[b]
            if not block.outputs:
                continue
            xs = X[block.states.start:block.states.stop]
            kernel = block.kernel
            if kernel.output is None:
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
        for block in self._blocks:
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
        labels = [lab for block in self._layout.blocks for lab in block.output_labels]

        def finite(values):
            return bool(np.all(np.isfinite(values)))

        for b in self._order:
            block = self._blocks[b]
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
        for block in self._blocks:
            if not block.states or block.kernel.update is None:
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
        return self._layout.output_map @ np.vstack([Y, UB])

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
