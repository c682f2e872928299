"""
Solutions: 09 sampling quantization saturation
==============================================

Worked solutions of the three exercises at the end of example 09 (the
controller on hardware: sampling, encoder quantization, speed estimation,
computation delay and voltage limits).
"""

# %%
import os
from dataclasses import replace

import matplotlib.pyplot as plt
import numpy as np

import tceas_ctrl as tc
from tceas_ctrl.blocks import road_disturbance
from tceas_ctrl.digital import REALISTIC, design_gain_scale
from tceas_ctrl.linear import analytic_loop, critical_sample_rate
from tceas_ctrl.model.mechanics import matrices

fast = bool(os.environ.get("TCEAS_CTRL_FAST"))
T = 1.0 if os.environ.get("TCEAS_CTRL_FAST") else 10.0    # continuous runs
T_sampled = 0.3 if fast else 2.0                          # sampled-data runs, as the example
scale = design_gain_scale(REALISTIC)
gains = tc.ControllerGains().scaled(scale)
base = tc.DigitalParams(rate=REALISTIC.rate, delay_samples=1)
road = road_disturbance()
print(f"continuous runs T = {T:g} s, sampled runs T = {T_sampled:g} s; "
      f"design gain scale {scale:.3f}")

# %% [markdown]
# Exercise 1
# ----------
# Raise the encoder to 24 bits: which imperfection dominates then?
#
# To tell the imperfections apart, we switch them on one at a time on top of
# the example's base case (10 kHz, one sample of delay, exact sampled
# signals, the design gains, the class E road): a 24-bit encoder with the
# exact speed, the observer and the backward difference with exact angles,
# then the example's combinations at 24 bits. The continuous loop at the
# same gains tells what sampling and delay themselves cost, and a 16-bit
# encoder with the exact speed recalls the example's case.
#
# Each factor printed at the end is ``Ae`` with the imperfection over
# ``Ae`` without it; the one farthest from 1 (in ratio) dominates.

# %%
cases = {
    "exact signals": base,
    "24-bit encoder, exact speed": replace(base, encoder_bits=24),
    "16-bit encoder, exact speed": replace(base, encoder_bits=16),
    "exact angles, observer speed": replace(base, speed_estimator="observer"),
    "exact angles, difference speed": replace(base, speed_estimator="difference"),
    "24-bit, observer": replace(base, encoder_bits=24, speed_estimator="observer"),
    "24-bit, difference": replace(base, encoder_bits=24, speed_estimator="difference"),
    "24-bit, observer, 1200 V limit": replace(base, encoder_bits=24, speed_estimator="observer",
                                              voltage_limit=(1200.0, 1200.0)),
}
continuous = tc.simulate(tc.closed_loop("ARSTC", "positioning", road, gains=gains), T=T_sampled)
ae = {"continuous, same gains": tc.tracking_metrics(continuous)}
print(f"{'continuous, same gains':32s} Ae h {ae['continuous, same gains'].h.Ae:.3e} "
      f"a {ae['continuous, same gains'].a.Ae:.3e} mrad")
for label, digital in cases.items():
    resp = tc.simulate_sampled(tc.sampled_loop("ARSTC", "positioning", road, digital=digital,
                                               gains=gains), T=T_sampled)
    ae[label] = tc.tracking_metrics(resp)
    u = np.abs(resp.sampled.outputs["ua_cmd"]).max()
    saturated = resp.sampled.outputs["sat_a"].mean()
    print(f"{label:32s} Ae h {ae[label].h.Ae:.3e} a {ae[label].a.Ae:.3e} mrad, "
          f"max |ua_cmd| {u:.3g} V, azimuth limited on {100 * saturated:.1f} % of samples")

step24 = 2 * np.pi / 2 ** 24
print(f"24-bit encoder step: {1e3 * step24:.3g} mrad (16 bits: {1e3 * 2 * np.pi / 2 ** 16:.3g} mrad)")
factors = {   # imperfection: (case with it, case without it)
    "sampling and one sample of delay": ("exact signals", "continuous, same gains"),
    "16-bit encoder (for comparison)": ("16-bit encoder, exact speed", "exact signals"),
    "24-bit encoder": ("24-bit encoder, exact speed", "exact signals"),
    "observer speed": ("exact angles, observer speed", "exact signals"),
    "difference speed": ("exact angles, difference speed", "exact signals"),
    "1200 V limit (24-bit, observer)": ("24-bit, observer, 1200 V limit", "24-bit, observer"),
}
for axis in "ha":
    print(f"axis {axis}: Ae with / without")
    ratio = {}
    for name, (with_it, without) in factors.items():
        ratio[name] = getattr(ae[with_it], axis).Ae / getattr(ae[without], axis).Ae
        print(f"  {name:34s} x {ratio[name]:.4f}")
    at_24 = {k: v for k, v in ratio.items()
             if k not in ("sampling and one sample of delay", "16-bit encoder (for comparison)")}
    worst = max(at_24, key=lambda k: abs(np.log(at_24[k])))
    print(f"  -> among the sensor and actuator imperfections at 24 bits, {worst} moves "
          f"Ae ({axis}) most (x {at_24[worst]:.4f})")

