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
from tceas_ctrl.blocks import (adaptation_block, controller_block, disturbance_block,
                               lugre_friction_block, plant_block, reference_block,
                               tanh_friction_block)

T = 0.5 if os.environ.get("TCEAS_CTRL_FAST") else 3.0

# %% [markdown]
# The diagram
# -----------
# Six blocks; each arrow is a named signal.

# %%
boxes = {"reference": (0.5, 3.0), "controller": (3.0, 3.0), "plant": (6.0, 3.0),
         "adaptation": (3.0, 1.2), "friction": (6.0, 1.2), "disturbance": (6.0, 4.8)}
fig, ax = plt.subplots(figsize=(9, 5), layout="constrained")
for name, (x, y) in boxes.items():
    ax.add_patch(plt.Rectangle((x - 0.8, y - 0.35), 1.6, 0.7, fc="#e8eef8", ec="k"))
    ax.text(x, y, name, ha="center", va="center")
wires = [("reference", "controller", "xd vd ad", 0.15), ("controller", "plant", "uh ua", 0.15),
         ("plant", "controller", "qh qa wh wa", -0.15), ("controller", "adaptation", "z2h z2a", 0),
         ("adaptation", "controller", "thetahat", 0), ("plant", "friction", "wh wa", -0.25),
         ("friction", "plant", "Tfh Tfa", 0.25), ("disturbance", "plant", "dh da fc fs", 0)]
for a, b, label, shift in wires:
    (xa, ya), (xb, yb) = boxes[a], boxes[b]
    if xa == xb:
        xa, xb = xa + shift, xb + shift
        ya, yb = ya + (-0.35 if yb < ya else 0.35), yb + (0.35 if yb < ya else -0.35)
    else:
        ya, yb = ya + shift, yb + shift
        xa, xb = xa + (0.8 if xb > xa else -0.8), xb + (-0.8 if xb > xa else 0.8)
    ax.annotate("", (xb, yb), (xa, ya), arrowprops=dict(arrowstyle="->"))
    ax.text((xa + xb) / 2, (ya + yb) / 2 + 0.08, label, ha="center", fontsize=8)
ax.set(xlim=(-0.5, 7.2), ylim=(0.5, 5.5), aspect="equal")
ax.axis("off")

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

for block in (reference, controller, adaptation, plant, friction, disturbance):
    print(f"{block.name:12s} inputs {block.input_labels}")
    print(f"{'':12s} outputs {block.output_labels}")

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
ct.connection_table(loop, show_names=True)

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
