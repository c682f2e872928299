"""A symbolic math backend (CasADi's SX) and the exact Jacobian of a loop, from its kernels.

The kernels of :mod:`tceas_ctrl.model` and :mod:`tceas_ctrl.laws` take the
math backend as an argument ``xp`` (:mod:`tceas_ctrl.backend`). Called with
:func:`symbolic_backend`, on CasADi symbols, the same code builds the
expression graph of a block; :func:`loop_jacobian` walks a
:class:`~tceas_ctrl.program.LoopProgram` with it and differentiates the
whole right-hand side by CasADi's automatic differentiation. Nothing of the
model is typed again for the Jacobian.

The graph's inputs are the time ``t``, the states ``x``, the diagram's
inputs ``u``, the outputs of the blocks of time alone (reference, road:
their derivative with respect to the state is zero, so they enter as
values) and the blocks' numbers ``P``, packed as the numba engine packs
them (:mod:`tceas_ctrl.jit_loop`), so that one traced Jacobian serves every
parameter value. :meth:`LoopJacobian.source` writes CasADi's evaluation
algorithm as straight-line Python that numba compiles into the CVODE
Jacobian callback (:mod:`tceas_ctrl.jit_cvode`).

What cannot be traced: a kernel that branches in Python on a signal or on
a number (``if x > 0``: a symbol has no truth value), or that writes
symbols into a float array. Flags of a block's numbers (``bool`` fields)
stay Python booleans, so ``if k.smooth`` traces. :class:`SymbolicTraceError`
names the block; the solver then uses CVODE's own difference quotients.

CasADi is optional (``pip install "tceas-ctrl[fast]"``); :func:`available`
tells whether it is installed.
"""

import functools
import importlib.util
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .backend import MathBackend
from .jit_loop import packed_blocks, packed_constants
from .program import OutputCall, StateOutputs, TableRead, UpdateCall

casadi = None                       # imported on first use: it costs about 0.2 s

__all__ = ["available", "symbolic_backend", "loop_jacobian", "loop_rhs", "loop_step", "LoopJacobian",
           "HELPERS",
           "SymbolicTraceError", "symbolic_constants"]


class SymbolicTraceError(ValueError):
    """A block's kernel cannot be traced on symbols (the message names the block and why)."""


@functools.lru_cache(maxsize=1)
def _installed():
    return importlib.util.find_spec("casadi") is not None


def available():
    """Whether CasADi is installed (without importing it)."""
    return casadi is not None or _installed()


def _require():
    global casadi
    if casadi is None:
        try:
            import casadi as module
        except ImportError as exc:
            raise ImportError("the symbolic backend needs CasADi: pip install "
                              "'tceas-ctrl[fast]'") from exc
        casadi = module


_BACKEND = []


def symbolic_backend():
    """The math backend on CasADi ``SX`` symbols (made once).

    ``any`` is False on symbols: a kernel's guard on values (a plant
    without leverage, say) cannot be decided on a graph; the numeric
    kernels keep it at every evaluation.
    """
    _require()
    if not _BACKEND:
        ca = casadi
        _BACKEND.append(MathBackend(
            "symbolic", sin=ca.sin, cos=ca.cos, tanh=ca.tanh, exp=ca.exp, sqrt=ca.sqrt,
            floor=ca.floor, abs=ca.fabs, maximum=ca.fmax, minimum=ca.fmin,
            clip=lambda v, lo, hi: ca.fmin(ca.fmax(v, lo), hi),
            any=lambda c: False, where=ca.if_else, logical_and=ca.logic_and,
            logical_or=ca.logic_or, zeros=lambda n: np.zeros(n, dtype=object)))
    return _BACKEND[0]


