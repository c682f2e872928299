"""
Quick start: the ARSTC loop, one run, its metrics
=================================================

Build the paper's closed loop (ARSTC tracking the positioning command),
simulate the paper's 10 s, plot the tracking and the errors, and print the
metrics of the paper's tables (Me, Ae, Se in mrad).
"""

# %%
import os

import tceas_ctrl as tc
from tceas_ctrl.plotting import show_figures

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
# by measurement (CVODE in machine code with the exact Jacobian where the `fast`
# extra is installed, else LSODA through odeint; BDF as the last fallback; per-state
# tolerances) and
# returns python-control's `TimeResponseData` on a 1 ms grid. `resp.solver`
# says how it was obtained.

# %%
resp = tc.simulate(loop, T=T)
print({k: v for k, v in resp.solver.items() if k != "atol"})

# %% [markdown]
# Plot
# ----
# Signals are looked up by name (``resp.outputs["z1h"]``), and
# :func:`tceas_ctrl.plot_loop` draws the usual three rows in one call: the
# angle against its command, the tracking error (its unit follows the data),
# the voltage. The errors are tiny: this is the ideal continuous loop with
# an exact model and no disturbance, and with the paper's gains (crossover
# near 7000 rad/s) friction leaves only nanoradians.

# %%
print("largest vertical error:", abs(resp.outputs["z1h"]).max(), "rad")
cplt = tc.plot_loop(resp)

# %% [markdown]
# Metrics (paper tables 1-4)
# --------------------------

# %%
print(tc.tracking_metrics(resp))

# %% [markdown]
# Exercises
# ---------
# 1. Replace ``"ARSTC"`` by ``"ARC"`` (no robust gain ``k2s``) and compare the
#    vertical ``Me`` of the two runs. Is their ratio close to
#    ``(k2 + k2s) / k2`` of ``tc.ControllerGains()`` for the h axis?
# 2. Track the servo command, ``tc.closed_loop("ARSTC", "servo")``, and plot
#    ``resp.outputs["z1a"]`` between 2.5 and 3.5 s: what does the error do when
#    the command switches at 3 s?
# 3. Print ``resp.solver["nfev"]`` for ``T=1`` and ``T=10``: does the solver's
#    work grow in proportion to the horizon?

# %%
show_figures()      # on a display; PNG files without one
