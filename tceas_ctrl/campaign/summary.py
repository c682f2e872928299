"""The campaign's summary: numbers (:func:`summarize`), then ``summary.csv``,
``summary.md`` and two figures rendered from them (:func:`write_summary`).

* each metric's distribution per controller (median, 90th percentile, max);
* the paired differences ARSTC - X on every draw, with a bootstrap 95 %
  confidence interval of the mean (2000 resamples, seeded), and the shares
  of draws on which ARSTC's error is smaller, or larger, by more than
  :data:`TIE` (1 %, the metrics' numerical uncertainty; closer is a tie);
* the worst draws of ARSTC (largest Ae), with their drawn values;
* the sensitivity of ARSTC's Ae to each uncertain quantity: Spearman's rank
  correlation over the draws (road class as its ISO index).
"""

import csv
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from scipy.stats import rankdata

from ..outcomes import OUTCOMES, SATURATED_SHARE, WITH_METRICS
from ..reporting import COINCIDE, format_number, markdown_table, relative_gap
from ..reproduction.analysis import TIE

__all__ = ["summarize", "write_summary", "campaign_figures", "TIE"]

_METRICS = ("Me_h", "Ae_h", "Se_h", "Me_a", "Ae_a", "Se_a")
_BOOTSTRAP = 2000


def _ok(rows, controller):
    """The runs of `controller` that finished (ok, saturated or in a limit cycle), by draw."""
    return {d: r for (d, c), r in rows.items()
            if c == controller and r["status"] in WITH_METRICS}


def _statuses(rows, controllers):
    """``{controller: {status: runs}}`` for the statuses that occur."""
    return {c: {s: n for s in OUTCOMES
                if (n := sum(1 for (_, cc), r in rows.items() if cc == c and r["status"] == s))}
            for c in controllers}


def _spearman(x, y):
    """Spearman's rank correlation (ties by average rank); NaN for a constant input."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if x.size < 3 or np.ptp(x) == 0 or np.ptp(y) == 0:
        return float("nan")
    return float(np.corrcoef(rankdata(x) - 1, rankdata(y) - 1)[0, 1])


def summarize(spec, rows):
    """The summary's numbers, as a dict of lists of plain rows."""
    controllers = spec.controllers
    dist = []
    for c in controllers:
        ok = _ok(rows, c)
        failed = sum(1 for (d, cc), r in rows.items()
                     if cc == c and r["status"] not in WITH_METRICS)
        for m in _METRICS:
            v = np.array([r[m] for r in ok.values()])
            dist.append({"controller": c, "metric": m, "runs": len(v), "failed": failed,
                         "median": float(np.median(v)) if v.size else float("nan"),
                         "p90": float(np.percentile(v, 90)) if v.size else float("nan"),
                         "max": float(v.max()) if v.size else float("nan")})
    paired = []
    rng = np.random.default_rng([spec.seed, 7])
    if "ARSTC" in controllers:
        base = _ok(rows, "ARSTC")
        for other in (c for c in controllers if c != "ARSTC"):
            them = _ok(rows, other)
            common = sorted(set(base) & set(them))
            for m in _METRICS:
                diff = np.array([base[d][m] - them[d][m] for d in common])
                scale = np.array([max(base[d][m], them[d][m]) for d in common])
                if diff.size:
                    means = rng.choice(diff, (_BOOTSTRAP, diff.size)).mean(axis=1)
                    low, high = np.percentile(means, [2.5, 97.5])
                    # a difference within the numerical uncertainty is a tie
                    better = float(np.mean(diff < -TIE * scale))
                    worse = float(np.mean(diff > TIE * scale))
                    relative = float(abs(diff.mean()) / np.mean(scale)) if np.mean(scale) else 0.0
                else:
                    low = high = better = worse = relative = float("nan")
                paired.append({"pair": f"ARSTC - {other}", "metric": m, "draws": int(diff.size),
                               "mean": float(diff.mean()) if diff.size else float("nan"),
                               "ci_low": float(low), "ci_high": float(high),
                               "relative": relative, "p_arstc_better": better,
                               "p_arstc_worse": worse})
    lead = "ARSTC" if "ARSTC" in controllers else controllers[0]
    ok = _ok(rows, lead)
    worst = [{"draw": d, "controller": lead, "Ae_h": ok[d]["Ae_h"], "Ae_a": ok[d]["Ae_a"],
              **{q: ok[d][q] for q in spec.quantities}}
             for d in sorted(ok, key=lambda d: -max(ok[d]["Ae_h"], ok[d]["Ae_a"]))[:5]]
    draws, sensitivity = sorted(ok), []
    for q in spec.quantities:
        x = [("ABCDEFGH".index(ok[d][q]) if q == "road.class" else ok[d][q]) for d in draws]
        sensitivity.append({"quantity": q, "controller": lead,
                            "rho_Ae_h": _spearman(x, [ok[d]["Ae_h"] for d in draws]),
                            "rho_Ae_a": _spearman(x, [ok[d]["Ae_a"] for d in draws])})
    return {"distribution": dist, "paired": paired, "worst": worst,
            "sensitivity": sensitivity, "lead": lead, "statuses": _statuses(rows, controllers)}


