"""The linear analysis report: ``tceas-ctrl linear-report --out DIR``.

Analysis apart from rendering:
:func:`~tceas_ctrl.linear.report_numbers.analyse_linear` computes every
number of the report into a
:class:`~tceas_ctrl.linear.report_numbers.LinearAnalysis`; :func:`render_linear_report`
writes it into a :class:`~tceas_ctrl.reporting.Document`, a small function per
section, every sentence of its prose computed from that dataclass, from the
same rows its tables print; :func:`linear_report` analyses, renders and
writes ``report.html`` (self-contained, figures embedded, opens offline),
``report.md`` (figures as PNG files beside it) and the tables as CSV:
operating points, margins per point and loop-breaking point, the margin
map, the friction's local slope, the sampled loop's margins.
"""

import csv
import json
import math

import numpy as np

from .. import __version__
from ..outputs import finish, prepare, writer
from ..reporting import Document, format_number as _f
from .margins import DEFAULT_OMEGA, NOISE_GAIN
from .plots import (bode_figure, friction_slope_figure, margin_map_figure, nyquist_figure,
                    plant_bode_figure, singular_values_figure)
from .report_numbers import LinearReportConfig, RESOLUTION_STEPS, analyse_linear

__all__ = ["render_linear_report", "interpretation", "linear_report"]


def _write_csv(path, rows):
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def _point_label(p):
    return "(" + ", ".join(f"{v:g}" for v in p) + ")"


def _labels(row, a):
    """A margin-table row's first cells; 'closed = open' where one row stands for both."""
    merged = row.other == "closed" and a.open_row(row.point, row.break_at).same_as_closed
    return [_point_label(row.point), row.break_at, "closed = open" if merged else row.other]


def _db(factor):
    """A gain factor in dB; 0 and inf (a disk margin alpha >= 2) as -inf and inf dB."""
    if factor <= 0.0:
        return -math.inf
    return math.inf if math.isinf(factor) else 20.0 * math.log10(factor)


def _margin_cells(row):
    """The margin table's cells of `row` after its labels: numbers, then a note."""
    m = row.margins
    if m.note:
        return ["-"] * 7 + [row.note]
    noise = m.lower_gain_margin_note if m.noise_gains else ""
    lower = (_f(_db(m.lower_gain_margin), 4) if m.lower_gain_margin > 0 else
             "none (noise)" if m.noise_gains else "none")
    upper = _f(_db(m.gain_margin), 4) if math.isfinite(m.gain_margin) else "none"
    return [_f(m.gain_crossover / (2 * math.pi), 6), _f(m.gain_crossover, 6),
            _f(m.phase_margin, 6), _f(1e6 * m.delay_margin), upper, lower,
            _f(row.zoh_rate / 1e3), f"lower GM {noise}" if noise else ""]


def _robustness_cells(row):
    r = row.robustness
    if not r.stable:
        return ["-"] * 6 + ["unstable: no margins (see the margin table)"]
    peaks = [_f(v) + (" (end)" if name in r.at_edge else "")     # a supremum at the grid's end
             for name, v in (("ms", r.ms), ("mt", r.mt), ("disk", r.disk_alpha))]
    return [*peaks, f"[{_f(_db(r.disk_gain[0]), 4)}, {_f(_db(r.disk_gain[1]), 4)}]",
            _f(r.disk_phase), _f(r.bandwidth / (2 * math.pi)), ""]


def _poles_sentence(speed, poles):
    real = np.sort(poles.real)
    at_zero = int(np.sum(np.abs(poles) < 1e-9))
    zeros = "one pole" if at_zero == 1 else f"{at_zero} poles"
    unstable = poles[poles.real > 1e-9]
    if unstable.size:
        listed = ", ".join(f"{z.real:+.3g}{z.imag:+.3g}j" if abs(z.imag) > 1e-12 else
                           f"{z.real:+.3g}" for z in unstable)
        return (f"at {speed:g} rad/s unstable ({'a pole' if unstable.size == 1 else 'poles'} "
                f"at s = {listed} 1/s)")
    if at_zero:
        return (f"at {speed:g} rad/s marginally stable ({zeros} at s = 0, the "
                f"others with real parts up to {real[real < -1e-9].max():.3g} 1/s)"
                if np.any(real < -1e-9) else f"at {speed:g} rad/s: all poles at s = 0")
    return f"at {speed:g} rad/s stable (real parts up to {real.max():.3g} 1/s)"