def symbolic_constants(value, P, start=0):
    """`value` rebuilt with the symbols ``P[start:]`` in place of its floats.

    Walks `value` in the order in which :func:`tceas_ctrl.jit_loop.packed_constants`
    packs a block's numbers, so that symbol ``P[i]`` is number ``i`` of the packed
    array. Booleans stay booleans (they are flags that select code) but
    keep their slot.

    Returns
    -------
    (object, int)
        The rebuilt value and the index after its last number.
    """
    if isinstance(value, tuple):
        parts = []
        for item in value:
            part, start = symbolic_constants(item, P, start)
            parts.append(part)
        if hasattr(type(value), "_fields"):
            return type(value)(*parts), start
        return tuple(parts), start
    if isinstance(value, np.ndarray):
        size = value.size
        items = np.empty(size, dtype=object)
        for i in range(size):
            items[i] = P[start + i]
        return items, start + size
    if isinstance(value, (bool, np.bool_)):
        return bool(value), start + 1
    if isinstance(value, (int, float, np.floating, np.integer)):
        return P[start], start + 1
    raise SymbolicTraceError(f"constant {value!r} of type {type(value).__name__} cannot be "
                             "traced")


def _time_alone(program):
    return {s.block for s in program.steps if isinstance(s, TableRead)} | {
        s.block for s in program.steps
        if isinstance(s, OutputCall) and program.blocks[s.block].of_time_alone}


def _to_tuple(values, block, what):
    try:
        values = tuple(values[i] for i in range(len(values)))
    except TypeError as exc:
        raise SymbolicTraceError(f"the {what} of block {block.name!r} are not a sequence: "
                                 f"{exc}") from exc
    if any(isinstance(v, (float, np.floating)) and v != v for v in values):
        # numpy turns a symbol written into a float array into NaN, without an error
        raise SymbolicTraceError(f"the {what} of block {block.name!r} are NaN on symbols: "
                                 "its kernel writes them into a float array (use xp.zeros)")
    return values


#: Straight-line Python of CasADi's scalar operations (``{0}``, ``{1}``: the operands).
_OPERATIONS = {}


def _operations():
    if _OPERATIONS:
        return _OPERATIONS
    _require()
    ca = casadi
    table = {
        "ASSIGN": "{0}", "ADD": "{0} + {1}", "SUB": "{0} - {1}", "MUL": "{0} * {1}",
        "DIV": "{0} / {1}", "NEG": "-{0}", "TWICE": "2.0 * {0}", "SQ": "{0} * {0}",
        "INV": "1.0 / {0}", "POW": "{0} ** {1}", "CONSTPOW": "{0} ** {1}",
        "EXP": "math.exp({0})", "LOG": "math.log({0})", "SQRT": "math.sqrt({0})",
        "SIN": "math.sin({0})", "COS": "math.cos({0})", "TAN": "math.tan({0})",
        "ASIN": "math.asin({0})", "ACOS": "math.acos({0})", "ATAN": "math.atan({0})",
        "SINH": "math.sinh({0})", "COSH": "math.cosh({0})", "TANH": "math.tanh({0})",
        "ATAN2": "math.atan2({0}, {1})", "FABS": "abs({0})", "FMIN": "min({0}, {1})",
        "FMAX": "max({0}, {1})", "FLOOR": "float(math.floor({0}))",
        "CEIL": "float(math.ceil({0}))", "COPYSIGN": "math.copysign({0}, {1})",
        "ERF": "math.erf({0})", "FMOD": "math.fmod({0}, {1})",
        "SIGN": "sx_sign({0})", "LT": "sx_less({0}, {1})", "LE": "sx_less_equal({0}, {1})",
        "EQ": "sx_equal({0}, {1})", "NE": "sx_not_equal({0}, {1})", "NOT": "sx_not({0})",
        "AND": "sx_and({0}, {1})", "OR": "sx_or({0}, {1})",
        "IF_ELSE_ZERO": "sx_if_else_zero({0}, {1})",
    }
    _OPERATIONS.update({getattr(ca, "OP_" + name): text for name, text in table.items()})
    return _OPERATIONS


# CasADi's comparisons and selection, as functions: a conditional expression in the
# straight-line code would split it into basic blocks, and numba's compile time grows
# with blocks times variables (measured: 953 lines, 174 blocks, 5.3 s)
def sx_sign(a):
    """CasADi's ``sign``: 1, -1, or 0 at 0."""
    return 1.0 if a > 0.0 else (-1.0 if a < 0.0 else 0.0)


