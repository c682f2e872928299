"""
Solutions: 08 gain and adaptation study
=======================================

Worked solutions of the three exercises at the end of example 08 (the gain
and adaptation study: where friction compensation matters, how large Gamma
must be).
"""

# %%
import os

import matplotlib.pyplot as plt
import numpy as np

import tceas_ctrl as tc
from tceas_ctrl.model.mechanics import matrices

fast = bool(os.environ.get("TCEAS_CTRL_FAST"))
T = 1.0 if os.environ.get("TCEAS_CTRL_FAST") else 10.0
paper = tc.ControllerGains()
truth = tc.FrictionParams().theta
print(f"horizon T = {T:g} s")

# %% [markdown]
# Exercise 1
# ----------
# Repeat the gain scan on the servo command (``"servo"`` instead of
# ``"positioning"``): do the errors still grow as ``1 / s^2``?
#
# The same scan as the example: all of ``k1, k2, k2s`` times ``s``; ARSTC and
# ARC start from the true friction, ARSC has none; then ARSC on the class E
# road. If the error grows as ``1 / s^2``, then ``Me(s) s^2 / Me(1)`` is 1 at
# every scale; the code prints that ratio per controller and axis, and calls
# the law kept if every ratio is within 10 % of 1.
#
# The servo command is the positioning command until ``t_switch = 3 s``, then
# adds a sine; a horizon that ends before 3 s (the short test run) sees only
# the positioning part, and the code says so.

# %%
scales = [1.0, 0.1, 0.03] if fast else [1.0, 0.3, 0.1, 0.03, 0.01]
servo_switch = tc.signals.ServoReference().t_switch
if T <= servo_switch:
    print(f"T = {T:g} s ends before the sine starts at {servo_switch:g} s: "
          "this servo scan is the positioning scan")
controllers = ("ARSTC", "ARSC", "ARC")
servo_me = {(c, axis): [] for c in controllers for axis in "ha"}
sine_me = {c: [] for c in controllers}          # Me over the sine phase only
worst_time = {}                                  # ARSC: time of the largest |z1h|, |z1a|
for s in scales:
    gains = paper.scaled(s)
    for controller in controllers:
        loop = tc.closed_loop(controller, "servo", gains=gains)
        theta0 = truth if controller != "ARSC" else None
        resp = tc.simulate(loop, T=T, theta_hat0=theta0)
        m = tc.tracking_metrics(resp)
        servo_me[controller, "h"].append(m.h.Me)
        servo_me[controller, "a"].append(m.a.Me)
        if T > servo_switch:
            sine_me[controller].append(tc.tracking_metrics(resp, window=(servo_switch, T)).h.Me)
        if controller == "ARSC":
            worst_time[s] = [resp.time[np.argmax(np.abs(resp.outputs[z]))]
                             for z in ("z1h", "z1a")]
road_me = []
for s in scales:
    loop = tc.closed_loop("ARSC", "servo", tc.blocks.road_disturbance(seed=0),
                          gains=paper.scaled(s))
    road_me.append(tc.tracking_metrics(tc.simulate(loop, T=T)).h.Me)

scaled = np.asarray(scales) ** 2


def print_law(label, values):
    """Print Me and Me s^2 / Me(1) of one curve, and whether the 1/s^2 law holds within 10 %."""
    ratio = np.asarray(values) * scaled / values[0]
    kept = bool(np.all(np.abs(ratio - 1.0) <= 0.10))
    print(f"{label:24s} Me (mrad): " + "  ".join(f"{v:.3g}" for v in values))
    print(f"{'':24s} Me s^2 / Me(1): " + "  ".join(f"{r:.3f}" for r in ratio)
          + f"  -> 1/s^2 {'holds' if kept else 'does not hold'} within 10 %")


print("scales s: " + "  ".join(f"{s:g}" for s in scales))
for controller in controllers:
    for axis in "ha":
        print_law(f"{controller} {axis} (friction)", servo_me[controller, axis])
if T > servo_switch:
    for controller in controllers:
        print_law(f"{controller} h, t > {servo_switch:g} s", sine_me[controller])
