"""The linear report: analysis apart from rendering, and what its tables, prose and figures say."""

import dataclasses
import math
import re

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg

from tceas_ctrl.linear import analytic_loop_system, loop_margins
from tceas_ctrl.linear.maps import margin_map
from tceas_ctrl.linear.margins import NOISE_GAIN
from tceas_ctrl.linear.plots import bode_figure, friction_slope_figure, margin_map_figure
from tceas_ctrl.linear.report import interpretation, render_linear_report
from tceas_ctrl.linear.report_numbers import PLANT_SPEEDS, LinearAnalysis, analyse_linear


def _table(markdown, header_cell):
    """The Markdown table whose header holds `header_cell`, as a list of {header: cell}."""
    lines = markdown.splitlines()
    start = next(i for i, line in enumerate(lines)
                 if line.startswith("|") and f"| {header_cell} |" in line)
    header = [c.strip() for c in lines[start].strip("|").split("|")]
    rows = []
    for line in lines[start + 2:]:
        if not line.startswith("|"):
            break
        rows.append(dict(zip(header, (c.strip() for c in line.strip("|").split("|")))))
    return rows


@pytest.fixture(scope="module")
def analysis(report_summary):
    return report_summary[1]["analysis"]


@pytest.fixture(scope="module")
def markdown(report_dir):
    return (report_dir / "report.md").read_text()


def test_linear_report_is_analysis_then_rendering(analysis, markdown):
    assert isinstance(analysis, LinearAnalysis)
    # rendering the same analysis again gives the same Markdown: nothing is computed in it
    doc = render_linear_report(analysis)          # the fixture's default command
    again = [line for line in doc.markdown().splitlines() if line and not line.startswith("![")]
    written = [line for line in markdown.splitlines() if line and not line.startswith("![")]
    assert again == written
    with pytest.raises(TypeError, match="config = 'x' is not allowed"):
        analyse_linear("x")


def test_the_phase_margin_summary_is_the_tables(analysis, markdown):
    rows = _table(markdown, "PM (deg)")
    values = [float(r["PM (deg)"]) for r in rows if r["PM (deg)"] != "-"]
    found = re.search(r"Over the margin table the phase margin varies between (\S+) and (\S+) "
                      "deg", markdown)
    assert found and float(found[1]) == min(values) and float(found[2]) == max(values)
    # and the analysis' own range, formatted as the table formats it
    lo, hi = analysis.phase_margin_range(analysis.printed_rows())
    assert f"{lo:.6g}" == found[1] and f"{hi:.6g}" == found[2]


def test_identical_open_and_closed_rows_are_one_row(analysis, markdown):
    rows = _table(markdown, "PM (deg)")
    rest, moving = "(0.1, 0.6, 0, 0)", "(0.3, 0.6, 0.2, 0.2)"
    at_rest = [r for r in rows if r["point (qh, qa, wh, wa)"] == rest]
    assert [r["other loop"] for r in at_rest] == ["closed = open", "closed = open"]
    for at in ("uh", "ua"):
        pair = analysis.open_row((0.1, 0.6, 0.0, 0.0), at)
        assert pair.same_as_closed and pair.difference <= pair.tolerance
        assert 0 < pair.tolerance < 1e-3           # a computed resolution, not a constant
        moved = analysis.open_row((0.3, 0.6, 0.2, 0.2), at)
        assert not moved.same_as_closed and moved.difference > moved.tolerance
    assert sorted(r["other loop"] for r in rows if r["point (qh, qa, wh, wa)"] == moving) == \
        ["closed", "closed", "open", "open"]
    assert len(rows) == len(analysis.printed_rows()) == 6
    assert "'closed = open'" in markdown and "finite-difference steps 1e-7 and 1e-6" in markdown


def test_noise_is_no_lower_gain_margin_and_unstable_loops_print_no_margins(analysis, markdown):
    for r in _table(markdown, "PM (deg)"):
        cell = r["lower GM (dB)"]
        # in dB: a fall of at most -20 log10(NOISE_GAIN), below 0 dB
        assert cell in ("-", "none", "none (noise)") or (
            20 * math.log10(NOISE_GAIN) <= float(cell) < 0.0)
        assert r["GM (dB)"] in ("-", "none") or float(r["GM (dB)"]) > 0.0
        assert "inf" not in r["GM (dB)"]
        if cell == "none (noise)":
            assert "is numerical noise" in r["note"] or "are numerical noise" in r["note"]
        if r["note"].startswith("the closed loop is unstable"):
            assert all(r[k] == "-" for k in ("PM (deg)", "delay margin (us)", "GM (dB)"))
    unstable = [row for row in analysis.loops if not row.margins.stable]
    for row in unstable:
        assert row.note.startswith("the closed loop is unstable (a pole at Re s = +")
        assert not row.valid and math.isnan(row.zoh_rate)
    # the small report has unstable rows (its moving point with the other axis open), so the
    # checks above ran; noise margins are tested on a loop built for it (test_robustness.py)
    assert unstable


