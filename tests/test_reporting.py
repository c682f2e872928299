"""The shared report helpers: number format, tables, Markdown and HTML documents."""

import math

import matplotlib
import numpy as np
import pytest

from tceas_ctrl.reporting import Document, format_number, html_table, markdown_table

matplotlib.use("Agg")


@pytest.mark.parametrize("value, text", [
    (0.000123456, "0.0001235"), (12, "12"), (np.int64(7), "7"), (np.float64(2.5), "2.5"),
    (math.nan, "-"), (None, "-"), (math.inf, "inf"), (-math.inf, "-inf"), (True, "yes"),
    ("ARSTC", "ARSTC"), (123456.0, "1.235e+05")])
def test_format_number(value, text):
    assert format_number(value) == text


def test_tables_share_cells():
    md = markdown_table(["a", "b"], [[1.23456789, math.nan], ["x<y", 3]])
    assert md.splitlines() == ["| a | b |", "|---|---|", "| 1.235 | - |", "| x<y | 3 |"]
    assert "<td>x&lt;y</td>" in html_table(["a", "b"], [["x<y", 3]])


def test_document_figures_are_reproducible(tmp_path):
    import matplotlib.pyplot as plt
    pages = []
    for _ in range(2):
        fig, ax = plt.subplots()
        ax.plot([0, 1], [0, 1])
        doc = Document(tmp_path)
        doc.heading("Title")
        doc.figure(fig, "line", "a line")
        plt.close(fig)
        pages.append((doc.html_page("t"), (tmp_path / "line.png").read_bytes()))
    assert pages[0] == pages[1]
    assert doc.files == ["line.png"]
    assert doc.markdown().startswith("## Title\n")


def test_an_image_file_is_shown_in_markdown_and_html():
    from tceas_ctrl.reporting import Document
    doc = Document()
    doc.image("figure_06.png", "Figure 6 <errors>")
    assert "![Figure 6 <errors>](figure_06.png)" in doc.markdown()
    page = doc.html_page("t")
    assert '<img alt="Figure 6 &lt;errors&gt;" src="figure_06.png">' in page
    assert "<figcaption>Figure 6 &lt;errors&gt;</figcaption>" in page
