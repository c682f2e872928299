"""The program of a block diagram: the ordered, typed steps of one evaluation.

:func:`loop_program` reads a diagram (the blocks and the connection matrices
of a :func:`control.interconnect` system) and returns a
:class:`LoopProgram`: the blocks, where each block's inputs come from (a
:data:`Sum` of block outputs and diagram inputs), and the steps that
evaluate it once, in an order in which every signal is computed before it
is read:

* :class:`TableRead`: the outputs of a block of time alone (reference,
  road), read from a table computed ahead for many times;
* :class:`StateOutputs`: a block whose outputs are its first states;
* :class:`OutputCall`: a block's output kernel, with its inputs if it has
  direct feedthrough;
* :class:`UpdateCall`: a block's state derivatives (its next state, in a
  discrete-time diagram).

The program is data, and the back ends are emitters that read it: the
Python function of :class:`tceas_ctrl.engine.CompiledLoop` and the numba
module of :mod:`tceas_ctrl.jit_loop` walk the same steps. Blocks whose
outputs do not depend on their inputs come first; a cycle of feedthrough
blocks is an algebraic loop (:class:`~tceas_ctrl.errors.AlgebraicLoopError`).
"""

from dataclasses import dataclass, replace

import control as ct
import numpy as np

from ._compat import block_functions, interconnect_layout
from .blocks._base import Kernel, block_info, state_space_form
from .errors import AlgebraicLoopError

__all__ = ["loop_program", "check_params", "LoopProgram", "ProgramBlock", "TableRead", "StateOutputs",
           "OutputCall", "UpdateCall", "render_sum"]


@dataclass(frozen=True)
class ProgramBlock:
    """One block of a program: its kernel and where its signals live.

    Attributes
    ----------
    name : str
    kernel : Kernel
    feedthrough : bool
        Whether its outputs depend on its inputs at the same instant.
    states, inputs, outputs : range
        Indices in the diagram's state vector, the stacked block inputs and
        the stacked block outputs (``y0, y1, ...``).
    """

    name: str
    kernel: Kernel
    feedthrough: bool
    states: range
    inputs: range
    outputs: range

    @property
    def of_time_alone(self):
        """No inputs, no states, and outputs computed by a kernel: a function of time."""
        return (not self.inputs and not self.states and bool(self.outputs)
                and self.kernel.output is not None)


@dataclass(frozen=True)
class TableRead:
    """Outputs of block `block` read from the table ``s`` from column `column` on."""
    block: int
    column: int


@dataclass(frozen=True)
class StateOutputs:
    """Outputs of block `block` are its first states."""
    block: int


@dataclass(frozen=True)
class OutputCall:
    """Outputs of block `block` from its output kernel (with its inputs if it feeds through)."""
    block: int


@dataclass(frozen=True)
class UpdateCall:
    """State derivatives (next state, in discrete time) of block `block`."""
    block: int


#: A linear combination of signals, ``((kind, index, gain), ...)``: ``kind`` is ``'y'`` (a
#: block output), ``'u'`` (a diagram input) or ``'b'`` (a block input, for diagram outputs).
Sum = tuple


def render_sum(terms, inputs=None):
    """Source of a :data:`Sum`: ``'y3'``, ``'(y1 + 2.0 * u[0])'`` or ``'0.0'``.

    `inputs` renders a block input (``'b'`` terms), which diagram outputs may read.
    """
    parts = []
    for kind, k, gain in terms:
        expr = {"y": f"y{k}", "u": f"u[{k}]"}.get(kind) or inputs(k)
        parts.append(expr if gain == 1.0 else f"{gain!r} * {expr}")
    if not parts:
        return "0.0"
    return parts[0] if len(parts) == 1 else "(" + " + ".join(parts) + ")"


@dataclass(frozen=True)
class LoopProgram:
    """The ordered, typed steps of one evaluation of a diagram (see the module docstring).

    Attributes
    ----------
    name : str
    discrete : bool
        Whether the updates are next states (a discrete-time diagram).
    dt : float
        Sample time (0 in continuous time).
    blocks : tuple of ProgramBlock
        In the order python-control stacks them.
    feeds : tuple of Sum
        Where each block input comes from (``'y'`` and ``'u'`` terms).
    outputs : tuple of Sum
        The diagram's outputs (``'y'`` and ``'b'`` terms).
    steps : tuple
        :class:`TableRead`, :class:`StateOutputs`, :class:`OutputCall` for
        each block with outputs, in evaluation order, then an
        :class:`UpdateCall` for each block with states.
    order : tuple of str
        Names of the blocks in the order their outputs are evaluated.
    state_labels, input_labels, output_labels : tuple of str
    output_map : ndarray
        The diagram's outputs from the stacked block outputs, then inputs.
    """

    name: str
    discrete: bool
    dt: float
    blocks: tuple
    feeds: tuple
    outputs: tuple
    steps: tuple
    order: tuple
    state_labels: tuple
    input_labels: tuple
    output_labels: tuple
    output_map: np.ndarray

    @property
    def nstates(self):
        return len(self.state_labels)

    @property
    def of_time_alone(self):
        """Indices of the blocks of time alone, in evaluation order."""
        return tuple(s.block for s in self.steps if isinstance(s, (OutputCall, TableRead))
                     and self.blocks[s.block].of_time_alone)

    def tabulated(self, blocks):
        """The same program with the outputs of `blocks` (indices) read from a table.

        The table's columns follow the evaluation order.
        """
        steps, column = [], 0
        for step in self.steps:
            if isinstance(step, OutputCall) and step.block in blocks:
                steps.append(TableRead(step.block, column))
                column += len(self.blocks[step.block].outputs)
            else:
                steps.append(step)
        return replace(self, steps=tuple(steps))

    def block_inputs(self, block):
        """Source of the tuple of a block's inputs, ``'(y0, u[1], )'``."""
        return "(" + "".join(f"{render_sum(self.feeds[i])}, " for i in block.inputs) + ")"

    def output_expression(self, j):
        """Source of diagram output `j`."""
        return render_sum(self.outputs[j], lambda i: render_sum(self.feeds[i]))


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
    update, output = block_functions(block, {**block.params, **params})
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


