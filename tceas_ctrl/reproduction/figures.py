"""Figures 4-15 of the paper, drawn from our runs in the paper's arrangement.

Each function takes the results ``{(scenario, reference, controller): RunResult}``
and returns a :class:`matplotlib.figure.Figure` (built without pyplot, so
the user's backend is left alone); :func:`save_figures` writes them as PNG
and SVG. :func:`figure_runs` names the runs a figure needs, so that
:func:`save_figure` can draw it as soon as those are done, e.g. in a worker
process while the other runs go on.
"""

from pathlib import Path

import matplotlib
from matplotlib.figure import Figure

from ..params import THETA_NAMES, FrictionParams
from .paper import CONTROLLERS, FIGURES

__all__ = ["figure", "figure_runs", "save_figure", "save_figures", "write_figure"]

_COLORS = {"ARSTC": "tab:red", "ARSC": "tab:blue", "ARC": "tab:green"}
# ARSTC and ARSC can coincide: draw ARSC dashed on top so both stay visible
_STYLE = {"ARSTC": dict(lw=1.6, ls="-"), "ARSC": dict(lw=0.9, ls="--"),
          "ARC": dict(lw=0.8, ls="-")}


def _tracking(results, scenario, reference, axis, caption, fig):
    run = results[(scenario, reference, "ARSTC")]
    top, bottom = fig.subplots(2, 1, sharex=True, gridspec_kw={"height_ratios": [3, 1]})
    top.plot(run.time, run.signal(f"xd{axis}"), "k--", lw=1.5, label="reference")
    top.plot(run.time, run.signal(f"q{axis}"), color=_COLORS["ARSTC"], lw=1, label="ARSTC")
    top.set(ylabel="angle (rad)")
    fig.suptitle(caption, fontsize=10)
    top.legend()
    bottom.plot(run.time, 1e3 * run.signal(f"z1{axis}"), color=_COLORS["ARSTC"], lw=0.8)
    bottom.set(xlabel="time (s)", ylabel="error (mrad)")
    return fig


def _errors(results, scenario, reference, axis, caption, fig):
    ax = fig.subplots()
    for controller in CONTROLLERS:
        run = results[(scenario, reference, controller)]
        ax.plot(run.time, 1e3 * run.signal(f"z1{axis}"), color=_COLORS[controller],
                label=controller, **_STYLE[controller])
    ax.set(xlabel="time (s)", ylabel="tracking error (mrad)")
    fig.suptitle(caption, fontsize=10)
    ax.legend()
    return fig


def _estimates(results, scenario, reference, axis, caption, fig):
    run = results[(scenario, reference, "ARSTC")]
    offset = 0 if axis == "h" else 3
    truth = FrictionParams().theta
    axes = fig.subplots(3, 1, sharex=True)
    for k, ax in enumerate(axes):
        i = offset + k
        values = run.signal(f"thetahat[{i}]")
        ax.plot(run.time, values - values[0], color=_COLORS["ARSTC"], lw=1)
        ax.set_ylabel(f"change of\n{THETA_NAMES[i]}")
        ax.set_title(f"{THETA_NAMES[i]}: estimate starts at {values[0]:g}, true value "
                     f"{truth[i]:g}, moves by {values[-1] - values[0]:.3g} in "
                     f"{run.time[-1]:g} s", fontsize=9)
        ax.ticklabel_format(axis="y", style="sci", scilimits=(-2, 3))
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(caption, fontsize=10)
    return fig


def _inputs(results, scenario, reference, axis, caption, fig):
    axes = fig.subplots(2, 1, sharex=True)
    for ax, (name, label) in zip(axes, (("uh", "vertical"), ("ua", "horizontal"))):
        for controller in CONTROLLERS:
            run = results[(scenario, reference, controller)]
            ax.plot(run.time, run.signal(name), color=_COLORS[controller], label=controller,
                    **_STYLE[controller])
        ax.set_ylabel(f"{name} (V), {label}")
    axes[0].legend()
    fig.suptitle(caption, fontsize=10)
    axes[-1].set_xlabel("time (s)")
    return fig


_DRAW = {"tracking": _tracking, "errors": _errors, "estimates": _estimates,
         "inputs": _inputs}


_SIZES = {"tracking": (7, 5), "errors": (7, 4), "estimates": (7, 6), "inputs": (7, 5)}
#: The controllers whose runs each kind of figure draws.
_CONTROLLERS = {"tracking": ("ARSTC",), "errors": CONTROLLERS, "estimates": ("ARSTC",),
                "inputs": CONTROLLERS}
# SVG ids are salted with a random uuid and stamped with the date unless told
# otherwise: a fixed salt and no date make the files reproducible byte for byte
_SVG_SALT = "tceas-ctrl"
_METADATA = {"svg": {"Date": None}}


def _check(number):
    if number not in FIGURES:
        raise ValueError(f"number = {number!r} is not allowed: the paper's figures are 4-15")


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
    _check(number)
    kind, reference, axis, caption = FIGURES[number]
    caption = f"Fig. {number} ({scenario} scenario): {caption}"
    if fig is None:
        fig = Figure(figsize=_SIZES[kind], layout="constrained")
    return _DRAW[kind](results, scenario, reference, axis, caption, fig)


def figure_runs(number, scenario="road"):
    """The keys ``(scenario, reference, controller)`` of the runs figure `number` draws.

    Parameters
    ----------
    number : int
        The paper's figure, 4-15.
    scenario : str, optional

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
    _check(number)
    kind, reference, _, _ = FIGURES[number]
    return tuple((scenario, reference, c) for c in _CONTROLLERS[kind])


def save_figure(number, results, out_dir, scenario="road", formats=("png", "svg")):
    """Draw figure `number` and write it to `out_dir` in every format.

    `results` needs to hold only the runs of :func:`figure_runs`. The files
    are the same whichever process writes them (the SVG has no date and a
    fixed id salt).

    Returns
    -------
    list of str
        The file names written, ``figure_NN.<format>``.
    """
    return write_figure(figure(number, results, scenario), out_dir, f"figure_{number:02d}",
                        formats)


def write_figure(fig, out_dir, stem, formats=("png", "svg")):
    """Write `fig` as ``<stem>.<format>`` for every format; byte-reproducible SVG.

    The SVG carries no date and a fixed id salt, so the same figure gives
    the same file whichever process writes it.

    Returns
    -------
    list of str
        The file names written.
    """
    out_dir = Path(out_dir)
    written = []
    with matplotlib.rc_context({"svg.hashsalt": _SVG_SALT}):
        for fmt in formats:
            name = f"{stem}.{fmt}"
            fig.savefig(out_dir / name, dpi=120, metadata=_METADATA.get(fmt))
            written.append(name)
    return written


def save_figures(results, out_dir, scenario="road", formats=("png", "svg")):
    """Write figures 4-15 to `out_dir`; return the list of file names written."""
    written = []
    for number in FIGURES:
        written += save_figure(number, results, out_dir, scenario, formats)
    return written
