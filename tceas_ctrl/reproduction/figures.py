"""Figures 4-15 of the paper, drawn from our runs in the paper's arrangement.

Each function takes the results ``{(scenario, reference, controller): RunResult}``
and returns a :class:`matplotlib.figure.Figure` (built without pyplot, so
the user's backend is left alone); :func:`save_figures` writes them as PNG
and SVG. :func:`figure_runs` names the runs a figure needs, so that
:func:`save_figure` can draw it as soon as those are done, e.g. in a worker
process while the other runs go on.
"""

import textwrap
from pathlib import Path

import matplotlib
import numpy as np
from matplotlib.backend_bases import FigureCanvasBase
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..params import THETA_NAMES, FrictionParams
from ..plotting import error_unit
from ..signals.reference import PositioningReference, ServoReference
from ..reporting import FIGURE_METADATA, FIGURE_OPTIONS
from .analysis import TIE, THETA_UNITS, _check_figure, _twin, figure_stem, largest_difference
from .paper import CONTROLLERS, FIGURES

__all__ = ["figure", "figure_size", "figure_runs", "save_figure", "save_figures",
           "write_figure", "scaled_unit"]

_COLORS = {"ARSTC": "tab:red", "ARSC": "tab:blue", "ARC": "tab:green"}
# ARSTC and ARSC can coincide: draw ARSC dashed on top so both stay visible
_STYLE = {"ARSTC": dict(lw=1.6, ls="-"), "ARSC": dict(lw=0.9, ls="--"),
          "ARC": dict(lw=0.8, ls="-")}
# controllers of yours, in the order they were run
_USER_COLORS = ("tab:purple", "tab:orange", "tab:brown", "tab:pink", "tab:olive", "tab:cyan")


def _drawn(results, scenario, reference):
    """``[(controller, color, style)]``: the paper's three, then yours present in `results`."""
    yours = [k[2] for k in results if k[:2] == (scenario, reference) and k[2] not in CONTROLLERS]
    return ([(c, _COLORS[c], _STYLE[c]) for c in CONTROLLERS]
            + [(c, _USER_COLORS[i % len(_USER_COLORS)], dict(lw=0.9, ls="-."))
               for i, c in enumerate(dict.fromkeys(yours))])
_PREFIXES = ((1.0, ""), (1e-3, "m"), (1e-6, "u"), (1e-9, "n"), (1e-12, "p"), (1e-15, "f"))
# caption characters per inch of figure width at the captions' 10 pt: wider
# captions are wrapped, which constrained layout then makes room for
_CAPTION_CHARS_PER_INCH = 11


def scaled_unit(values, unit):
    """``(scale, label)`` that shows small `values` (in `unit`) from 0.1 up, with an SI prefix.

    Prefixes go down to femto; values of 0.1 and more keep the bare unit.

    For differences far below the signals' own size (pico- or femto-radians);
    the error axes themselves use :func:`tceas_ctrl.plotting.error_unit`.

    Parameters
    ----------
    values : array_like
    unit : str
        The base unit, e.g. ``'rad'`` or ``'V'``.

    Returns
    -------
    scale : float
        Multiply the values by it.
    label : str
        The prefixed unit.

    Examples
    --------
    >>> scaled_unit([6e-13, -2e-13], "rad")
    (1000000000000.0, 'prad')
    >>> scaled_unit([0.0], "V")
    (1.0, 'V')
    """
    peak = float(np.max(np.abs(values))) if np.size(values) else 0.0
    fallback = (1.0, "") if peak == 0.0 else _PREFIXES[-1]     # zero: the bare unit
    factor, prefix = next(((f, p) for f, p in _PREFIXES if peak >= 0.1 * f), fallback)
    return 1.0 / factor, prefix + unit


def _largest_estimate_change(run):
    """The largest ``|theta_hat(t) - theta_hat(0)|`` of a run, None if it has no estimates."""
    names = [f"thetahat[{i}]" for i in range(len(THETA_NAMES))]
    if not all(n in run.signals for n in names):
        return None
    return max(float(np.max(np.abs(run.signal(n) - run.signal(n)[0]))) for n in names)


