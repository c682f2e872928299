"""One-call plot of a loop response.

python-control's ``resp.plot()`` plots inputs against outputs and refuses a
closed loop's response, which has no inputs. :func:`plot_loop` plots what a
reader of this toolbox looks at first, per axis: the angle against its
command, the tracking error (in mrad, urad or nrad, scaled to the data), and
the voltage. It returns python-control's :class:`control.ControlPlot`.
"""

import numpy as np

__all__ = ["plot_loop", "error_unit"]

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
