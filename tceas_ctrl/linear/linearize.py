"""Linearization of the blocks and the loop about a point, and the loop broken at a plant input.

Every block that depends on the loop (plant, friction, controller,
adaptation, a state-dependent disturbance) is linearized by
:func:`control.linearize` with ``copy_names=True`` at the inputs it sees in
the loop at that time and state; blocks that do not (reference, road,
vehicle) are constants whose perturbation is zero. The linear blocks are
then wired by name again with :func:`control.interconnect`, which gives a
linear system with the same signals as the nonlinear loop.

Breaking the loop at a signal (a plant input ``uh``, or any signal one
block provides and others read) renames that input of every block that
reads it to ``uh_in``; the transfer from ``uh_in`` to the source's ``uh``,
negated, is the loop transfer ``L`` (negative feedback: the loop closes
when ``1 + L = 0``). Blocks of your own are linearized as the package's
are: the diagram is linearized as built.
"""

import control as ct
import numpy as np

from ..engine import compile_loop
from ..wiring import blocks_by_role

__all__ = ["linear_blocks", "linear_loop", "loop_transfer", "loop_transfer_matrix",
           "linear_plant"]

_CONSTANT_ROLES = ("reference", "road", "vehicle")


def _rebuild(lin, inputs=None, keep=None, name=None, outputs=None):
    """Copy a linear system, renaming or dropping inputs, keeping only `outputs` if given."""
    names = list(lin.input_labels)
    keep = list(range(len(names))) if keep is None else keep
    rows = [lin.output_labels.index(s) for s in outputs] if outputs else slice(None)
    new = [(inputs or {}).get(names[j], names[j]) for j in keep]
    return ct.ss(lin.A, lin.B[:, keep], lin.C[rows], lin.D[rows][:, keep], lin.dt, inputs=new,
                 outputs=list(outputs or lin.output_labels), states=list(lin.state_labels),
                 name=name or lin.name)


def linear_blocks(point, eps=1e-7):
    """Linearize every block of `point.loop` that depends on the loop.

    Parameters
    ----------
    point : LoopPoint
    eps : float, optional
        Relative step of the finite differences.

    Returns
    -------
    list of control.StateSpace
        One per block, named as the block, with its signal and state names;
        inputs fed by constant blocks are dropped.
    """
    loop = point.loop
    ulist = compile_loop(loop).signals([point.t], np.reshape(point.x, (-1, 1)))[0][:, 0]
    skipped = [b for b, _, _ in blocks_by_role(loop, _CONSTANT_ROLES)]
    constant = {s for b in skipped for s in b.output_labels}
    x_at = np.cumsum([0] + [b.nstates for b in loop.syslist])     # each block's states
    u_at = np.cumsum([0] + [b.ninputs for b in loop.syslist])     # and inputs
    blocks = []
    for k, block in enumerate(loop.syslist):
        if any(block is b for b in skipped):
            continue
        lin = ct.linearize(block, point.x[x_at[k]:x_at[k + 1]], ulist[u_at[k]:u_at[k + 1]],
                           t=point.t, eps=eps, copy_names=True, name=block.name)
        keep = [j for j, s in enumerate(block.input_labels) if s not in constant]
        blocks.append(_rebuild(lin, keep=keep, name=block.name))
    return blocks


def _names_of(point, role):
    """Names of the loop's blocks with `role` (found by role, never by name)."""
    return [b.name for b, _, _ in blocks_by_role(point.loop, role)]


def _by_role(point, blocks, role):
    """The linear block made from the loop's block with `role`."""
    names = _names_of(point, role)
    for b in blocks:
        if b.name in names:
            return b
    raise ValueError(f"the loop {point.loop.name!r} has no {role} block; its blocks: "
                     f"{[b.name for b in point.loop.syslist]}")


def linear_loop(point, inputs=("dh", "da"), outputs=("qh", "qa", "z1h", "z1a", "uh", "ua")):
    """The closed loop linearized about `point`.

    Parameters
    ----------
    point : LoopPoint
    inputs : sequence of str
        Plant inputs made external inputs (added to what the loop feeds them),
        e.g. the disturbance torques.
    outputs : sequence of str

    Returns
    -------
    control.StateSpace
        With the loop's state names.
    """
    blocks = linear_blocks(point)
    plant = _by_role(point, blocks, "plant")
    for s in inputs:
        if s not in plant.input_labels:
            raise ValueError(f"inputs: {s!r} is not a plant input ({plant.input_labels})")
    return _interconnect(blocks, list(inputs), list(outputs), f"{point.loop.name}_linear")


