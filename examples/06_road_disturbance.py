"""
The road disturbance: ISO 8608 profile, hull motion, torques on the axes
========================================================================

The paper drives its study with a class E road at 30 km/h. This example
generates the profile by harmonic superposition, checks its spectrum
against the ISO 8608 line, drives the vehicle model with it, and shows the
disturbance torques the hull's motion puts on the two axes.
"""

# %%
import os

import control as ct
import matplotlib.pyplot as plt
import numpy as np
from scipy.signal import welch

import tceas_ctrl as tc
from tceas_ctrl.blocks import road_block, road_vehicle_block, vehicle_block
from tceas_ctrl.signals import RoadProfile, iso8608_psd, iso8608_variance
from tceas_ctrl.plotting import show_figures

T = 2.0 if os.environ.get("TCEAS_CTRL_FAST") else 10.0

# %% [markdown]
# The profile
# -----------
# 200 harmonics per track over 0.011-2.83 cycles/m, frequencies jittered in
# log-spaced bins, phases from a seed. Its RMS over a long distance is the
# ISO integral, about 60.9 mm for class E.

# %%
road = RoadProfile("E", seed=0)
x = np.arange(0.0, 200.0, 0.05)
left, right = road.height(x)
fig, ax = plt.subplots(figsize=(9, 3), layout="constrained")
ax.plot(x, 1e3 * left, label="left track")
ax.plot(x, 1e3 * right, label="right track", alpha=0.7)
ax.set(xlabel="distance (m)", ylabel="height (mm)", title="class E road, seed 0")
ax.legend()
print(f"RMS: analytic {1e3 * np.sqrt(iso8608_variance(0.011, 2.83)):.1f} mm, "
      f"of the harmonics {1e3 * road.rms:.1f} mm")

# %% [markdown]
# Its spectrum against the ISO line
# ---------------------------------

# %%
long_x = np.arange(0.0, 20000.0, 0.1)
n, psd = welch(road.height(long_x)[0], fs=10.0, nperseg=2**15)
band = (n > 0.011) & (n < 2.83)
fig, ax = plt.subplots(figsize=(6, 4), layout="constrained")
ax.loglog(n[band], psd[band], lw=0.6, label="Welch estimate (20 km)")
ax.loglog(n[band], iso8608_psd(n[band], "E"), "k--", label="ISO 8608 class E")
ax.set(xlabel="spatial frequency (cycles/m)", ylabel="Gd (m^3)")
ax.legend()

# %% [markdown]
# Hull motion
# -----------
# The road under the eight wheels drives the linear heave-pitch-roll model;
# it starts on its periodic steady state, so there is no start-up transient.

# %%
roadblk, vehicle = road_block(road), vehicle_block()
hull = ct.interconnect([roadblk, vehicle], inputs=[], outputs=list(vehicle.output_labels))
resp = tc.simulate(hull, T=T, method="RK45", rtol=1e-8, atol={"vehicle": 1e-9, "other": 1e-9})
fig, axes = plt.subplots(3, 1, figsize=(8, 6), sharex=True, layout="constrained")
for ax, (name, unit) in zip(axes, (("hull_z_acc", "m/s^2"), ("hull_pitch_acc", "rad/s^2"),
                                   ("hull_roll_acc", "rad/s^2"))):
    ax.plot(resp.time, resp.outputs[name])
    ax.set_ylabel(f"{name}\n({unit})")
axes[-1].set_xlabel("time (s)")

# %% [markdown]
# Nothing feeds back into the vehicle, so once it is on its steady state its
# motion is the sum of its steady-state responses to the road's harmonics.
# `road_vehicle_block` evaluates that sum directly (no states); it is what
# `road_disturbance` uses by default.

# %%
vehicle_closed_form = tc.compile_loop(road_vehicle_block(road))
closed_form = ct.TimeResponseData(        # named signals, as the integrated response has
    resp.time, vehicle_closed_form.outputs(resp.time, np.zeros((0, resp.time.size))),
    output_labels=vehicle_closed_form.output_labels, issiso=False)
for name in ("hull_z_acc", "hull_pitch_acc", "hull_roll_acc"):
    print(f"largest difference, closed form vs integrated, {name}:",
          f"{np.max(np.abs(closed_form.outputs[name] - resp.outputs[name])):.3g} of",
          f"{np.max(np.abs(resp.outputs[name])):.3g}")

# %% [markdown]
# Torques on the axes, in the loop
# --------------------------------
# The mount loads take the plant's angles (unbalance depends on `qh`), so
# they are computed inside the closed loop.

# %%
loop = tc.closed_loop("ARSTC", "positioning", tc.blocks.road_disturbance(seed=0))
run = tc.simulate(loop, T=T)
fig, ax = plt.subplots(figsize=(8, 3.5), layout="constrained")
for name in ("dh", "da"):
    ax.plot(run.time, 1e-3 * run.outputs[name], label=name)
ax.set(xlabel="time (s)", ylabel="torque (kN m)")
ax.legend()
print(tc.tracking_metrics(run))

# %% [markdown]
# Exercises
# ---------
# 1. Make the profile of classes ``"D"`` and ``"F"`` with ``RoadProfile``: by
#    what factor does the RMS change from one class to the next, and does
#    ``iso8608_psd`` explain it?
# 2. Halve the speed: ``tc.blocks.road_disturbance(seed=0,
#    vehicle_params=VehicleParams(speed=15 / 3.6))`` (``from tceas_ctrl.model.vehicle
#    import VehicleParams``). Which of ``dh`` and ``da`` falls more, and does
#    the vertical error follow?
# 3. Use ``n_bins=50`` and ``n_bins=400`` in ``RoadProfile``: how closely does
#    the Welch estimate follow the ISO line in each case?

# %%
show_figures()      # on a display; PNG files without one
