"""
Solutions: 10 robustness campaign
=================================

Worked solutions of the two exercises at the end of example 10 (the
robustness campaign: paired draws of plant, model, friction and road).
"""

# %%
import math
import os
import tempfile

import matplotlib.pyplot as plt
import numpy as np
from scipy.stats import rankdata

import tceas_ctrl as tc
from tceas_ctrl.campaign import CampaignSpec, run_campaign, summarize
from tceas_ctrl.campaign.summary import TIE
from tceas_ctrl.digital import crossover_hz, design_gain_scale

fast = bool(os.environ.get("TCEAS_CTRL_FAST"))

# the example's spec: a few draws of a short servo run
base = {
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
}
out = tempfile.mkdtemp(prefix="campaign_solutions_")
print(f"{base['draws']} draws of T = {base['T']:g} s; campaign directories under {out}")

# %% [markdown]
# Exercise 1
# ----------
# Add ``"implementation": "digital"`` and ``"digital": {"rate": 10000,
# "encoder_bits": 18}`` with ``"gain_scale": "design"``: does the ranking
# change?
#
# We run the example's campaign (continuous) and the same draws with the
# digital implementation (the same seed gives the same draws: a paired
# comparison across implementations too). ``"design"`` scales the gains by
# the largest factor that keeps 45 deg of phase margin in discrete time at
# this rate, delay (0) and speed estimator (exact, the default).
#
# "Ranking" is read from the paired summary, pair by pair, as
# ``summary.md`` reads it: a tie if the mean difference is below the 1 %
# numerical uncertainty, ARSTC better (worse) if the bootstrap interval of
# ARSTC - other lies below (above) 0, else no difference shown.

# %%
digital = {"rate": 10000, "encoder_bits": 18}
specs = {
    "continuous": CampaignSpec.from_dict(base),
    "digital, 18-bit": CampaignSpec.from_dict({**base, "implementation": "digital",
                                               "digital": digital, "gain_scale": "design"}),
}
scale = design_gain_scale(tc.DigitalParams(**digital))
print(f"design gain scale at 10 kHz, no delay, exact speed: {scale:.3f}")

results, numbers = {}, {}
for i, (label, spec) in enumerate(specs.items()):
    results[label] = run_campaign(spec, os.path.join(out, f"campaign_{i}"), progress=False)
    numbers[label] = summarize(spec, results[label]["rows"])
    failed = sum(r["status"] != "ok" for r in results[label]["rows"].values())
    print(f"{label}: {results[label]['ran']} runs in {results[label]['wall']:.1f} s, "
          f"{failed} failed")


def verdict(p):
    """The reading of one paired row, as summary.md gives it."""
    if p["relative"] < TIE:
        return "tie"
    if p["ci_high"] < 0:
        return "ARSTC better"
    if p["ci_low"] > 0:
        return "ARSTC worse"
    return "no difference shown"


verdicts = {}
for label, n in numbers.items():
    medians = {(r["controller"], r["metric"]): r["median"] for r in n["distribution"]}
    print(f"\n{label}")
    for metric in ("Ae_h", "Ae_a"):
        order = sorted(specs[label].controllers, key=lambda c: medians[c, metric])
        print(f"  median {metric} (mrad): "
              + ", ".join(f"{c} {medians[c, metric]:.3g}" for c in order))
    for p in n["paired"]:
        if p["metric"] in ("Ae_h", "Ae_a"):
            verdicts[label, p["pair"], p["metric"]] = verdict(p)
            print(f"  {p['pair']:14s} {p['metric']}: {verdict(p):20s} better on "
                  f"{100 * p['p_arstc_better']:.0f} %, worse on {100 * p['p_arstc_worse']:.0f} % "
                  f"of draws, mean {p['mean']:.3g} mrad [{p['ci_low']:.3g}, {p['ci_high']:.3g}]")

