"""One-call plot of a loop response, and the examples' figures where no display shows them.

python-control's ``resp.plot()`` plots every output of a response, one row
each. :func:`plot_loop` plots what a reader of this toolbox looks at first,
per axis: the angle against its command, the tracking error (in mrad, urad
or nrad, scaled to the data), and the voltage. It returns python-control's
:class:`control.ControlPlot`.

:func:`show_figures` ends every example: it shows the figures on a display,
and writes them as PNG files where there is none (a server, CI) or where
``TCEAS_CTRL_FIGURES=DIR`` asks for them.
"""

import os
import sys

import numpy as np

__all__ = ["plot_loop", "error_unit", "show_figures", "FIGURES_VARIABLE"]

#: Environment variable naming the directory the examples write their figures to.
FIGURES_VARIABLE = "TCEAS_CTRL_FIGURES"
#: matplotlib backends that draw to no display.
_HEADLESS = ("agg", "pdf", "ps", "svg", "cairo", "pgf", "template")


def _headless_script():
    """A script run without a display (not a notebook, not sphinx-gallery's build)."""
    import matplotlib
    backend = matplotlib.get_backend().lower()
    return backend in _HEADLESS and "sphinx_gallery" not in sys.modules


def show_figures(directory=None, name=None):
    """Show pyplot's figures; write them as PNG files if there is no display, or if asked.

    Parameters
    ----------
    directory : str or path, optional
        Where to write them; ``$TCEAS_CTRL_FIGURES`` if set, else
        ``figures`` in the working directory when no display is attached
        (a non-interactive backend), else nothing is written.
    name : str, optional
        The files' prefix, ``<name>_01.png`` ...; the running script's name
        if omitted.

    Returns
    -------
    list of str
        The files written (empty when the figures went to a display).
    """
    import matplotlib.pyplot as plt
    directory = directory or os.environ.get(FIGURES_VARIABLE) or (
        "figures" if _headless_script() else None)
    written = []
    if directory:
        os.makedirs(directory, exist_ok=True)
        name = name or os.path.splitext(os.path.basename(sys.argv[0] or "figure"))[0]
        for k, number in enumerate(plt.get_fignums(), start=1):
            path = os.path.join(directory, f"{name}_{k:02d}.png")
            plt.figure(number).savefig(path, dpi=100)
            written.append(path)
        print(f"wrote {len(written)} figure(s) to {directory}")
    plt.show()
    return written

_UNITS = ((1e-3, "mrad", 1e3), (1e-6, "urad", 1e6), (0.0, "nrad", 1e9))


def error_unit(values):
    """``(scale, unit)`` for errors in rad: mrad, urad or nrad, whichever reads 0.1 to 1000."""
    peak = float(np.max(np.abs(values))) if np.size(values) else 0.0
    for threshold, unit, scale in _UNITS:
        if peak >= threshold * 0.1:
            return scale, unit
    return 1e9, "nrad"


def plot_loop(resp, figure=None, title=None):
    """Angles with their commands, tracking errors and voltages of a loop response.

    Parameters
    ----------
    resp : control.TimeResponseData
        From :func:`tceas_ctrl.simulate` or :func:`tceas_ctrl.simulate_sampled`
        (needs the outputs ``qh qa xdh xda z1h z1a uh ua``).
    figure : matplotlib.figure.Figure, optional
        Drawn into (cleared); a new pyplot figure if omitted.
    title : str, optional
        Default: the response's system name.

    Returns
    -------
    control.ControlPlot
        ``lines`` and ``axes`` arrays of shape (3, 2): rows angle, error,
        voltage; columns the vertical and horizontal axis.

    Examples
    --------
    >>> import tceas_ctrl as tc
    >>> cplt = plot_loop(tc.simulate(tc.closed_loop("ARC"), T=0.1))
    >>> cplt.axes.shape
    (3, 2)
    """
    import control as ct
    labels = list(resp.output_labels or [])
    needed = ["qh", "qa", "xdh", "xda", "z1h", "z1a", "uh", "ua"]
    missing = [s for s in needed if s not in labels]
    if missing:
        raise ValueError(f"resp lacks the output(s) {missing}: plot_loop needs {needed} "
                         "(the outputs of tceas_ctrl.closed_loop or sampled_loop)")
    if figure is None:
        import matplotlib.pyplot as plt
        figure = plt.figure(figsize=(9, 6.5))
    if figure.get_layout_engine() is None:
        # the right column's axis labels would lie on the left column's panels
        figure.set_layout_engine("constrained")
    figure.clear()
    axes = figure.subplots(3, 2, sharex=True, squeeze=False)
    lines = np.empty((3, 2), dtype=object)
    t = np.asarray(resp.time)
    for j, (axis, name) in enumerate((("h", "vertical"), ("a", "horizontal"))):
        q, xd = np.asarray(resp.outputs[f"q{axis}"]), np.asarray(resp.outputs[f"xd{axis}"])
        lines[0, j] = axes[0, j].plot(t, xd, "k--", lw=1.2, label="command") + axes[0, j].plot(
            t, q, lw=1.0, label="angle")
        axes[0, j].set(title=f"{name} axis", ylabel="angle (rad)")
        e = np.asarray(resp.outputs[f"z1{axis}"])
        scale, unit = error_unit(e)
        lines[1, j] = axes[1, j].plot(t, scale * e, lw=0.8)
        axes[1, j].set(ylabel=f"error ({unit})")
        lines[2, j] = axes[2, j].plot(t, np.asarray(resp.outputs[f"u{axis}"]), lw=0.8)
        axes[2, j].set(xlabel="time (s)", ylabel="voltage (V)")
    legend = axes[0, 0].legend(fontsize=8)
    figure.suptitle(title or resp.sysname or "", fontsize=10)
    return ct.ControlPlot(lines, axes, figure, legend)