def test_robustness_table_matches_the_analysis(analysis, markdown):
    rows = _table(markdown, "disk margin alpha")
    assert len(rows) == len(analysis.printed_rows())
    for cells, row in zip(rows, analysis.printed_rows()):
        r = row.robustness
        if not r.stable:
            assert cells["Mt (peak of T)"] == "-"
            continue
        assert float(cells["disk margin alpha"]) == pytest.approx(r.disk_alpha, rel=1e-3)
        assert float(cells["bandwidth of T (Hz)"]) == pytest.approx(r.bandwidth / (2 * math.pi),
                                                                     rel=1e-3)
    assert "Seiler, Packard and Gahinet" in markdown


def test_continuous_and_sampled_margins_in_one_table(analysis, markdown):
    rows = _table(markdown, "PM uh (deg)")
    assert rows[0]["loop"] == "continuous"
    sampled = [r for r in rows if r["loop"].startswith("sampled")]
    assert len(sampled) == len(analysis.sampled)
    for cells, s in zip(sampled, analysis.sampled):
        if not s.stable:
            assert cells["stable"] == "no" and cells["PM uh (deg)"] == "-"
        else:
            assert float(cells["PM uh (deg)"]) == pytest.approx(s.margins["uh"].phase_margin,
                                                                rel=1e-3)
    assert "The sampled loop in discrete time" not in markdown


def test_headings_and_wording(analysis, markdown):
    assert "## Operating points analysed" in markdown
    assert "uh holding at rest (V)" in markdown
    assert "nan" not in markdown.lower().replace("nyquist", "")
    # the plant's poles are said as they are
    for w in PLANT_SPEEDS:
        poles = analysis.plant_poles[w]
        word = "unstable" if poles.real.max() > 1e-9 else "marginally stable" \
            if np.any(np.abs(poles) < 1e-9) else "stable"
        assert f"at {w:g} rad/s {word} (" in markdown
    # the friction slope's negative minimum is the table's
    s = analysis.friction_slopes
    assert s.min() < 0 and f"most negative, {s.min():.4g} N m s/rad" in markdown


def test_no_crossover_in_the_grid_is_said_in_the_interpretation(analysis):
    out_of_grid = loop_margins(analytic_loop_system("h"), np.logspace(-1, 2, 300))
    changed = dataclasses.replace(analysis, analytic_margins={**analysis.analytic_margins,
                                                              "h": out_of_grid})
    text = " ".join(interpretation(changed))
    assert "no gain crossover in the grid [0.1, 100] rad/s" in text
    assert "nan" not in text


def test_bode_figure_in_db_and_hz_with_distinct_references():
    loops = {"L": analytic_loop_system("h"), "analytic L (h)": analytic_loop_system("h"),
             "analytic L (a)": analytic_loop_system("a")}
    fig = bode_figure(loops)
    mag = fig.axes[0]
    assert "dB" in mag.get_ylabel() and "Hz" in fig.axes[1].get_xlabel()
    assert any("rad/s" in ax.get_xlabel() for ax in fig.axes[2:]) or \
        any("rad/s" in c.get_xlabel() for c in mag.child_axes)
    lines = {line.get_label(): line for line in mag.get_lines()}
    refs = [lines["analytic L (h)"], lines["analytic L (a)"]]
    assert (refs[0].get_linestyle(), refs[0].get_marker()) != \
        (refs[1].get_linestyle(), refs[1].get_marker())
    labels = [t.get_text() for t in mag.get_legend().get_texts()]
    assert "analytic L (h)" in labels and "analytic L (a)" in labels
    # |L| = 1 at the crossover: 0 dB there
    m = loop_margins(analytic_loop_system("h"))
    hz = lines["L"].get_xdata()
    db = np.interp(m.gain_crossover / (2 * math.pi), hz, lines["L"].get_ydata())
    assert abs(db) < 0.05


def test_margin_map_figure_has_no_offsets_and_an_outside_legend():
    mmap = margin_map(qh=[0.0, 0.3], speeds=[0.0, 0.1])
    fig = margin_map_figure(mmap)
    FigureCanvasAgg(fig).draw()
    for ax in fig.axes:
        assert ax.yaxis.get_major_formatter().get_offset() == ""
        assert ax.get_legend() is None
    assert len(fig.legends) == 1 and len(fig.legends[0].get_texts()) == 2


def test_friction_slope_figure_is_signed():
    speeds = np.logspace(-4, 1, 50)
    slopes = np.vstack([np.linspace(-5, 5, 50), np.linspace(10, -10, 50)])
    fig = friction_slope_figure(speeds, slopes)
    ax = fig.axes[0]
    assert ax.get_yscale() == "symlog"
    assert min(np.min(line.get_ydata()) for line in ax.get_lines()) < 0