print()
changed = False
for (label, pair, metric), v in verdicts.items():
    if label == "continuous":
        w = verdicts["digital, 18-bit", pair, metric]
        changed |= v != w
        print(f"{pair:14s} {metric}: continuous '{v}', digital '{w}' -> "
              f"{'changed' if v != w else 'unchanged'}")
print(f"the ranking {'changes' if changed else 'does not change'} with the digital implementation")

# %% [markdown]
# Why it can change. ARSTC and ARSC differ by the friction feed-forward and
# its adaptation, which start from zero friction and, with the paper's
# ``Gamma``, hardly move in a short run (example 08); the same gains reject
# the friction to a small fraction of the road's error, so the two are
# expected to tie, as the verdicts above check. ARC lacks ``k2s``: in the
# continuous loop it rejects less of the road's torque, hence "ARSTC better"
# where the interval says so. The digital loop adds an error source that a
# larger gain can make worse: an 18-bit encoder rounds the angle to steps of
# ``2 pi / 2^18`` rad, and the controller acts on that rounding as if it were
# tracking error. A loop of wider bandwidth passes more of this measurement
# error into the true angle, and ARC, without ``k2s``, has the lower
# crossover (printed below). The check that follows runs the same digital
# campaign with exact angles: if the order of ARSTC and ARC flips back there,
# the encoder is what changed it.

# %%
step = 2 * np.pi / 2 ** digital["encoder_bits"]
gains = tc.ControllerGains().scaled(scale)
print(f"encoder step {1e3 * step:.3g} mrad; crossover at the design gains: "
      f"ARSTC {crossover_hz(gains, 'ARSTC'):.0f} Hz, ARC {crossover_hz(gains, 'ARC'):.0f} Hz")
exact_spec = CampaignSpec.from_dict({**base, "implementation": "digital",
                                     "digital": {"rate": 10000}, "gain_scale": "design"})
exact = run_campaign(exact_spec, os.path.join(out, "campaign_exact_angles"), progress=False)
exact_numbers = summarize(exact_spec, exact["rows"])
for p in exact_numbers["paired"]:
    if p["metric"] in ("Ae_h", "Ae_a"):
        print(f"digital, exact angles: {p['pair']:14s} {p['metric']}: {verdict(p)} "
              f"(mean {p['mean']:.3g} mrad [{p['ci_low']:.3g}, {p['ci_high']:.3g}])")
for label, n in (*numbers.items(), ("digital, exact angles", exact_numbers)):
    arstc = next(r for r in n["distribution"] if r["controller"] == "ARSTC"
                 and r["metric"] == "Ae_h")
    print(f"{label:22s} ARSTC median Ae_h {arstc['median']:.3g} mrad "
          f"({arstc['median'] / (1e3 * step):.3g} encoder steps)")

# %%
fig, ax = plt.subplots(figsize=(7, 3.8), layout="constrained")
for (label, res), style in zip(results.items(), ("-", "--")):
    for c, color in zip(specs[label].controllers, ("C0", "C1", "C2")):
        v = np.sort([r["Ae_h"] for (d, cc), r in res["rows"].items()
                     if cc == c and r["status"] == "ok"])
        ax.step(v, np.arange(1, v.size + 1) / v.size, style, color=color, where="post",
                label=f"{c}, {label}")
ax.set(xscale="log", xlabel="Ae, vertical axis (mrad)", ylabel="share of draws",
       title="the same draws, continuous and digital")
ax.legend(fontsize=7)

# %% [markdown]
# Exercise 2
# ----------
# Which quantity does ARSTC's error depend on most?
# (``numbers["sensitivity"]``)
#
# ``numbers["sensitivity"]`` holds Spearman's rank correlation of ARSTC's
# ``Ae`` with each drawn quantity (road class as its ISO index). We print it
# for the example's continuous campaign and the digital one, and name the
# quantity with the largest ``|rho|`` per axis. With few draws a large
# ``|rho|`` arises by chance, so each ``rho`` gets a permutation p-value:
# the share of 2000 random reorderings of the draws that give an ``|rho|``
# at least as large. With ``n`` draws there are only ``n!`` orderings, two
# of which give ``|rho| = 1``: with few draws (the short test run) even a
# perfect correlation is not rare enough to single out a quantity (the code
# prints that chance); more draws can.

