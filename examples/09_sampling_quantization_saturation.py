"""
The controller on hardware: sampling, quantization and saturation
=================================================================

The paper's controllers run in continuous time with exact angles and
speeds and unlimited voltage. A real drive samples, reads encoders of a
finite resolution, estimates speed from those readings, needs time to
compute, and has a voltage limit. This example builds the sampled-data loop
(:func:`tceas_ctrl.sampled_loop`: a digital diagram at ``Ts``, the continuous
plant, a zero-order hold between), finds the lowest sample rate at which it
is stable, and shows what each imperfection does to the tracking error and
to the voltage the controller commands.
"""

# %%
import os
from dataclasses import replace

import matplotlib.pyplot as plt
import numpy as np

import tceas_ctrl as tc
from tceas_ctrl.blocks import road_disturbance
from tceas_ctrl.digital import REALISTIC, design_gain_scale
from tceas_ctrl.linear import critical_sample_rate, sampled_margins, sampled_point
from tceas_ctrl.outcomes import classify_samples
from tceas_ctrl.plotting import show_figures

fast = bool(os.environ.get("TCEAS_CTRL_FAST"))
T = 0.3 if fast else 2.0

# %% [markdown]
# The digital diagram
# -------------------
# The sampled-data loop keeps two python-control diagrams: the digital one
# (discrete time, ``dt = Ts``) and the continuous plant. The compiled digital
# diagram shows the order of one sample: encoder, speed estimator,
# controller, adaptation, delay, voltage limit.

# %%
loop = tc.sampled_loop("ARSTC", "positioning", digital=REALISTIC,
                       gains=tc.ControllerGains().scaled(design_gain_scale(REALISTIC)))
print(loop)
print(tc.compile_loop(loop.digital).order)

# %% [markdown]
# How fast must it sample?
# ------------------------
# At the paper's gains, with exact sampled signals: the critical rate from the
# poles of the linearized loop in discrete time, without and with one sample
# of computation delay.

# %%
for delay in (0, 1):
    rate = critical_sample_rate("ARSTC", delay, rtol=1e-2)
    print(f"delay {delay}: stable from {rate / 1e3:.2f} kHz")

# %% [markdown]
# Lower gains let a slower loop keep its margins. The design rule of the
# study keeps 45 deg of phase margin on both axes in discrete time:

# %%
scale = design_gain_scale(REALISTIC)
point = sampled_point("ARSTC", REALISTIC, gains=tc.ControllerGains().scaled(scale))
for at in ("uh", "ua"):
    m = sampled_margins(point, at)
    print(f"{at}: gain scale {scale:.3f}, phase margin {m.phase_margin:.1f} deg at "
          f"{m.gain_crossover / (2 * np.pi):.0f} Hz")

# %% [markdown]
# One imperfection at a time
# --------------------------
# Positioning command on the road; the exact digital loop first, then encoder
# rounding, a backward-difference speed, and a voltage limit.

# %%
gains = tc.ControllerGains().scaled(scale)
base = tc.DigitalParams(rate=REALISTIC.rate, delay_samples=1)
cases = {
    "exact signals": base,
    "16-bit encoder, observer speed": replace(base, encoder_bits=16,
                                              speed_estimator="observer"),
    "16-bit encoder, difference speed": replace(base, encoder_bits=16,
                                                speed_estimator="difference"),
    "16-bit, observer, 1200 V limit": replace(base, encoder_bits=16,
                                              speed_estimator="observer",
                                              voltage_limit=(1200.0, 1200.0)),
}
road = road_disturbance()
responses = {}
for label, digital in cases.items():
    resp = tc.simulate_sampled(tc.sampled_loop("ARSTC", "positioning", road, digital=digital,
                                               gains=gains), T=T)
    responses[label] = resp
    m = tc.tracking_metrics(resp)
    u = np.abs(resp.sampled.outputs["ua_cmd"]).max()
    # what happened: ok, saturated, limit-cycle (tceas_ctrl.outcomes), from the samples
    outcome = classify_samples({name: resp.sampled.outputs[name]
                                for name in ("sat_h", "sat_a", "uh", "ua", "uh_cmd", "ua_cmd")})
    print(f"{label:34s} Ae h {m.h.Ae:.2e} a {m.a.Ae:.2e} mrad, max |ua_cmd| {u:.3g} V, "
          f"{outcome.status} {outcome.reason}")

# %%
fig, (ax_e, ax_u) = plt.subplots(2, 1, sharex=True, figsize=(8, 6))
for label, resp in responses.items():
    ax_e.plot(resp.time, 1e3 * resp.outputs["z1a"], lw=0.8, label=label)
    ax_u.plot(resp.sampled.time, resp.sampled.outputs["ua"], lw=0.5, label=label)
ax_e.set(ylabel="azimuth error (mrad)")
ax_u.set(xlabel="time (s)", ylabel="applied azimuth voltage (V)")
ax_e.legend(fontsize=7)
fig.tight_layout()

# %% [markdown]
# Read the status at the end of each line: a run whose commanded voltage is
# many times its limit and whose applied voltage bangs between the limits is
# a ``limit-cycle``, however small its error looks; its error is that of a
# loop held by the limit, not of a working drive. Without a limit there is
# nothing to be at, so those runs are ``ok`` whatever they command: compare
# their ``max |ua_cmd|`` with the bus voltage of a drive (hundreds of volts)
# before you believe their errors.
#
# The whole study (every bit count, estimator, rate, gain scale and voltage
# limit, and the paper's claims under the base configuration, with every
# run's status) is one command: ``tceas-ctrl digital --out results/digital``.
#
# Exercises
# ---------
# 1. Raise the encoder to 24 bits: which imperfection dominates then?
# 2. With ``voltage_limit=(600.0, 600.0)`` the azimuth cannot follow the
#    paper's command. How large is the voltage the ideal continuous loop
#    needs (``tc.simulate(tc.closed_loop(...)).outputs["ua"]``)?
# 3. Find the critical rate with two samples of delay. How does it scale?

# %%
show_figures()      # on a display; PNG files without one
