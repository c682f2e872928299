# %% [markdown]
# # Quick start: the ARSTC loop, one run, its metrics
#
# Build the paper's closed loop (ARSTC tracking the positioning command),
# simulate the paper's 10 s, plot the tracking and the errors, and print the
# metrics of the paper's tables (Me, Ae, Se in mrad).
#
# Set the environment variable `TCEAS_CTRL_FAST=1` for a short run.

# %%
import os

import matplotlib.pyplot as plt

import tceas_ctrl as tc

T = 1.0 if os.environ.get("TCEAS_CTRL_FAST") else 10.0

# %% [markdown]
# ## Build the loop
# `closed_loop` wires the reference, the ARSTC controller, the adaptive law, the
# plant, its friction and a (zero) disturbance. The result is an ordinary
# `control.InterconnectedSystem`.

# %%
loop = tc.closed_loop("ARSTC", "positioning")
print(loop)

# %% [markdown]
# ## Simulate
# `simulate` starts the plant on the reference, picks the stiff solver
# measured to give converged metrics, and returns python-control's
# `TimeResponseData` on a 1 ms grid.

# %%
resp = tc.simulate(loop, T=T)
print("solver:", resp.solver)

# %% [markdown]
# ## Plot
# Signals are looked up by name. The tracking errors are tiny: this is the
# ideal continuous loop with an exact model and no disturbance.

# %%
def signal(name):
    return resp.outputs[resp.output_labels.index(name)]


fig, axes = plt.subplots(2, 2, figsize=(10, 6), sharex=True)
for col, (axis, label) in enumerate((("h", "vertical"), ("a", "horizontal"))):
    axes[0, col].plot(resp.time, signal(f"xd{axis}"), "k--", label="reference")
    axes[0, col].plot(resp.time, signal(f"q{axis}"), label="ARSTC")
    axes[0, col].set(title=f"{label} axis", ylabel="angle (rad)")
    axes[0, col].legend()
    axes[1, col].plot(resp.time, 1e3 * signal(f"z1{axis}"))
    axes[1, col].set(xlabel="time (s)", ylabel="tracking error (mrad)")
fig.tight_layout()

# %% [markdown]
# ## Metrics (paper tables 1-4)

# %%
print(tc.tracking_metrics(resp))

if "agg" not in plt.get_backend().lower():
    plt.show()
