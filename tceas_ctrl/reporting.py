"""What the reports share: one number format, one table, Markdown and HTML side by side.

The reports of :mod:`tceas_ctrl.reproduction`, :mod:`tceas_ctrl.linear` and
:mod:`tceas_ctrl.digital` compute their numbers first (analysis) and then
render them with these helpers, so a number reads the same in every report
and every table has one layout.
"""

import base64
import html
import io
import math
from numbers import Integral, Real

import numpy as np

__all__ = ["format_number", "markdown_table", "html_table", "Document", "FIGURE_METADATA",
           "FIGURE_OPTIONS", "COINCIDE", "relative_gap"]

#: Metadata that keeps saved figures byte-reproducible (no date, no version stamp).
FIGURE_METADATA = {"png": {"Software": None},
                   "svg": {"Date": None, "Creator": None},
                   "pdf": {"CreationDate": None, "Creator": None, "Producer": None}}

#: ``savefig`` options per format, beside the metadata. PNG: zlib level 1, not Pillow's 6.
#: Measured on the reproduction's figures: the compression was 10 % of a figure's
#: processor time (PNG and SVG); level 1 writes the files in a fifth of it, 3 % larger.
FIGURE_OPTIONS = {"png": {"pil_kwargs": {"compress_level": 1}}}


#: Curves whose values agree to this relative size cannot be told apart in a figure: its
#: legend says they coincide, and by how much they differ (:func:`relative_gap`).
COINCIDE = 1e-3


def relative_gap(a, b):
    """The largest ``|a - b|`` over the largest ``|a|``; inf for different shapes or none.

    Examples
    --------
    >>> round(relative_gap([1.0, 2.0], [1.0, 2.000002]), 12)
    1e-06
    """
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape or not a.size:
        return float("inf")
    return float(np.max(np.abs(a - b))) / max(float(np.max(np.abs(a))), 1e-300)


def format_number(x, digits=4):
    """A table cell: `x` to `digits` significant digits; '-' for None or NaN, 'inf' for infinity.

    Strings pass through, integers (not bools) print in full, booleans as
    'yes'/'no'.

    Parameters
    ----------
    x : object
    digits : int, optional

    Returns
    -------
    str

    Examples
    --------
    >>> format_number(0.000123456), format_number(float('nan')), format_number(12)
    ('0.0001235', '-', '12')
    """
    if isinstance(x, str):
        return x
    if x is None:
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, Integral):
        return str(int(x))
    if isinstance(x, Real):
        x = float(x)
        if math.isnan(x):
            return "-"
        if math.isinf(x):
            return "inf" if x > 0 else "-inf"
        return f"{x:.{digits}g}"
    return str(x)


def _cells(row, digits):
    return [format_number(c, digits) for c in row]


def _markdown_cell(text):
    """A cell's text with its pipes escaped (a note such as '|z| = 1.2' would split it)."""
    return str(text).replace("|", "\\|")


def markdown_table(header, rows, digits=4):
    """A Markdown (pipe) table, cells formatted by :func:`format_number`.

    Parameters
    ----------
    header : sequence
        Column titles.
    rows : sequence of sequence
        Cells, numbers or text; pipes in them are escaped.
    digits : int, optional
        Significant digits of numbers.

    Returns
    -------
    str
    """
    lines = ["| " + " | ".join(_markdown_cell(h) for h in header) + " |",
             "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(_markdown_cell(c) for c in _cells(row, digits)) + " |"
              for row in rows]
    return "\n".join(lines)


def html_table(header, rows, digits=4):
    """The same table as :func:`markdown_table`, as HTML with escaped cells.

    Returns
    -------
    str
    """
    head = "".join(f"<th>{html.escape(str(h))}</th>" for h in header)
    body = "".join("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in _cells(row, digits))
                   + "</tr>" for row in rows)
    return f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>"


_STYLE = ("body{font-family:sans-serif;max-width:60em;margin:2em auto;padding:0 1em;"
          "line-height:1.4}table{border-collapse:collapse;margin:1em 0;font-size:90%}"
          "td,th{border:1px solid #bbb;padding:.2em .5em;text-align:right}"
          "th{background:#eee}img{max-width:100%}figure{margin:1em 0}"
          "figcaption{font-style:italic;font-size:90%}")


class Document:
    """A report built as Markdown and self-contained HTML at once.

    Parameters
    ----------
    out : pathlib.Path or None
        Where :meth:`figure` writes its PNG files (None: figures only in the HTML).
    digits : int, optional
        Significant digits of table cells.
    """

    def __init__(self, out=None, digits=4):
        self.out, self.digits = out, digits
        self.md, self.html, self.files = [], [], []

    def heading(self, text, level=2):
        self.md += ["#" * level + " " + text, ""]
        self.html.append(f"<h{level}>{html.escape(text)}</h{level}>")

    def para(self, text):
        self.md += [text, ""]
        self.html.append(f"<p>{html.escape(text)}</p>")

    def items(self, texts):
        self.md += [f"* {t}" for t in texts] + [""]
        self.html.append("<ul>" + "".join(f"<li>{html.escape(t)}</li>" for t in texts) + "</ul>")

    def table(self, header, rows):
        self.md += [markdown_table(header, rows, self.digits), ""]
        self.html.append(html_table(header, rows, self.digits))

    def figure(self, fig, name, caption, dpi=110):
        """Save `fig` as ``name.png`` (byte-reproducible) and embed it in the HTML."""
        buffer = io.BytesIO()
        fig.savefig(buffer, format="png", dpi=dpi, metadata=FIGURE_METADATA["png"],
                    **FIGURE_OPTIONS["png"])
        data = buffer.getvalue()
        if self.out is not None:
            path = self.out / f"{name}.png"
            path.write_bytes(data)
            self.files.append(path.name)
            self.md += [f"![{caption}]({path.name})", ""]
        self.md += [f"*{caption}*", ""]
        encoded = base64.b64encode(data).decode("ascii")
        self.html.append(f'<figure><img alt="{html.escape(caption)}" '
                         f'src="data:image/png;base64,{encoded}"><figcaption>'
                         f"{html.escape(caption)}</figcaption></figure>")

    def image(self, name, caption):
        """Show an image file already written beside the report (linked, not embedded)."""
        self.md += [f"![{caption}]({name})", ""]
        self.html.append(f'<figure><img alt="{html.escape(caption)}" src="{html.escape(name)}">'
                         f"<figcaption>{html.escape(caption)}</figcaption></figure>")

    def markdown(self):
        """The Markdown text."""
        return "\n".join(self.md).rstrip() + "\n"

    def html_page(self, title):
        """A self-contained HTML page (figures embedded, no network)."""
        return (f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>"
                f"{html.escape(title)}</title><style>{_STYLE}</style></head><body>"
                + "\n".join(self.html) + "</body></html>\n")
