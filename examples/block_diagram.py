# %% [markdown]
# # The block diagram wired by hand, Simulink-style
#
# `tceas_ctrl.closed_loop` is a convenience. Underneath, every part of the
# system is an ordinary `control.NonlinearIOSystem` with named signals, and
# `control.interconnect` connects every output to the inputs of the same
# name, as wires in a Simulink diagram. This example builds the ARSTC loop
# block by block, prints its connection table, checks that it equals
# `closed_loop`, and then changes one block (the plant's friction) without
# touching any other.
#
# Set `TCEAS_CTRL_FAST=1` for a short run.

# %%
import os

import control as ct
import numpy as np

import tceas_ctrl as tc
from tceas_ctrl.blocks import (adaptation_block, controller_block, disturbance_block,
                               lugre_friction_block, plant_block, reference_block,
                               tanh_friction_block)

T = 0.5 if os.environ.get("TCEAS_CTRL_FAST") else 3.0

# %% [markdown]
# ## The blocks and their signals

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
# ## Wire them
# No connection list is needed: signals with the same name are connected.
# The outputs we want to see are named explicitly.

# %%
loop = ct.interconnect(
    [plant, adaptation, friction, disturbance, reference, controller],
    inputs=[], outputs=["qh", "qa", "xdh", "xda", "z1h", "z1a", "uh", "ua", "dh"],
    name="hand_wired")
ct.connection_table(loop, show_names=True)

# %% [markdown]
# ## It is the same loop as `closed_loop`
# Both right-hand sides agree at a random state.

# %%
reference_loop = tc.closed_loop("ARSTC", "servo", disturbance_block(
    dh=lambda t: 2e3 * np.sin(12 * t)))
x = tc.initial_state(loop, t0=4.0) + 1e-4
print("max difference of the right-hand sides:",
      np.max(np.abs(loop._rhs(4.0, x, []) - reference_loop._rhs(4.0, x, []))))

# %% [markdown]
# ## Swap one block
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