def _plain(ax):
    """Tick labels as plain numbers: no offset or multiplier in the corner."""
    ax.ticklabel_format(axis="y", style="plain", useOffset=False)


def _small_title(ax, text):
    """An 8 pt panel title, wrapped to the figure's width."""
    width = int(ax.figure.get_figwidth() * _CAPTION_CHARS_PER_INCH * 10 / 8)
    ax.set_title(textwrap.fill(text, width=width), fontsize=8)


def _caption(fig, text):
    width = int(fig.get_figwidth() * _CAPTION_CHARS_PER_INCH)
    fig.suptitle(textwrap.fill(text, width=width), fontsize=10)


def _difference_panel(ax, results, scenario, reference, name, unit):
    """ARSTC - ARSC of signal `name` in a unit scaled to it; its peak in the title."""
    x = results[(scenario, reference, "ARSTC")]
    diff = x.signal(name) - results[(scenario, reference, "ARSC")].signal(name)
    scale, label = scaled_unit(diff, unit)
    biggest, peak = largest_difference(results, scenario, reference, name)
    ax.plot(x.time, scale * diff, color="k", lw=0.7)
    ax.set_ylabel(f"ARSTC - ARSC\n({label})")
    share = biggest / peak if peak else float("nan")
    title = (f"largest |ARSTC - ARSC| {scale * biggest:.3g} {label}, {share:.2g} of ARSTC's "
             f"peak |{name}|" + (" (they coincide)" if share < TIE else ""))
    moved = _largest_estimate_change(x)
    if moved is not None:       # why: ARSTC's friction feed-forward is its estimates
        title += f"; ARSTC's estimates move by at most {moved:.2g} in the run"
    _small_title(ax, title)
    _plain(ax)
    return ax


def _tracking(results, scenario, reference, axis, caption, fig):
    run = results[(scenario, reference, "ARSTC")]
    top, bottom = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [3, 1]})
    top.plot(run.time, run.signal(f"xd{axis}"), "k--", lw=1.5, label="reference")
    top.plot(run.time, run.signal(f"q{axis}"), color=_COLORS["ARSTC"], lw=1, label="ARSTC")
    top.set(ylabel="angle (rad)")
    _caption(fig, caption)
    top.legend()
    error = run.signal(f"z1{axis}")
    scale, unit = error_unit(error)
    bottom.plot(run.time, scale * error, color=_COLORS["ARSTC"], lw=0.8)
    bottom.set(xlabel="time (s)", ylabel=f"error ({unit})")
    _plain(bottom)
    return fig


def _errors(results, scenario, reference, axis, caption, fig):
    top, bottom = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [3, 1.3]})
    name = f"z1{axis}"
    drawn = _drawn(results, scenario, reference)
    scale, unit = error_unit(np.concatenate([results[(scenario, reference, c)].signal(name)
                                             for c, _, _ in drawn]))
    for controller, color, style in drawn:
        run = results[(scenario, reference, controller)]
        top.plot(run.time, scale * run.signal(name), color=color, label=controller, **style)
    top.set(ylabel=f"tracking error ({unit})")
    _plain(top)
    top.legend()
    _difference_panel(bottom, results, scenario, reference, name, "rad")
    bottom.set_xlabel("time (s)")
    _caption(fig, caption + " (lower panel: ARSTC - ARSC)")
    return fig


