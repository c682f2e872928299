"""
The block diagram wired by hand, Simulink-style
===============================================

`tceas_ctrl.closed_loop` is a convenience. Underneath, every part of the
system is an ordinary `control.NonlinearIOSystem` with named signals, and
`control.interconnect` connects every output to the inputs of the same name,
as wires in a Simulink diagram. This example draws the diagram, builds the
ARSTC loop block by block, prints its connection table, checks that it
equals `closed_loop`, and then changes one block (the plant's friction)
without touching any other.
"""

# %%
import os

import matplotlib.pyplot as plt

import control as ct
import numpy as np

import tceas_ctrl as tc
from tceas_ctrl.reporting import markdown_table
from tceas_ctrl.blocks import (adaptation_block, controller_block, disturbance_block,
                               lugre_friction_block, plant_block, reference_block,
                               tanh_friction_block)
from tceas_ctrl.plotting import show_figures

T = 0.5 if os.environ.get("TCEAS_CTRL_FAST") else 3.0

# %% [markdown]
# The blocks and their signals
# ----------------------------

# %%
reference = reference_block("servo")                 # -> xdh xda vdh vda adh ada
controller = controller_block("ARSTC")               # reference, qh qa wh wa, thetahat -> uh ua, z1, z2
adaptation = adaptation_block()                      # qh wh wa z2h z2a -> thetahat[0..5]
plant = plant_block()                                # uh ua Tfh Tfa dh da fc fs -> qh qa wh wa
friction = tanh_friction_block()                     # wh wa -> Tfh Tfa
disturbance = disturbance_block(dh=lambda t: 2e3 * np.sin(12 * t))   # -> dh da fc fs
blocks = [reference, controller, adaptation, plant, friction, disturbance]

for block in blocks:
    print(f"{block.name:12s} inputs {block.input_labels}")
    print(f"{'':12s} outputs {block.output_labels}")

# %% [markdown]
# The diagram
# -----------
# Each arrow is the set of signals one block outputs and another reads,
# taken from the blocks' labels, so the picture cannot miss a wire.


# %%
def wires(blocks):
    """(source, destination, signals) for every pair of blocks that share signals."""
    return [(a.name, b.name, [s for s in a.output_labels if s in b.input_labels])
            for a in blocks for b in blocks
            if a is not b and set(a.output_labels) & set(b.input_labels)]


def short_label(signals):
    """'thetahat[0]' ... 'thetahat[5]' -> 'thetahat[0..5]'; more than four names on two lines."""
    names = []
    for s in signals:
        base = s.split("[")[0]
        if "[" not in s:
            names.append(s)
        elif not any(n.startswith(base + "[") for n in names):
            count = sum(t.startswith(base + "[") for t in signals)
            names.append(f"{base}[0..{count - 1}]")
    per_line = 4 if len(names) <= 4 else 3
    return "\n".join(" ".join(names[i:i + per_line]) for i in range(0, len(names), per_line))


def edge_point(center, direction, half=(0.8, 0.35)):
    """Where a ray from a box's centre leaves the box."""
    return center + min(half[k] / abs(direction[k]) for k in (0, 1) if direction[k]) * direction


positions = {"reference": (0.6, 3.0), "controller": (3.3, 3.0), "plant": (6.8, 3.0),
             "adaptation": (3.3, 0.9), "friction": (6.8, 0.9), "disturbance": (6.8, 5.1)}
connections = wires(blocks)
fig, ax = plt.subplots(figsize=(9.5, 5.5), layout="constrained")
for name, (x, y) in positions.items():
    ax.add_patch(plt.Rectangle((x - 0.8, y - 0.35), 1.6, 0.7, fc="#e8eef8", ec="k"))
    ax.text(x, y, name, ha="center", va="center")
for a, b, signals in connections:
    ca, cb = np.array(positions[a]), np.array(positions[b])
    d = (cb - ca) / np.linalg.norm(cb - ca)
    n = np.array([-d[1], d[0]])                           # left of the wire's direction
    both_ways = any(w[:2] == (b, a) for w in connections)
    offset = 0.18 * n if both_ways else 0.0 * n           # the two wires of a pair apart
    start, end = edge_point(ca, d) + offset, edge_point(cb, -d) + offset
    ax.annotate("", end, start, arrowprops=dict(arrowstyle="->"))
    side = n if both_ways else (n if n[1] >= 0 else -n)   # label on the outer side
    x, y = (start + end) / 2 + 0.12 * side
    vertical = abs(d[1]) > abs(d[0])
    ax.text(x, y, short_label(signals), fontsize=8,
            ha=("left" if side[0] > 0 else "right") if vertical else "center",
            va="center" if vertical else ("bottom" if side[1] > 0 else "top"))