# %% [markdown]
# How to read it. The encoder's rounding error is at most half a step; what
# the loop makes of it grows with the gains (a step in the measured angle is
# a step in ``z1`` that ``k1`` and ``k2 + k2s`` turn into voltage). From 16
# to 24 bits the step shrinks by ``2^8``, so the encoder's factor should fall
# towards 1: compare the 16-bit and 24-bit factors. What remains are the
# imperfections that do not depend on the resolution: the speed estimator
# (the observer assumes constant speed and lags an accelerating axis; the
# backward difference is half a sample late) and, on top of it, the limit,
# which only acts where the commanded voltage exceeds it (the share of
# limited samples says how often). A factor below 1 is possible: an
# imperfection that slows or clips the loop's reaction to the road can also
# lower its average error; the printed factors decide. The factor of the
# sampling and delay, beside them, shows what part of the error the digital
# loop has before any sensor is imperfect.

# %% [markdown]
# Exercise 2
# ----------
# With ``voltage_limit=(600.0, 600.0)`` the azimuth cannot follow the
# paper's command. How large is the voltage the ideal continuous loop needs
# (``tc.simulate(tc.closed_loop(...)).outputs["ua"]``)?
#
# The ideal continuous ARSTC on the positioning command, with the paper's
# gains, without and with the road, and with the design gains of the
# sampled study on the road. At ``t = 0`` the loop starts on the reference at
# rest, so the law's voltage is exactly the feed-forward
# ``M22 x1d''(0) / K22``; we compute that beside the simulation.

# %%
ideal = {
    "paper gains, no road": tc.closed_loop("ARSTC", "positioning"),
    "paper gains, road": tc.closed_loop("ARSTC", "positioning", road),
    "design gains, road": tc.closed_loop("ARSTC", "positioning", road, gains=gains),
}
ideal_resp = {}
for label, loop in ideal.items():
    resp = tc.simulate(loop, T=T)
    ideal_resp[label] = resp
    ua = resp.outputs["ua"]
    k = int(np.argmax(np.abs(ua)))
    print(f"{label:22s} max |ua| {np.abs(ua).max():7.1f} V at t = {resp.time[k]:.3f} s; "
          f"|ua| > 600 V for {1e3 * np.sum(np.abs(ua) > 600.0) * (resp.time[1] - resp.time[0]):.0f} ms, "
          f"> 1200 V for {1e3 * np.sum(np.abs(ua) > 1200.0) * (resp.time[1] - resp.time[0]):.0f} ms "
          "(on the 1 ms grid)")

M, K, _, _ = matrices([0.0, 0.0], [0.0, 0.0])
_, _, ad0 = tc.signals.PositioningReference()(0.0)
print(f"feed-forward at t = 0: M22 {M[1, 1]:.6g} kg m^2 x x1d''(0) {ad0[1]:g} rad/s^2 / "
      f"K22 {K[1, 1]:.4g} N m/V = {M[1, 1] * ad0[1] / K[1, 1]:.1f} V")

# the sampled loop with exact signals, with and without the 600 V limit
limited = {}
for label, digital in (("no limit", base), ("600 V limit", replace(base, voltage_limit=(600.0, 600.0)))):
    limited[label] = tc.simulate_sampled(tc.sampled_loop("ARSTC", "positioning", road,
                                                         digital=digital, gains=gains),
                                         T=T_sampled)
    m = tc.tracking_metrics(limited[label])
    print(f"sampled, exact signals, {label:11s}: Ae a {m.a.Ae:.3g} mrad, Me a {m.a.Me:.3g} mrad, "
          f"azimuth limited on {100 * limited[label].sampled.outputs['sat_a'].mean():.1f} % "
          "of samples")
ratio = (tc.tracking_metrics(limited["600 V limit"]).a.Ae
         / tc.tracking_metrics(limited["no limit"]).a.Ae)
print(f"the 600 V limit multiplies the azimuth Ae by {ratio:.3g}")
tail = (0.75 * T_sampled, T_sampled)
late = tc.tracking_metrics(limited["600 V limit"], window=tail).a.Me
free = tc.tracking_metrics(limited["no limit"]).a.Me
print(f"600 V limit, last quarter of the run: Me a {late:.3g} mrad against {free:.3g} mrad over "
      f"the whole unlimited run -> {'recovered' if late <= free else 'not recovered'} "
      "within the run")

