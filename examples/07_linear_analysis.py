"""
Linear analysis at operating points: Bode, Nyquist, margins, margin map
=======================================================================

Servo engineers judge a loop by its margins; the paper gives none. This
example linearizes the ARSTC loop at a frozen operating point, breaks it at
each plant input, computes gain, phase and delay margins on the state-space
model, compares them with the analytic exact-cancellation loop, and maps
them over operating points.
"""

# %%
import os

import matplotlib.pyplot as plt
import numpy as np

from tceas_ctrl.linear import (analytic_loop, analytic_loop_system, frozen_point,
                               loop_margins, loop_transfer, loop_transfer_matrix,
                               margin_map, static_equilibrium, zoh_sample_rate)
from tceas_ctrl.linear.plots import (bode_figure, margin_map_figure, nyquist_figure,
                                     singular_values_figure)
from tceas_ctrl.plotting import show_figures

fast = bool(os.environ.get("TCEAS_CTRL_FAST"))

# %% [markdown]
# Operating points
# ----------------
# A static equilibrium (the voltage that holds the elevating mass), and a
# frozen point of the loop moving at 0.1 rad/s on both axes.

# %%
op = static_equilibrium(0.1, 0.6)
print("holding voltages:", op.inputs)
point = frozen_point("ARSTC", qh=0.1, qa=0.6, wh=0.1, wa=0.1)

# %% [markdown]
# Margins at each plant input
# ---------------------------

# %%
analytic = analytic_loop()
for at, axis in (("uh", "h"), ("ua", "a")):
    m = loop_margins(loop_transfer(point, at))
    print(f"{at}: crossover {m.gain_crossover:.1f} rad/s (analytic "
          f"{analytic[axis]['crossover']:.1f}), PM {m.phase_margin:.3f} deg, delay margin "
          f"{1e6 * m.delay_margin:.1f} us, ZOH needs {zoh_sample_rate(m, 45) / 1e3:.1f} kHz "
          "to keep 45 deg")

# %% [markdown]
# Bode, Nyquist, singular values
# ------------------------------

# %%
loops = {"L at uh": loop_transfer(point, "uh"), "L at ua": loop_transfer(point, "ua"),
         "analytic L (h)": analytic_loop_system("h")}
bode_figure(loops, fig=plt.figure(figsize=(7, 6), layout="constrained"))
nyquist_figure({k: v for k, v in loops.items() if not k.startswith("analytic")},
               fig=plt.figure(figsize=(6, 6), layout="constrained"))
singular_values_figure(loop_transfer_matrix(point),
                       fig=plt.figure(figsize=(7, 4.5), layout="constrained"))

# %% [markdown]
# Margin map
# ----------
# The controller cancels the model, so the margins hardly depend on the
# operating point.

# %%
grid = np.linspace(-0.1, 0.6, 3 if fast else 8)
mmap = margin_map("ARSTC", qh=grid, speeds=(0.0, 0.1) if fast else (0.0, 0.01, 0.1, 0.5))
margin_map_figure(mmap, fig=plt.figure(figsize=(9, 6), layout="constrained"))
pm = mmap.field("uh", "phase_margin")
print(f"phase margin at uh over the map: {pm.min():.4f} to {pm.max():.4f} deg")

# %% [markdown]
# Exercises
# ---------
# 1. Scale every gain: ``frozen_point("ARSTC", qh=0.1, qa=0.6, wh=0.1, wa=0.1,
#    gains=tc.ControllerGains().scaled(0.1))`` (``import tceas_ctrl as tc``).
#    How do the crossover, the delay margin and the sample rate that
#    ``zoh_sample_rate`` asks for scale?
# 2. Ask ``zoh_sample_rate(m, 30)`` instead of 45 degrees: how much slower may
#    the controller be sampled if you accept 15 degrees less phase margin?
# 3. Move the operating point up the cylinder's stroke, ``qh=1.2`` and nearer
#    its end (the range is ``-alpha0 < qh < pi - alpha0``, with ``alpha0 =
#    tc.PlantParams().alpha0``): does the margin at ``uh`` change, and why does
#    exact cancellation make it so?

# %%
show_figures()      # on a display; PNG files without one