ax.set(xlim=(-0.5, 8.0), ylim=(0.2, 5.8), aspect="equal")
ax.axis("off")
for a, b, signals in connections:
    print(f"{a:12s} -> {b:12s} {' '.join(signals)}")

# %% [markdown]
# Wire them
# ---------
# No connection list is needed: signals with the same name are connected.
# The outputs we want to see are named explicitly.

# %%
loop = ct.interconnect(
    [plant, adaptation, friction, disturbance, reference, controller],
    inputs=[], outputs=["qh", "qa", "xdh", "xda", "z1h", "z1a", "uh", "ua", "dh"],
    name="hand_wired")

# %% [markdown]
# The connection table
# --------------------
# Each signal, the block that drives it and the blocks (or the loop's
# outputs) that read it, in the order of the blocks' own labels, so the table
# is the same at every run (``ct.connection_table`` gives the same facts in the
# order of a Python set, which changes from one run to the next).


# %%
def connection_rows(loop):
    """[signal, source, readers] in the order the blocks list their outputs."""
    rows = []
    for source in loop.syslist:
        for signal in source.output_labels:
            readers = [b.name for b in loop.syslist if signal in b.input_labels]
            if loop.find_output(signal) is not None:
                readers.append("(loop output)")
            rows.append([signal, source.name, ", ".join(readers) or "-"])
    return rows


print(markdown_table(["signal", "source", "read by"], connection_rows(loop)))

# %% [markdown]
# It is the same loop as `closed_loop`
# ------------------------------------
# Both right-hand sides agree at a perturbed state.

# %%
reference_loop = tc.closed_loop("ARSTC", "servo", disturbance_block(
    dh=lambda t: 2e3 * np.sin(12 * t)))
x = tc.initial_state(loop, t0=4.0) + 1e-4
print("max difference of the right-hand sides:",
      np.max(np.abs(loop.dynamics(4.0, x, []) - reference_loop.dynamics(4.0, x, []))))

# %% [markdown]
# What the engine makes of it
# ---------------------------
# `simulate` compiles the diagram: the blocks whose outputs do not depend on
# their inputs (plant, adaptation, disturbance, reference) first, then the
# others in signal order, each once per evaluation. The generated function
# is plain Python: read it.

# %%
compiled = tc.compile_loop(loop)
print(compiled.order)
print(compiled.source)

# %% [markdown]
# Swap one block
# --------------
# Replace the plant's tanh friction by LuGre friction (two bristle states).
# The controller keeps its tanh regressor: this is now a model-mismatch study.

# %%
lugre_loop = ct.interconnect(
    [plant, adaptation, lugre_friction_block(), disturbance, reference, controller],
    inputs=[], outputs=["z1h", "z1a"], name="lugre_plant")
print(lugre_loop.state_labels)
for name, system in (("tanh friction", loop), ("LuGre friction", lugre_loop)):
    print(name)
    print(tc.tracking_metrics(tc.simulate(system, T=T)))

# %% [markdown]
# Exercises
# ---------
# 1. Leave ``friction`` out of the list given to ``ct.interconnect``. Which of
#    ``plant.input_labels`` does no block drive now, and what do python-control
#    and ``tc.simulate`` say about it?
# 2. Add ``"thetahat[0]"`` to the hand-wired loop's ``outputs`` and plot
#    ``tc.simulate(loop, T=T).outputs["thetahat[0]"]`` for the tanh and the
#    LuGre plant: does the mismatch change what the estimate learns?
# 3. Replace ``disturbance`` by the blocks of
#    ``tc.blocks.road_disturbance(seed=0)`` (a list: pass its elements with the
#    other blocks), then print ``wires(...)`` of the new list: which blocks
#    now drive ``dh da fc fs``, and what feeds them?

# %%
show_figures()      # on a display; PNG files without one
