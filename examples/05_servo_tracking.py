"""
Servo tracking: the paper's figures 11 to 15
============================================

The servo command adds a growing sine after t = 3 s to the positioning
command. Its acceleration jumps there (by 0.064 and 0.128 rad/s^2): the
paper's "extreme transition", which also breaks its assumption that the
command is C3. Figures 11-12 (tracking), 13-14 (errors), 15 (inputs) and the
metrics of tables 3-4, on the class E road.
"""

# %%
import os

import matplotlib.pyplot as plt
import numpy as np

from tceas_ctrl.reproduction import RunSpec, execute
from tceas_ctrl.reproduction.figures import figure, figure_size
from tceas_ctrl.reproduction.analysis import table_rows
from tceas_ctrl.signals import ServoReference
from tceas_ctrl.plotting import show_figures

T = 4.0 if os.environ.get("TCEAS_CTRL_FAST") else 10.0

# %% [markdown]
# The command and its jump
# ------------------------

# %%
t = np.linspace(0.0, 10.0, 2001)
xd, vd, ad = ServoReference()(t)
fig, axes = plt.subplots(3, 1, figsize=(7, 6), sharex=True, layout="constrained")
for ax, values, name in zip(axes, (xd, vd, ad), ("angle (rad)", "speed (rad/s)",
                                                  "acceleration (rad/s^2)")):
    ax.plot(t, values[0], label="h")
    ax.plot(t, values[1], label="a")
    ax.set_ylabel(name)
axes[0].legend()
axes[-1].set_xlabel("time (s)")

# %% [markdown]
# Run the three controllers
# -------------------------

# %%
results = {}
for controller in ("ARSTC", "ARSC", "ARC"):
    run = execute(RunSpec(controller, "servo", scenario="road", T=T))
    results[run.spec.key] = run

# %% [markdown]
# Figures 11 to 15
# ----------------

# %%
for number in range(11, 16):
    figure(number, results, fig=plt.figure(figsize=figure_size(number), layout="constrained"))

# %% [markdown]
# Tables 3 and 4 (ours; mrad)
# ---------------------------
# The road dominates the error; the servo command itself adds almost
# nothing, because the controller feeds its acceleration forward.

# %%
for number in (3, 4):
    print(f"Table {number}")
    for controller, (me, ae, se) in table_rows(results, number).items():
        print(f"  {controller:6s} Me {me:.4g}  Ae {ae:.4g}  Se {se:.4g}")

# %% [markdown]
# Exercises
# ---------
# 1. The command's acceleration jumps at the switch (spec section 9: the
#    command is C1 but not C2). Measure the jump of each axis with
#    ``np.diff(ad, axis=1)`` around ``t = 3`` on a finer grid than ``t``.
# 2. Run ``RunSpec(controller, "servo", scenario="ideal", T=T)`` (no road; the
#    friction stays): which part of tables 3 and 4 is the road's, which the
#    friction's, and what does the command alone leave?
# 3. How large a voltage does the azimuth need? Take
#    ``np.abs(tc.simulate(tc.closed_loop("ARSTC", "servo"), T=T).outputs["ua"]).max()``
#    and compare it with a 270 V or a 600 V supply.

# %%
show_figures()      # on a display; PNG files without one