print_law("ARSC h on the road", road_me)
print(f"azimuth friction rates: fs2 {tc.FrictionParams().a.fs2:g}, fs3 {tc.FrictionParams().a.fs3:g}, "
      f"fc2 {tc.FrictionParams().a.fc2:g} s/rad")
for s in scales:
    tau = [1.0 / (s * (paper.k2[i] + paper.k2s[i])) for i in range(2)]
    th, ta = worst_time[s]
    print(f"ARSC, s = {s:g}: largest |z1h| at t = {th:.3f} s, largest |z1a| at t = {ta:.3f} s; "
          f"loop time constants 1 / (k2 + k2s): h {1e3 * tau[0]:.3g} ms, a {1e3 * tau[1]:.3g} ms")

# %% [markdown]
# How to read it. ARSC has no friction feed-forward: the whole friction torque
# ``F`` is rejected by the loop, and its steady error is
# ``F / (M k1 (k2 + k2s))``, which scales exactly as ``1 / s^2`` as long as
# the loop is fast beside the change of the friction (ratios near 1). Where
# a ratio falls below 1, the lowered loop has become too slow to reach that
# static error before the friction torque changes again: compare the time of
# the largest error with the printed time constants. The azimuth friction
# has a narrow Stribeck hump (``fs3 = 85 s/rad`` against ``fs2 = 300 s/rad``)
# that the axis crosses within moments of starting to move, a torque pulse
# that a slow loop only partly turns into error.
#
# On the servo command the largest friction error may fall in either phase:
# the printed times say which one sets ``Me`` (t below 3 s: the positioning
# part; when the horizon passes 3 s, the extra lines give ``Me`` of the
# vertical axis over the sine phase alone, where the speed reverses and the
# friction changes sign).
#
# ARSTC and ARC start on the true friction and their regressor has the true
# shape, so they can cancel the friction almost exactly; what they leave
# (compare their ``Me`` with ARSC's) is the residue of that cancellation and
# of the solver, not a rejected torque, and there is no reason for it to
# follow ``1 / s^2`` (compare their ratios).
# The road error of ARSC is a rejected torque too, but the road's torque
# has content over a band of frequencies (example 08 gives its upper end), so
# once the lowered bandwidth nears that band the loop no longer rejects it
# quasi-statically, and its ratios are free to drift from 1.

# %%
fig, ax = plt.subplots(figsize=(7, 4), layout="constrained")
for controller in controllers:
    ax.loglog(scales, servo_me[controller, "h"], "o-", label=f"{controller}, friction only")
ax.loglog(scales, road_me, "k^--", label="ARSC on the class E road")
ax.loglog(scales, servo_me["ARSC", "h"][0] / scaled, "k:", lw=0.8, label="1 / s^2 from s = 1")
ax.set(xlabel="gain scale s (1 = paper)", ylabel="Me, vertical (mrad)",
       title="servo command: tracking error against loop gain")
ax.invert_xaxis()
ax.legend(fontsize=8)

# %% [markdown]
# Exercise 2
# ----------
# With ``Gamma`` times 1e12, shrink the box to
# ``theta_max = (30, 200, 200, 1000, 500, 500)``. Plot
# ``resp.outputs["thetahat[0]"]``: where does the projection stop the
# estimate, and what happens to the error?
#
# The true ``fs1h`` is 42 N m, above the new bound of 30 N m. We run ARSTC on
# the servo command (as the example's Gamma scan) with the default box and
# with the shrunk one, and ARSC for reference.

# %%
gamma = 1e12 * np.asarray(tc.AdaptationParams().gamma)
small_box = (30.0, 200.0, 200.0, 1000.0, 500.0, 500.0)
boxes = {"default box": tc.AdaptationParams(gamma=gamma),
         "fs1h <= 30 N m": tc.AdaptationParams(gamma=gamma, theta_max=small_box)}
runs = {}
for label, adaptation in boxes.items():
    runs[label] = tc.simulate(tc.closed_loop("ARSTC", "servo", adaptation_params=adaptation), T=T)
arsc = tc.simulate(tc.closed_loop("ARSC", "servo"), T=T)