def sx_less(a, b):
    return 1.0 if a < b else 0.0


def sx_less_equal(a, b):
    return 1.0 if a <= b else 0.0


def sx_equal(a, b):
    return 1.0 if a == b else 0.0


def sx_not_equal(a, b):
    return 1.0 if a != b else 0.0


def sx_not(a):
    return 1.0 if a == 0.0 else 0.0


def sx_and(a, b):
    return 1.0 if (a != 0.0 and b != 0.0) else 0.0


def sx_or(a, b):
    return 1.0 if (a != 0.0 or b != 0.0) else 0.0


def sx_if_else_zero(condition, value):
    """CasADi's ``if_else_zero``: `value` where `condition` holds, else 0 (even for NaN)."""
    return value if condition != 0.0 else 0.0


#: The functions the Jacobian's source calls, by the name it calls them.
HELPERS = {f.__name__: f for f in (sx_sign, sx_less, sx_less_equal, sx_equal, sx_not_equal,
                                    sx_not, sx_and, sx_or, sx_if_else_zero)}


def _literal(value):
    """Python source of a float, ``math.nan`` and ``math.inf`` included."""
    value = float(value)
    if value != value:
        return "math.nan"
    if value in (math.inf, -math.inf):
        return "math.inf" if value > 0 else "-math.inf"
    return repr(value)


@dataclass(frozen=True)
class LoopJacobian:
    """The exact Jacobian ``df/dx`` of a loop's right-hand side, traced from its kernels.

    Attributes
    ----------
    function : casadi.Function
        ``(t, x, u, y_time, P) -> (f, J)``: the right-hand side and its
        Jacobian (dense, ``nstates x nstates``).
    time_outputs : tuple of int
        The block outputs (``y`` indices of the program) that enter as
        values, in the order of the input ``y_time``.
    nstates : int
    nonzeros : int
        Entries of the Jacobian that are not structurally zero.
    """

    function: Any
    time_outputs: tuple
    nstates: int
    nonzeros: int

    def evaluate(self, t, x, u, y_time, P):
        """``(f, J)`` as arrays, evaluated by CasADi (for tests and diagnosis)."""
        f, J = self.function(t, np.asarray(x, float), np.asarray(u, float),
                             np.asarray(y_time, float), np.asarray(P, float))
        return np.asarray(f).reshape(-1), np.asarray(J)

    def source(self, indent="    "):
        """Straight-line Python that writes the Jacobian into ``J`` (column-major, every entry).

        Reads ``t``, ``x[i]``, ``u[i]``, ``y<k>`` (the outputs of the blocks
        of time alone) and ``P[i]``; uses ``math`` and the functions of
        :data:`HELPERS`, by their names. Raises
        :class:`SymbolicTraceError` for an operation it cannot write.
        """
        ca, ops = casadi, _operations()
        jac = self.function.slice("jacobian", [0, 1, 2, 3, 4], [1])
        rows, cols = jac.sparsity_out(0).get_triplet()
        inputs = ("t", "x[{}]", "u[{}]", None, "P[{}]")
        lines = []
        for k in range(jac.n_instructions()):
            op, out = jac.instruction_id(k), jac.instruction_output(k)
            args = jac.instruction_input(k)
            if op == ca.OP_CONST:
                lines.append(f"{indent}w{out[0]} = {_literal(jac.instruction_constant(k))}")
            elif op == ca.OP_INPUT:
                which, nz = args
                name = (f"y{self.time_outputs[nz]}" if which == 3
                        else inputs[which].format(nz))
                lines.append(f"{indent}w{out[0]} = {name}")
            elif op == ca.OP_OUTPUT:
                nz = out[1]
                lines.append(f"{indent}J[{cols[nz] * self.nstates + rows[nz]}] = w{args[0]}")
            elif op in ops:
                lines.append(f"{indent}w{out[0]} = "
                             + ops[op].format(*[f"w{a}" for a in args]))
            else:
                raise SymbolicTraceError(f"CasADi operation {op} has no Python form here")
        return lines


