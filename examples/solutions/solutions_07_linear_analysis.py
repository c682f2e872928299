"""
Solutions: 07 linear analysis
=============================

Worked solutions of the three exercises at the end of example 07 (the ARSTC
loop linearized at frozen operating points: margins, Bode, margin map).
"""

# %%
import math

import matplotlib.pyplot as plt

import tceas_ctrl as tc
from tceas_ctrl.linear import (analytic_loop, frozen_point, loop_margins, loop_transfer,
                               zoh_sample_rate)
from tceas_ctrl.linear.plots import bode_figure

# %% [markdown]
# This example simulates nothing: every number comes from linearizations at
# frozen points, which take a fraction of a second each, so there is no
# horizon ``T`` and nothing to shorten under ``TCEAS_CTRL_FAST``.
#
# The point of example 07: ARSTC at ``qh = 0.1, qa = 0.6`` rad, both axes at
# 0.1 rad/s, broken at each plant input.

# %%
point = frozen_point("ARSTC", qh=0.1, qa=0.6, wh=0.1, wa=0.1)
margins = {at: loop_margins(loop_transfer(point, at)) for at in ("uh", "ua")}
for at, m in margins.items():
    print(f"{at}: crossover {m.gain_crossover:.1f} rad/s, PM {m.phase_margin:.3f} deg, "
          f"delay margin {1e6 * m.delay_margin:.1f} us, ZOH rate for 45 deg "
          f"{zoh_sample_rate(m, 45) / 1e3:.2f} kHz")

# %% [markdown]
# Exercise 1
# ----------
# Scale every gain, ``gains=tc.ControllerGains().scaled(0.1)``: how do the
# crossover, the delay margin and the sample rate that ``zoh_sample_rate`` asks
# for scale?

# %%
S = 0.1
gains = tc.ControllerGains().scaled(S)
scaled_point = frozen_point("ARSTC", qh=0.1, qa=0.6, wh=0.1, wa=0.1, gains=gains)
scaled = {at: loop_margins(loop_transfer(scaled_point, at)) for at in ("uh", "ua")}
analytic_scaled = analytic_loop(gains)
for at, axis in (("uh", "h"), ("ua", "a")):
    m, ms = margins[at], scaled[at]
    factors = {"crossover": ms.gain_crossover / m.gain_crossover,
               "delay margin": ms.delay_margin / m.delay_margin,
               "ZOH rate (45 deg)": zoh_sample_rate(ms, 45) / zoh_sample_rate(m, 45)}
    expected = {"crossover": S, "delay margin": 1 / S, "ZOH rate (45 deg)": S}
    print(f"{at}: scaled PM {ms.phase_margin:.3f} deg (unscaled {m.phase_margin:.3f}); "
          f"analytic scaled crossover {analytic_scaled[axis]['crossover']:.2f} rad/s, "
          f"linearized {ms.gain_crossover:.2f}")
    for name, f in factors.items():
        ok = abs(f / expected[name] - 1) < 0.01
        print(f"  {name:18s} x {f:.5f} (S = {S:g} gives {expected[name]:g}): "
              f"{'within' if ok else 'not within'} 1 %")

bode_figure({"L at uh, paper's gains": loop_transfer(point, "uh"),
             f"L at uh, gains x {S:g}": loop_transfer(scaled_point, "uh")},
            fig=plt.figure(figsize=(7, 6), layout="constrained"))

# %% [markdown]
# Why: with exact cancellation the loop at each input is
# ``L(s) = (k1 kz + (k1 + kz) s) / s^2``. Multiplying ``k1`` and ``kz`` by ``S``
# gives ``(S^2 k1 kz + S (k1 + kz) s) / s^2 = L(s / S)``: the same curve moved
# along the frequency axis by ``S``. So the crossover scales by ``S``, the
# phase margin (a phase, read at the moved crossover) stays, the delay margin
# ``PM / w_c`` scales by ``1 / S``, and ``zoh_sample_rate``, which is
# ``w_c / (2 (PM - 45 deg))``, scales by ``S``. The linearized loop also holds
# what the controller does not cancel (the friction's slope, as its estimates
# are zero); the "within 1 %" verdicts say whether that matters even at the
# lower gains, where the uncancelled part weighs more against ``k1 kz``. If
# they hold, ``scaled`` is the way to fit a slower sample rate: gains scaled
# by ``S`` let the controller be sampled ``1 / S`` times slower for the same
# margin (by the ZOH estimate), at the price of an error ``1 / S^2`` larger
# against slow disturbances, since it goes as ``D / (k1 kz)``.