print(f"true fs1h {truth[0]:g} N m, fc1h {truth[1]:g} N m, fb1h {truth[2]:g} N m s/rad")
for label, resp in runs.items():
    fs1 = resp.outputs["thetahat[0]"]
    print(f"{label}: largest fs1h estimate {fs1.max():.4g} N m; final estimates "
          f"fs1h {fs1[-1]:.4g}, fc1h {resp.outputs['thetahat[1]'][-1]:.4g}, "
          f"fb1h {resp.outputs['thetahat[2]'][-1]:.4g}; "
          f"fs1h + fc1h = {fs1[-1] + resp.outputs['thetahat[1]'][-1]:.4g} N m")
bound = small_box[0]
print(f"the shrunk bound is {truth[0] - bound:g} N m below the true fs1h")
capped = runs["fs1h <= 30 N m"]
at_bound = np.flatnonzero(capped.outputs["thetahat[0]"] >= bound - 1e-9)
if at_bound.size:
    print(f"shrunk box: fs1h reaches the bound {bound:g} N m at t = "
          f"{capped.time[at_bound[0]]:.3f} s and sits there for "
          f"{100 * at_bound.size / capped.time.size:.0f} % of the run")
else:
    print(f"shrunk box: fs1h never reaches the bound {bound:g} N m in this run")

errors = {label: tc.tracking_metrics(resp) for label, resp in runs.items()}
errors["ARSC (no compensation)"] = tc.tracking_metrics(arsc)
for label, m in errors.items():
    print(f"{label:24s} h axis: Me {m.h.Me:.3g}  Ae {m.h.Ae:.3g} mrad")
default_ae = errors["default box"].h.Ae
capped_ae = errors["fs1h <= 30 N m"].h.Ae
arsc_ae = errors["ARSC (no compensation)"].h.Ae
print(f"Ae, h: the shrunk box gives {capped_ae / default_ae:.3g} times the default box's, "
      f"{capped_ae / arsc_ae:.3g} times ARSC's")
fc1_default = runs["default box"].outputs["thetahat[1]"][-1]
fc1_capped = capped.outputs["thetahat[1]"][-1]
print(f"final fc1h estimate: {fc1_capped:.4g} N m with the shrunk box, {fc1_default:.4g} N m "
      f"with the default box -> fc1h {'rose' if fc1_capped > fc1_default else 'did not rise'} "
      "when fs1h was capped")

# %%
fig, (ax_s, ax_c) = plt.subplots(2, 1, sharex=True, figsize=(7, 5), layout="constrained")
for label, resp in runs.items():
    ax_s.plot(resp.time, resp.outputs["thetahat[0]"], label=label)
    ax_c.plot(resp.time, resp.outputs["thetahat[1]"], label=label)
ax_s.axhline(truth[0], color="k", ls="--", lw=0.8, label="true fs1h")
ax_s.axhline(bound, color="r", ls=":", lw=0.8, label="shrunk bound")
ax_c.axhline(truth[1], color="k", ls="--", lw=0.8, label="true fc1h")
ax_s.set(ylabel="fs1h estimate (N m)", title="Gamma x 1e12: the projection at work")
ax_c.set(xlabel="time (s)", ylabel="fc1h estimate (N m)")
ax_s.legend(fontsize=8)
ax_c.legend(fontsize=8)

# %% [markdown]
# How to read it. The discontinuous projection holds each estimate inside its
# box: the update of ``fs1h`` that would push it past ``theta_max[0]`` is
# dropped, so the estimate stops at the bound (30 N m, the first printed
# line of the shrunk box) instead of reaching the true 42 N m.
#
# That does not by itself leave the printed shortfall uncompensated. On a motion of one
# sign the regressors of ``fs1`` (``tanh(fs2 v) - tanh(fs3 v)``) and of
# ``fc1`` (``tanh(fc2 v)``) are both close to 1, so the law sees mostly their
# sum; compare the default box's final estimates with the true values: they
# need not converge one by one, the law only needs a combination that
# cancels the friction along the motion it sees. With ``fs1h`` held at the
# bound, ``fc1h`` (and ``fb1h``) can move to take over part of the missing
# torque; the last printed line says whether ``fc1h`` did. The residual torque
# that remains is rejected by the robust terms like any other, so the error
# grows by the factor printed above and stays between the default box and
# ARSC if that factor and the ratio to ARSC are above and below 1. In that
# case a box that excludes the truth costs accuracy, but less than no
# compensation at all, and the loop stays stable (the run completes).