def test_csv_rows_hold_no_margins_of_unstable_loops():
    import control as ct
    from tceas_ctrl.linear import analytic_loop
    from tceas_ctrl.linear.maps import MarginMap
    from tceas_ctrl.linear.margins import loop_robustness
    from tceas_ctrl.linear.report_numbers import LoopRow
    L = ct.ss(ct.tf([10.0], [1.0, -1.0, 0.0]))           # closed loop s^2 - s + 10: unstable
    m = loop_margins(L)
    assert m.delay_margin < 0                             # what must not be printed
    row = LoopRow((0.1, 0.6, 0.0, 0.0), "uh", "open", m, loop_robustness(L), math.nan)
    csv = row.csv_row(analytic_loop())
    assert math.isnan(csv["delay_margin_us"]) and math.isnan(csv["phase_margin_deg"])
    assert math.isnan(csv["disk_alpha"]) and not csv["stable"]
    assert csv["note"].startswith("the closed loop is unstable")
    mmap = MarginMap("ARSTC", np.array([0.1]), np.array([0.0]), 0.6, "closed",
                     {"uh": [[m]]})
    (only,) = mmap.rows()
    assert math.isnan(only["delay_margin"]) and only["note"] == m.note


def test_the_report_of_your_controller_leaves_out_only_the_papers_parts(tmp_path):
    from tceas_ctrl.linear.report import linear_report
    from tceas_ctrl.linear.report_numbers import LinearReportConfig
    from tceas_ctrl.params import ControllerGains
    cfg = LinearReportConfig(controller="user_controllers:make_pd",
                             points=[(0.1, 0.6, 0.0, 0.0)], qh_grid=[0.1], speeds=[0.0])
    summary = linear_report(tmp_path, cfg, command="test")
    a = summary["analysis"]
    assert a.analytic is None and a.sampled == [] and a.loop_damping is None
    assert "sampled_margins.csv" not in summary["files"]
    rows = summary["margins"]
    assert len(rows) == 4 and all(math.isnan(r["analytic_crossover_rad_s"]) for r in rows)
    # the PD's margins, computed as for the paper's loops
    closed = [r for r in rows if r["other_loop"] == "closed"]
    assert all(70.0 < r["phase_margin_deg"] < 85.0 for r in closed)
    report = (tmp_path / "report.md").read_text()
    assert "The controller is yours (user_controllers:make_pd)" in report
    assert "Continuous and sampled loop" not in report and "exact-cancellation loop (spec" \
        in report
    assert "needs at least" in report and "Gains k1" not in report
    with pytest.raises(ValueError, match=r"gains are given but the controller is "
                                         r"'user_controllers:make_pd'"):
        LinearReportConfig(controller="user_controllers:make_pd",
                           gains=ControllerGains().scaled(0.5))
    with pytest.raises(ValueError, match=r"module 'nowhere' cannot be imported"):
        LinearReportConfig(controller="nowhere:make")


def test_a_spread_below_the_resolution_is_not_blown_up(analysis):
    resolution = analysis.phase_resolution
    assert 0.0 < resolution < 0.1
    fig = margin_map_figure(analysis.margin_map, resolution=resolution)
    FigureCanvasAgg(fig).draw()
    pm_axes = fig.axes[:2]
    for ax in pm_axes:
        values = np.concatenate([line.get_ydata() for line in ax.get_lines()])
        values = values[np.isfinite(values)]
        low, high = ax.get_ylim()
        if np.ptp(values) < 2 * resolution:            # drawn on +-resolution, and says so
            assert high - low == pytest.approx(2 * resolution)
            assert "spread below the resolution" in ax.get_title()
        else:
            assert "spread below" not in ax.get_title()


def test_the_analysis_shows_its_progress(capsys):
    from tceas_ctrl.linear.report_numbers import LinearReportConfig
    cfg = LinearReportConfig(controller="user_controllers:make_pd",
                             points=[(0.1, 0.6, 0.0, 0.0)], qh_grid=[0.1, 0.2], speeds=[0.0])
    analyse_linear(cfg, progress=True)
    err = capsys.readouterr().err
    assert "3/3 steps" in err and "margin map" in err
    analyse_linear(cfg)
    assert capsys.readouterr().err == ""


def test_the_span_floor_of_a_flat_panel():
    from matplotlib.figure import Figure
    from tceas_ctrl.linear.plots import _floor_span
    ax = Figure().subplots()
    ax.plot([0, 1, 2], [78.001, 78.002, 78.0015])
    assert _floor_span(ax, np.array([78.001, 78.002, 78.0015, np.nan]), 0.01)
    assert ax.get_ylim() == pytest.approx((78.0015 - 0.01, 78.0015 + 0.01))
    assert not _floor_span(ax, np.array([70.0, 78.0]), 0.01)
    assert not _floor_span(ax, np.array([78.0, 78.001]), None)
