"""
Solutions: 02 block diagram wired by hand
=========================================

Worked solutions of the three exercises at the end of ``02_block_diagram.py``
(the ARSTC loop wired block by block with ``control.interconnect``).
"""

# %%
import os
import warnings

import control as ct
import matplotlib.pyplot as plt
import numpy as np

import tceas_ctrl as tc
from tceas_ctrl.blocks import (adaptation_block, controller_block, disturbance_block,
                               lugre_friction_block, plant_block, reference_block,
                               tanh_friction_block)
from tceas_ctrl.model import friction_regressor, matrices

T = 1.0 if os.environ.get("TCEAS_CTRL_FAST") else 10.0

# %% [markdown]
# The blocks of the example, and its loop with tanh friction.

# %%
reference = reference_block("servo")
controller = controller_block("ARSTC")
adaptation = adaptation_block()
plant = plant_block()
friction = tanh_friction_block()
disturbance = disturbance_block(dh=lambda t: 2e3 * np.sin(12 * t))
outputs = ["qh", "qa", "xdh", "xda", "z1h", "z1a", "uh", "ua", "dh"]

loop = ct.interconnect([plant, adaptation, friction, disturbance, reference, controller],
                       inputs=[], outputs=outputs, name="hand_wired")

# %% [markdown]
# Exercise 1
# ----------
# Leave ``friction`` out of the list given to ``ct.interconnect``. Which of
# ``plant.input_labels`` does no block drive now, and what do python-control
# and ``tc.simulate`` say about it?

# %%
blocks = [plant, adaptation, disturbance, reference, controller]
driven = {s for b in blocks for s in b.output_labels}
print("plant inputs no block drives:", [s for s in plant.input_labels if s not in driven])

with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    no_friction = ct.interconnect(blocks, inputs=[], outputs=outputs, name="no_friction")
print(f"python-control, at interconnect: {len(caught)} warning(s)")
for w in caught:
    print(f"  {w.category.__name__}: {w.message}")
print("inputs of the wired loop:", no_friction.input_labels)

with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    resp_no_friction = tc.simulate(no_friction, T=T)
print(f"tc.simulate: {len(caught)} warning(s), solver {resp_no_friction.solver['method']}, "
      f"reached t = {resp_no_friction.solver['t_reached']:g} s")

# %% [markdown]
# python-control warns about the unused inputs (printed) and wires the loop
# anyway, with no inputs left to drive them. ``tc.simulate`` then runs the
# loop as given, with no warning and no error (printed): it cannot tell a
# forgotten block from a plant meant to have no friction. (``tc.closed_loop`` always wires a friction
# block, and checks that every block's inputs are provided before it calls
# ``ct.interconnect``.)
#
# To see what the loop became, compare it with the same diagram wired with a
# tanh friction block whose amplitudes are all zero: the printed differences
# of the right-hand sides (python-control's own evaluation) and of the
# simulated errors say whether "undriven" means "zero".

# %%
zero_friction = tanh_friction_block(tc.FrictionParams().with_theta(np.zeros(6)))
zero_loop = ct.interconnect([plant, adaptation, zero_friction, disturbance, reference,
                             controller], inputs=[], outputs=outputs, name="zero_friction")
x = tc.initial_state(loop, t0=0.5) + 1e-4
print("max difference of the right-hand sides:",
      np.max(np.abs(no_friction.dynamics(0.5, x, []) - zero_loop.dynamics(0.5, x, []))))
resp_zero = tc.simulate(zero_loop, T=T)
for signal in ("z1h", "z1a"):
    print(f"max |{signal}(no friction block) - {signal}(zero friction)|:",
          np.max(np.abs(resp_no_friction.outputs[signal] - resp_zero.outputs[signal])), "rad")

resp_tanh = tc.simulate(loop, T=T)
print("with the friction block:")
print(tc.tracking_metrics(resp_tanh))
print("without it:")
print(tc.tracking_metrics(resp_no_friction))

# %% [markdown]
# If both differences are zero or at rounding level, the loop without the
# friction block is a frictionless plant, simulated as such. The metrics
# show what was lost: the vertical axis is also driven by the sinusoidal
# disturbance ``dh``, so its error changes little if that dominates, while
# friction is the horizontal axis' only forcing here, so the change of its
# error is friction's whole share.

# %% [markdown]
# Exercise 2
# ----------
# Add ``"thetahat[0]"`` to the hand-wired loop's ``outputs`` and plot
# ``tc.simulate(loop, T=T).outputs["thetahat[0]"]`` for the tanh and the
# LuGre plant: does the mismatch change what the estimate learns?
#
# ``thetahat[0]`` estimates ``fs1h``, the Stribeck amplitude of the vertical
# axis. The outputs ``z2h`` and ``wh`` are added too, to explain the answer:
# the adaptive law is ``theta_hat' = Proj(-Gamma phi^T M^-1 z2)``, so
# ``|thetahat[0](t)|`` can never exceed
# ``Gamma_0 * integral |phi_h0(wh) z2h / M11| dt`` (the projection only stops
# it at the box).

