"""Checks of drawn figures: no two pieces of text (tick labels, axis labels, titles) overlap,
and no text lies on another axes' plotting area."""

from matplotlib.backends.backend_agg import FigureCanvasAgg


def _texts(fig):
    """``[(what, bbox)]`` of every visible, non-empty text of `fig`, in display pixels."""
    if not isinstance(fig.canvas, FigureCanvasAgg):
        FigureCanvasAgg(fig)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    found = []

    def add(what, text):
        if text.get_visible() and text.get_text().strip():
            found.append((what, text.get_window_extent(renderer)))

    for k, ax in enumerate(fig.axes):
        if not ax.get_visible() or not ax.axison:
            continue
        for name, axis in (("x", ax.xaxis), ("y", ax.yaxis)):
            # tick labels drawn inside the axes' view only
            low, high = sorted(axis.get_view_interval())
            for tick in axis.get_major_ticks() + axis.get_minor_ticks():
                if tick.label1.get_visible() and low - 1e-12 <= tick.get_loc() <= high + 1e-12:
                    add(f"axes {k} {name} tick {tick.label1.get_text()!r}", tick.label1)
            add(f"axes {k} {name} label", axis.label)
            add(f"axes {k} {name} offset", axis.get_offset_text())
        add(f"axes {k} title", ax.title)
    if fig._suptitle is not None:
        add("suptitle", fig._suptitle)
    return found


def _overlap(a, b, tolerance):
    dx = min(a.x1, b.x1) - max(a.x0, b.x0)
    dy = min(a.y1, b.y1) - max(a.y0, b.y0)
    return dx > tolerance and dy > tolerance


def overlapping_texts(fig, tolerance=1.0):
    """What overlaps in `fig`, by more than `tolerance` pixels each way.

    Pairs of texts whose boxes overlap, and texts lying on the plotting area
    of an axes other than their own (an axis label on the next panel).
    """
    texts = _texts(fig)
    pairs = []
    for i, (a, box_a) in enumerate(texts):
        for b, box_b in texts[i + 1:]:
            if _overlap(box_a, box_b, tolerance):
                pairs.append((a, b))
    renderer = fig.canvas.get_renderer()
    for k, ax in enumerate(fig.axes):
        if not ax.get_visible() or not ax.axison:
            continue
        area = ax.patch.get_window_extent(renderer)
        for what, box in texts:
            if not what.startswith(f"axes {k} ") and _overlap(box, area, tolerance):
                pairs.append((what, f"axes {k} plotting area"))
    return pairs
