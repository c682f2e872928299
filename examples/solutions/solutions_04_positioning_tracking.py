"""
Solutions: 04 positioning tracking
==================================

Worked solutions of the three exercises at the end of example 04 (positioning
tracking, the paper's figures 4 to 10 and tables 1-2).
"""

# %%
import os

import matplotlib.pyplot as plt
import numpy as np

import tceas_ctrl as tc
from tceas_ctrl.backend import ARRAY
from tceas_ctrl.model.mechanics import inertia, plant_constants
from tceas_ctrl.reproduction import RunSpec, execute
from tceas_ctrl.reproduction.analysis import table_rows

T = 1.0 if os.environ.get("TCEAS_CTRL_FAST") else 10.0
CONTROLLERS = ("ARSTC", "ARSC", "ARC")
print(f"horizon T = {T:g} s")

# %% [markdown]
# Exercise 1
# ----------
# Run the three controllers on another road (``seed=1``): by how much do the
# numbers of table 1 move from seed 0?
#
# The seed draws the road's phases and the frequencies inside each bin; the
# spectrum (the class) stays the same. We run both seeds and print table 1 of
# each, then the change from seed 0 in percent.

# %%
road = {}
for seed in (0, 1):
    for controller in CONTROLLERS:
        run = execute(RunSpec(controller, "positioning", scenario="road", seed=seed, T=T))
        road[seed, controller] = run

tables = {}
for seed in (0, 1):
    results = {run.spec.key: run for (s, _), run in road.items() if s == seed}
    tables[seed] = table_rows(results, 1)
    print(f"Table 1, seed {seed} (mrad)")
    for controller, (me, ae, se) in tables[seed].items():
        print(f"  {controller:6s} Me {me:.4g}  Ae {ae:.4g}  Se {se:.4g}")

print("Change from seed 0 to seed 1 (%)")
ratios = {}
for controller in CONTROLLERS:
    ratios[controller] = np.array(tables[1][controller]) / np.array(tables[0][controller])
    me, ae, se = 100.0 * (ratios[controller] - 1.0)
    print(f"  {controller:6s} Me {me:+.1f}  Ae {ae:+.1f}  Se {se:+.1f}")

spread = np.max([np.max(np.abs(ratios[c] / ratios["ARSTC"] - 1.0)) for c in CONTROLLERS])
print(f"largest difference between the controllers' seed-1/seed-0 ratios: {100 * spread:.2f} %")

# %% [markdown]
# How to read it: the three numbers of a row are statistics of one finite
# stretch of one random road (``30 km/h * T``), so they move with the seed:
# ``Me`` is a single extreme of the run, ``Ae`` and ``Se`` averages over it,
# and which of them moves most depends on the stretch. A short run
# (``TCEAS_CTRL_FAST``) samples only a few metres of road, so expect larger
# changes there than over the paper's 10 s. The last line compares
# the controllers: every controller's error is, to first order, the same
# disturbance divided by its own gains (exercise 3), so if that line is small
# the road sample rescales all three controllers together and the ranking of
# the table does not depend on the seed, even when its values do.

# %% [markdown]
# Exercise 2
# ----------
# Run ``scenario="ideal"`` (no disturbance): how much of table 1's error is the
# road's, and how much the friction's?
#
# The ideal scenario removes the road but keeps the plant's friction, and the
# command. The error of an ideal run is therefore the friction's (plus
# whatever the command itself leaves, checked below with a run without
# friction). The errors are tiny, so the error dynamics are linear in the
# disturbance to a very good approximation: the road's part is the road run's
# error minus the ideal run's, sample by sample.

# %%
ideal = {c: execute(RunSpec(c, "positioning", scenario="ideal", T=T)) for c in CONTROLLERS}


def metrics(e):
    """Me, Ae, Se in mrad of an error signal in rad."""
    e = 1e3 * np.asarray(e)
    return np.max(np.abs(e)), np.mean(np.abs(e)), np.std(e)


print("vertical axis (table 1), mrad: Me, Ae, Se")
for c in CONTROLLERS:
    e_road, e_ideal = road[0, c].signals["z1h"], ideal[c].signals["z1h"]
    print(f"  {c:6s} road run      Me {metrics(e_road)[0]:.4g}  Ae {metrics(e_road)[1]:.4g}  "
          f"Se {metrics(e_road)[2]:.4g}")
    print(f"  {'':6s} friction part Me {metrics(e_ideal)[0]:.4g}  Ae {metrics(e_ideal)[1]:.4g}  "
          f"Se {metrics(e_ideal)[2]:.4g}")
    e_part = e_road - e_ideal
    print(f"  {'':6s} road part     Me {metrics(e_part)[0]:.4g}  Ae {metrics(e_part)[1]:.4g}  "
          f"Se {metrics(e_part)[2]:.4g}")
    print(f"  {'':6s} friction part / road run, Me: {metrics(e_ideal)[0] / metrics(e_road)[0]:.3g}")

# %% [markdown]
# Two checks of that split, for ARSTC: a run with neither road nor friction
# (what the command alone leaves), and a road run without friction, which
# should equal the "road part" above if superposition holds.

# %%
no_friction = tc.FrictionParams().with_theta(np.zeros(6))
command_only = tc.simulate(tc.closed_loop("ARSTC", "positioning", friction_params=no_friction),
                           T=T)
road_only = tc.simulate(tc.closed_loop("ARSTC", "positioning",
                                       tc.blocks.road_disturbance(seed=0),
                                       friction_params=no_friction), T=T)
print(f"command alone (no road, no friction): Me {metrics(command_only.outputs['z1h'])[0]:.3g} "
      "mrad")