def _trace(program, trace_time, with_outputs=False, fixed=()):
    """``(t, x, u, y_time, time_outputs, P, f)``: the right-hand side of `program` on symbols.

    With `trace_time` the blocks of time alone are traced too (then
    ``y_time`` is empty); else their outputs are the symbols ``y_time``.
    With `with_outputs` the diagram's outputs follow ``f``, as one column.
    The blocks in `fixed` (indices) are traced with their numbers, not with
    the symbols ``P`` (for kernels that branch on a number).
    """
    _require()
    ca, xp = casadi, symbolic_backend()
    n = program.nstates
    timed = set() if trace_time else _time_alone(program)
    t, x = ca.SX.sym("t"), ca.SX.sym("x", n)
    u = ca.SX.sym("u", len(program.input_labels))
    time_outputs = tuple(k for b in sorted(timed) for k in program.blocks[b].outputs)
    y_time = ca.SX.sym("y_time", len(time_outputs))
    y = {k: y_time[i] for i, k in enumerate(time_outputs)}
    P = ca.SX.sym("P", packed_constants(program).size)
    constants, start = {}, 0
    for b in packed_blocks(program):
        numbers = program.blocks[b].kernel.jit.constants
        constants[b], start = symbolic_constants(numbers, P, start)
        if b in fixed:
            constants[b] = numbers
    xs = [x[i] for i in range(n)]
    us = [u[i] for i in range(u.shape[0])]

    def inputs_of(block):
        values = []
        for i in block.inputs:
            total = 0.0
            for kind, k, gain in program.feeds[i]:
                term = y[k] if kind == "y" else us[k]
                total = total + (term if gain == 1.0 else gain * term)
            values.append(total)
        return tuple(values)

    derivatives = [None] * n
    for step in program.steps:
        b = step.block
        block = program.blocks[b]
        if b in timed and not isinstance(step, UpdateCall):
            continue
        states = tuple(xs[i] for i in block.states)
        if isinstance(step, StateOutputs):
            for j, k in enumerate(block.outputs):
                y[k] = states[j]
            continue
        form = block.kernel.jit
        if form is None or isinstance(step, TableRead):
            raise SymbolicTraceError(f"block {block.name!r} has no compiled form to trace")
        kernel = form.update if isinstance(step, UpdateCall) else form.output
        if isinstance(step, OutputCall) and not block.feedthrough:
            args = (0.0,) * len(block.inputs)
        else:
            args = inputs_of(block)
        try:
            values = kernel(t, states, args, constants[b], xp)
        except Exception as exc:
            error = SymbolicTraceError(
                f"the kernel {kernel.__qualname__} of block {block.name!r} cannot be traced "
                f"on symbols: {type(exc).__name__}: {exc}")
            error.block = b
            raise error from exc
        values = _to_tuple(values, block, "outputs" if isinstance(step, OutputCall)
                           else "state derivatives")
        if isinstance(step, OutputCall):
            for j, k in enumerate(block.outputs):
                y[k] = values[j]
        else:
            for j, i in enumerate(block.states):
                derivatives[i] = values[j]
    f = ca.vertcat(*[ca.SX(d) for d in derivatives]) if n else ca.SX(0, 1)
    if not with_outputs:
        return t, x, u, y_time, time_outputs, P, f
    feeds = [None] * len(program.feeds)

    def block_input(i):
        if feeds[i] is None:
            feeds[i] = sum(((y[k] if kind == "y" else us[k]) * gain
                            for kind, k, gain in program.feeds[i]), ca.SX(0.0))
        return feeds[i]

    outputs = []
    for terms in program.outputs:
        total = ca.SX(0.0)
        for kind, k, gain in terms:
            term = y[k] if kind == "y" else us[k] if kind == "u" else block_input(k)
            total = total + (term if gain == 1.0 else gain * term)
        outputs.append(total)
    return t, x, u, y_time, time_outputs, P, f, ca.vertcat(*outputs)


