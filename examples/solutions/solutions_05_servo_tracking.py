"""
Solutions: 05 servo tracking
============================

Worked solutions of the three exercises at the end of example 05 (servo
tracking, the paper's figures 11 to 15 and tables 3-4).
"""

# %%
import os

import matplotlib.pyplot as plt
import numpy as np

import tceas_ctrl as tc
from tceas_ctrl.reproduction import RunSpec, execute
from tceas_ctrl.reproduction.analysis import table_rows
from tceas_ctrl.signals import ServoReference

# %% [markdown]
# The sine of the servo command starts at ``t_switch = 3 s``: a short run must
# reach past it, so the fast horizon is 4 s here (as in example 05), not 1 s.

# %%
T = 4.0 if os.environ.get("TCEAS_CTRL_FAST") else 10.0
CONTROLLERS = ("ARSTC", "ARSC", "ARC")
reference = ServoReference()
print(f"horizon T = {T:g} s, switch at {reference.t_switch:g} s")

# %% [markdown]
# Exercise 1
# ----------
# The command's acceleration jumps at the switch (C1 but not C2). Measure the
# jump of each axis with ``np.diff(ad, axis=1)`` around ``t = 3`` on a finer
# grid than example 05's ``t``.
#
# On a grid of step ``dt`` a continuous acceleration changes by about
# ``jerk * dt`` per step, which vanishes as ``dt`` shrinks; a jump stays the
# same size. So the largest step of ``ad`` near the switch, on a fine grid, is
# the jump. Differentiating the added sine ``B sin(w tau) (1 - exp(-tau))``
# twice at ``tau = 0+`` gives ``2 w B``, to compare with.

# %%
ts = reference.t_switch
for dt in (1e-4, 1e-6):
    t_fine = np.arange(ts - 100 * dt, ts + 100 * dt, dt)
    xd, vd, ad = reference(t_fine)
    steps = np.diff(ad, axis=1)
    k = np.argmax(np.abs(steps), axis=1)
    typical = np.median(np.abs(steps), axis=1)
    print(f"grid step {dt:g} s:")
    for i, axis in enumerate("ha"):
        print(f"  axis {axis}: largest step of ad {steps[i, k[i]]:.6f} rad/s^2 between "
              f"t = {t_fine[k[i]]:.7f} and {t_fine[k[i] + 1]:.7f} s; median step "
              f"{typical[i]:.3g}; largest step of vd {np.max(np.abs(np.diff(vd[i]))):.3g} rad/s")
predicted = 2.0 * reference.omega * np.asarray(reference.servo_amplitude)
print("2 w B:", predicted, "rad/s^2")

t_plot = np.linspace(ts - 0.05, ts + 0.05, 1001)
_, vd_plot, ad_plot = reference(t_plot)
fig, axes = plt.subplots(2, 1, figsize=(7, 4.5), sharex=True, layout="constrained")
for i, axis in enumerate("ha"):
    axes[0].plot(t_plot, vd_plot[i], label=axis)
    axes[1].plot(t_plot, ad_plot[i], label=axis)
axes[0].set_ylabel("vd (rad/s)")
axes[1].set(xlabel="time (s)", ylabel="ad (rad/s^2)")
axes[0].legend()

# %% [markdown]
# How to read it: if the largest step of ``ad`` is the same on both grids and
# equals ``2 w B``, it is a jump, not a steep slope; the median step, the
# smooth change per grid step, shrinks with the grid. The speed ``vd`` has
# only steps that shrink with the grid: it is continuous (C1), its slope is
# what breaks.

# %% [markdown]
# Exercise 2
# ----------
# Run ``RunSpec(controller, "servo", scenario="ideal", T=T)``: which part of
# tables 3 and 4 does the command alone leave?
#
# ``scenario="ideal"`` removes the road, but the plant keeps its friction: an
# ideal run leaves the command's error *and* the friction's. To isolate the
# command, one more run of ARSTC removes the friction as well
# (``friction_params`` with zero amplitudes).