# %% [markdown]
# How to read it. The azimuth carries the heavy turret: ``M22`` (kg m^2)
# times the command's largest acceleration, which the positioning command
# ``A (1 - exp(-t^2))`` has at ``t = 0``, over the torque constant ``K22``.
# The simulated peak should sit at the start and match that feed-forward if
# the road adds little there; the road adds its own torque to the peak. The
# printed durations say for how long the ideal loop would need more than
# 600 V (or 1200 V): that part of the command cannot be delivered by such
# an amplifier, whatever the controller does. The voltage is set by the
# command, not the feedback: the paper's and the design gains give nearly
# the same peak if the loop tracks well (compare the lines). With a 600 V
# limit the sampled loop is short of torque at the start and falls behind;
# the printed factor, the share of limited samples and the last line show
# whether it recovers within the run. While the voltage is clipped the loop
# is no longer the linear one its gains were designed for, so nothing
# guarantees a return; a real drive would shape the command to the voltage
# it has (a slower start) rather than ask for more than the amplifier gives.

# %%
fig, (ax_u, ax_e) = plt.subplots(2, 1, figsize=(8, 6), layout="constrained")
for label, resp in ideal_resp.items():
    ax_u.plot(resp.time, resp.outputs["ua"], lw=0.8, label=label)
for v in (600.0, 1200.0):
    ax_u.axhline(v, color="k", ls=":", lw=0.8)
ax_u.set(xlabel="time (s)", ylabel="ua (V)", title="voltage the ideal continuous loop needs",
         xlim=(0, min(T, 1.0)))
ax_u.legend(fontsize=7)
for label, resp in limited.items():
    ax_e.plot(resp.time, 1e3 * resp.outputs["z1a"], lw=0.8, label=f"sampled, {label}")
ax_e.set(xlabel="time (s)", ylabel="azimuth error (mrad)")
ax_e.legend(fontsize=7)

# %% [markdown]
# Exercise 3
# ----------
# Find the critical rate with two samples of delay. How does it scale?
#
# The example's bisection (exact sampled signals, paper gains) for 0, 1, 2
# and 3 samples of delay. A loop of crossover ``wc`` and phase margin ``pm``
# tolerates a pure delay up to its delay margin ``pm / wc``; the zero-order
# hold acts like half a sample of delay, so with ``d`` samples the total is
# about ``(d + 1/2) Ts``, and the loop should lose stability near
# ``f = (d + 1/2) / delay margin``, with the smaller delay margin of the two
# axes of the exact-cancellation loop (printed first).

# %%
margins = analytic_loop(tc.ControllerGains())
tau = min(margins[a]["delay_margin"] for a in "ha")
print("delay margins of the exact-cancellation loop: "
      + ", ".join(f"{a} {1e6 * margins[a]['delay_margin']:.1f} us" for a in "ha"))
rates = {}
for delay in (0, 1, 2, 3):
    rates[delay] = critical_sample_rate("ARSTC", delay, rtol=1e-2)
    predicted = (delay + 0.5) / tau
    print(f"delay {delay}: stable from {rates[delay] / 1e3:6.2f} kHz; (d + 1/2) / delay margin "
          f"= {predicted / 1e3:6.2f} kHz (ratio {rates[delay] / predicted:.3f}, "
          f"{'within' if abs(rates[delay] / predicted - 1) <= 0.10 else 'not within'} 10 %)")
steps = [rates[d + 1] - rates[d] for d in (0, 1, 2)]
print("each extra sample of delay adds " + ", ".join(f"{s / 1e3:.2f}" for s in steps)
      + f" kHz; 1 / delay margin = {1 / tau / 1e3:.2f} kHz")
print(f"rate(2) / rate(1) = {rates[2] / rates[1]:.3f}; (2 + 1/2) / (1 + 1/2) = {2.5 / 1.5:.3f}")

# %% [markdown]
# How to read it. If the ratios are near 1, the critical rate grows linearly
# with the delay, as ``(d + 1/2)`` times the inverse delay margin: each
# added sample of delay costs one more "delay margin's worth" of rate, and
# two samples need about ``2.5 / 1.5`` times the rate of one. The estimate
# treats the hold as a pure half-sample delay and the loop as continuous,
# which is good when ``wc Ts`` is small, i.e. at the high rates a long delay
# forces; at ``d = 0`` the critical rate is lowest and the approximation
# coarsest, so that is where a ratio far from 1 is expected. Lower gains
# lower ``wc`` in proportion and the critical rate with it, which is what the
# design rule of the example uses.

# %%
plt.show()