e_part = road[0, "ARSTC"].signals["z1h"] - ideal["ARSTC"].signals["z1h"]
misfit = np.max(np.abs(road_only.outputs["z1h"] - e_part)) / np.max(np.abs(e_part))
print(f"road run without friction vs road part: largest difference {100 * misfit:.3g} % of "
      "the road part's Me")
s = road[0, "ARSTC"].signals
print(f"largest torques in the road run: friction |Tfh| {np.max(np.abs(s['Tfh'])):.3g} N m, "
      f"road load |dh| {np.max(np.abs(s['dh'])):.3g} N m")

fig, ax = plt.subplots(figsize=(8, 3.5), layout="constrained")
ax.plot(road[0, "ARSTC"].time, 1e3 * e_part, label="road part")
ax.plot(ideal["ARSTC"].time, 1e3 * ideal["ARSTC"].signals["z1h"], label="friction part")
ax.set(xlabel="time (s)", ylabel="z1h (mrad)", title="ARSTC, vertical error")
ax.legend()

# %% [markdown]
# How to read it: the printed "friction part / road run" ratio is the share
# of table 1's worst error that the friction alone would produce; the rest is
# the road's (maxima do not add exactly: the two parts need not peak at the
# same time). The friction part is small when the friction torque is small
# against the road's load (the largest of each is printed above): one
# controller's loop divides both by the same ``M k1 kz`` (exercise 3), which
# is also why the ratio should come out the same for the three controllers.
# ARSTC does not remove the friction, since its estimates hardly move from
# zero (exercise 3). The command alone should leave an error at the solver's
# noise level: with the exact model the feed-forward of ``x1d''`` cancels the
# command. If the superposition check is a small percentage, the split of
# the road run into a road part and a friction part is meaningful.

# %% [markdown]
# Exercise 3
# ----------
# Divide ARC's ``Me`` by ARSTC's, axis by axis, and compare with
# ``(k2 + k2s) / k2`` from ``tc.ControllerGains()``. Why does the ratio hold so
# well?

# %%
gains = tc.ControllerGains()
for i, axis in enumerate("ha"):
    expected = (gains.k2[i] + gains.k2s[i]) / gains.k2[i]
    for metric in ("Me", "Ae", "Se"):
        ratio = road[0, "ARC"].metrics[axis][metric] / road[0, "ARSTC"].metrics[axis][metric]
        print(f"axis {axis}, {metric}: ARC / ARSTC = {ratio:.4f}, (k2 + k2s) / k2 = "
              f"{expected:.4f}, difference {100 * (ratio / expected - 1):+.2f} %")

# %% [markdown]
# Why: with the model known exactly, the law leaves per axis
# ``z2' = -kz z2 + D`` and ``z1' = -k1 z1 + z2`` with ``kz = k2 + k2s``
# (ARSTC, ARSC) or ``kz = k2`` (ARC), and ``D = (fc - d - Tf - phi theta_hat)
# / M`` the lumped disturbance. When ``D`` varies far more slowly than the
# corners ``k1`` and ``kz`` (the code below prints them in hertz, with the
# highest frequency the road's harmonics reach at this speed), the error is
# quasi-static, ``z1 ~ D / (k1 kz)``, and the ratio of two controllers'
# errors is the ratio of their ``kz``, for ``Me``, ``Ae`` and ``Se`` alike.
# It also needs the same ``D`` in both runs: the angles (on which the loads
# depend) differ only by the tiny errors, and the friction estimates hardly
# move, so ARC's feed-forward is ARSTC's. The code below checks both premises: how far the
# estimates move, and how well ``D / (k1 kz)`` reproduces the error.

# %%
top = tc.model.VehicleParams().speed * tc.signals.RoadProfile().n_high
print(f"highest road harmonic at 30 km/h: {top:.3g} Hz")
for i, axis in enumerate("ha"):
    print(f"axis {axis}: k1 {gains.k1[i] / (2 * np.pi):.4g} Hz, k2 {gains.k2[i] / (2 * np.pi):.4g} "
          f"Hz, k2 + k2s {(gains.k2[i] + gains.k2s[i]) / (2 * np.pi):.4g} Hz")
print("true friction amplitudes (fs1, fc1, fb1 per axis):", tc.FrictionParams().theta)
c = plant_constants()
for controller in ("ARSTC", "ARC"):
    run = road[0, controller]
    moved = max(np.max(np.abs(v - v[0])) for v in run.states.values())
    print(f"{controller}: largest move of a friction estimate {moved:.3g} (N m or N m s/rad)")
    s = run.signals
    M = inertia(s["qh"], c, ARRAY)                        # (M11, M22) along the run
    for i, axis in enumerate("ha"):
        kz = gains.k2[i] + (0.0 if controller == "ARC" else gains.k2s[i])
        actuator = s["fc"] if axis == "h" else s["fs"]
        D = (actuator - s["d" + axis] - s["Tf" + axis]) / M[i]
        predicted = D / (gains.k1[i] * kz)
        e = s["z1" + axis]
        misfit = np.sqrt(np.mean((e - predicted) ** 2) / np.mean(e ** 2))
        print(f"  axis {axis}: error vs D / (k1 kz): relative RMS difference {100 * misfit:.2g} %")

# %% [markdown]
# If the estimates' moves are negligible against the true friction
# amplitudes (printed) and the quasi-static prediction matches the error to a
# few percent, both premises hold, and the ratio can only deviate by the small
# dynamic part that the quasi-static formula leaves out (the lag of
# ``1 / ((1 + s/k1) (1 + s/kz))``, longer for ARC, whose ``kz`` is lower).

# %%
plt.show()