def _render_operating_points(doc, a):
    doc.heading("Operating points analysed")
    doc.para("The frozen points analysed below (the loop tracks a ramp through (q, qdot) with "
             "zero error, so the speeds need not be zero), with the voltages that hold the "
             "plant at rest at their angles (control.find_operating_point on the plant with "
             "its friction, result checked).")
    doc.table(["qh (rad)", "qa (rad)", "wh (rad/s)", "wa (rad/s)", "uh holding at rest (V)",
               "ua holding at rest (V)"],
              [[r["qh"], r["qa"], r["wh"], r["wa"], _f(r["uh_hold"]), _f(r["ua_hold"])]
               for r in a.operating_points])


def _merged_note(a):
    """What 'closed = open' means and how many pairs it merged, at the computed resolution."""
    merged = [r for r in a.loops if r.other == "open" and r.same_as_closed]
    if not merged:
        return ("No loop with the other axis open equals the one with it closed to within the "
                "linearization's resolution: both are printed.")
    tolerances = [r.tolerance for r in a.rows(other="open")]
    largest = max(r.difference for r in merged)
    steps = [f"{x:g}".replace("e-0", "e-") for x in RESOLUTION_STEPS]       # 1e-7, not 1e-07
    return (f"'closed = open': the loop transfer with the other axis open equals the one with "
            f"it closed to within the linearization's resolution, so one row stands for both "
            f"({len(merged)} of {len(a.rows(other='open'))} pairs). The resolution is computed "
            "at each point: the largest relative change of L over the grid between "
            f"finite-difference steps {steps[0]} and {steps[1]} (here {_f(min(tolerances), 2)} to "
            f"{_f(max(tolerances), 2)}); "
            + ("the merged pairs are identical." if largest == 0 else
               f"the merged pairs differ by at most {_f(largest, 2)} (relative)."))


def _render_margins(doc, a):
    doc.heading("Margins per axis and loop-breaking point")
    doc.table(["point (qh, qa, wh, wa)", "break at", "other loop", "crossover (Hz)",
               "crossover (rad/s)", "PM (deg)", "delay margin (us)", "GM (dB)",
               "lower GM (dB)",
               f"ZOH rate for PM {a.config.remaining_phase_margin:g} deg (kHz)", "note"],
              [[*_labels(r, a), *_margin_cells(r)] for r in a.printed_rows()])
    doc.items([
        _merged_note(a),
        "Margins are computed on the state-space model: its frequency response on a "
        f"grid of {DEFAULT_OMEGA.size} frequencies over [{DEFAULT_OMEGA[0]:g}, "
        f"{DEFAULT_OMEGA[-1]:g}] rad/s, each crossing refined by root finding on L(jw), "
        "cross-checked against control.stability_margins on the same response (a "
        "transfer-function conversion of the linearized loop is avoided). A loop whose "
        "closed loop is unstable has no margins (its pole is given); a loop with no gain "
        "crossover in the grid says so.",
        "GM (dB): how far the loop gain may rise before the loop goes unstable, at a "
        "phase crossover where |L| < 1; 'none': no such crossover (the gain may rise "
        "without bound in the linear loop). Lower GM (dB, negative): how far it may fall, "
        "at a phase crossover where |L| > 1; 'none': no phase crossover with |L| > 1. "
        f"Falls of more than {-20 * math.log10(NOISE_GAIN):g} dB come from a phase grazing "
        "-180 deg where |L| is huge and are beyond the linearization's accuracy: 'none "
        "(noise)', their value in the note."])


def _render_robustness(doc, a):
    doc.heading("Sensitivity peaks, disk margins and bandwidth", 3)
    doc.table(["point (qh, qa, wh, wa)", "break at", "other loop", "Ms (peak of S)",
               "Mt (peak of T)", "disk margin alpha", "disk gain interval (dB)",
               "disk phase (+- deg)", "bandwidth of T (Hz)", "note"],
              [[*_labels(r, a), *_robustness_cells(r)] for r in a.printed_rows()])
    doc.para("S = 1/(1 + L), T = L/(1 + L), peaks on the same grid, refined between "
             "neighbours. The balanced disk margin (skew 0) is alpha = 1/max|S - 1/2| "
             "(Seiler, Packard and Gahinet, 'An introduction to disk margins', IEEE Control "
             "Systems Magazine 40(5), 2020): the loop stays stable under any gain change "
             "alone in [(2 - alpha)/(2 + alpha), (2 + alpha)/(2 - alpha)] (given in dB, "
             "20 log10 of those factors), any phase change "
             "alone within +-2 atan(alpha/2), and any joint change inside the disk those "
             "bound. Bandwidth: the lowest frequency where |T| falls below -3 dB. '(end)': "
             "found at the grid's end, the supremum is approached there (|S| tends to 1 as "
             "the frequency grows for a strictly proper loop), not reached inside.")