def loop_jacobian(program):
    """Trace `program` on symbols and differentiate it: a :class:`LoopJacobian`.

    Parameters
    ----------
    program : LoopProgram
        Continuous-time, every block with states or with outputs that
        depend on the state has a compiled form
        (:class:`~tceas_ctrl.blocks.JitForm`).

    Raises
    ------
    SymbolicTraceError
        Naming the block whose kernel cannot be traced, and why.
    ImportError
        Without CasADi.
    """
    t, x, u, y_time, time_outputs, P, f = _trace(program, trace_time=False)
    ca = casadi
    J = ca.jacobian(f, x)
    function = ca.Function("loop_jacobian", [t, x, u, y_time, P], [f, ca.densify(J)],
                           ["t", "x", "u", "y_time", "P"], ["f", "jacobian"])
    return LoopJacobian(function, time_outputs, program.nstates, int(J.nnz()))


def loop_step(program):
    """One sample of a discrete-time `program` on symbols: ``(t, x, u, y_time, P) -> (x+, y)``.

    The blocks of time alone (the reference) are not traced: their outputs
    are the inputs ``y_time``, so that the command comes from outside (as a
    drive gets it from its trajectory generator). ``x+`` are the next states
    and ``y`` the diagram's outputs, in the order of ``program.state_labels``
    and ``program.output_labels``; ``P`` is the packed numbers of the blocks
    (:func:`tceas_ctrl.jit_loop.packed_constants`). The code generator
    (:mod:`tceas_ctrl.codegen`) emits it as C.

    Returns
    -------
    (casadi.Function, tuple of int, tuple of int)
        The function; the program's block outputs that ``y_time`` holds; the
        blocks traced with their numbers (a kernel that branches on a number,
        such as the encoder on its step, cannot take it as a symbol: those
        numbers are fixed in the function, their ``P`` entries unused).

    Raises
    ------
    SymbolicTraceError
        As :func:`loop_jacobian`, or for a continuous-time program.
    """
    if not program.discrete:
        raise SymbolicTraceError(f"program {program.name!r} is continuous-time: loop_step "
                                 "takes a discrete-time diagram (use loop_rhs)")
    fixed = set()
    while True:      # a block whose kernel branches on one of its numbers keeps its numbers
        try:
            t, x, u, y_time, time_outputs, P, f, y = _trace(
                program, trace_time=False, with_outputs=True, fixed=fixed)
            break
        except SymbolicTraceError as exc:
            block = getattr(exc, "block", None)
            if block is None or block in fixed:
                raise
            fixed.add(block)
    function = casadi.Function("loop_step", [t, x, u, y_time, P], [f, y],
                               ["t", "x", "u", "y_time", "P"], ["x_next", "y"])
    return function, time_outputs, tuple(sorted(fixed))


def loop_rhs(program):
    """The whole right-hand side of `program` as a CasADi function ``f(t, x, u, P)``.

    Every block is traced, those of time alone too, so that CasADi's own
    integrators (or its C code generator) can take the loop whole; ``P`` is
    the packed numbers of the numba engine
    (``CompiledLoop.jitted().constants``).

    Returns
    -------
    casadi.Function

    Raises
    ------
    SymbolicTraceError
        As :func:`loop_jacobian`.
    """
    t, x, u, _, _, P, f = _trace(program, trace_time=True)
    return casadi.Function("loop_rhs", [t, x, u, P], [f], ["t", "x", "u", "P"], ["f"])


@functools.lru_cache(maxsize=1)
def _fingerprint():
    """A hash of this module's code and CasADi's version (a traced Jacobian's provenance)."""
    import hashlib
    import inspect
    import sys
    from importlib.metadata import PackageNotFoundError, version
    try:
        casadi_version = version("casadi")
    except PackageNotFoundError:
        casadi_version = "absent"
    source = inspect.getsource(sys.modules[__name__])
    return hashlib.sha256(f"{source}{casadi_version}".encode()).hexdigest()[:16]
