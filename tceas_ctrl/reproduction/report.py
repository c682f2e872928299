"""The reproduction's report and tables, rendered from :mod:`~tceas_ctrl.reproduction.analysis`.

``report.md`` is written by :func:`render_reproduction_report` from a
:class:`~tceas_ctrl.reproduction.analysis.ReportNumbers` (small section renderers on
:class:`tceas_ctrl.reporting.Document`); tables 1-4 and the comparison are
written as CSV and Markdown.
"""

import csv

from ..reporting import Document, format_number as _g, markdown_table as _md_table
from .analysis import TIE, _METRICS, analyse_report, check_claims, figure_stem, table_rows
from .figures import scaled_unit
from .paper import AXES, CONTROLLERS, FIGURES, PAPER_TABLES, TABLE_RUNS

__all__ = ["write_tables", "write_comparison", "render_reproduction_report",
           "write_reproduction_report"]


def write_tables(results, out_dir, scenario="road"):
    """Write ``table_N.csv`` and ``table_N.md`` (our values, the paper's layout)."""
    written = []
    for number, (reference, axis) in TABLE_RUNS.items():
        rows = table_rows(results, number, scenario)
        stem = f"table_{number}" if scenario == "road" else f"table_{number}_{scenario}"
        with open(out_dir / f"{stem}.csv", "w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow(["Indexes (mrad)", *_METRICS])
            for c in rows:
                writer.writerow([c, *(repr(v) for v in rows[c])])
        title = (f"Table {number}. Performance evaluation indicators of the {AXES[axis]} "
                 f"subsystem, {reference} tracking ({scenario}; mrad)")
        md = _md_table(["Indexes (mrad)", *_METRICS],
                       [[c, *(_g(v) for v in rows[c])] for c in rows])
        (out_dir / f"{stem}.md").write_text(f"{title}\n\n{md}\n")
        written += [f"{stem}.csv", f"{stem}.md"]
    return written


def write_comparison(results, out_dir, scenario="road"):
    """Write ``comparison.csv`` (ours beside the paper's) and ``claims.csv``."""
    with open(out_dir / "comparison.csv", "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["table", "axis", "reference", "controller", "metric", "ours_mrad",
                         "paper_mrad", "ratio"])
        for number, (reference, axis) in TABLE_RUNS.items():
            ours = table_rows(results, number, scenario)
            for c in ours:
                for k, m in enumerate(_METRICS):
                    if c not in PAPER_TABLES[number]:          # yours: the paper has none
                        writer.writerow([number, AXES[axis], reference, c, m,
                                         f"{ours[c][k]:.4g}", "", ""])
                        continue
                    paper = PAPER_TABLES[number][c][k]
                    writer.writerow([number, AXES[axis], reference, c, m, f"{ours[c][k]:.4g}",
                                     paper, f"{ours[c][k] / paper:.3g}"])
    with open(out_dir / "claims.csv", "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["claim", "paper", "ours", "detail"])
        for c in check_claims(results, scenario):
            writer.writerow([c["claim"], {True: "yes", False: "no", None: "figures"}[c["paper"]],
                             c["ours"], c["detail"]])
    return ["comparison.csv", "claims.csv"]


def _pair(values, digits=4):
    return "(" + ", ".join(_g(v, digits) for v in values) + ")"


def _solver_text(solver):
    atol = ", ".join(f"{k} {v:g}" for k, v in solver["atol"].items())
    return (f"{solver['method']} with a {solver['jacobian']} Jacobian, rtol "
            f"{solver['rtol']:g}, absolute tolerances {atol} (estimates per unit of Gamma)")


def _render_header(doc, n):
    doc.heading("Reproduction of Yuan et al. (2025), section 4: figures "
                f"{min(FIGURES)}-{max(FIGURES)}, tables {min(TABLE_RUNS)}-{max(TABLE_RUNS)}", 1)
    doc.para(f"Command: `{n.command}`  \ntceas-ctrl {n.version}, {n.runs} runs of {n.T:g} s "
             f"on {n.jobs} worker process(es): {n.wall:.1f} s elapsed (wall clock) in all. "
             f"Each run's own wall time, from building its loop to the end of its "
             f"simulation in its worker, added over the {n.runs} runs: "
             f"{n.runs_wall_summed:.1f} s (a sum over parallel workers, so it can exceed the "
             "elapsed time; it is not processor time).")


def _render_setup(doc, n):
    doc.heading("What was run")
    axles = ", ".join(f"{x:+g}" for x in n.axle_positions)
    items = [
        "The paper's three controllers (ARSTC, ARSC, ARC) with the paper's gains (k1 = "
        f"{_pair(n.gains['k1'])}, k2 = {_pair(n.gains['k2'])}, k2s = {_pair(n.gains['k2s'])} "
        f"1/s, vertical and horizontal), on its two commands (positioning, servo; {n.T:g} s; "
        f"the paper's is {n.paper_T:g} s), on the model of the paper restated in "
        "docs/spec/MODEL.md, in an ideal continuous-time simulation.",
        f"Disturbance (**road** scenario, the tables): ISO 8608 class {n.road_class} road at "
        f"{n.speed_kmh:g} km/h, seed {n.seed}, {n.harmonics} harmonics per track over "
        f"{n.band[0]:g}-{n.band[1]:g} cycles/m, left/right coherence {n.coherence:g}; the "
        f"vehicle model of `tceas_ctrl.model.vehicle` ({n.wheels} wheels, "
        f"{n.vehicle_mass / 1e3:g} t, pitch inertia {n.pitch_inertia:.3g} kg m^2, axles at "
        f"{axles} m from the centre of gravity; the remaining values are stated "
        "assumptions) and the d'Alembert mount loads of `tceas_ctrl.model.mount_loads`. "
        f"Actuator modelling errors: largest |fc|, |fs| in the runs {n.actuator_error_peak:g} "
        "N m.",
        "**ideal** scenario: no disturbance at all (friction is the only uncertainty).",
        f"`theta_hat(0) = {_pair(n.theta_hat0)}`: the paper does not give it; with zero "
        "friction knowledge ARSTC starts as ARSC and whatever it compensates it has learned.",
        f"Solver: {_solver_text(n.solver)}, output grid {1e3 * n.dt:g} ms; metrics on that "
        "grid over the whole run, compiled engine (`tceas_ctrl.compile_loop`). How much "
        "tightening the tolerances moves the metrics is measured by "
        "`benchmarks/bench_solvers.py`, not in this run.",
        "The paper's own co-simulation (RecurDyn multibody + Simulink, calibrated "
        "disturbance from unpublished measurements) is not available; nothing here is "
        "fitted to its numbers."]
    doc.items(items)
    if n.T <= n.servo_switch:
        doc.para(f"**Short horizon.** T = {n.T:g} s ends before {n.servo_switch:g} s, where "
                 "the servo command departs from the positioning one: tables 3 and 4 repeat "
                 "tables 1 and 2, and nothing here says anything about servo tracking.")


def _render_tables(doc, n):
    doc.heading("Tables 1-4: ours beside the paper's")
    doc.para("Ratio = ours / paper. Values in mrad.")
    for number, (reference, axis) in TABLE_RUNS.items():
        ours, paper = n.tables[number], PAPER_TABLES[number]
        header = ["Table " + str(number)] + [h for m in _METRICS
                                             for h in (f"{m} ours", f"{m} paper", "ratio")]
        rows = [[c, *(cell for k in range(3) for cell in
                      (_g(ours[c][k]), _g(paper[c][k]), f"{ours[c][k] / paper[c][k]:.2e}"))]
                for c in CONTROLLERS]
        doc.para(f"**Table {number}** ({AXES[axis]} axis, {reference})")
        doc.table(header, rows)
    if n.ideal_tables:
        doc.heading("Without any disturbance (ideal scenario)", 3)
        rows = [[f"Table {number} ({AXES[axis]}, {reference})",
                 *(_g(n.ideal_tables[number][c][0]) for c in CONTROLLERS)]
                for number, (reference, axis) in TABLE_RUNS.items()]
        doc.table(["run", *(f"{c} Me" for c in CONTROLLERS)], rows)
        doc.para(f"Friction alone leaves peak errors {n.ideal_share[0]:.2g} to "
                 f"{n.ideal_share[1]:.2g} times those of the road runs; ARSTC and ARSC differ "
                 f"by at most {100 * n.ideal_gap:.2g} % because the estimates do not move "
                 "(below).")


def _render_yours(doc, n):
    if not n.yours:
        return
    doc.heading("Your controllers beside ARSTC")
    doc.para("The same runs (commands, road, seed, solver) with the controllers given by "
             "`--controller`; the paper has no values for them. Ratio = yours / ARSTC's, per "
             "table (below 1: yours tracks better).")
    for c, rows in n.yours.items():
        ahead = sum(r[1] < 1.0 - TIE for r in rows)
        doc.para(f"**{c}**: Me below ARSTC's in {ahead} of {len(rows)} tables.")
        doc.table(["table", *(f"{m} ratio" for m in _METRICS), "Me (mrad)"],
                  [[f"Table {number}", *(f"{v:.3g}" for v in r), _g(n.tables[number][c][0])]
                   for number, *r in rows])


def _render_claims(doc, n):
    doc.heading("The paper's claims, one by one")
    doc.para("`paper`: whether the paper's own tables support the claim (`figures` where "
             "the paper argues from its figures); `ours`: whether it holds in our runs, "
             f"`tie` where the deciding difference is below {TIE:.0%} (the metrics are "
             "converged to well under that, so such a difference means nothing).")
    doc.table(["claim", "paper", "ours", "detail"],
              [[c["claim"], {True: "yes", False: "no", None: "figures"}[c["paper"]],
                f"**{c['ours']}**", c["detail"]] for c in n.claims])


def _render_loop(doc, n):
    lo, hi = n.ratio_range
    doc.heading(f"Why our errors are {1 / hi:.2g} to {1 / lo:.2g} times smaller than the "
                "paper's")
    doc.para("**1. The loop the gains imply.** With the model cancelled the loop seen at "
             "each plant input is `L(s) = (k1 (k2+k2s) + (k1+k2+k2s) s) / s^2` "
             "(spec section 12):")
    doc.table(["axis", "crossover (rad/s)", "phase margin (deg)", "delay margin (us)",
               "largest ZOH period, Ts/2 = delay margin (us)"],
              [[AXES[a], f"{v['crossover']:.0f}", f"{v['phase_margin']:.1f}",
                f"{1e6 * v['delay_margin']:.0f}", f"{1e6 * 2 * v['delay_margin']:.0f}"]
               for a, v in n.loop.items()])
    doc.para("A disturbance acceleration `D = (f - d) / M` far below the crossover leaves the "
             "quasi-static error `z1 = +D / (k1 (k2 + k2s))` (from `z2' = -(k2 + k2s) z2 + D` "
             "and `z2 = z1' + k1 z1`, with `z1 = q - xd`). Our simulated peaks follow that "
             "prediction from the disturbance signal of the same run, and the error signal "
             "follows it with this sign: the last two columns give the largest "
             "`z1 - D / (k1 (k2 + k2s))` (sign +) and `z1 + D / (k1 (k2 + k2s))` (sign -), "
             "in absolute value, over the peak of `z1`.")
    doc.table(["run (ARSTC)", "axis", "predicted Me (mrad)", "simulated Me (mrad)",
               "disturbance torque RMS (N m)", "residual, sign +", "residual, sign -"],
              [[r.reference, AXES[r.axis], _g(r.predicted_Me), _g(r.simulated_Me),
                f"{r.disturbance_rms:.3g}", f"{r.residual_plus:.2g}",
                f"{r.residual_minus:.2g}"] for r in n.prediction])
    margins = n.delay_margins
    doc.para(f"To reach the paper's {_g(n.paper_Me)} mrad (table 1, ARSTC) through this loop "
             "the elevation would need a disturbance acceleration of "
             f"{n.needed_acceleration:.3g} rad/s^2, with its mean inertia M11 = {n.M11:.0f} "
             f"kg m^2 (actuator included) a torque of about {n.needed_torque:.3g} N m, "
             f"{n.needed_torque / n.road_torque_peak:.3g} times the peak of ours "
             f"({n.road_torque_peak:.3g} N m). A road cannot do that; the paper's magnitudes "
             "must come from what its co-simulation adds to this loop (sampled control and "
             "data exchange, the multibody model's compliance, the calibrated disturbance), "
             f"none of which is published. With delay margins of {1e3 * margins[0]:.2g} to "
             f"{1e3 * margins[1]:.2g} ms, a sampled implementation slower than "
             f"{n.critical_rates[0] / 1e3:.2g} kHz would change the loop completely "
             "(below).")


def _render_estimates(doc, n):
    taus = [e.time_constant for e in n.estimates]
    point = ", ".join(f"{v:g}" for v in n.operating_point)
    doc.para("**2. What moves the estimates.** The adaptive law integrates "
             "`Gamma phi^T M^-1 z2`; with `z2` of order `M^-1 phi theta_tilde / kz` the "
             "estimation error decays at a rate of about `Gamma |phi|^2 / (M^2 kz)`, i.e. "
             "with a time constant `M^2 kz / (Gamma |phi|^2)` (`|phi|` of order 1 while "
             f"moving; M at the command's end point q = ({point}) rad). With the paper's "
             f"Gamma that is {min(taus):.2g} to {max(taus):.2g} s, so in a run the estimates "
             "move by nothing measurable (ARSTC, positioning, road):")
    doc.table(["estimate", "Gamma", f"change in {n.T:g} s", "true value",
               "time constant M^2 kz / Gamma (s)"],
              [[e.name, f"{e.gamma:g}", f"{e.change:.3g} {e.unit}",
                f"{e.true_value:g} {e.unit}", f"{e.time_constant:.3g}"] for e in n.estimates])
    doc.para("So ARSTC's friction feed-forward stays at its initial value and ARSTC is ARSC "
             "to within the last digits. For the estimates to move within a run, Gamma must "
             f"grow by about {n.gamma_factor:.1g} (the shortest time constant over the "
             "horizon over the run's length; the test suite and the gain-study example "
             "show ARSTC learning the friction with a much larger Gamma).")
    doc.para("**3. Why ARC is worse by a fixed factor.** Without `us2` the z2 gain falls "
             "from k2+k2s to k2: the quasi-static error grows by "
             f"{n.arc_factor['h']:.3g} (vertical) and {n.arc_factor['a']:.3g} (horizontal); "
             f"our ratios ARC/ARSTC of Me are {n.ours_arc[0]:.3g} to {n.ours_arc[1]:.3g}. The "
             f"paper's ratios ARC/ARSTC of Me and Ae range from {n.paper_arc[0]:.3g} to "
             f"{n.paper_arc[1]:.3g}.")


def _difference_rows(rows):
    out = []
    for r in rows:
        scale, unit = scaled_unit([r.largest], r.unit)
        peak_scale, peak_unit = scaled_unit([r.peak], r.unit)
        out.append([r.figures, r.signal, f"{scale * r.largest:.3g} {unit}",
                    f"{peak_scale * r.peak:.3g} {peak_unit}",
                    f"{r.largest / r.peak:.2g}" if r.peak else "-"])
    return out


def _render_figures(doc, n):
    doc.heading("What the figures show")
    doc.para("ARSTC and ARSC coincide in every figure; each error and input figure has a "
             "lower panel with ARSTC - ARSC. Largest difference in each (road):")
    doc.table(["figure", "signal", "largest ARSTC - ARSC (absolute)", "peak of ARSTC",
               "share"],
              _difference_rows(n.coincidence))
    doc.para(f"Figures 13-15 (servo) look like figures 6, 7 and 10 (positioning): the two "
             f"commands agree up to {n.servo_switch:g} s (largest difference before then "
             f"{n.command_gap_before_switch:.3g} rad), and the errors are the road's, not the "
             "command's. Largest servo - positioning difference of ARSTC's signals:")
    doc.table(["figures", "signal", "largest servo - positioning (absolute)", "peak, positioning",
               "share"], _difference_rows(n.servo_vs_positioning))


def _render_summary(doc, n):
    held = [c["claim"] for c in n.claims if c["ours"] == "yes"]
    tied = [c["claim"] for c in n.claims if c["ours"] == "tie"]
    failed = [c["claim"] for c in n.claims if c["ours"] == "no"]
    lo, hi = n.ratio_range
    doc.heading("What was reproduced, what was not")
    doc.items([
        "Reproduced: the model, the three controllers and the adaptive law, the content and "
        f"arrangement of figures {min(FIGURES)}-{max(FIGURES)} and the layout of tables "
        f"{min(TABLE_RUNS)}-{max(TABLE_RUNS)}.",
        f"Claims that hold here ({len(held)}): " + ("; ".join(held) or "none") + ".",
        f"Claims decided by differences below {TIE:.0%}, i.e. not shown either way "
        f"({len(tied)}): " + ("; ".join(tied) or "none") + ". ARSTC and ARSC coincide "
        "because the estimates do not move within a run (section 2 above).",
        f"Claims that do not hold here ({len(failed)}): " + ("; ".join(failed) or "none")
        + ".",
        f"Magnitudes: ours are {1 / hi:.2g} to {1 / lo:.2g} times smaller, for the reasons "
        "above."])


def _render_digital(doc, n):
    doc.heading("The controller as it would run on hardware")
    doc.para("These runs, like the paper's equations, are continuous in time, with exact "
             "angles and speeds and no voltage limit. Sampled, the paper's ARSTC loop is "
             f"stable only from {n.critical_rates[0] / 1e3:.3g} kHz (no computation delay) or "
             f"{n.critical_rates[1] / 1e3:.3g} kHz (one sample of delay), from the poles of the "
             "linearized sampled loop in discrete time. `tceas-ctrl digital --out DIR` runs "
             "the digital study: encoders, speed estimators, delay, voltage limits, a gain "
             "design rule for a sample rate, and the paper's tables and claims under a "
             "realistic implementation; its `digital_report.md` says whether those explain "
             "the paper's magnitudes.")


def _render_calibration(doc, n):
    if not n.calibration:
        return
    doc.heading("Calibrated scenario (one documented scale)")
    doc.para(f"Every road amplitude scaled by {n.calibration['scale']:.4g}, chosen so that "
             f"ARSTC's table-1 Me equals the paper's {_g(n.paper_Me)} mrad. That one number is "
             "a fit; every other number below is a prediction.")
    for number, ours in n.calibration["tables"].items():
        paper = PAPER_TABLES[number]
        doc.para(f"Table {number} (ratio to the paper in parentheses)")
        doc.table(["", *_METRICS], [[c, *(f"{_g(ours[c][k])} ({ours[c][k] / paper[c][k]:.2f})"
                                          for k in range(3))] for c in CONTROLLERS])


def _render_files(doc, n):
    doc.heading("Files")
    names = {"road": "the road", "ideal": "no disturbance"}
    figures = "; ".join(f"`{first}` ... `{last}` ({names.get(s, s)})"
                        for s, (first, last) in n.figure_stems.items())
    doc.para(f"Figures {figures}, each as PNG and SVG; tables `table_1.csv/.md` ... "
             "`table_4.csv/.md` (road) and `table_N_ideal.*`, `comparison.csv` (ours beside "
             "the paper's), `claims.csv`, `MANIFEST.json`, this report.")
    doc.image(f"{figure_stem(6)}.png", "Figure 6")


def render_reproduction_report(numbers):
    """The report as a :class:`~tceas_ctrl.reporting.Document`, computing nothing.

    Parameters
    ----------
    numbers : ReportNumbers
        From :func:`~tceas_ctrl.reproduction.analysis.analyse_report`.

    Returns
    -------
    tceas_ctrl.reporting.Document
        ``.markdown()`` is ``report.md``.
    """
    doc = Document()
    for section in (_render_header, _render_setup, _render_tables, _render_yours,
                    _render_claims, _render_loop, _render_estimates, _render_figures, _render_summary,
                    _render_digital, _render_calibration, _render_files):
        section(doc, numbers)
    return doc


def write_reproduction_report(results, out_dir, meta, scenario="road", rates=None):
    """Write ``report.md``: analyse the runs, then :func:`render_reproduction_report`.

    Parameters
    ----------
    results : dict
        ``{(scenario, reference, controller): RunResult}`` of the study.
    out_dir : pathlib.Path
    meta : dict
        What :func:`~tceas_ctrl.reproduction.reproduce` records (command,
        horizon, seed, solver, timings).
    scenario : str, optional
        The scenario of the tables.
    rates : dict, optional
        :func:`~tceas_ctrl.reproduction.analysis.critical_rates`, if computed
        already (e.g. in a worker); computed if omitted.

    Returns
    -------
    pathlib.Path
        The file written.
    """
    path = out_dir / "report.md"
    numbers = analyse_report(results, meta, scenario, rates)
    path.write_text(render_reproduction_report(numbers).markdown())
    return path
