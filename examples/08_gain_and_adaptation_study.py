"""
Gain and adaptation study: when does friction compensation matter?
==================================================================

With the paper's gains the loop is so stiff that friction leaves nanoradians
and ARSTC, ARSC and ARC differ only by their robust gain. This study scales
the loop gains down from the paper's to find where friction compensation
starts to matter, and scales the adaptation gain Gamma up to find how large
it must be for the estimates to move within a run. No disturbance: friction
is the only uncertainty.
"""

# %%
import os

import matplotlib.pyplot as plt
import numpy as np

import tceas_ctrl as tc
from tceas_ctrl.plotting import show_figures

fast = bool(os.environ.get("TCEAS_CTRL_FAST"))
T = 3.0 if fast else 10.0
paper = tc.ControllerGains()
truth = tc.FrictionParams().theta

# %% [markdown]
# Scaling the loop gains
# ----------------------
# All of `k1, k2, k2s` times a factor `s`. ARSTC is given the true friction
# as its (frozen) estimate, to show what compensation can do at best; ARSC
# has none; ARC has the estimate but no `k2s`. The error of an uncompensated
# friction torque `F` is about `F / (M k1 (k2 + k2s))`: it grows as
# `1 / s^2`.

# %%
scales = [1.0, 0.1, 0.03] if fast else [1.0, 0.3, 0.1, 0.03, 0.01]
errors = {c: [] for c in ("ARSTC", "ARSC", "ARC")}
for s in scales:
    gains = tc.ControllerGains(k1=np.multiply(paper.k1, s), k2=np.multiply(paper.k2, s),
                               k2s=np.multiply(paper.k2s, s))
    for controller in errors:
        loop = tc.closed_loop(controller, "positioning", gains=gains)
        theta0 = truth if controller != "ARSC" else None
        resp = tc.simulate(loop, T=T, theta_hat0=theta0)
        errors[controller].append(tc.tracking_metrics(resp).h.Me)
# the same loops on the class E road: the error the road leaves at each gain
road = []
for s in scales:
    gains = tc.ControllerGains(k1=np.multiply(paper.k1, s), k2=np.multiply(paper.k2, s),
                               k2s=np.multiply(paper.k2s, s))
    loop = tc.closed_loop("ARSC", "positioning", tc.blocks.road_disturbance(seed=0),
                          gains=gains)
    road.append(tc.tracking_metrics(tc.simulate(loop, T=T)).h.Me)
fig, ax = plt.subplots(figsize=(7, 4), layout="constrained")
for controller, values in errors.items():
    ax.loglog(scales, values, "o-", label=f"{controller}, friction only")
ax.loglog(scales, road, "k^--", label="ARSC on the class E road")
ax.set(xlabel="gain scale s (1 = paper)", ylabel="Me, vertical (mrad)",
       title="tracking error against loop gain")
ax.invert_xaxis()
ax.legend()
for s, a, b, r in zip(scales, errors["ARSTC"], errors["ARSC"], road):
    print(f"s = {s:5.2f}: friction alone leaves {b:.3g} mrad uncompensated (ARSC), "
          f"{a:.3g} mrad compensated (ARSTC); the road leaves {r:.3g} mrad")

# %% [markdown]
# What the numbers say
# --------------------
# Both errors grow as the gains fall: the friction error exactly as
# `1 / s^2`, the road error a little slower once the loop's bandwidth nears
# the road's content (up to 24 Hz at 30 km/h). So the friction share grows,
# but slowly: with this road, friction stays a small part of the error
# (about a thousandth with the paper's gains) over the whole range, and
# compensating it pays only where friction is the main uncertainty (the
# friction-only curves). Note also the magnitude: at gains about a hundred
# times below the paper's, the road alone leaves errors of the order of the
# paper's tables (1 mrad). This is an observation, not a fit; the paper's
# printed gains are those of the other curves.

# %% [markdown]
# Scaling Gamma
# -------------
# With the paper's gains and `theta_hat(0) = 0`, the estimates only move
# when `Gamma` is many orders of magnitude larger than the paper's: the
# estimation error decays at about `Gamma |phi|^2 / (M^2 (k2 + k2s))`.

# %%
factors = [1.0, 1e9, 1e12] if fast else [1.0, 1e8, 1e10, 1e11, 1e12]
fig, ax = plt.subplots(figsize=(7, 4), layout="constrained")
for f in factors:
    adaptation = tc.AdaptationParams(gamma=f * np.asarray(tc.AdaptationParams().gamma))
    resp = tc.simulate(tc.closed_loop("ARSTC", "servo", adaptation_params=adaptation), T=T)
    estimate = resp.outputs["thetahat[0]"]
    ax.plot(resp.time, estimate, label=f"Gamma x {f:g}")
ax.axhline(truth[0], color="k", ls="--", label="true fs1h")
ax.set(xlabel="time (s)", ylabel="estimate of fs1h (N m)", title="how large Gamma must be")
ax.legend()

# %% [markdown]
# Exercises
# ---------
# 1. Repeat the gain scan on the servo command (``"servo"`` instead of
#    ``"positioning"``): do the errors still grow as ``1 / s^2``?
# 2. With ``Gamma`` times 1e12, shrink the box:
#    ``tc.AdaptationParams(gamma=..., theta_max=(30, 200, 200, 1000, 500, 500))``.
#    Plot ``resp.outputs["thetahat[0]"]``: where does the projection stop the
#    estimate, and what happens to the error?
# 3. Estimate the friction error of ARSC from ``F / (M k1 (k2 + k2s))`` with
#    ``F = fs1 + fc1`` of the h axis and the inertia of the h axis, and set it
#    beside the curve above at ``s = 1``.

# %%
show_figures()      # on a display; PNG files without one