def _terms(kind, row):
    return tuple((kind, int(k), float(row[k])) for k in np.flatnonzero(row))


def _program_blocks(sys, layout, feedthrough):
    """The blocks of `layout` as :class:`ProgramBlock`, and the names assumed to feed through."""
    overrides = dict(feedthrough or {})
    unknown = set(overrides) - {b.name for b in layout.blocks}
    if unknown:
        raise ValueError(f"feedthrough names {sorted(unknown)}, which are not blocks of "
                         f"{sys.name!r}; its blocks: {[b.name for b in layout.blocks]}")
    discrete = bool(ct.isdtime(sys, strict=True))
    blocks, assumed, xi, ui, yi = [], [], 0, 0, 0
    for block in layout.blocks:
        if ct.isdtime(block, strict=True) and not discrete:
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
        if block.nstates and kernel.update is None:
            raise ValueError(f"block {block.name!r} has {block.nstates} states but its "
                             "kernel has no update function")
        blocks.append(ProgramBlock(block.name, kernel, through, range(xi, xi + block.nstates),
                                   range(ui, ui + block.ninputs), range(yi, yi + block.noutputs)))
        xi, ui, yi = xi + block.nstates, ui + block.ninputs, yi + block.noutputs
    return blocks, assumed


def check_params(sys):
    """Refuse parameters set on a diagram that none of its blocks reads.

    python-control passes a diagram's ``params`` to the update and output
    functions of its blocks; the toolbox's blocks bind their numbers when they
    are built (``closed_loop(gains=...)``) and read none, so a key that no
    block of your own declares (in its own ``params``) would be ignored.

    Raises
    ------
    ValueError
        Naming the keys, and the blocks that read parameters.
    """
    params = dict(getattr(sys, "params", None) or {})
    if not params:
        return
    blocks = getattr(sys, "syslist", None) or [sys]
    read = {}
    for block in blocks:
        if block_info(block) is None and not isinstance(block, ct.StateSpace):
            for key in (getattr(block, "params", None) or {}):
                read.setdefault(key, block.name)
    unread = sorted(set(params) - set(read))
    if unread:
        readers = sorted(set(read.values()))
        raise ValueError(f"{sys.name}.params sets {unread}, which no block of the loop reads: "
                         "the toolbox's blocks bind their numbers when they are built (e.g. "
                         "closed_loop(gains=...)); a block of yours reads the keys of its own "
                         "params" + (f" (here: {', '.join(readers)})" if readers else ""))


def loop_program(sys, feedthrough=None):
    """The :class:`LoopProgram` of a diagram (or of a lone block).

    Parameters
    ----------
    sys : control.NonlinearIOSystem
        A diagram from :func:`control.interconnect`, or one block.
    feedthrough : dict, optional
        ``{block name: bool}`` (see :func:`tceas_ctrl.compile_loop`).

    Returns
    -------
    LoopProgram

    Raises
    ------
    AlgebraicLoopError
        If blocks with direct feedthrough form a cycle.
    ValueError
        For a discrete-time block in a continuous-time diagram, a block with
        states and no update, or a `feedthrough` entry that names no block.
    TypeError
        If `sys` is not a python-control system.
    """
    if not isinstance(sys, ct.NonlinearIOSystem):
        raise TypeError(f"sys = {sys!r} is not allowed: must be a control.NonlinearIOSystem")
    check_params(sys)
    layout = interconnect_layout(sys)
    blocks, assumed = _program_blocks(sys, layout, feedthrough)
    n_outputs = sum(len(b.outputs) for b in blocks)
    feeds = tuple(_terms("y", layout.connect_map[i]) + _terms("u", layout.input_map[i])
                  for i in range(layout.connect_map.shape[0]))
    outputs = tuple(
        tuple(("y", k, g) if k < n_outputs else ("b", k - n_outputs, g)
              for _, k, g in _terms("y", row)) for row in layout.output_map)
    order = _order(blocks, layout.connect_map, assumed)
    steps = []
    for b in order:
        block = blocks[b]
        if block.outputs:
            steps.append(StateOutputs(b) if block.kernel.output is None else OutputCall(b))
    steps += [UpdateCall(b) for b, block in enumerate(blocks) if block.states]
    discrete = bool(ct.isdtime(sys, strict=True))
    return LoopProgram(
        name=sys.name, discrete=discrete, dt=sys.dt if discrete else 0, blocks=tuple(blocks),
        feeds=feeds, outputs=outputs, steps=tuple(steps),
        order=tuple(blocks[b].name for b in order), state_labels=tuple(sys.state_labels),
        input_labels=tuple(sys.input_labels), output_labels=tuple(sys.output_labels),
        output_map=layout.output_map)
