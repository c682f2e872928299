"""
Quick start: the ARSTC loop, one run, its metrics
=================================================

Build the paper's closed loop (ARSTC tracking the positioning command),
simulate the paper's 10 s, plot the tracking and the errors, and print the
metrics of the paper's tables (Me, Ae, Se in mrad).
"""

# %%
import os

import matplotlib.pyplot as plt

import tceas_ctrl as tc

T = 1.0 if os.environ.get("TCEAS_CTRL_FAST") else 10.0

# %% [markdown]
# Build the loop
# --------------
# `closed_loop` wires the reference, the ARSTC controller, the adaptive law,
# the plant, its friction and a (zero) disturbance. The result is an ordinary
# `control.InterconnectedSystem`: its states are the plant's angles and speeds
# and the six friction estimates.

# %%
loop = tc.closed_loop("ARSTC", "positioning")
print(loop.state_labels)
print(loop.output_labels)

# %% [markdown]
# Simulate
# --------
# `simulate` starts the plant on the reference, uses the stiff solver chosen
# by measurement (BDF with a constant Jacobian and per-state tolerances) and
# returns python-control's `TimeResponseData` on a 1 ms grid. `resp.solver`
# says how it was obtained.

# %%
resp = tc.simulate(loop, T=T)
print({k: v for k, v in resp.solver.items() if k != "atol"})

# %% [markdown]
# Plot
# ----
# Signals are looked up by name. The errors are tiny: this is the ideal
# continuous loop with an exact model and no disturbance, and with the
# paper's gains (crossover near 7000 rad/s) friction leaves only
# nanoradians.

# %%
def signal(name):
    return resp.outputs[resp.output_labels.index(name)]


fig, axes = plt.subplots(2, 2, figsize=(10, 6), sharex=True, layout="constrained")
for col, (axis, label) in enumerate((("h", "vertical"), ("a", "horizontal"))):
    axes[0, col].plot(resp.time, signal(f"xd{axis}"), "k--", label="reference")
    axes[0, col].plot(resp.time, signal(f"q{axis}"), label="ARSTC")
    axes[0, col].set(title=f"{label} axis", ylabel="angle (rad)")
    axes[0, col].legend()
    axes[1, col].plot(resp.time, 1e3 * signal(f"z1{axis}"))
    axes[1, col].set(xlabel="time (s)", ylabel="tracking error (mrad)")

# %% [markdown]
# Metrics (paper tables 1-4)
# --------------------------

# %%
print(tc.tracking_metrics(resp))