def _estimates(results, scenario, reference, axis, caption, fig):
    run = results[(scenario, reference, "ARSTC")]
    truth = FrictionParams().theta
    axes = fig.subplots(3, 1, sharex=True)
    for i, ax in enumerate(axes, start=0 if axis == "h" else 3):
        name = THETA_NAMES[i]
        unit = THETA_UNITS[name[:3]]
        values = run.signal(f"thetahat[{i}]")
        ax.plot(run.time, values, color=_COLORS["ARSTC"], lw=1.2, label="estimate")
        ax.axhline(truth[i], color="k", ls="--", lw=1, label="true value")
        ax.set_ylabel(f"{name}\n({unit})")
        ax.set_ylim(min(0.0, float(np.min(values))) - 0.05 * truth[i],
                    1.1 * max(truth[i], float(np.max(values))))
        _plain(ax)
        change = np.max(np.abs(values - values[0]))
        _small_title(ax, f"{name}: estimate {values[0]:g} -> {values[-1]:.3g} {unit} in "
                         f"{run.time[-1]:g} s (largest change {change:.3g}); true value "
                         f"{truth[i]:g} {unit}")
    axes[0].legend(loc="center right", fontsize=8)
    axes[-1].set_xlabel("time (s)")
    _caption(fig, caption + " (ARSTC; estimates against the true values)")
    return fig


def _inputs(results, scenario, reference, axis, caption, fig):
    axes = fig.subplots(4, 1, sharex=True, gridspec_kw={"height_ratios": [3, 1.3, 3, 1.3]})
    for ax, diff_ax, (name, label) in zip(axes[::2], axes[1::2],
                                           (("uh", "vertical"), ("ua", "horizontal"))):
        for controller, color, style in _drawn(results, scenario, reference):
            run = results[(scenario, reference, controller)]
            ax.plot(run.time, run.signal(name), color=color, label=controller, **style)
        ax.set_ylabel(f"{name} (V)\n{label}")
        _plain(ax)
        _difference_panel(diff_ax, results, scenario, reference, name, "V")
    axes[0].legend(fontsize=8)
    _caption(fig, caption + " (ARSTC - ARSC below each)")
    axes[-1].set_xlabel("time (s)")
    return fig


#: Kind of figure -> (its drawing, its size in inches, the controllers whose runs it draws).
_KINDS = {"tracking": (_tracking, (7, 5), ("ARSTC",)), "errors": (_errors, (7, 5), CONTROLLERS),
          "estimates": (_estimates, (7, 6.5), ("ARSTC",)),
          "inputs": (_inputs, (7, 8), CONTROLLERS)}
# SVG ids are salted with a random uuid and stamped with the date unless told
# otherwise: a fixed salt and no date make the files reproducible byte for byte
_SVG_SALT = "tceas-ctrl"
# resolution of the written PNG files (and of the layout computed for every format)
_DPI = 120


def _servo_note(results, scenario, number):
    """Why a servo figure looks like its positioning twin, from the run's own command."""
    run = results[(scenario, "servo", "ARSTC")]
    servo = ServoReference()
    positioning = np.asarray(PositioningReference().evaluate_many(run.time), dtype=float)
    added = max(float(np.max(np.abs(run.signal(f"xd{a}") - positioning[i])))   # rows xdh, xda
                for i, a in enumerate("ha"))
    twin = _twin(number)
    if run.time[-1] <= servo.t_switch:
        return (f". The servo command is the positioning one over this run (its sine starts "
                f"at t = {servo.t_switch:g} s), so this figure repeats figure {twin}.")
    return (f". The servo command is the positioning one until t = {servo.t_switch:g} s and "
            f"adds at most {added:.3g} rad after, so this figure resembles figure {twin}.")


def figure(number, results, scenario="road", fig=None):
    """Draw the paper's figure `number` (4-15) from `results` of `scenario`.

    Parameters
    ----------
    number : int
    results : dict
        ``{(scenario, reference, controller): RunResult}``.
    scenario : str, optional
    fig : matplotlib.figure.Figure, optional
        Figure to draw into (e.g. ``plt.figure(layout="constrained")`` in a
        notebook); a new, pyplot-free one if omitted.

    Returns
    -------
    matplotlib.figure.Figure
    """
    _check_figure(number)
    kind, reference, axis, caption = FIGURES[number]
    caption = f"Fig. {number} ({scenario} scenario): {caption}"
    draw, size, _ = _KINDS[kind]
    fig = draw(results, scenario, reference, axis, caption,
               Figure(figsize=size, layout="constrained") if fig is None else fig)
    if reference == "servo" and kind in ("errors", "inputs"):
        _caption(fig, fig.get_suptitle().replace("\n", " ")
                 + _servo_note(results, scenario, number))
    return fig