def _with_unit(quantity):
    """A drawn quantity's column title with its unit: relative errors say so."""
    if quantity.startswith(("plant.", "model.", "friction.")):
        return f"{quantity} (relative error)"
    return {"road.speed": "road.speed (km/h)"}.get(quantity, quantity)


def _markdown(spec, numbers):
    n_runs = spec.draws * len(spec.controllers)
    failed = sum(r["failed"] for r in numbers["distribution"] if r["metric"] == "Me_h")
    lines = ["# Campaign summary", "",
             f"{spec.draws} draws x {len(spec.controllers)} controllers = {n_runs} runs "
             f"({failed} without metrics, unstable or failed, recorded in `runs.csv` with "
             f"their cause); {spec.implementation} implementation, {spec.reference} command, "
             f"T = {spec.T:g} s, seed {spec.seed}. Errors in mrad.", "",
             "What happened in the runs (`tceas_ctrl.outcomes`: ok; saturated, more than "
             f"{100 * SATURATED_SHARE:g} % of the samples at the voltage limit; limit-cycle, an "
             "oscillation held by the limit; unstable; failed):", ""]
    for c, counts in numbers["statuses"].items():
        lines.append(f"* {c}: " + ", ".join(f"{n} {s}" for s, n in counts.items()))
    limited = sum(n for counts in numbers["statuses"].values()
                  for s, n in counts.items() if s in ("saturated", "limit-cycle"))
    lines += ([""] if not limited else [
        "", f"The distributions below include the {limited} runs at their limit: their "
        "errors are those of a loop held by its voltage limit, not of a working "
        "configuration.", ""])
    if numbers["paired"]:
        lines += ["## Does ARSTC's advantage survive?", ""]
        for p in numbers["paired"]:
            if p["metric"] in ("Ae_h", "Ae_a"):
                if p["relative"] < TIE:
                    verdict = (f"a tie: the mean difference is {100 * p['relative']:.2g} % of "
                               f"the error, below the {TIE:.0%} numerical uncertainty")
                elif p["ci_high"] < 0 or p["ci_low"] > 0:
                    verdict = "the interval excludes 0"
                else:
                    verdict = "the interval includes 0: no difference shown"
                lines.append(
                    f"* {p['pair']}, {p['metric']}: ARSTC is better by more than {TIE:.0%} "
                    f"on {100 * p['p_arstc_better']:.0f} % of {p['draws']} draws and worse on "
                    f"{100 * p['p_arstc_worse']:.0f} %; mean difference "
                    f"{format_number(p['mean'])} mrad, 95 % CI [{format_number(p['ci_low'])}, "
                    f"{format_number(p['ci_high'])}] ({verdict}).")
        lines += ["", "Paired differences (ARSTC - other) on every metric:", "",
                  markdown_table(["pair", "metric", "draws", "mean", "CI low", "CI high",
                                  "P(ARSTC better)", "P(ARSTC worse)"],
                                 [[p["pair"], p["metric"], p["draws"], p["mean"], p["ci_low"],
                                   p["ci_high"], p["p_arstc_better"], p["p_arstc_worse"]]
                                  for p in numbers["paired"]]), ""]
    q = list(spec.quantities)
    lines += ["## Distributions per controller", "",
              markdown_table(["controller", "metric", "runs", "median", "90th percentile", "max"],
                             [[r["controller"], r["metric"], r["runs"], r["median"], r["p90"],
                               r["max"]] for r in numbers["distribution"]]),
              "", f"## Worst draws ({numbers['lead']}, by the larger Ae)", "",
              markdown_table(["draw", "Ae_h (mrad)", "Ae_a (mrad)", *map(_with_unit, q)],
                             [[w["draw"], w["Ae_h"], w["Ae_a"], *[w[k] for k in q]]
                              for w in numbers["worst"]]),
              "", f"## Sensitivity ({numbers['lead']}): Spearman rank correlation with Ae", "",
              markdown_table(["quantity", "rho (Ae_h)", "rho (Ae_a)"],
                             [[s["quantity"], s["rho_Ae_h"], s["rho_Ae_a"]]
                              for s in numbers["sensitivity"]]),
              "", "Figures: `ecdf.png` (each controller's Ae), `paired.png` (paired "
              "differences).", ""]
    return lines