def _at_rest_cells(margins):
    """Crossover, PM and delay margin per input; a note, or dashes, where there are none."""
    out = []
    for at in ("uh", "ua"):
        m = margins[at]
        out += (["-"] * 3 if m is None else [m.note, "-", "-"] if m.note else
                [_f(m.gain_crossover / (2 * math.pi)), _f(m.phase_margin),
                 _f(1e6 * m.delay_margin)])
    return out


def _render_sampled(doc, a):
    qh0, qa0 = a.config.points[0][:2]
    doc.heading(f"Continuous and sampled loop at qh = {qh0:g}, qa = {qa0:g} rad, at rest", 3)
    continuous = a.continuous_at_rest
    rows = [["continuous", "-", "-", "yes" if all(m.stable for m in continuous.values())
             else "no", *_at_rest_cells(continuous)]]
    rows += [["sampled (exact, z)", _f(s.rate / 1e3), s.delay, "yes" if s.stable else "no",
              *(_at_rest_cells(s.margins) if s.stable else
                ["unstable: no margins"] + ["-"] * 5)] for s in a.sampled]
    doc.table(["loop", "rate (kHz)", "delay (samples)", "stable", "crossover uh (Hz)",
               "PM uh (deg)", "delay margin uh (us)", "crossover ua (Hz)", "PM ua (deg)",
               "delay margin ua (us)"], rows)
    doc.para("The sampled rows: the linearized plant (with friction) discretized with the "
             "zero-order hold, the digital controller linearized at its samples with the delay "
             "as its delay line (z^-d), exact sampled angles and speeds, margins on the unit "
             "circle up to the Nyquist frequency. The loop is stable from "
             f"{a.critical_rates[0] / 1e3:.4g} kHz without delay and from "
             f"{a.critical_rates[1] / 1e3:.4g} kHz with one sample of delay (the lowest rate "
             "at which every closed-loop pole lies inside the unit circle, by bisection).")


def _render_crosscheck(doc, a):
    doc.heading("Cross-check against the exact-cancellation loop (spec section 12)")
    rows = []
    for at, axis in (("uh", "h"), ("ua", "a")):
        worst_w, worst_pm = a.crosscheck(at)
        ref, rob = a.analytic[axis], a.analytic_robustness[axis]
        rows.append([at, _f(ref["crossover"], 6), _f(ref["phase_margin"], 5),
                     _f(1e6 * ref["delay_margin"]), _f(rob.disk_alpha), _f(rob.mt),
                     _f(rob.bandwidth / (2 * math.pi)), f"{worst_w:.2e}", f"{worst_pm:.2e}"])
    doc.table(["loop", "analytic crossover (rad/s)", "analytic PM (deg)",
               "analytic delay margin (us)", "analytic disk alpha", "analytic Mt",
               "analytic bandwidth (Hz)", "largest relative crossover difference",
               "largest PM difference (deg)"], rows)
    doc.para("The differences are over the rows above with the other loop closed and valid "
             "margins.")


def _render_friction(doc, a):
    doc.heading("The friction's local slope")
    slopes = a.friction_slopes
    doc.table(["speed (rad/s)", "dTfh/dwh (N m s/rad)", "dTfa/dwa (N m s/rad)"],
              [[w, _f(slopes[0, k]), _f(slopes[1, k])] for k, w in enumerate(a.friction_speeds)])
    doc.figure(friction_slope_figure(*a.figures["friction"]), "friction_slope",
               "The friction's local slope against speed, signed (symmetric-log axis): "
               "negative, shaded, in the Stribeck region")


