"""Plots of the linear analysis, as matplotlib Figures (no pyplot state is touched).

Every function draws into `fig` if given (e.g. ``plt.figure(layout="constrained")``
in a notebook or an example), else into a new pyplot-free Figure.
"""

import itertools
import math

import control as ct
import numpy as np
from matplotlib.figure import Figure

from .margins import loop_margins

__all__ = ["bode_figure", "nyquist_figure", "singular_values_figure", "margin_map_figure",
           "plant_bode_figure", "friction_slope_figure"]


def _H(sys, omega):
    resp = ct.frequency_response(sys, omega)
    return np.squeeze(resp.magnitude) * np.exp(1j * np.squeeze(resp.phase))


#: Line styles of the reference (analytic) curves, in turn: each one its own.
_REFERENCE_STYLES = (dict(ls="--", lw=1.2, color="k", marker="o", ms=4, markevery=0.08),
                     dict(ls="-.", lw=1.2, color="0.4", marker="s", ms=4, markevery=(0.04, 0.08)),
                     dict(ls=":", lw=1.5, color="k", marker="^", ms=4, markevery=0.08))


def bode_figure(loops, omega=None, title="Loop transfer", fig=None):
    """Bode plot of loop transfers with gain crossover and phase margin marked.

    Magnitude in dB and phase in deg against frequency in Hz (rad/s on the
    top axis). Loops whose label starts with ``'analytic'`` are references:
    thin, each with its own line style and markers, no margin marks.

    Parameters
    ----------
    loops : dict
        ``{label: L}`` of SISO state-space loop transfers.
    omega : array_like, optional
        rad/s.
    title : str, optional
    fig : matplotlib.figure.Figure, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    omega = np.logspace(1, 6, 1500) if omega is None else np.asarray(omega, dtype=float)
    hz = omega / (2 * np.pi)
    fig = fig if fig is not None else Figure(figsize=(7.5, 6.5), layout="constrained")
    mag_ax, ph_ax = fig.subplots(2, 1, sharex=True)
    n_marked, reference_styles = 0, itertools.cycle(_REFERENCE_STYLES)
    for label, L in loops.items():
        H = _H(L, omega)
        reference = label.startswith("analytic")
        style = next(reference_styles) if reference else dict(lw=2.5, alpha=0.8)
        line, = mag_ax.semilogx(hz, 20 * np.log10(np.abs(H)), label=label, **style)
        ph_ax.semilogx(hz, np.degrees(np.unwrap(np.angle(H))),
                       **{**style, "color": line.get_color()})
        if reference:
            continue
        m = loop_margins(L)
        if math.isfinite(m.gain_crossover) and m.stable:
            fc = m.gain_crossover / (2 * np.pi)
            mag_ax.plot(fc, 0.0, "o", color=line.get_color(), ms=7)
            ph_ax.vlines(fc, -180, -180 + m.phase_margin, color=line.get_color(), lw=2)
            ph_ax.annotate(f"PM {m.phase_margin:.1f} deg\nat {fc:.0f} Hz",
                           (fc, -180 + m.phase_margin / 2), textcoords="offset points",
                           xytext=(6, -30 * n_marked), fontsize=8, color=line.get_color())
            n_marked += 1
    mag_ax.axhline(0.0, color="k", lw=0.5)
    ph_ax.axhline(-180.0, color="k", lw=0.5)
    mag_ax.set(ylabel="|L| (dB)", title=title)
    mag_ax.secondary_xaxis("top", functions=(lambda f: 2 * np.pi * f, lambda w: w / (2 * np.pi))
                           ).set_xlabel("frequency (rad/s)")
    ph_ax.set(ylabel="phase (deg)", xlabel="frequency (Hz)")
    mag_ax.legend(fontsize=8, loc="upper right")
    return fig


def nyquist_figure(loops, radius=4.0, title="Nyquist (near -1)", fig=None):
    """Nyquist curves near the critical point, with the unit circle.

    The loops have a double integrator: the full curve comes from infinity,
    so the view is clipped to ``|L| < radius`` around the origin.
    """
    omega = np.logspace(0, 7, 4000)
    fig = fig if fig is not None else Figure(figsize=(6, 6), layout="constrained")
    ax = fig.subplots()
    for label, L in loops.items():
        H = _H(L, omega)
        keep = np.abs(H) < radius
        line, = ax.plot(H.real[keep], H.imag[keep], label=label)
        ax.plot(H.real[keep], -H.imag[keep], ls="--", color=line.get_color(), lw=0.7)
    phi = np.linspace(0, 2 * np.pi, 200)
    ax.plot(np.cos(phi), np.sin(phi), "k:", lw=0.7)
    ax.plot(-1, 0, "r+", ms=12)
    ax.set(xlim=(-radius, radius), ylim=(-radius, radius), aspect="equal",
           xlabel="Re L", ylabel="Im L", title=title)
    ax.legend(fontsize=8)
    return fig


def singular_values_figure(L, omega=None, title="MIMO singular values", fig=None):
    """Singular values of ``L``, ``S = (I + L)^-1`` and ``T = L (I + L)^-1``."""
    omega = np.logspace(0, 6, 800) if omega is None else omega
    resp = ct.frequency_response(L, omega)
    H = resp.magnitude * np.exp(1j * resp.phase)          # (2, 2, n)
    Lk = np.moveaxis(H, -1, 0)                             # (n, 2, 2)
    S = np.linalg.inv(np.eye(H.shape[0]) + Lk)
    fig = fig if fig is not None else Figure(figsize=(7, 4.5), layout="constrained")
    ax = fig.subplots()
    for name, M, style, color in (("L", Lk, "-", "tab:blue"), ("S", S, "--", "tab:red"),
                                  ("T", Lk @ S, ":", "tab:green")):
        values = np.linalg.svd(M, compute_uv=False)
        ax.loglog(omega, values[:, 0], style, color=color, label=f"sigma max {name}")
        ax.loglog(omega, values[:, -1], style, lw=0.7, color=color, label=f"sigma min {name}")
    ax.axhline(1.0, color="k", lw=0.5)
    ax.set(xlabel="frequency (rad/s)", ylabel="singular value", title=title)
    ax.legend(fontsize=7, ncol=3)
    return fig


def _floor_span(ax, values, resolution):
    """Show `values` on at least +-`resolution` about their middle: no noise blown up."""
    finite = values[np.isfinite(values)]
    if resolution is None or not finite.size or np.ptp(finite) >= 2 * resolution:
        return False
    middle = 0.5 * (finite.min() + finite.max())
    ax.set_ylim(middle - resolution, middle + resolution)
    return True


def margin_map_figure(mmap, fig=None, resolution=None):
    """Phase margin and delay margin against ``qh`` for each speed and loop.

    Plain tick labels (no offset such as ``1e-5 + ...``: the reader wants
    the values) and the legend below the axes, where it hides no point.
    Loops that are unstable or have no crossover in the grid are gaps.

    Parameters
    ----------
    mmap : MarginMap
    fig : matplotlib.figure.Figure, optional
    resolution : float, optional
        The phase margins' numerical resolution, deg (e.g.
        :attr:`~tceas_ctrl.linear.report_numbers.LinearAnalysis.phase_resolution`).
        A panel whose values spread less than twice that is drawn on
        +-`resolution` about their middle (the delay margins on the same
        relative span), and says so, so that noise does not look like structure.
    """
    fig = fig if fig is not None else Figure(figsize=(9, 6.5), layout="constrained")
    axes = fig.subplots(2, 2, sharex=True)
    for col, at in enumerate(("uh", "ua")):
        pm, dm = mmap.field(at, "phase_margin"), mmap.field(at, "delay_margin")
        valid = np.array([[not m.note for m in row] for row in mmap.margins[at]])
        pm, dm = np.where(valid, pm, np.nan), np.where(valid, dm, np.nan)
        for i, w in enumerate(mmap.speeds):
            axes[0, col].plot(mmap.qh, pm[i], "o-", label=f"speed {w:g} rad/s")
            axes[1, col].plot(mmap.qh, 1e6 * dm[i], "o-")
        title = f"loop broken at {at} ({mmap.other} other loop)"
        if _floor_span(axes[0, col], pm, resolution):
            title += f"\nspread below the resolution, +-{resolution:.2g} deg shown"
            mean_pm = np.nanmean(pm)
            _floor_span(axes[1, col], 1e6 * dm,
                        1e6 * np.nanmean(dm) * resolution / mean_pm if mean_pm else None)
        axes[0, col].set(title=title, ylabel="phase margin (deg)")
        axes[1, col].set(xlabel="qh (rad)", ylabel="delay margin (us)")
    for ax in axes.ravel():
        ax.ticklabel_format(axis="y", useOffset=False, style="plain")
    handles, labels = axes[0, 0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=len(labels), fontsize=8)
    fig.suptitle(f"{mmap.controller}: margins over operating points (qa = {mmap.qa:g} rad)")
    return fig


def plant_bode_figure(plants, omega=None, title="Open-loop plant with friction", fig=None):
    """Diagonal responses ``qh/uh`` and ``qa/ua`` of linearized plants."""
    omega = np.logspace(-3, 3, 800) if omega is None else omega
    fig = fig if fig is not None else Figure(figsize=(9, 4.5), layout="constrained")
    axes = fig.subplots(1, 2)
    for label, P in plants.items():
        resp = ct.frequency_response(P, omega)
        for k, (ax, name) in enumerate(zip(axes, ("qh / uh", "qa / ua"))):
            ax.loglog(omega, resp.magnitude[k, k], label=label)
            ax.set(title=name, xlabel="frequency (rad/s)", ylabel="rad / V")
    axes[0].legend(fontsize=8)
    fig.suptitle(title)
    return fig


def friction_slope_figure(speeds, slopes, fig=None):
    """Local friction slope against speed for both axes, signed.

    The slope axis is symmetric-logarithmic (linear within +-1 N m s/rad)
    so the Stribeck region, where the slope is negative, shows below zero;
    it is shaded.

    Parameters
    ----------
    speeds : array_like
        rad/s, positive (log axis).
    slopes : array_like, shape (2, len(speeds))
        ``dTf/dw`` of the vertical and horizontal axes, N m s/rad (signed).
    fig : matplotlib.figure.Figure, optional

    Returns
    -------
    matplotlib.figure.Figure
    """
    speeds, slopes = np.asarray(speeds, dtype=float), np.asarray(slopes, dtype=float)
    fig = fig if fig is not None else Figure(figsize=(7, 4.5), layout="constrained")
    ax = fig.subplots()
    for k, (label, ls) in enumerate((("vertical (h)", "-"), ("horizontal (a)", "--"))):
        line, = ax.plot(speeds, slopes[k], ls=ls, label=label)
        negative = slopes[k] < 0
        if negative.any():
            ax.fill_between(speeds, 0, slopes[k], where=negative, color=line.get_color(),
                            alpha=0.2, label=f"{label}: negative slope (Stribeck)")
    ax.axhline(0.0, color="k", lw=0.7)
    ax.set_xscale("log")
    ax.set_yscale("symlog", linthresh=1.0)
    ax.set(xlabel="speed (rad/s)", ylabel="dTf/dw (N m s/rad, symlog)",
           title="Local slope of the tanh friction")
    ax.legend(fontsize=8)
    return fig
