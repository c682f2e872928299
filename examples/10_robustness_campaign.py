"""
Robustness campaign: does ARSTC's advantage survive model error and roads?
==========================================================================

The paper compares the controllers on one road with an exactly known plant.
A campaign draws the true plant, the controller's model, the true friction
and the road at random, runs every controller on every draw (a paired
comparison), and summarizes how often, and by how much, ARSTC beats ARSC and
ARC. The same thing runs from the command line
(``tceas-ctrl campaign SPEC --out DIR``), locally or on a Dask cluster
(``--scheduler ADDRESS``), and resumes when interrupted.
"""

# %%
import os
import tempfile

import matplotlib.pyplot as plt
import numpy as np

from tceas_ctrl.campaign import CampaignSpec, run_campaign, summarize
from tceas_ctrl.plotting import show_figures

fast = bool(os.environ.get("TCEAS_CTRL_FAST"))

# %% [markdown]
# The spec
# --------
# Anything left out takes the documented default (``DEFAULT_SPEC``): here a
# few draws of a short servo run, with 10 % error on the elevating mass, 5 %
# model error on the azimuth mass, 30 % on the true Coulomb friction, and
# roads of class D to F.

# %%
spec = CampaignSpec.from_dict({
    "draws": 4 if fast else 12,
    "seed": 1,
    "reference": "servo",
    "T": 0.5 if fast else 4.0,
    "uncertain": {
        "plant.mh": {"dist": "uniform", "low": -0.1, "high": 0.1},
        "model.ma": {"dist": "normal", "std": 0.05},
        "friction.h.fc1": {"dist": "uniform", "low": -0.3, "high": 0.3},
        "friction.a.fc1": {"dist": "uniform", "low": -0.3, "high": 0.3},
        "road.class": {"dist": "choice", "values": ["D", "E", "F"]},
        "road.seed": {"dist": "integers", "low": 0, "high": 10000},
    },
})
print(spec.to_dict()["uncertain"])

# %% [markdown]
# Run it
# ------
# Every row of ``runs.csv`` is one draw and one controller; running again in
# the same directory would only run what is missing.

# %%
out = tempfile.mkdtemp(prefix="campaign_")
result = run_campaign(spec, out, progress=False)
print(f"{result['ran']} runs in {result['wall']:.1f} s; files: {result['files']}")

# %% [markdown]
# The summary
# -----------
# Paired differences ARSTC - other, per metric: a bootstrap interval of the
# mean, and the share of draws on which ARSTC is better or worse by more than
# the 1 % numerical uncertainty.

# %%
numbers = summarize(spec, result["rows"])
for p in numbers["paired"]:
    if p["metric"] in ("Ae_h", "Ae_a"):
        print(f"{p['pair']:14s} {p['metric']}: better on {100 * p['p_arstc_better']:.0f} %, "
              f"worse on {100 * p['p_arstc_worse']:.0f} %, mean {p['mean']:.3g} mrad "
              f"[{p['ci_low']:.3g}, {p['ci_high']:.3g}]")

# %%
fig, ax = plt.subplots(figsize=(6, 3.5))
for c in spec.controllers:
    v = np.sort([r["Ae_h"] for (d, cc), r in result["rows"].items()
                 if cc == c and r["status"] == "ok"])
    ax.step(v, np.arange(1, v.size + 1) / v.size, where="post", label=c)
ax.set(xscale="log", xlabel="Ae, vertical axis (mrad)", ylabel="share of draws")
ax.legend()
fig.tight_layout()

# %% [markdown]
# Exercises
# ---------
# 1. Add ``"implementation": "digital"`` and ``"digital": {"rate": 10000,
#    "encoder_bits": 18}`` with ``"gain_scale": "design"``: does the ranking change?
# 2. Which quantity does ARSTC's error depend on most? (``numbers["sensitivity"]``)

# %%
show_figures()      # on a display; PNG files without one