def _render_figures(doc, a):
    f = a.figures
    doc.heading(f"Loop transfers at {f['point_label']}")
    doc.figure(bode_figure(f["loops"]), "bode",
               "Bode plot of the loop transfers (magnitude in dB, frequency in Hz, rad/s on "
               "top), crossover and phase margin marked; the analytic loops dashed and "
               "dash-dotted with markers")
    doc.figure(nyquist_figure({k: v for k, v in f["loops"].items()
                               if not k.startswith("analytic")}),
               "nyquist", "Nyquist curves near -1 (dashed: negative frequencies)")
    doc.figure(singular_values_figure(f["mimo"]), "singular_values",
               "Singular values of the 2x2 loop L, its sensitivity S and complementary "
               "sensitivity T")
    qh_p, qa_p = f["plant_angles"]
    doc.figure(plant_bode_figure({f"speed {w:g} rad/s": P for w, P in f["plants"].items()}),
               "plant_bode", f"Open-loop plant with friction, at rest and moving "
                             f"(qh = {qh_p:g}, qa = {qa_p:g} rad)")
    doc.heading("Margin map over operating points")
    resolution = a.phase_resolution
    doc.figure(margin_map_figure(a.margin_map, resolution=resolution), "margin_map",
               "Phase and delay margins over qh and axis speed (gaps: unstable or no "
               "crossover in the grid); a panel whose spread is below the phase margins' "
               f"numerical resolution ({resolution:.2g} deg: the two linearizations' largest "
               "difference of L, as an angle) is drawn on that span")


def render_linear_report(analysis, out=None, command="tceas-ctrl linear-report"):
    """The report as a :class:`~tceas_ctrl.reporting.Document`, computing nothing.

    Parameters
    ----------
    analysis : LinearAnalysis
        From :func:`~tceas_ctrl.linear.report_numbers.analyse_linear`.
    out : pathlib.Path, optional
        Where the figures' PNG files go (None: in the HTML only).
    command : str, optional
        Recorded in the report.

    Returns
    -------
    tceas_ctrl.reporting.Document
        ``.markdown()`` is ``report.md``, ``.html_page(title)`` ``report.html``.
    """
    doc, cfg = Document(out), analysis.config
    doc.heading(f"Linear analysis of the {cfg.controller} loop", 1)
    if cfg.paper:
        doc.para(f"Command: {command}. tceas-ctrl {__version__}. Gains k1 = {cfg.gains.k1}, "
                 f"k2 = {cfg.gains.k2}, k2s = {cfg.gains.k2s}.")
        sections = (_render_operating_points, _render_margins, _render_robustness,
                    _render_sampled, _render_crosscheck, _render_friction, _render_figures)
    else:
        doc.para(f"Command: {command}. tceas-ctrl {__version__}. The controller is yours "
                 f"({cfg.controller}), linearized as built with the rest of the loop. Not "
                 "analysed for it: the exact-cancellation loop (spec section 12) and the "
                 "sampled loop, which are the paper's law's and its digital form's.")
        sections = (_render_operating_points, _render_margins, _render_robustness,
                    _render_friction, _render_figures)
    for section in sections:
        section(doc, analysis)
    doc.heading("Interpretation")
    doc.items(interpretation(analysis))
    return doc


def _map_phase_margins(a):
    """The phase margins of the margin map's loops that have margins, and its number of loops."""
    rows = [m for at in a.margin_map.margins for row in a.margin_map.margins[at] for m in row]
    return [m.phase_margin for m in rows if not m.note], len(rows)


def _analytic_clause(a):
    worst_w = max(a.crosscheck(at)[0] for at in ("uh", "ua"))
    h, v = a.analytic["h"], a.analytic["a"]
    return (f"The controller cancels the model, so the linearized loop is the analytic one: "
            f"crossover {h['crossover']:.0f} rad/s ({h['crossover'] / (2 * math.pi):.0f} Hz) "
            f"vertical and {v['crossover']:.0f} rad/s ({v['crossover'] / (2 * math.pi):.0f} Hz)"
            f" horizontal, phase margin {h['phase_margin']:.1f} and {v['phase_margin']:.1f} "
            f"deg; the linearized crossovers differ from it by at most {worst_w:.1e} "
            "(relative). ")


def _range_clause(a):
    """The phase-margin ranges of the margin table and map, and their loops without margins."""
    printed = a.printed_rows()
    invalid = [r for r in printed if not r.valid]
    if len(invalid) < len(printed):
        lo, hi = a.phase_margin_range(printed)
        text = (f"Over the margin table the phase margin varies between {_f(lo, 6)} and "
                f"{_f(hi, 6)} deg")
    else:
        text = "No loop of the margin table has valid margins"
    held = sum(bool(r.cause) for r in invalid)
    if invalid:
        text += (f"; {len(invalid)} of its {len(printed)} rows have none ("
                 + "; ".join(sorted({r.margins.note.split(' (')[0] for r in invalid}))
                 + (", all with the other axis open" if {r.other for r in invalid} == {"open"}
                    else "")
                 + (f", {held} of them from the held axis' own unstable mode" if held else "")
                 + ")")
    pm, n = _map_phase_margins(a)
    if pm:
        text += (f"; over the margin map (margin_map.csv) between {_f(min(pm), 6)} and "
                 f"{_f(max(pm), 6)} deg")
    return text + (f", {n - len(pm)} of its {n} loops without margins" if n > len(pm) else "")


