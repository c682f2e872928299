"""Figures of the digital study, drawn from a :class:`~tceas_ctrl.digital.DigitalStudy`.

Built without pyplot (the user's backend is left alone); written with
:func:`tceas_ctrl.reproduction.figures.write_figure` (byte-reproducible SVG).
"""

import numpy as np
from matplotlib.figure import Figure

from ..outcomes import WITH_METRICS
from ..reporting import COINCIDE, relative_gap
from ..reproduction.figures import _COLORS, write_figure
from ..reproduction.paper import CONTROLLERS, PAPER_TABLES

__all__ = ["error_vs_bits", "error_vs_rate", "stability_boundary", "time_history",
           "write_figures"]

_MARKERS = {"ARSTC": "o", "ARSC": "s", "ARC": "^"}
_AXES = {"h": "vertical (elevation)", "a": "horizontal (azimuth)"}


def _sweep(study, name, xlabel, xscale, title):
    fig = Figure(figsize=(9, 3.8), layout="constrained")
    axes = fig.subplots(1, 2, sharey=True)
    paper = [v[1] for table in PAPER_TABLES.values() for v in table.values()]    # Ae
    for ax, axis in zip(axes, ("h", "a")):
        ax.axhspan(min(paper), max(paper), color="0.85", zorder=0,
                   label="paper's Ae (tables 1-4)")
        drawn = {}
        for controller in CONTROLLERS:
            rows = [r for r in study.sweeps if r["sweep"] == name
                    and r["controller"] == controller and r["status"] in WITH_METRICS]
            values = np.array([r[f"Ae_{axis}"] for r in rows])
            # a curve under another says so in the legend, with by how much they differ
            gaps = {c: relative_gap(values, v) for c, v in drawn.items()}
            twin = min(gaps, key=gaps.get) if gaps and min(gaps.values()) <= COINCIDE else None
            label = controller if twin is None else (
                f"{controller} (= {twin} within {gaps[twin]:.1g} relative)")
            ax.plot([r["value"] for r in rows], values, marker=_MARKERS[controller],
                    color=_COLORS[controller], lw=1, label=label,
                    ls="-" if twin is None else "--")
            drawn[controller] = values
        # runs that finished at their limit: errors of no working configuration
        limited = [r for r in study.sweeps if r["sweep"] == name
                   and r["status"] in WITH_METRICS and r["status"] != "ok"]
        ax.plot([r["value"] for r in limited], [r[f"Ae_{axis}"] for r in limited], "x",
                color="tab:red", ms=9, ls="none", label="at its limit (saturated or "
                                                         "limit cycle)")
        ax.set(xlabel=xlabel, xscale=xscale, yscale="log", title=_AXES[axis])
        ax.grid(True, which="both", alpha=0.3)
    axes[0].set_ylabel("mean |error| Ae (mrad)")
    axes[1].legend(fontsize=8)
    fig.suptitle(title, fontsize=10)
    return fig


def error_vs_bits(study):
    """Ae against encoder bits, both axes, the three controllers, the paper's band."""
    return _sweep(study, "encoder_bits", "encoder bits per revolution", "linear",
                  f"Error against encoder resolution ({study.base.rate:g} Hz, "
                  f"{study.base.speed_estimator} speed, delay {study.base.delay_samples}, "
                  "positioning on the road)")


def error_vs_rate(study):
    """Ae against sample rate with the gains of the design rule at each rate."""
    return _sweep(study, "rate", "sample rate (Hz)", "log",
                  "Error against sample rate, gains by the design rule (phase margin "
                  f">= {study.meta['design_phase_margin']:g} deg)")


def stability_boundary(study):
    """Critical sample rate against gain scale (linear, delay 0 and 1) and the runs."""
    fig = Figure(figsize=(6.5, 4.2), layout="constrained")
    ax = fig.subplots()
    for delay, style in ((0, "-"), (1, "--")):
        rows = [r for r in study.boundary if r["delay_samples"] == delay]
        ax.plot([r["gain_scale"] for r in rows], [r["critical_rate_linear_hz"] for r in rows],
                "k" + style, label=f"critical rate, delay {delay} (linear)")
    for r in study.stability:
        if r["controller"] == "ARSTC":
            ax.plot(1.0, r["critical_rate_simulated_hz"], "kx", ms=8)
    ax.plot([], [], "kx", label="critical rate, nonlinear bisection (ARSTC)")
    runs = [r for r in study.sweeps if r["sweep"] in ("rate", "gain_scale")
            and r["controller"] == "ARSTC"]
    for statuses, marker, color, label in (
            (("ok",), "o", "tab:green", "run ok"),
            (("saturated", "limit-cycle"), "s", "tab:orange", "run at its limit"),
            (("unstable",), "X", "tab:red", "run unstable")):
        chosen = [r for r in runs if r["status"] in statuses]
        ax.plot([r["gain_scale"] for r in chosen], [r["rate_hz"] for r in chosen], marker,
                color=color, ls="none", label=f"{label} (delay {study.base.delay_samples})")
    ax.set(xscale="log", yscale="log", xlabel="gain scale S (k1, k2, k2s times S)",
           ylabel="sample rate (Hz)", title="Stability boundary of the sampled loop")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    return fig


def time_history(study, reference="servo"):
    """Errors and voltages of the three controllers, realistic configuration, road."""
    fig = Figure(figsize=(9, 6.5), layout="constrained")
    axes = fig.subplots(2, 2, sharex=True)
    p, limit = study.base, study.base.voltage_limit
    for j, axis in enumerate(("h", "a")):
        for controller in CONTROLLERS:
            run = study.realistic[("digital", reference, controller)]
            axes[0, j].plot(run.time, 1e3 * run.signal(f"z1{axis}"), lw=0.6,
                            color=_COLORS[controller], label=controller)
            axes[1, j].plot(run.time, run.signal(f"u{axis}"), lw=0.6,
                            color=_COLORS[controller], label=controller)
        axes[0, j].set(title=_AXES[axis], ylabel="tracking error (mrad)")
        axes[1, j].set(xlabel="time (s)", ylabel="applied voltage (V)")
        if limit is not None:
            for sign in (-1, 1):
                axes[1, j].axhline(sign * limit[j], color="k", lw=0.8, ls=":")
    axes[0, 1].legend(fontsize=8)
    fig.suptitle(f"{reference} command on the road: {p.rate:g} Hz, {p.encoder_bits}-bit "
                 f"encoders, {p.speed_estimator} speed, delay {p.delay_samples}, limit "
                 f"{limit} V, gains x{study.base_scale:.3g}", fontsize=10)
    return fig


def write_figures(study, out_dir):
    """Write the four figures (PNG and SVG); return the file names."""
    return [name for stem, draw in (("digital_error_vs_bits", error_vs_bits),
                                    ("digital_error_vs_rate", error_vs_rate),
                                    ("digital_stability_boundary", stability_boundary),
                                    ("digital_time_history", time_history))
            for name in write_figure(draw(study), out_dir, stem)]