# %%
gamma0 = tc.AdaptationParams().gamma[0]
fs1h = tc.FrictionParams().h.fs1
plant_friction = {"tanh": tanh_friction_block(), "LuGre": lugre_friction_block()}
fig, ax = plt.subplots(figsize=(8, 4), layout="constrained")
final = {}
for name, friction_block in plant_friction.items():
    wired = ct.interconnect([plant, adaptation, friction_block, disturbance, reference,
                             controller], inputs=[],
                            outputs=outputs + ["thetahat[0]", "z2h", "wh"], name=f"{name}_plant")
    resp = tc.simulate(wired, T=T)
    t, estimate = resp.time, resp.outputs["thetahat[0]"]
    rate = np.array([abs(friction_regressor([wh, 0.0])[0, 0] * z2 /
                         matrices([qh, 0.0], [wh, 0.0])[0][0, 0])
                     for qh, wh, z2 in zip(resp.outputs["qh"], resp.outputs["wh"],
                                           resp.outputs["z2h"])])
    bound = gamma0 * np.sum((rate[1:] + rate[:-1]) / 2 * np.diff(t))
    final[name] = estimate[-1]
    print(f"{name} plant: thetahat[0] at {T:g} s = {estimate[-1]:.4g} N m, largest "
          f"{estimate.max():.4g} N m; true fs1h = {fs1h:g} N m "
          f"(largest / true = {estimate.max() / fs1h:.3g})")
    print(f"  bound Gamma_0 * integral |phi_h0 z2h / M11| dt = {bound:.4g} N m; "
          f"largest estimate below it: {estimate.max() <= bound * (1 + 1e-6)}")
    ax.plot(t, estimate, label=f"{name} plant")
difference = (final["LuGre"] - final["tanh"]) / final["tanh"]
print(f"final estimate, LuGre against tanh plant: {100 * difference:+.1f} %")
ax.set(xlabel="time (s)", ylabel="thetahat[0] (N m)",
       title=f"estimate of fs1h (true value {fs1h:g} N m)")
ax.legend()

# %% [markdown]
# Read the estimate against the true ``fs1h``: the "largest / true" fraction
# says how much of the Stribeck amplitude was learned in the run. The
# bound shows why it cannot be more: the adaptation is driven by ``z2h``,
# and the high gains keep ``z2h`` so small that even its integrated
# magnitude, times ``Gamma_0`` and the regressor, over the axis inertia
# ``M11``, stays at the printed bound. The
# mismatch does change the trajectory of the estimate (the percentage), but
# only within that bound: if both estimates are a negligible fraction of
# ``fs1h``, the plant's friction model does not change what is learned in
# any practical sense, because in this loop nothing is learned; the robust
# feedback, not the adaptation, keeps the error small.

# %% [markdown]
# Exercise 3
# ----------
# Replace ``disturbance`` by the blocks of
# ``tc.blocks.road_disturbance(seed=0)`` (a list: pass its elements with the
# other blocks), then print ``wires(...)`` of the new list: which blocks
# now drive ``dh da fc fs``, and what feeds them?
#
# ``wires`` is the example's function, repeated here.


# %%
def wires(blocks):
    """(source, destination, signals) for every pair of blocks that share signals."""
    return [(a.name, b.name, [s for s in a.output_labels if s in b.input_labels])
            for a in blocks for b in blocks
            if a is not b and set(a.output_labels) & set(b.input_labels)]


road = tc.blocks.road_disturbance(seed=0)
road_blocks = [reference, controller, adaptation, plant, friction, *road]
print("road blocks:", [b.name for b in road])
connections = wires(road_blocks)
for a, b, signals in connections:
    print(f"{a:12s} -> {b:12s} {' '.join(signals)}")

loads = {"dh", "da", "fc", "fs"}
drivers = [b.name for b in road_blocks if loads & set(b.output_labels)]
print("blocks driving dh da fc fs:", drivers)
for name in drivers:
    print(f"what feeds {name}:", [(a, signals) for a, b, signals in connections if b == name])
read = {s for b in road_blocks for s in b.input_labels}
print("road outputs no block reads:", [s for b in road for s in b.output_labels if s not in read])

# %% [markdown]
# The printed wires answer the question: the mount-load block drives the
# four disturbance signals, fed by the road-and-vehicle block (the hull's
# motion) and by the plant itself (``qh qa``): the loads depend on where the
# gun points, so the disturbance is no longer an open-loop signal but closes
# a second path plant -> mount loads -> plant. An output nobody reads (last
# line) is one python-control warns about when the loop is wired; the wiring
# below catches and prints that warning.
#
# With ``vehicle_model="state_space"`` the same loads come from three
# blocks: the road profile feeds the vehicle, the vehicle the mount loads.

# %%
for a, b, signals in wires([plant, *tc.blocks.road_disturbance(seed=0,
                                                               vehicle_model="state_space")]):
    print(f"{a:12s} -> {b:12s} {' '.join(signals)}")

# %% [markdown]
# The new diagram simulates like the others; the compiled order puts the
# mount loads after the plant and the road, whose outputs it reads.

# %%
with warnings.catch_warnings(record=True) as caught:
    warnings.simplefilter("always")
    road_loop = ct.interconnect(road_blocks, inputs=[], outputs=["z1h", "z1a", "dh", "da"],
                                name="road_loop")
for w in caught:
    print(f"python-control: {w.category.__name__}: {w.message}")
print(tc.compile_loop(road_loop).order)
road_resp = tc.simulate(road_loop, T=T)
print("solver:", road_resp.solver["method"])
print(tc.tracking_metrics(road_resp))

# %%
plt.show()