def _valid_sentences(valid):
    """The delay and disk margins of the table's loops with margins (`valid`, not empty)."""
    worst = min(valid, key=lambda r: r.margins.delay_margin)
    best = max(valid, key=lambda r: r.margins.delay_margin)
    delay = (f"The delay margins of the table range from {_f(1e6 * worst.margins.delay_margin)}"
             f" us (broken at {worst.break_at}, point {_point_label(worst.point)}) to "
             f"{_f(1e6 * best.margins.delay_margin)} us: a loop delay of "
             f"{_f(1e6 * worst.margins.delay_margin)} us destabilises the "
             f"{'vertical' if worst.break_at == 'uh' else 'horizontal'} axis.")
    alphas = [r.robustness.disk_alpha for r in valid]
    bandwidths = [b for b in (r.robustness.bandwidth for r in valid) if np.isfinite(b)]
    band = (f"{_f(min(bandwidths) / (2 * math.pi))} to {_f(max(bandwidths) / (2 * math.pi))} Hz"
            if bandwidths else "not found on the frequency grid")
    weakest = min(valid, key=lambda r: r.robustness.disk_alpha).robustness
    return [delay, f"The balanced disk margins are alpha = {_f(min(alphas))} to "
            f"{_f(max(alphas))}: every loop tolerates a gain change alone in "
            f"[{_f(_db(weakest.disk_gain[0]), 4)}, {_f(_db(weakest.disk_gain[1]), 4)}] dB, a "
            "phase change alone "
            f"of +-{_f(weakest.disk_phase)} deg, or a joint change inside that disk; Mt is at "
            f"most {_f(max(r.robustness.mt for r in valid))} and the closed-loop bandwidth is "
            f"{band}."]


def _zoh_sentence(a):
    missing = [ax for ax in "ha" if a.analytic_margins[ax].note]
    if missing:
        return ("The zero-order-hold rate is not computed for the "
                + " and ".join("vertical" if ax == "h" else "horizontal" for ax in missing)
                + " analytic loop: "
                + "; ".join(a.analytic_margins[ax].note for ax in missing) + ".")
    need = {ax: "more phase margin than the loop has" if math.isinf(r) else
            f"at least {r / 1e3:.3g} kHz" for ax, r in a.analytic_zoh_rates.items()}
    dm = min(a.analytic[ax]["delay_margin"] for ax in "ha")
    return (f"Keeping {a.config.remaining_phase_margin:g} deg of phase margin with a "
            f"zero-order hold (its delay approximated by half a period) needs "
            f"{need['h']} (vertical) and {need['a']} (horizontal); the exact "
            f"discrete-time loop is stable from {a.critical_rates[0] / 1e3:.4g} kHz without "
            f"delay and {a.critical_rates[1] / 1e3:.4g} kHz with one sample. A 1 kHz "
            "zero-order hold (about 500 us of delay) would "
            + ("exceed" if 500e-6 > dm else "stay within")
            + f" the smaller analytic delay margin, {1e6 * dm:.0f} us.")


def _table_zoh_sentence(a, valid):
    """The zero-order-hold rate that the table's loops need (a controller of yours)."""
    rates = [r.zoh_rate for r in valid if np.isfinite(r.zoh_rate)]
    if not rates:
        return ("The zero-order-hold rate is not computed: no loop of the table has the "
                "margins it is computed from.")
    worst = max((r for r in valid if np.isfinite(r.zoh_rate)), key=lambda r: r.zoh_rate)
    return (f"Keeping {a.config.remaining_phase_margin:g} deg of phase margin with a "
            f"zero-order hold (its delay approximated by half a period) needs at least "
            f"{worst.zoh_rate / 1e3:.3g} kHz, "
            f"for the loop broken at {worst.break_at} at point {_point_label(worst.point)}.")


