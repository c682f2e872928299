"""
Solutions: 01 quick start
=========================

Worked solutions of the three exercises at the end of ``01_quickstart.py``
(the ARSTC loop, one run, its metrics).
"""

# %%
import os

import matplotlib.pyplot as plt
import numpy as np

import tceas_ctrl as tc
from tceas_ctrl.model import friction_regressor, matrices

T = 1.0 if os.environ.get("TCEAS_CTRL_FAST") else 10.0

# %% [markdown]
# Exercise 1
# ----------
# Replace ``"ARSTC"`` by ``"ARC"`` (no robust gain ``k2s``) and compare the
# vertical ``Me`` of the two runs. Is their ratio close to
# ``(k2 + k2s) / k2`` of ``tc.ControllerGains()`` for the h axis?
#
# With the exact model the controller cancels ``M``, ``C``, ``G`` and the
# friction it has estimated, so the errors obey, per axis,
# ``z1' = -k1 z1 + z2`` and ``z2' = -kz z2 + M^-1 (phi theta_hat - Tf)``,
# with ``kz = k2 + k2s`` for ARSTC and ``kz = k2`` for ARC. The forcing (the
# friction not yet compensated) moves on the command's time scale of a
# second, far slower than ``1/k1`` and ``1/kz`` (a millisecond or less
# with these gains), so the errors sit on their quasi-static values
# ``z2 = forcing / kz`` and ``z1 = z2 / k1``. If the forcing is the same in
# both runs, ``Me`` scales as ``1 / kz`` and the ratio ARC / ARSTC is
# ``(k2 + k2s) / k2``. The forcing is the same only if the estimates are:
# the code prints how far the two runs' estimates get from their common
# start (zero) compared with the true amplitudes.

# %%
gains = tc.ControllerGains()
expected = (gains.k2[0] + gains.k2s[0]) / gains.k2[0]
runs = {}
for name in ("ARSTC", "ARC"):
    runs[name] = tc.simulate(tc.closed_loop(name, "positioning"), T=T)
    print(name, f"(T = {T:g} s, solver {runs[name].solver['method']})")
    print(tc.tracking_metrics(runs[name]))

me_arstc = tc.tracking_metrics(runs["ARSTC"]).h.Me
me_arc = tc.tracking_metrics(runs["ARC"]).h.Me
ratio = me_arc / me_arstc
print(f"h axis: k2 = {gains.k2[0]:g}, k2s = {gains.k2s[0]:g}, (k2 + k2s) / k2 = {expected:.4f}")
print(f"h axis: Me(ARC) / Me(ARSTC) = {ratio:.4f}, "
      f"{100 * (ratio / expected - 1):+.3f} % from (k2 + k2s) / k2")
print("within 10 %:", abs(ratio / expected - 1) < 0.10)

expected_a = (gains.k2[1] + gains.k2s[1]) / gains.k2[1]
ratio_a = tc.tracking_metrics(runs["ARC"]).a.Me / tc.tracking_metrics(runs["ARSTC"]).a.Me
print(f"a axis, for comparison: ratio {ratio_a:.4f} against (k2 + k2s) / k2 = {expected_a:.4f}")

theta = tc.FrictionParams().theta
for name, resp in runs.items():
    estimates = np.array([resp.outputs[f"thetahat[{i}]"] for i in range(6)])
    print(f"{name}: largest |theta_hat| / |theta| over the run: "
          f"{np.max(np.abs(estimates).max(axis=1) / theta):.3g}, "
          f"largest |z2h| {np.abs(resp.outputs['z2h']).max():.3g} rad/s")

# %% [markdown]
# Read the printed ratio against ``(k2 + k2s) / k2``: the verdict line says
# whether it is within 10 %. If the estimates stay a tiny fraction of the
# true amplitudes (the last two lines), both controllers face the same
# uncompensated friction, and the only difference between the loops is
# ``kz``, which is why the ratio lands where the quasi-static argument puts
# it. The estimates can move only as fast as the adaptation rate
# ``Gamma phi^T M^-1 z2`` allows, and ``z2`` (printed) is kept small by the
# same high gains.

# %% [markdown]
# Exercise 2
# ----------
# Track the servo command, ``tc.closed_loop("ARSTC", "servo")``, and plot
# ``resp.outputs["z1a"]`` between 2.5 and 3.5 s: what does the error do when
# the command switches at 3 s?
#
# The window ends at 3.5 s, beyond the short horizon of the tests, so this
# run lasts ``max(T, 3.5)`` seconds.
#
# The dashed curve is the quasi-static error of exercise 1, computed from
# the run's own friction torque and estimates:
# ``z1a = (phi_a theta_hat - Tfa) / (M22 k1a (k2a + k2sa))``. The lower panel
# shows the horizontal speed and its friction torque.

# %%
T_servo = max(T, 3.5)
resp = tc.simulate(tc.closed_loop("ARSTC", "servo"), T=T_servo)
t, out = resp.time, resp.outputs
window = np.flatnonzero((t >= 2.5 - 1e-9) & (t <= 3.5 + 1e-9))

theta_hat = np.array([out[f"thetahat[{i}]"] for i in range(6)])
kz_a = gains.k2[1] + gains.k2s[1]
predicted = []
for k in window:
    M = matrices([out["qh"][k], out["qa"][k]], [out["wh"][k], out["wa"][k]])[0]
    phi = friction_regressor([out["wh"][k], out["wa"][k]])
    predicted.append((phi[1] @ theta_hat[:, k] - out["Tfa"][k]) / (M[1, 1] * gains.k1[1] * kz_a))