# %%
road = {c: execute(RunSpec(c, "servo", scenario="road", T=T)) for c in CONTROLLERS}
ideal = {c: execute(RunSpec(c, "servo", scenario="ideal", T=T)) for c in CONTROLLERS}
results = {**{r.spec.key: r for r in road.values()}, **{r.spec.key: r for r in ideal.values()}}
for number in (3, 4):
    rows_road = table_rows(results, number, "road")
    rows_ideal = table_rows(results, number, "ideal")
    print(f"Table {number} (mrad): road run, ideal run, ideal / road")
    for c in CONTROLLERS:
        for name, r, i in zip(("Me", "Ae", "Se"), rows_road[c], rows_ideal[c]):
            print(f"  {c:6s} {name}  road {r:.4g}  ideal {i:.4g}  ratio {i / r:.3g}")

no_friction = tc.FrictionParams().with_theta(np.zeros(6))
alone = tc.simulate(tc.closed_loop("ARSTC", "servo", friction_params=no_friction), T=T)
print("ARSTC, command alone (no road, no friction):")
print(tc.tracking_metrics(alone))

# %% [markdown]
# How to read it: the ratio column is the share of each table entry that
# remains without the road; whatever is left of it is friction plus command.
# The frictionless run then says how much of that is the command: with the
# exact model, the law feeds ``x1d''`` forward and cancels the command, so
# what it leaves, including the response to the acceleration jump of
# exercise 1, should sit near the solver's tolerance. If it does, the ideal
# run's error is the friction's: the ratio column is then the friction's
# share of tables 3 and 4, and the rest of each entry is the road's.

# %% [markdown]
# Exercise 3
# ----------
# How large a voltage does the azimuth need? Take
# ``np.abs(tc.simulate(tc.closed_loop("ARSTC", "servo"), T=T).outputs["ua"]).max()``
# and compare it with a 270 V or a 600 V supply.
#
# That loop has no road (``closed_loop`` without a disturbance). We also print
# when the peak occurs, the peak after the switch, and the peak of the road
# run of exercise 2 (``extra["ua_max"]``), since the road adds its loads.

# %%
resp = tc.simulate(tc.closed_loop("ARSTC", "servo"), T=T)
ua = np.asarray(resp.outputs["ua"])
peak = np.abs(ua).max()
k = int(np.argmax(np.abs(ua)))
after = resp.time >= reference.t_switch
peak_after = np.abs(ua[after]).max() if after.any() else float("nan")
peak_road = road["ARSTC"].extra["ua_max"]
k_road = int(np.argmax(np.abs(road["ARSTC"].signals["ua"])))
print(f"no road: peak |ua| {peak:.4g} V at t = {resp.time[k]:.3f} s; after the switch "
      f"{peak_after:.4g} V")
print(f"on the road: peak |ua| {peak_road:.4g} V at t = {road['ARSTC'].time[k_road]:.3f} s")
_, _, ad0 = reference(0.0)
print(f"command acceleration at t = 0: {ad0[1]:.3g} rad/s^2 (azimuth)")
for supply in (270.0, 600.0):
    for name, value in (("no road", peak), ("no road, after the switch", peak_after),
                        ("on the road", peak_road)):
        verdict = "within" if value <= supply else "beyond"
        print(f"  {supply:.0f} V supply, {name}: {verdict} ({value / supply:.2f} of it)")

# %% [markdown]
# How to read it: the azimuth voltage is ``(M22 alpha1' + C x2 + ...) / K22``,
# so without the road it is largest when the command accelerates hardest;
# on the road the loads ``da`` add to it. Compare the time of
# the peak with the switch: if the peak sits near ``t = 0``, it comes from the
# positioning part of the command, whose acceleration is largest at the start
# (printed), not from the servo sine or its jump. Each verdict line says
# whether that voltage fits a supply; a peak beyond it means the loop, as
# simulated, relies on a voltage the amplifier could not give, and a real
# amplifier would saturate there (example 09 simulates saturation). A longer
# run cannot lower a peak: it only adds time (with the sine still growing).

# %%
plt.show()
