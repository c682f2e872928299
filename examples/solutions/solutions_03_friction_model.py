"""
Solutions: 03 friction model
============================

Worked solutions of the three exercises at the end of ``03_friction_model.py``
(the smooth tanh friction of each axis, its Stribeck hump, and LuGre beside it).
"""

# %%
import matplotlib.pyplot as plt
import numpy as np
from scipy.optimize import brentq, curve_fit

import tceas_ctrl as tc
from tceas_ctrl.model import axis_friction_torque

friction = tc.FrictionParams()
v_log = np.logspace(-5, 1, 600)

# %% [markdown]
# Exercise 1
# ----------
# Find the speed at which each axis' friction torque peaks
# (``v_log[np.argmax(axis_friction_torque(v_log, friction.h))]``) and the
# peak's height above ``fc1``. How do they move when you double ``fs2``
# with ``friction.h.replace(fs2=220.0)``?
#
# First the expression the exercise suggests, as it stands.

# %%
for name, axis in (("h", friction.h), ("a", friction.a)):
    torque = axis_friction_torque(v_log, axis)
    k = np.argmax(torque)
    print(f"{name} axis: argmax over v_log at v = {v_log[k]:.4g} rad/s, Tf = {torque[k]:.4g} N m "
          f"(last grid speed: {v_log[-1]:.4g} rad/s)")

# %% [markdown]
# If the argmax lands on the last speed of the grid, it has found the
# viscous term ``fb1 v``, which grows without bound and at 10 rad/s outweighs
# any hump, not the Stribeck peak. The peak the exercise means is the hump's
# local maximum: the first speed where the slope turns from rising to
# falling. Below, it is located on ``v_log`` (where the grid's differences
# change sign), then refined as the zero of the exact slope
#
# ``Tf'(v) = fs1 (fs2 sech^2(fs2 v) - fs3 sech^2(fs3 v)) + fc1 fc2 sech^2(fc2 v) + fb1``
#
# bracketed by the neighbouring grid points. Each axis is then re-evaluated
# with ``fs2`` doubled (``friction.h.replace(fs2=220.0)`` for h, the same
# doubling for a). The last columns split the slope at the peak into its
# rising parts (the ``fs2`` and ``fc2`` terms) and its falling part (the
# ``fs3`` term, with the viscous ``fb1``), to show which term the peak's
# position answers to.


# %%
def sech2(x):
    return 1.0 / np.cosh(x) ** 2


def slope(v, axis):
    return (axis.fs1 * (axis.fs2 * sech2(axis.fs2 * v) - axis.fs3 * sech2(axis.fs3 * v))
            + axis.fc1 * axis.fc2 * sech2(axis.fc2 * v) + axis.fb1)


peaks = {}
print(f"{'case':14s}{'v_peak grid':>12s}{'v_peak':>11s}{'Tf peak':>10s}{'above fc1':>11s}"
      f"{'fs2 term':>10s}{'fc2 term':>10s}{'fs3, fb1':>11s}")
for name, axis in (("h", friction.h), ("h, 2 fs2", friction.h.replace(fs2=2 * friction.h.fs2)),
                   ("a", friction.a), ("a, 2 fs2", friction.a.replace(fs2=2 * friction.a.fs2))):
    torque = axis_friction_torque(v_log, axis)
    rising = np.diff(torque) > 0
    k = int(np.flatnonzero(rising[:-1] & ~rising[1:])[0]) + 1      # first local maximum
    v_peak = brentq(slope, v_log[k - 1], v_log[k + 1], args=(axis,))
    height = float(axis_friction_torque(v_peak, axis))
    peaks[name] = (v_peak, height - axis.fc1)
    print(f"{name:14s}{v_log[k]:12.4g}{v_peak:11.4g}{height:10.4g}{height - axis.fc1:11.4g}"
          f"{axis.fs1 * axis.fs2 * sech2(axis.fs2 * v_peak):10.3g}"
          f"{axis.fc1 * axis.fc2 * sech2(axis.fc2 * v_peak):10.3g}"
          f"{axis.fb1 - axis.fs1 * axis.fs3 * sech2(axis.fs3 * v_peak):11.3g}")
print(f"(v_log's spacing: a factor {v_log[1] / v_log[0]:.4f} between neighbours)")
for axis in ("h", "a"):
    (v1, h1), (v2, h2) = peaks[axis], peaks[f"{axis}, 2 fs2"]
    print(f"{axis} axis, fs2 doubled: peak speed x {v2 / v1:.3f}, height above fc1 "
          f"{h1:.4g} -> {h2:.4g} N m ({h2 - h1:+.3g} N m)")