def campaign_figures(spec, rows):
    """``{'ecdf': Figure, 'paired': Figure}`` of a campaign's rows (paired with ARSTC only)."""
    from matplotlib.ticker import MaxNLocator, NullFormatter

    from ..reproduction.figures import scaled_unit
    figures = {}
    fig = Figure(figsize=(9, 4.0), layout="constrained")
    for ax, m in zip(fig.subplots(1, 2), ("Ae_h", "Ae_a")):
        drawn = {}
        for c in spec.controllers:
            v = np.sort([r[m] for r in _ok(rows, c).values()])
            gaps = {d: relative_gap(v, w) for d, w in drawn.items()}
            twin = min(gaps, key=gaps.get) if gaps and min(gaps.values()) <= COINCIDE else None
            # a curve under another says so: dashed, and named in the legend with the gap
            label = c if twin is None else f"{c} (= {twin} within {gaps[twin]:.1g} relative)"
            ax.step(v, np.arange(1, v.size + 1) / max(v.size, 1), where="post", label=label,
                    ls="-" if twin is None else "--")
            drawn[c] = v
        ax.set(xscale="log", xlabel=f"{m} (mrad)", ylabel="share of draws",
               title=f"{m}, {'vertical' if m.endswith('h') else 'horizontal'} axis")
        ax.xaxis.set_minor_formatter(NullFormatter())      # minor labels crowd a short decade
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f"Campaign: empirical distribution of the mean error over {spec.draws} draws "
                 f"({spec.reference}, {spec.implementation})", fontsize=10)
    figures["ecdf"] = fig
    if "ARSTC" in spec.controllers and len(spec.controllers) > 1:
        fig = Figure(figsize=(9, 4.0), layout="constrained")
        base = _ok(rows, "ARSTC")
        for ax, m in zip(fig.subplots(1, 2), ("Ae_h", "Ae_a")):
            diffs = {}
            for c in spec.controllers:
                if c != "ARSTC":
                    them = _ok(rows, c)
                    diffs[c] = np.array([base[d][m] - them[d][m]
                                         for d in sorted(set(base) & set(them))])
            every = np.concatenate(list(diffs.values())) if diffs else np.zeros(0)
            scale, unit = scaled_unit(1e-3 * every, "rad")       # the differences are in mrad
            scale *= 1e-3
            for c, diff in diffs.items():
                ax.hist(scale * diff, bins=30, alpha=0.6, histtype="stepfilled", lw=1.2,
                        edgecolor="k", label=f"ARSTC - {c}: |difference| <= "
                                             f"{format_number(scale * np.max(np.abs(diff)), 2)}"
                                             f" {unit}" if diff.size else f"ARSTC - {c}")
            ax.axvline(0.0, color="k", lw=0.8, ls=":")
            ax.xaxis.set_major_locator(MaxNLocator(5))
            ax.yaxis.set_major_locator(MaxNLocator(integer=True))      # draws are counted
            ax.set(xlabel=f"paired difference of {m} ({unit})", ylabel="draws",
                   title=f"{m}: ARSTC minus the others, draw by draw")
            ax.legend(fontsize=8)
        fig.suptitle("Campaign: paired differences (negative: ARSTC's error is smaller)",
                     fontsize=10)
        figures["paired"] = fig
    return figures


def _figures(spec, rows, out):
    from ..reproduction.figures import write_figure
    return [name for stem, fig in campaign_figures(spec, rows).items()
            for name in write_figure(fig, out, stem, formats=("png",))]


def write_summary(spec, rows, out):
    """Write ``summary.csv``, ``summary.md``, ``ecdf.png`` and ``paired.png``; return the names."""
    out = Path(out)
    numbers = summarize(spec, rows)
    with open(out / "summary.csv", "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["section", "key", "metric", "statistic", "value"])
        for r in numbers["distribution"]:
            for stat in ("runs", "failed", "median", "p90", "max"):
                writer.writerow(["distribution", r["controller"], r["metric"], stat, r[stat]])
        for p in numbers["paired"]:
            for stat in ("draws", "mean", "ci_low", "ci_high", "relative", "p_arstc_better",
                         "p_arstc_worse"):
                writer.writerow(["paired", p["pair"], p["metric"], stat, p[stat]])
        for s in numbers["sensitivity"]:
            for stat in ("rho_Ae_h", "rho_Ae_a"):
                writer.writerow(["sensitivity", s["quantity"], stat.split("_", 1)[1],
                                 "spearman", s[stat]])
    (out / "summary.md").write_text("\n".join(_markdown(spec, numbers)) + "\n")
    return ["summary.csv", "summary.md"] + _figures(spec, rows, out)