# %% [markdown]
# Exercise 3
# ----------
# Estimate the friction error of ARSC from ``F / (M k1 (k2 + k2s))`` with
# ``F = fs1 + fc1`` of the h axis and the inertia of the h axis, and set it
# beside the curve above at ``s = 1``.
#
# With exact cancellation the ARSC loop is ``z1' = z2 - k1 z1``,
# ``z2' = -(k2 + k2s) z2 - Tf / M``: at steady state ``z2 = -Tf / (M (k2 +
# k2s))`` and ``z1 = z2 / k1``. ``M11`` depends on the elevation, so we give
# it at the start (0) and at the end (0.1 rad) of the positioning move. The
# example's curve is the positioning one; we rerun its ARSC point at
# ``s = 1``.

# %%
friction_h = tc.FrictionParams().h
F = friction_h.fs1 + friction_h.fc1
k1, kz = paper.k1[0], paper.k2[0] + paper.k2s[0]
print(f"h axis: F = fs1 + fc1 = {F:g} N m, k1 = {k1:g} 1/s, k2 + k2s = {kz:g} 1/s")
for qh in (0.0, 0.1):
    M11 = matrices([qh, 0.0], [0.0, 0.0])[0][0, 0]
    estimate = 1e3 * F / (M11 * k1 * kz)
    print(f"qh = {qh:g} rad: M11 = {M11:.6g} kg m^2, F / (M11 k1 (k2 + k2s)) = "
          f"{estimate:.4g} mrad")

resp = tc.simulate(tc.closed_loop("ARSC", "positioning", gains=paper), T=T)
measured = tc.tracking_metrics(resp).h.Me
print(f"ARSC, positioning, s = 1: Me (h) = {measured:.4g} mrad")

# the same formula along the run, with the friction torque and the inertia of each instant
M11_t = np.array([matrices([q, 0.0], [0.0, 0.0])[0][0, 0] for q in resp.outputs["qh"]])
quasi_static = 1e3 * np.abs(resp.outputs["Tfh"]) / (M11_t * k1 * kz)
print(f"largest |Tfh| in the run: {np.abs(resp.outputs['Tfh']).max():.4g} N m (F = {F:g} N m); "
      f"largest viscous part fb1 |wh|: {friction_h.fb1 * np.abs(resp.outputs['wh']).max():.3g} N m")
print(f"max over t of |Tfh(t)| / (M11(qh(t)) k1 (k2 + k2s)) = {quasi_static.max():.4g} mrad")
M11_0 = matrices([0.0, 0.0], [0.0, 0.0])[0][0, 0]
ratio = measured / (1e3 * F / (M11_0 * k1 * kz))
print(f"Me / estimate (M11 at qh = 0): {ratio:.3f} -> "
      f"{'within' if abs(ratio - 1.0) <= 0.10 else 'not within'} 10 %")

# %% [markdown]
# How to read it. ``F = fs1 + fc1`` is the largest friction the tanh model
# gives at low speed (``tanh(fs2 v)`` and ``tanh(fc2 v)`` near 1, ``tanh(fs3
# v)`` still near 0), so the formula is an upper estimate of the static
# error, apart from the viscous part ``fb1 v`` (its largest value in this
# move is printed beside the largest friction torque).
# The printed ratio says how close the simple estimate comes to the
# simulated ``Me``; the quasi-static error along the run (the actual
# friction torque and inertia at each instant) is the sharper check: if it
# matches ``Me``, the error is the static rejection of the friction torque,
# with no dynamic overshoot: the loop's poles are at ``-k1`` and
# ``-(k2 + k2s)`` (printed above), far faster than the friction changes
# along this smooth move.

# %%
plt.show()