# %% [markdown]
# How to read the table: at the peak the slope is zero, so the rising and
# falling columns cancel. A term whose column is negligible there does not
# set the peak, and changing its rate barely moves it.
#
# * On the vertical axis ``fs2 = 110`` and ``fc2 = 30``: the Stribeck rise
#   is faster than the Coulomb rise, so by the time the
#   Coulomb term has saturated, ``tanh(fs2 v)`` has too. If the ``fs2``
#   column is negligible for h, the peak sits where the Coulomb rise
#   ``fc1 fc2 sech^2(fc2 v)`` has slowed to the slow decay
#   ``fs1 fs3 sech^2(fs3 v) - fb1``; doubling ``fs2`` then leaves the speed
#   and the height where they were; the last two lines show whether it does.
# * On the horizontal axis ``fs2 = 300`` and ``fs3 = 85`` are close: the
#   hump is a narrow difference of two tanh, its peak set by the race
#   between them. Doubling ``fs2`` lets the rise finish earlier, before
#   ``tanh(fs3 v)`` has eaten into it, so the peak should come at a lower
#   speed and stand higher; the printed ratio and heights give by how much.

# %% [markdown]
# Exercise 2
# ----------
# Try ``friction.a.replace(fs3=400.0)``: what does ``AxisFriction`` answer,
# and why would such a curve contradict the Stribeck dip?

# %%
try:
    friction.a.replace(fs3=400.0)
except ValueError as error:
    print(f"{type(error).__name__}: {error}")

# %% [markdown]
# ``AxisFriction`` refuses it, and says why. To see the curve it refuses,
# evaluate the formula by hand with the horizontal axis' other values.

# %%
a = friction.a
fs3 = 400.0
v = np.logspace(-6, 1, 4000)
refused = a.fs1 * (np.tanh(a.fs2 * v) - np.tanh(fs3 * v)) + a.fc1 * np.tanh(a.fc2 * v) + a.fb1 * v
stribeck = a.fs1 * (np.tanh(a.fs2 * v) - np.tanh(fs3 * v))
print(f"Stribeck term for v > 0: between {stribeck.min():.4g} and {stribeck.max():.4g} N m")
print(f"slope at v = 0: fs1 (fs2 - fs3) + fc1 fc2 + fb1 = "
      f"{a.fs1 * (a.fs2 - fs3) + a.fc1 * a.fc2 + a.fb1:.4g} N m s/rad")
k = np.argmin(refused)
print(f"lowest torque for v > 0: {refused[k]:.4g} N m at v = {v[k]:.4g} rad/s")
negative = v[refused < 0]
if negative.size:
    print(f"torque negative (friction pushing along the motion) for v in "
          f"[{negative.min():.3g}, {negative.max():.3g}] rad/s, largest power delivered "
          f"{-np.min(refused * v):.3g} W")
else:
    print("the torque stays >= 0 for v > 0")

fig, ax = plt.subplots(figsize=(7, 4), layout="constrained")
ax.semilogx(v, axis_friction_torque(v, a), label=f"a axis, fs3 = {a.fs3:g} (allowed)")
ax.semilogx(v, refused, "--", label=f"fs3 = {fs3:g} > fs2 = {a.fs2:g} (refused)")
ax.axhline(a.fc1, ls=":", lw=0.8, color="k")
ax.axhline(0.0, lw=0.5, color="k")
ax.set(xlabel="speed (rad/s)", ylabel="Tf (N m)", title="fs3 > fs2 turns the hump into a trough")
ax.legend()

# %% [markdown]
# With ``fs3 > fs2``, ``tanh(fs2 v) - tanh(fs3 v)`` is negative for every
# positive speed (``tanh`` is increasing), so the Stribeck term has the
# sign opposite to the velocity: the first printed line shows it never
# rises above zero. The "hump" becomes a trough below the Coulomb level.
# The Stribeck effect is the opposite: at low speed friction is *higher*
# than while sliding (static friction above Coulomb, breakaway), then dips
# as the speed grows, which is where the negative slope, the dip, comes
# from. A trough has no dip; and if the printed slope at zero is negative,
# the torque is negative just above zero speed: friction would push the
# axis along its motion and deliver power (the printed watts), which no
# dissipative friction can do. That is why ``AxisFriction`` asks for
# ``fs3 <= fs2``.

# %% [markdown]
# Exercise 3
# ----------
# Fit the LuGre steady-state parameters ``Tc, Ts, vs, sigma2`` to the tanh
# curve of the h axis with :func:`scipy.optimize.curve_fit` on ``v_log``.
# Where does the best fit still differ, and by how many N m?
#
# The steady state is
# ``Tc + (Ts - Tc) exp(-(v/vs)^2) + sigma2 v``; the fit starts from the
# defaults of ``tc.model.LuGreAxis`` and keeps all four parameters >= 0.
# The differences are tabulated per decade of speed.


