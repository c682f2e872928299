"""
Positioning tracking: the paper's figures 4 to 10
=================================================

The positioning command `x1d = A (1 - exp(-t^2))` (A = 0.1 and 0.6 rad) on
the ISO 8608 class E road at 30 km/h, for ARSTC, ARSC and ARC: angle
tracking (figures 4-5), tracking errors (6-7), friction estimates (8-9) and
control inputs (10), and the metrics of tables 1-2.
"""

# %%
import os

import matplotlib.pyplot as plt

from tceas_ctrl.reproduction import RunSpec, execute
from tceas_ctrl.reproduction.figures import figure, figure_size
from tceas_ctrl.reproduction.analysis import table_rows
from tceas_ctrl.plotting import show_figures

T = 1.0 if os.environ.get("TCEAS_CTRL_FAST") else 10.0

# %% [markdown]
# Run the three controllers
# -------------------------
# Each run builds `closed_loop(controller, "positioning",
# road_disturbance(seed=0))` and simulates it; `execute` keeps the signals,
# the metrics and the solver's record.

# %%
results = {}
for controller in ("ARSTC", "ARSC", "ARC"):
    run = execute(RunSpec(controller, "positioning", scenario="road", T=T))
    results[run.spec.key] = run
    print(f"{controller}: {run.wall_time:.1f} s, {run.solver['nfev']} evaluations")

# %% [markdown]
# Figures 4 to 10
# ---------------
# ARSTC and ARSC coincide: with the paper's Gamma the estimates move by
# about 1e-7 in 10 s (figures 8-9), so ARSTC's friction feed-forward stays at
# its initial value, zero. ARC lacks the robust gain `k2s`: its error is
# larger by `(k2 + k2s) / k2`.

# %%
for number in range(4, 11):
    figure(number, results, fig=plt.figure(figsize=figure_size(number), layout="constrained"))

# %% [markdown]
# Tables 1 and 2 (ours; mrad)
# ---------------------------

# %%
for number in (1, 2):
    print(f"Table {number}")
    for controller, (me, ae, se) in table_rows(results, number).items():
        print(f"  {controller:6s} Me {me:.4g}  Ae {ae:.4g}  Se {se:.4g}")

# %% [markdown]
# Exercises
# ---------
# 1. Run the three controllers on another road,
#    ``RunSpec(controller, "positioning", scenario="road", seed=1, T=T)``: by how
#    much do the numbers of table 1 move from seed 0?
# 2. Run ``scenario="ideal"`` (no disturbance): how much of table 1's error is
#    the road's, and how much the friction's?
# 3. Divide ARC's ``Me`` by ARSTC's, axis by axis, and compare with
#    ``(k2 + k2s) / k2`` from ``tc.ControllerGains()``. Why does the ratio
#    hold so well?

# %%
show_figures()      # on a display; PNG files without one