# %% [markdown]
# Exercise 2
# ----------
# Ask ``zoh_sample_rate(m, 30)`` instead of 45 degrees: how much slower may the
# controller be sampled if you accept 15 degrees less phase margin?

# %%
for at, m in margins.items():
    f45, f30 = zoh_sample_rate(m, 45), zoh_sample_rate(m, 30)
    formula = (m.phase_margin - 30) / (m.phase_margin - 45)
    print(f"{at}: {f45 / 1e3:.2f} kHz for 45 deg, {f30 / 1e3:.2f} kHz for 30 deg: "
          f"{f45 / f30:.3f} times slower ({100 * (1 - f30 / f45):.1f} % lower rate); "
          f"(PM - 30) / (PM - 45) = {formula:.3f}")

# %% [markdown]
# Why: a zero-order hold delays the loop by about half a period, a phase lag
# of ``w_c Ts / 2`` at the crossover, so the longest period that keeps a
# margin ``PM_r`` is ``Ts = 2 (PM - PM_r) / w_c``. The rate is inversely
# proportional to the margin spent, ``PM - PM_r``; going from 45 to 30
# degrees lets it fall by the factor ``(PM - 30) / (PM - 45)``, the same on
# both axes when their phase margins are about equal (printed above). How
# much the 15 degrees buy depends on the spare phase the loop had: the closer
# its margin to 45 degrees, the larger the factor. The formula
# counts only the hold; a real digital controller also has its computation
# delay, which ``tceas_ctrl.linear.sampled_margins`` and
# ``critical_sample_rate`` take into account.

# %% [markdown]
# Exercise 3
# ----------
# Move the operating point up the cylinder's stroke, ``qh = 1.2`` and nearer
# its end: does the margin at ``uh`` change, and why does exact cancellation
# make it so?
#
# The cylinder has leverage for ``qh`` in ``(-alpha0, pi - alpha0)``; we print
# that range, and add a point at 90 % of the way to its upper end, closer to
# the end than 1.2 rad. At each point: the plant's ``M11``, ``K11`` (the
# cylinder's leverage, N m/V) and ``G1``, then the margins at ``uh``.

# %%
alpha0 = tc.PlantParams().alpha0
upper = math.pi - alpha0
print(f"cylinder range: qh in ({-alpha0:.4f}, {upper:.4f}) rad")
base = None
for qh in (0.1, 1.2, 0.9 * upper):
    M, K, C, G = tc.model.matrices([qh, 0.6], [0.1, 0.1])
    m = loop_margins(loop_transfer(frozen_point("ARSTC", qh=qh, qa=0.6, wh=0.1, wa=0.1), "uh"))
    base = base or m
    print(f"qh = {qh:.3f} rad: M11 {M[0, 0]:.5g} kg m^2, K11 {K[0, 0]:.5g} N m/V, "
          f"G1 {G[0]:.5g} N m")
    print(f"  at uh: crossover {m.gain_crossover:.2f} rad/s, PM {m.phase_margin:.4f} deg, "
          f"gain margin {m.gain_margin:g}, delay margin {1e6 * m.delay_margin:.2f} us; "
          f"PM change from qh = 0.1: {m.phase_margin - base.phase_margin:+.2g} deg, "
          f"crossover change {100 * (m.gain_crossover / base.gain_crossover - 1):+.2g} %")
print(f"analytic loop (h): crossover {analytic_loop()['h']['crossover']:.2f} rad/s, "
      f"PM {analytic_loop()['h']['phase_margin']:.4f} deg")

# %% [markdown]
# How to read it: compare how much the plant's ``M11``, ``K11`` and ``G1``
# change between the points with how much the margins at ``uh`` change
# (the printed changes from ``qh = 0.1``), and with the analytic loop. If the
# margins stay put while the plant moves, the reason is the law's form,
# ``u = K11^-1 (M11 alpha1' + C x2 + G + ...) + K11^-1 M11 (us1 + us2)``: the
# controller uses the same ``M11``, ``K11``, ``C`` and ``G`` as the plant (exact
# model knowledge), so in the loop broken at ``uh`` every factor of the plant
# meets its inverse in the controller, the perturbations of ``K11`` and ``G``
# with ``qh`` included, and what remains is the analytic
# ``(k1 kz + (k1 + kz) s) / s^2`` at every angle. Only what the controller does
# not model (the friction's slope, with its estimates at zero) leaves a trace.
# The cancellation holds only as long as the model is exact; a model error
# (``controller_model``) would make the margins depend on ``qh`` again.

# %%
plt.show()