def figure_size(number):
    """``(width, height)`` in inches of figure `number` (4-15), as :func:`figure` draws it.

    For drawing into a pyplot figure of the same size:
    ``figure(n, results, fig=plt.figure(figsize=figure_size(n), layout="constrained"))``.

    Parameters
    ----------
    number : int
        The paper's figure, 4-15.

    Returns
    -------
    tuple of float

    Examples
    --------
    >>> figure_size(10)
    (7, 8)
    """
    _check_figure(number)
    return _KINDS[FIGURES[number][0]][1]


def figure_runs(number, scenario="road", controllers=()):
    """The keys ``(scenario, reference, controller)`` of the runs figure `number` draws.

    Parameters
    ----------
    number : int
        The paper's figure, 4-15.
    scenario : str, optional
    controllers : sequence of str, optional
        Controllers of yours in the study: the figures that draw every
        controller draw them too.

    Returns
    -------
    tuple of tuple

    Examples
    --------
    >>> figure_runs(4)
    (('road', 'positioning', 'ARSTC'),)
    >>> len(figure_runs(6))
    3
    """
    _check_figure(number)
    kind, reference, _, _ = FIGURES[number]
    every = _KINDS[kind][2] == CONTROLLERS
    return tuple((scenario, reference, c)
                 for c in _KINDS[kind][2] + (tuple(controllers) if every else ()))


def save_figure(number, results, out_dir, scenario="road", formats=("png", "svg")):
    """Draw figure `number` and write it to `out_dir` in every format.

    `results` needs to hold only the runs of :func:`figure_runs`. The files
    are the same whichever process writes them (the SVG has no date and a
    fixed id salt).

    Returns
    -------
    list of str
        The file names written, ``<figure_stem(number, scenario)>.<format>``.
    """
    return write_figure(figure(number, results, scenario), out_dir,
                        figure_stem(number, scenario), formats)


def write_figure(fig, out_dir, stem, formats=("png", "svg")):
    """Write `fig` as ``<stem>.<format>`` for every format; byte-reproducible SVG.

    The SVG carries no date and a fixed id salt, so the same figure gives
    the same file whichever process writes it. The figure's layout engine
    (constrained, tight) is run once, at the files' dpi, and every format is
    written with that layout; the engine is given back to `fig` afterwards.

    Returns
    -------
    list of str
        The file names written.
    """
    out_dir = Path(out_dir)
    written = []
    engine, dpi, canvas = fig.get_layout_engine(), fig.dpi, fig.canvas
    try:
        if type(canvas) is FigureCanvasBase:
            # a pyplot-free figure: with an Agg canvas the layout and the PNG
            # share one renderer, and so its cache of text sizes
            FigureCanvasAgg(fig)
        if engine is not None:
            # savefig would run the layout (two passes over every axes' tight
            # box) and a dry draw again for each format, some 40 % of a
            # figure's time for the same result: run it once here
            fig.set_dpi(_DPI)
            engine.execute(fig)
            with matplotlib.rc_context({"figure.autolayout": False,
                                        "figure.constrained_layout.use": False}):
                fig.set_layout_engine(None)
        with matplotlib.rc_context({"svg.hashsalt": _SVG_SALT}):
            for fmt in formats:
                name = f"{stem}.{fmt}"
                fig.savefig(out_dir / name, dpi=_DPI, metadata=FIGURE_METADATA.get(fmt),
                            **FIGURE_OPTIONS.get(fmt, {}))
                written.append(name)
    finally:
        fig.set_dpi(dpi)
        if engine is not None:
            fig.set_layout_engine(engine)
        fig.set_canvas(canvas)
    return written


def save_figures(results, out_dir, scenario="road", formats=("png", "svg")):
    """Write figures 4-15 of `scenario` to `out_dir`; return the list of file names written."""
    return [name for number in FIGURES
            for name in save_figure(number, results, out_dir, scenario, formats)]