# %%
rng = np.random.default_rng(0)
n_draws = base["draws"]
print(f"{n_draws} draws: |rho| = 1 arises by chance with probability "
      f"2 / {n_draws}! = {2 / math.factorial(n_draws):.3g}")
for label, n in numbers.items():
    rows = {d: r for (d, c), r in results[label]["rows"].items()
            if c == "ARSTC" and r["status"] == "ok"}
    draws = sorted(rows)
    print(f"\n{label} ({len(draws)} draws): Spearman rho of ARSTC's Ae, permutation p")
    for metric in ("Ae_h", "Ae_a"):
        y = rankdata([rows[d][metric] for d in draws])
        found = []
        for s in n["sensitivity"]:
            q, rho = s["quantity"], s[f"rho_{metric}"]
            x = rankdata([("ABCDEFGH".index(rows[d][q]) if q == "road.class" else rows[d][q])
                          for d in draws])
            perms = [abs(np.corrcoef(x, rng.permutation(y))[0, 1]) for _ in range(2000)]
            p = float(np.mean(np.asarray(perms) >= abs(rho) - 1e-12)) if np.isfinite(rho) \
                else float("nan")
            print(f"  {metric} {q:16s} rho {rho:+.2f}  p {p:.3f}")
            if np.isfinite(rho):
                found.append((q, rho, p))
        top = max(abs(rho) for q, rho, p in found)
        for q, rho, p in found:
            if abs(rho) >= top - 1e-9:          # several quantities may share the top |rho|
                print(f"  -> {metric}: largest |rho| for {q} (rho {rho:+.2f}, p {p:.3f}): "
                      + ("unlikely to be chance at the 5 % level" if p < 0.05 else
                         "not distinguishable from chance with these draws"))
    ae = np.array([rows[d]["Ae_h"] for d in draws])
    print(f"  spread of ARSTC's Ae_h over the draws: (max - min) / median = "
          f"{np.ptp(ae) / np.median(ae):.3g}")
ratios = [tc.signals.road.ISO8608_CLASSES[b] / tc.signals.road.ISO8608_CLASSES[a]
          for a, b in ("DE", "EF")]
tests = 2 * len(specs["continuous"].quantities)
print(f"{tests} tests: chance of at least one p < 0.05 with no effect: "
      f"{1 - 0.95 ** tests:.2f}")
print("ISO 8608: Gd(n0) of E / D and F / E: " + ", ".join(f"{r:g}" for r in ratios)
      + f" (amplitude x {np.sqrt(ratios[0]):g} per class)")

# %% [markdown]
# How to read it. In the continuous loop the controller cancels the model
# and the friction and its stiff gains reject what is left, so the drawn
# errors of masses and Coulomb amplitudes are expected to move ``Ae`` less
# than the road: the road's torques are what the loop cannot cancel, and
# each ISO class step multiplies the road's spectral density by the printed
# factor. If the road class comes out on top with a small p, that is the
# reason. A second quantity with a p below 0.05 is weaker evidence than it
# looks: six quantities on two axes are twelve tests, and the line
# "12 tests: ..." gives the chance that at least one of twelve independent
# tests falls below 0.05 with no effect at all. In the digital loop the
# encoder rounding adds an error that no drawn quantity moves: if the
# printed spread of the digital ``Ae`` over the draws is much smaller than
# the continuous one, that floor dominates, its correlations say little, and
# a top quantity without a small p-value is no finding. ``rho`` measures a
# monotone dependence over the drawn ranges only: a quantity drawn over a
# narrow range can matter physically and still rank low.

# %%
plt.show()
