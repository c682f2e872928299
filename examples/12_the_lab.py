"""
The lab: the lessons of the sliders, then the lab itself
========================================================

``tceas-ctrl lab`` opens an interactive page: move a gain, the friction, the
disturbance or the sample rate and the loop is run again. This notebook first
computes, with the lab's own model (:mod:`tceas_ctrl.lab`), the three things a
lecture shows with it, and then opens the lab inline (in Jupyter, with the
``[lab]`` extra):

1. why ARSTC and ARSC tie at the paper's adaptation gain ``Gamma``;
2. where friction compensation starts to matter;
3. what sampling and a voltage limit do.

Every sentence the lab prints under its plots is computed from the runs
(:func:`tceas_ctrl.lab.headline`); the same sentences appear below.
"""

# %%
import os
import sys

import matplotlib.pyplot as plt

from tceas_ctrl.lab import LabSettings, headline, linear_view, run_setting
from tceas_ctrl.plotting import show_figures

T = 1.0 if os.environ.get("TCEAS_CTRL_FAST") else 6.0

# %% [markdown]
# ## 1. ARSTC and ARSC tie at the paper's Gamma
#
# ARSC is ARSTC without the friction estimate. With the paper's ``Gamma`` and
# an initial estimate of zero (the paper does not give one), the estimates move
# by about 1e-8 in a run: too little to change the voltage, so the two
# controllers give the same errors. A Gamma ten thousand times larger moves them
# ten thousand times more, and still they tie: the tracking errors that drive the
# adaptive law are too small.

# %%
paper = LabSettings(T=T, compare="ARSC")
for gamma in (1.0, 1e4):
    s = paper.replace(gamma_scale=gamma)
    print(f"Gamma x {gamma:g}:", headline(run_setting(s), run_setting(s, "ARSC")))

# %% [markdown]
# ## 2. Where friction compensation starts to matter
#
# Start the estimate at the paper's friction instead (``estimate_share = 1``):
# ARSTC now cancels the friction and leaves ARSC far behind. Then let the true
# friction differ from what the controller believes (``friction_scale``): the
# advantage shrinks as the model error grows.

# %%
fig, axes = plt.subplots(1, 2, figsize=(10, 3.6), layout="constrained")
shares = (0.0, 0.5, 1.0)
for share in shares:
    s = paper.replace(estimate_share=share)
    run = run_setting(s)
    axes[0].plot(run.time, run.signals["z1h"], label=f"theta_hat(0) = {share:g} x paper")
    print(f"estimate {share:g}:", headline(run, run_setting(s, "ARSC")))
arsc = run_setting(paper, "ARSC")
axes[0].plot(arsc.time, arsc.signals["z1h"], "k--", label="ARSC")
axes[0].set(title="Elevation error, ARSTC", xlabel="t (s)", ylabel="z1h (mrad)")
axes[0].legend(fontsize=8)

scales = (0.5, 0.8, 1.0, 1.25, 2.0)
me = [run_setting(paper.replace(estimate_share=1.0, friction_scale=k)).metrics["h"]["Me"]
      for k in scales]
me_arsc = [run_setting(paper.replace(friction_scale=k), "ARSC").metrics["h"]["Me"]
           for k in scales]
axes[1].semilogy(scales, me, "o-", label="ARSTC, estimate at the paper's friction")
axes[1].semilogy(scales, me_arsc, "s--", label="ARSC")
axes[1].set(title="Elevation Me against the true friction", xlabel="true friction / paper's",
            ylabel="Me (mrad)")
axes[1].legend(fontsize=8)

# %% [markdown]
# ## 3. Sampling and a voltage limit
#
# The digital controller is stable only above a critical sample rate, which the
# linear panel computes; below it the run diverges. A voltage limit below the
# azimuth's peak demand (about 830 V on the servo command) holds the voltage at
# the limit and the error grows.

# %%
digital = LabSettings(T=T, implementation="digital")
for changes in ({"rate": 5000.0}, {"rate": 10000.0}, {"rate": 10000.0, "voltage_limit": 600.0}):
    s = digital.replace(**changes)
    print(changes, "->", headline(run_setting(s), linear=linear_view(s)))

# %% [markdown]
# ## The lab itself
#
# In Jupyter (with ``pip install "tceas-ctrl[lab]"``) the next cell shows the
# lab inline; from a terminal, ``tceas-ctrl lab`` opens it in the browser.

# %%
try:
    import panel  # noqa: F401
except ImportError:
    print('the lab needs Panel: pip install "tceas-ctrl[lab]"')
else:
    import tceas_ctrl.lab

    lab = tceas_ctrl.lab.app(LabSettings(T=T, compare="ARSC"))
    if "ipykernel" in sys.modules:          # shown inline in a notebook only
        from IPython.display import display
        display(lab)

show_figures()

# %% [markdown]
# ## Exercises
#
# 1. In the lab, raise Gamma until ARSTC and ARSC no longer coincide. Which
#    estimate moves first, and why that one?
# 2. With the estimate at the paper's friction, find the true friction scale at
#    which ARSTC's advantage over ARSC falls below a factor of ten.
# 3. Find the lowest sample rate at which the digital ARSTC runs with one sample
#    of delay. Compare it with the critical rate the linear panel prints.