def _interconnect(blocks, inputs, outputs, name, dt=0, sign=1.0):
    """`blocks` wired by name as a plain StateSpace, its outputs multiplied by `sign`."""
    system = ct.interconnect(blocks, inputs=inputs, outputs=outputs, check_unused=False,
                             name=name)
    return ct.ss(system.A, system.B, sign * system.C, sign * system.D, dt, inputs=inputs,
                 outputs=outputs, states=list(system.state_labels), name=name)


def _broken(point, blocks, renames, inputs, outputs, name):
    """``L``: the loop broken where its blocks' inputs are renamed, negative feedback."""
    blocks = linear_blocks(point) if blocks is None else blocks
    blocks = [_rebuild(b, inputs=renames) if set(renames) & set(b.input_labels) else b
              for b in blocks]
    return _interconnect(blocks, inputs, outputs, name, sign=-1.0)


def _signal_check(blocks, name, signal, allowed=None):
    """`signal` is an output of one linear block and an input of another; return it."""
    if not isinstance(signal, str):
        raise TypeError(f"{name} = {signal!r} is not allowed: must be a signal name")
    sources = [b.name for b in blocks if signal in b.output_labels]
    readers = [b.name for b in blocks if signal in b.input_labels]
    if len(sources) != 1 or not readers:
        offered = sorted({s for b in blocks for s in b.output_labels}
                         & {s for b in blocks for s in b.input_labels})
        raise ValueError(f"{name} = {signal!r} is not allowed: must be a signal that one block "
                         f"of the loop provides and another reads ({', '.join(offered)})")
    return signal


def loop_transfer(point, at="uh", other="closed", blocks=None, hold=()):
    """The loop transfer ``L(s)`` broken at the signal `at`.

    Every block that reads `at` reads the new input ``{at}_in`` instead; ``L``
    is the transfer from ``{at}_in`` to `at`, negated (negative feedback:
    the loop closes when ``1 + L = 0``).

    Parameters
    ----------
    point : LoopPoint
    at : str, optional
        Where to break the loop: a plant input ``'uh'`` or ``'ua'`` (the
        classical loop at the actuator), or any signal that one block
        provides and another reads (``'qh'``, ``'Tfh'``, ...).
    other : {'closed', 'open'}
        With `at` a voltage: whether the other axis' loop stays closed, or
        is opened too (its voltage held at its operating value). With any
        other `at` only ``'closed'`` (use `hold`).
    blocks : list of control.StateSpace, optional
        :func:`linear_blocks` of `point`, if already computed.
    hold : sequence of str, optional
        Signals held at their operating values as well (their readers see
        no perturbation): the other loops opened by name.

    Returns
    -------
    control.StateSpace
        SISO, input ``{at}_in``, output ``{at}``; ``1 + L = 0`` closes the
        loop.

    Raises
    ------
    ValueError
        For a signal that no single block provides or that no block reads.
    """
    blocks = linear_blocks(point) if blocks is None else blocks
    _signal_check(blocks, "at", at)
    if other not in ("closed", "open"):
        raise ValueError(f"other = {other!r} is not allowed: must be 'closed' or 'open'")
    if other == "open" and at not in ("uh", "ua"):
        raise ValueError(f"other = 'open' is for a loop broken at 'uh' or 'ua' (at = {at!r}): "
                         "hold the signals of the loops to open with hold=[...]")
    held = list(hold) + ([{"uh": "ua", "ua": "uh"}[at]] if other == "open" else [])
    for signal in held:
        _signal_check(blocks, "hold", signal)
        if signal == at:
            raise ValueError(f"hold = {list(hold)!r} holds {at!r}, where the loop is broken")
    renames = {at: f"{at}_in", **{s: f"{s}_held" for s in held}}
    return _broken(point, blocks, renames, [f"{at}_in"], [at], f"L_{at}_{other}")


def loop_transfer_matrix(point, blocks=None):
    """The 2x2 loop transfer broken at both plant inputs (inputs ``uh_in, ua_in``)."""
    return _broken(point, blocks, {"uh": "uh_in", "ua": "ua_in"}, ["uh_in", "ua_in"],
                   ["uh", "ua"], "L_mimo")


def linear_plant(point, with_friction=True, blocks=None):
    """The open-loop plant (with its friction) linearized at `point`: ``uh, ua -> qh, qa``."""
    wanted = _names_of(point, "plant") + (_names_of(point, "friction") if with_friction else [])
    blocks = [b for b in (linear_blocks(point) if blocks is None else blocks) if b.name in wanted]
    name = "plant_with_friction" if with_friction else "plant_alone"
    return _interconnect(blocks, ["uh", "ua"], ["qh", "qa"], name)
