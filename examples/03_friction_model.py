"""
The friction model: Stribeck dip, Coulomb level, regressor
==========================================================

The paper's smooth friction per axis is
``Tf(v) = fs1 (tanh(fs2 v) - tanh(fs3 v)) + fc1 tanh(fc2 v) + fb1 v``.
This example plots it for both axes, zooms on the Stribeck hump at low
speed, shows the three regressor columns whose weighted sum it is, and sets
it beside the LuGre model's steady-state curve.
"""

# %%
import matplotlib.pyplot as plt
import numpy as np

import tceas_ctrl as tc
from tceas_ctrl.model import axis_friction_torque, friction_regressor, friction_torque
from tceas_ctrl.plotting import show_figures

friction = tc.FrictionParams()
print("true amplitudes theta =", dict(zip(tc.THETA_NAMES, friction.theta)))

# %% [markdown]
# Torque against speed
# --------------------
# Both axes on a linear scale, then the low-speed region on a log scale: the
# Stribeck term `fs1 (tanh(fs2 v) - tanh(fs3 v))` rises fast (rate `fs2`) and
# decays slowly (rate `fs3`), so the torque peaks above the Coulomb level
# `fc1` and then falls back: the Stribeck dip, where the slope is negative.

# %%
v = np.linspace(-1.0, 1.0, 2001)
v_log = np.logspace(-5, 1, 600)
fig, (lin, log) = plt.subplots(1, 2, figsize=(11, 4), layout="constrained")
for axis, label in ((friction.h, "vertical (h)"), (friction.a, "horizontal (a)")):
    lin.plot(v, axis_friction_torque(v, axis), label=label)
    log.semilogx(v_log, axis_friction_torque(v_log, axis), label=label)
    log.axhline(axis.fc1, ls=":", lw=0.8)
lin.set(xlabel="speed (rad/s)", ylabel="Tf (N m)", title="friction torque")
log.set(xlabel="speed (rad/s)", ylabel="Tf (N m)", title="low speeds (dotted: fc1)")
lin.legend()

# %% [markdown]
# The regressor
# -------------
# The amplitudes enter linearly: `Tf = phi(qdot) @ theta`, with
# `phi_axis = [tanh(fs2 v) - tanh(fs3 v), tanh(fc2 v), v]`. The adaptive law
# estimates `theta`; the shapes `fs2, fs3, fc2` are known to the controller.

# %%
phi = np.array([friction_regressor([s, s], friction) for s in v])      # (n, 2, 6)
fig, axes = plt.subplots(1, 2, figsize=(11, 4), layout="constrained")
for row, (ax, axis) in enumerate(zip(axes, "ha")):
    for k in range(3):
        ax.plot(v, phi[:, row, 3 * row + k], label=tc.THETA_NAMES[3 * row + k])
    ax.set(title=f"regressor of the {axis} axis", xlabel="speed (rad/s)")
    ax.legend()
w = [0.02, -0.3]
print("phi @ theta =", friction_regressor(w) @ friction.theta, " torque =", friction_torque(w))

# %% [markdown]
# Beside LuGre
# ------------
# The LuGre model (one bristle state per axis) in steady state follows
# `Tc + (Ts - Tc) exp(-(v/vs)^2) + sigma2 v`. Its defaults here are
# assumptions chosen near the tanh curve of the vertical axis; a plant with
# LuGre friction is a model-mismatch case for the tanh controller.

# %%
lugre = tc.model.LuGreAxis()
ss = lugre.Tc + (lugre.Ts - lugre.Tc) * np.exp(-(v_log / lugre.vs) ** 2) + lugre.sigma2 * v_log
fig, ax = plt.subplots(figsize=(6, 4), layout="constrained")
ax.semilogx(v_log, axis_friction_torque(v_log, friction.h), label="tanh (paper), h axis")
ax.semilogx(v_log, ss, "--", label="LuGre steady state (assumed parameters)")
ax.set(xlabel="speed (rad/s)", ylabel="Tf (N m)")
ax.legend()

# %% [markdown]
# Exercises
# ---------
# 1. Find the speed of each axis' Stribeck hump, the first local maximum of
#    ``axis_friction_torque(v_log, friction.h)`` (the largest value on
#    ``v_log`` is at its end, where the viscous term ``fb1 v`` has taken
#    over), and the hump's height above ``fc1``. How do they move when you
#    double ``fs2`` with ``friction.h.replace(fs2=220.0)``?
# 2. Try ``friction.a.replace(fs3=400.0)``: what does ``AxisFriction`` answer,
#    and why would such a curve contradict the Stribeck dip?
# 3. Fit the LuGre steady-state parameters ``Tc, Ts, vs, sigma2`` to the tanh
#    curve of the h axis with :func:`scipy.optimize.curve_fit` on ``v_log``.
#    Where does the best fit still differ, and by how many N m?

# %%
show_figures()      # on a display; PNG files without one