predicted = np.array(predicted)

tw, z = t[window], out["z1a"][window]
before, after = tw < 3.0 - 1e-9, tw > 3.0 + 1e-9
k_peak = np.argmax(np.abs(z) * after)
print(f"servo run, T = {T_servo:g} s, solver {resp.solver['method']}")
print(f"acceleration command ada just before / after 3 s: {out['ada'][window][before][-1]:.4g}, "
      f"{out['ada'][window][after][0]:.4g} rad/s^2")
print(f"speed wa at 3 s: {out['wa'][window][~before & ~after][0]:.3g} rad/s")
print(f"z1a at 3 s: {z[~before & ~after][0]:.3g} rad")
print(f"largest |z1a| in [2.5, 3) s: {np.abs(z[before]).max():.3g} rad")
print(f"largest |z1a| in (3, 3.5] s: {np.abs(z[after]).max():.3g} rad, at t = {tw[k_peak]:.3f} s")
print(f"z1a at 3.5 s: {z[-1]:.3g} rad")
print(f"largest |theta_hat| / |theta| up to 3.5 s: "
      f"{np.max(np.abs(theta_hat[:, :window[-1] + 1]).max(axis=1) / theta):.3g}")
print(f"friction torque Tfa at 3 s, at the error's peak, at 3.5 s: "
      f"{out['Tfa'][window][~before & ~after][0]:.3g}, {out['Tfa'][window][k_peak]:.3g}, "
      f"{out['Tfa'][window][-1]:.3g} N m")
deviation = np.max(np.abs(predicted - z)) / np.max(np.abs(z))
print(f"quasi-static prediction: largest deviation {100 * deviation:.2f} % of max |z1a|; "
      f"within 10 %: {deviation < 0.10}")

fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 6), sharex=True, layout="constrained")
top.plot(tw, z, label="z1a (simulated)")
top.plot(tw, predicted, "--", label="quasi-static, from Tfa and theta_hat")
top.axvline(3.0, color="k", lw=0.8, ls=":")
top.set(ylabel="z1a (rad)", title="horizontal tracking error around the switch at 3 s")
top.legend()
bottom.plot(tw, out["wa"][window])
bottom.axvline(3.0, color="k", lw=0.8, ls=":")
bottom.set(xlabel="time (s)", ylabel="wa (rad/s)")
torque_axis = bottom.twinx()
torque_axis.plot(tw, out["Tfa"][window], color="C1")
torque_axis.set_ylabel("Tfa (N m)", color="C1")

# %% [markdown]
# How to read it. Before 3 s the positioning command has nearly arrived
# (``A (1 - exp(-t^2))``), so the horizontal axis creeps ever more slowly,
# and at low speed its friction torque falls with the speed; compare the
# largest error in [2.5, 3) s with the error at 3 s. At 3 s the sine starts:
# the commanded acceleration steps (printed), the speed rises from near
# zero, and the friction torque is swept up the Stribeck hump and, once the
# speed has passed the hump, back down towards the Coulomb level (the three
# printed torques, the lower panel). The quasi-static formula makes the
# error follow ``phi_a theta_hat - Tfa``; with estimates as small as the
# printed fraction, that is ``-Tfa`` alone, so the error takes the sign
# opposite to the motion and its size tracks the friction torque.
#
# The dashed curve is built from friction alone. If it matches the
# simulated error (the deviation line), the step in ``ada`` leaves no mark
# of its own, as expected: the controller feeds the commanded acceleration
# forward through ``alpha1'``, so with the exact model the step is
# cancelled as it happens, and friction explains the whole response to the
# switch.

# %% [markdown]
# Exercise 3
# ----------
# Print ``resp.solver["nfev"]`` for ``T=1`` and ``T=10``: does the solver's
# work grow in proportion to the horizon?
#
# The two horizons here are ``T / 10`` and ``T``: 1 s and 10 s as the
# exercise asks in a full run, 0.1 s and 1 s under ``TCEAS_CTRL_FAST``, the
# same tenfold ratio.

# %%
work = {}
for horizon in (T / 10, T):
    solver = tc.simulate(tc.closed_loop("ARSTC", "positioning"), T=horizon).solver
    work[horizon] = solver
    print(f"T = {horizon:g} s: method {solver['method']}, nfev {solver['nfev']}, "
          f"steps {solver.get('nsteps', 'n/a')}, Jacobians {solver.get('njev', 'n/a')}")
short, long = work[T / 10]["nfev"], work[T]["nfev"]
print(f"nfev grows {long / short:.2f} times for a horizon 10 times longer")
print(f"evaluations per second of simulated time: {short / (T / 10):.0f} in [0, {T / 10:g}] s, "
      f"{(long - short) / (T - T / 10):.0f} in ({T / 10:g}, {T:g}] s")
print("proportional (within 10 %):", abs(long / short / 10 - 1) < 0.10)

# %% [markdown]
# The solver's step is not set by the 1 ms output grid but by its error
# control: it steps where the solution changes and interpolates the grid
# points in between. The positioning command ``A (1 - exp(-t^2))`` does
# all its moving in the first two seconds and then holds still, so the
# state changes little later on and the steps grow. The per-second
# rates printed for the start and for the rest of the run show where the
# work went; if the rate of the later part is the lower, the work grows
# less than in proportion to the horizon, and the verdict line says so.

# %%
plt.show()