def _friction_sentence(a):
    s = a.friction_slopes
    k_min = int(np.argmin(s.min(axis=0)))
    axis_min = int(np.argmin(s[:, k_min]))
    poles = "; ".join(_poles_sentence(w, p) for w, p in a.plant_poles.items())
    qh0, qa0 = a.config.points[0][:2]
    text = (f"The friction's slope is {s[0, 0]:.4g} and {s[1, 0]:.4g} N m s/rad at rest "
            f"(vertical, horizontal) and {s[0, -1]:.3g} and {s[1, -1]:.3g} at "
            f"{a.friction_speeds[-1]:g} rad/s")
    if s.min() < 0:
        text += (f"; it is most negative, {s[axis_min, k_min]:.4g} N m s/rad, at "
                 f"{a.friction_speeds[k_min]:g} rad/s "
                 f"({'vertical' if axis_min == 0 else 'horizontal'}, the Stribeck region)")
    text += (f". The open-loop plant with friction (qh = {qh0:g}, qa = {qa0:g} rad, both axes "
             f"at the speed) is {poles}")
    if a.loop_damping is not None:
        text += (f". Beside the damping the loop imposes ((k1 + k2 + k2s) M_ii = "
                 f"{a.loop_damping[0]:.2g} and {a.loop_damping[1]:.2g} N m s/rad) these slopes "
                 f"are at most {max(np.abs(s[i]).max() / a.loop_damping[i] for i in (0, 1)):.1e}"
                 " of it")
    pm = _map_phase_margins(a)[0]
    if pm:          # the speeds' whole effect on the margins, from the map's range
        text += (f"; over the margin map, speeds included, the phase margin spans "
                 f"{_f(max(pm) - min(pm), 3)} deg")
    return text + "."


def interpretation(analysis):
    """The report's conclusions, each sentence computed from `analysis`.

    Parameters
    ----------
    analysis : LinearAnalysis
        From :func:`~tceas_ctrl.linear.report_numbers.analyse_linear`.

    Returns
    -------
    list of str
    """
    valid = [r for r in analysis.printed_rows() if r.valid]
    lead = _analytic_clause(analysis) if analysis.config.paper else ""
    return ([lead + _range_clause(analysis) + "."]
            + (_valid_sentences(valid) if valid else [])
            + [_zoh_sentence(analysis) if analysis.config.paper
               else _table_zoh_sentence(analysis, valid),
               _friction_sentence(analysis)])


@writer
def linear_report(out, config=None, command="tceas-ctrl linear-report", progress=False):
    """Write the linear analysis report to `out`: analyse, then :func:`render_linear_report`.

    Parameters
    ----------
    out : str or path
        Output directory (created; marked complete in its manifest at the end).
    config : LinearReportConfig, optional
    command : str, optional
        Recorded in the report.
    progress : bool, optional
        A progress bar on stderr (the analysis takes a minute or two).

    Returns
    -------
    dict
        ``files`` written, the computed ``margins`` rows (as in
        ``margins.csv``) and the ``analysis``
        (:class:`~tceas_ctrl.linear.report_numbers.LinearAnalysis`).

    Raises
    ------
    ValueError
        If `out` cannot be written (see :func:`tceas_ctrl.outputs.prepare`).
    """
    cfg = config or LinearReportConfig()
    out = prepare(out, command)
    analysis = analyse_linear(cfg, progress=progress)
    doc = render_linear_report(analysis, out, command)
    slopes = analysis.friction_slopes
    tables = {"operating_points.csv": analysis.operating_points,
              "margins.csv": [r.csv_row(analysis.analytic) for r in analysis.loops],
              "friction_slope.csv": [{"speed": w, "slope_h": slopes[0, k], "slope_a": slopes[1, k]}
                                     for k, w in enumerate(analysis.friction_speeds)],
              "margin_map.csv": analysis.margin_map.rows(),
              "sampled_margins.csv": [r.csv_row() for r in analysis.sampled]}
    # a controller of yours has no sampled rows: no empty table
    tables = {name: rows for name, rows in tables.items() if rows}
    for name, rows in tables.items():
        _write_csv(out / name, rows)
    (out / "report.md").write_text(doc.markdown())
    (out / "report.html").write_text(doc.html_page("Linear analysis"))
    (out / "config.json").write_text(json.dumps(cfg.to_dict(), indent=2))
    files = doc.files + ["report.md", "report.html", "config.json", *tables]
    finish(out, files)
    return {"files": files, "margins": tables["margins.csv"], "analysis": analysis}