# %%
def lugre_steady_state(v, Tc, Ts, vs, sigma2):
    return Tc + (Ts - Tc) * np.exp(-(v / vs) ** 2) + sigma2 * v


lugre = tc.model.LuGreAxis()
start = [lugre.Tc, lugre.Ts, lugre.vs, lugre.sigma2]
tanh_h = axis_friction_torque(v_log, friction.h)
decades = [(10.0 ** e, 10.0 ** (e + 1)) for e in range(-5, 1)]


def report(label, params, fitted):
    residual = lugre_steady_state(v_log, *params) - tanh_h
    print(label)
    print("  Tc = {:.4g} N m, Ts = {:.4g} N m, vs = {:.4g} rad/s, sigma2 = {:.4g} N m s/rad"
          .format(*params))
    print(f"  Ts >= Tc (as LuGreAxis requires): {params[1] >= params[0]}")
    k = np.argmax(np.abs(residual * fitted))
    print(f"  largest |difference| on the fitted speeds: {abs(residual[k]):.4g} N m at "
          f"v = {v_log[k]:.4g} rad/s (LuGre {'above' if residual[k] > 0 else 'below'} tanh)")
    for lo, hi in decades:
        band = (v_log >= lo) & (v_log <= hi)
        note = "" if fitted[band].all() else " (outside the fit, at least in part)"
        print(f"  v in [{lo:7.0e}, {hi:7.0e}] rad/s: max |difference| "
              f"{np.abs(residual[band]).max():7.3g} N m{note}")
    return residual


everywhere = np.ones(v_log.size, dtype=bool)
params_all, _ = curve_fit(lugre_steady_state, v_log, tanh_h, p0=start, bounds=(0, np.inf))
residual_all = report("fit on all of v_log:", params_all, everywhere)
print(f"share of v_log below the tanh curve's rise (Tf < fc1): "
      f"{np.mean(tanh_h < friction.h.fc1):.0%}")

# %% [markdown]
# Where and why they differ. The LuGre steady state does not go to zero with
# the speed: as ``v -> 0+`` it tends to ``Ts`` (at ``v = 0`` it jumps, like
# a sign function), while the tanh curve passes smoothly through zero and
# rises over speeds of order ``1/fs2`` and ``1/fc2``. No choice of the four
# parameters bends the LuGre curve down to zero, so the fit must trade the
# low-speed points against the rest. On the log grid a large share of the
# points (printed) lies in that low-speed region, and an unweighted least
# squares fit gives them as much weight as the sliding range: read the
# decade table to see where the compromise left the largest differences,
# and the fitted ``Tc`` against the tanh curve's Coulomb level ``fc1``.
#
# A fairer comparison of the shapes fits only the sliding range, from the
# tanh curve's hump (exercise 1) upwards, and shows how far the LuGre curve
# then misses below it.

# %%
fitted = v_log >= peaks["h"][0]
params_slide, _ = curve_fit(lugre_steady_state, v_log[fitted], tanh_h[fitted], p0=start,
                            bounds=(0, np.inf))
residual_slide = report(f"fit on v >= {peaks['h'][0]:.4g} rad/s (the hump's peak):",
                        params_slide, fitted)

fig, (top, bottom) = plt.subplots(2, 1, figsize=(7, 6), sharex=True, layout="constrained")
top.semilogx(v_log, tanh_h, "k", label="tanh, h axis")
top.semilogx(v_log, lugre_steady_state(v_log, *params_all), "--", label="LuGre, fit on all")
top.semilogx(v_log, lugre_steady_state(v_log, *params_slide), ":",
             label="LuGre, fit above the hump")
top.set(ylabel="Tf (N m)")
top.legend()
bottom.semilogx(v_log, residual_all, "--", label="fit on all")
bottom.semilogx(v_log, residual_slide, ":", label="fit above the hump")
bottom.axhline(0.0, color="k", lw=0.5)
bottom.set(xlabel="speed (rad/s)", ylabel="LuGre - tanh (N m)")
bottom.legend()

# %% [markdown]
# Restricted to the sliding range, the two models can agree closely (the
# fitted speeds' largest difference is printed): there both are a Coulomb
# level, a decaying excess and a viscous slope. What remains is the
# low-speed end, where the difference reaches roughly ``Ts`` (see the
# decades outside the fit): the two models disagree on what friction is at
# rest, a jump for LuGre in steady state (its bristle state smooths it in
# time, not in speed), a smooth ramp for tanh. That is exactly the region
# a positioning axis crosses at every reversal, which is why a LuGre plant
# is a model-mismatch case for the tanh controller.

# %%
plt.show()
