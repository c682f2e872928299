"""``digital_report.md``: the digital study's numbers in prose and tables.

:func:`render_digital_report` writes a :class:`~tceas_ctrl.digital.DigitalStudy`
into a :class:`~tceas_ctrl.reporting.Document`, a small function per section.
Every number here is read from the study; the renderer computes nothing the
study does not hold, except ratios and ranges of its values.
"""

import math
from pathlib import Path

from ..outcomes import SATURATED_SHARE, WITH_METRICS
from ..reproduction.paper import AXES, CONTROLLERS, PAPER_TABLES, TABLE_RUNS
from ..reporting import Document, format_number as _g
from ..reproduction.analysis import TIE

__all__ = ["write_digital_report", "render_digital_report"]

_SWEEP_TITLES = {"encoder_bits": "Encoder resolution (bits per revolution)",
                 "speed_estimator": "Speed estimator",
                 "rate": "Sample rate (Hz), gains by the design rule, observer bandwidth "
                         "rate / 10",
                 "gain_scale": "Gain scale at the base rate",
                 "voltage_limit": "Voltage limit (V; inf: none)"}


def _configuration(p, scale):
    bits = f"{p.encoder_bits}-bit encoders" if p.encoder_bits else "exact angles"
    limit = (f"a {p.voltage_limit[0]:g} V / {p.voltage_limit[1]:g} V limit"
             if p.voltage_limit else "no voltage limit")
    return (f"{p.rate:g} Hz, {bits}, {p.speed_estimator} speed estimate, "
            f"{p.delay_samples} sample(s) of delay, {limit}, gains x{scale:.3g}")


def _render_header(doc, study):
    meta = study.meta
    doc.heading("The controller as it runs on hardware: the digital study", 1)
    doc.para(f"Command: `{meta.get('command', 'tceas-ctrl digital')}`; tceas-ctrl "
             f"{meta['version']}; road class {meta['road_class']}, seed {meta['seed']}; "
             f"{meta['runs']} sampled-data runs plus the stability bisections on "
             f"{meta['jobs']} worker(s), {meta['wall']:.0f} s wall for the runs "
             f"(their own wall times add up to {meta['sim_wall_summed']:.0f} s).")


def _base_name(study):
    """'the realistic implementation' only if its runs say so; else 'the base configuration'."""
    return "the realistic implementation" if study.base_works() else "the base configuration"


def _render_base_statuses(doc, study):
    """What happened in the paper's runs under the base configuration, in numbers."""
    rows = study.base_statuses()
    doc.table(["controller", "command", "status", "samples at the limit", "peak command (V)"],
              [[c, ref, status, f"{100 * share:.1f} %", peak]
               for c, ref, status, share, peak, _ in rows])
    limited = [r for r in rows if r[2] != "ok"]
    if not limited:
        doc.para("Every run is ok: no voltage at its limit on more than "
                 f"{100 * SATURATED_SHARE:g} % of the samples, no limit cycle.")
        return
    worst = max(limited, key=lambda r: r[3])
    doc.para(f"{len(limited)} of these {len(rows)} runs are not ok "
             f"({', '.join(sorted({r[2] for r in limited}))}): this configuration is no working "
             f"one, and its errors below are those of a loop held by its voltage limit. Worst: "
             f"{worst[0]}, {worst[1]}: {worst[5]}; peak command {_g(worst[4])} V.")


def _render_answer(doc, study):
    answer = study.magnitude_answer()
    pme, pae, ome, oae = (answer[k] for k in ("paper_me", "paper_ae", "ours_me", "ours_ae"))
    doc.heading("Answer")
    doc.para(f"The paper's runs under {_base_name(study)} "
             f"({_configuration(study.base, study.base_scale)}; statuses as defined in "
             "`tceas_ctrl.outcomes`):")
    _render_base_statuses(doc, study)
    doc.para(f"Under it our errors in the paper's runs are Me {_g(ome[0])} to {_g(ome[1])} mrad "
             f"and Ae {_g(oae[0])} to {_g(oae[1])} mrad; the paper prints Me {_g(pme[0])} to "
             f"{_g(pme[1])} mrad and Ae {_g(pae[0])} to {_g(pae[1])} mrad.")
    if oae[1] >= pae[0] and oae[0] <= pae[1]:
        doc.para("Our Ae range overlaps the paper's: this implementation gives errors of the "
                 "paper's size.")
    elif oae[1] < pae[0]:
        doc.para(f"The two ranges do not overlap: the paper's smallest Ae is "
                 f"{_g(answer['ratio_ae'], 3)} times our largest.")
    else:
        doc.para(f"The two ranges do not overlap: our smallest Ae is {_g(oae[0] / pae[1], 3)} "
                 "times the paper's largest.")
    band = answer["in_band"]
    if not band:
        doc.para("No sweep run is ok (none at its limit) with an Ae within the paper's range "
                 "on both axes.")
        return
    doc.para(f"{len(band)} of the {len(study.sweeps)} sweep runs are ok (none at its limit) "
             f"and have an Ae within the paper's range ({_g(pae[0])} to {_g(pae[1])} mrad) on "
             "both axes:")
    doc.table(["sweep", "value", "controller", "Ae h", "Ae a", "at limit"],
              [[r["sweep"], r["value"], r["controller"], r["Ae_h"], r["Ae_a"],
                f"{100 * r['saturated_fraction']:.1f} %"] for r in band])


def _render_stability(doc, study):
    doc.heading("Stability: the critical sample rate")
    doc.para("At the paper's gains, exact sampled angles and speeds, no voltage limit. "
             "Linear: the lowest rate at which every pole of the linearized sampled loop "
             "(zero-order-hold plant, digital controller with its delay line) lies inside "
             "the unit circle. Simulated: bisection on nonlinear runs of the positioning "
             f"command kicked by {_g(study.meta['stability_kick'])} rad (stable when the kick "
             "has decayed).")
    rows, gaps = [], []
    for r in study.stability:
        lin, sim = r["critical_rate_linear_hz"], r["critical_rate_simulated_hz"]
        gap = sim / lin - 1 if math.isfinite(lin) and math.isfinite(sim) else math.nan
        gaps.append(abs(gap))
        # an infinite rate (unstable at the bisection's top) has no relative difference
        rows.append([r["controller"], r["delay_samples"], lin, sim,
                     f"{100 * gap:+.2f} %" if math.isfinite(gap) else "-"])
    doc.table(["controller", "delay (samples)", "linear (Hz)", "simulated (Hz)",
               "difference"], rows)
    finite = [g for g in gaps if math.isfinite(g)]
    if finite:
        doc.para(f"The two agree within {100 * max(finite):.2f} % (the simulated bisection's "
                 f"tolerance is {100 * study.meta['stability_rtol']:g} %).")


def _fixed_ratio_clause(margins):
    """What the fs / 10 rule leaves: its phase margins, or that the loop is unstable."""
    if all(math.isfinite(pm) for pm in margins):
        return (f"would leave phase margins of {_g(margins[0], 3)} and {_g(margins[1], 3)} "
                "deg")
    axes = [name for name, pm in zip(("vertical", "horizontal"), margins)
            if not math.isfinite(pm)]
    return ("would leave the sampled loop unstable (no phase margin on the "
            + " and ".join(axes) + " axis)")


def _render_actuator_design(doc, study):
    """The phase rule's gains checked against the voltage limit, and the design that keeps it."""
    design, meta = study.design, study.meta
    if design is None:
        doc.para("The actuator: no gain scale makes the base configuration's check runs ok "
                 f"({meta['design_error']}); the study keeps the phase rule's scale, and its "
                 "runs below are not those of a working drive.")
        return
    runs = design.runs
    text = (f"The actuator: the gains are then checked on both of the paper's commands on the "
            f"road ({_g(design.T)} s) with the base's encoder, speed estimator and voltage "
            f"limit, and lowered until both runs are ok (at the limit on at most "
            f"{100 * SATURATED_SHARE:g} % of the samples, no limit cycle; "
            "`tceas_ctrl.digital.actuator_gain_scale`). ")
    if design.limited_by == "phase margin":
        text += f"At the phase rule's S = {_g(design.phase_scale, 3)} they are ok already."
    else:
        text += (f"At the phase rule's S = {_g(design.phase_scale, 3)} they are not; the "
                 f"largest S that keeps them ok is {_g(design.scale, 3)}, "
                 f"{_g(design.phase_scale / design.scale, 3)} times lower: the voltage limit "
                 "and the noise the speed estimate passes to the voltage set the gains, not "
                 "the phase margin.")
    doc.para(text)
    doc.table(["command", "status", "samples at the limit", "peak command h (V)",
               "peak command a (V)", "Me h (mrad)", "Me a (mrad)"],
              [[r["reference"], r["status"], f"{100 * r['limited_share']:.2f} %",
                r["peak_command_h"], r["peak_command_a"], r["Me_h"], r["Me_a"]] for r in runs])


def _render_design_rule(doc, study):
    meta, m = study.meta, study.margins
    rule = meta["phase_rule_scale"]
    doc.heading("Design rule")
    doc.para("Scaling `k1, k2, k2s` by `S` scales the loop's crossover by `S`; the "
             "implementation's lag (hold, delay, speed estimate) grows with `w_c Ts`. The "
             f"phase rule: the largest `S <= 1` at which the linearized sampled loop keeps a "
             f"phase margin of at least {_g(meta['design_phase_margin'])} deg on both axes "
             "(exact in discrete time, bisection on `S`). At the paper's gains the faster "
             f"axis crosses over at {_g(study.crossover_hz)} Hz. For the base "
             f"configuration (`REALISTIC`) the phase rule gives S = {_g(rule, 3)}, a crossover "
             f"of `fs / {_g(study.base.rate / (rule * study.crossover_hz), 3)}`. (The textbook "
             f"`fs / 10`, gains x{_g(meta['fixed_ratio_scale'], 3)}, "
             + _fixed_ratio_clause(meta['fixed_ratio_margins']) + ".)")
    _render_actuator_design(doc, study)
    doc.para(f"At the base's S = {_g(study.base_scale, 3)} the linear loop's phase margins are "
             f"{_g(m['h']['phase_margin'], 3)} deg (vertical) and "
             f"{_g(m['a']['phase_margin'], 3)} deg (horizontal), its delay margins "
             f"{_g(1e6 * m['h']['delay_margin'], 3)} and "
             f"{_g(1e6 * m['a']['delay_margin'], 3)} us.")
    rate_rows = sorted({(r["value"], r["gain_scale"]) for r in study.sweeps
                        if r["sweep"] == "rate"})
    doc.para("Gains the rule allows per rate (the rate sweep):")
    doc.table(["rate (Hz)", "gain scale S", "continuous crossover (Hz)", "fs / crossover"],
              [[rate, s, s * study.crossover_hz, rate / (s * study.crossover_hz)]
               for rate, s in rate_rows])
    doc.para("Critical rate against gain scale (linear, ARSTC): the boundary of "
             "`digital_stability_boundary.png`.")
    doc.table(["gain scale", "delay 0 (Hz)", "delay 1 (Hz)"], [
        [s, *[next(r["critical_rate_linear_hz"] for r in study.boundary
                   if r["gain_scale"] == s and r["delay_samples"] == d) for d in (0, 1)]]
        for s in sorted({r["gain_scale"] for r in study.boundary})])


def _sweep_row(r):
    if r["status"] not in WITH_METRICS:
        return [r["value"], r["controller"], r["status"], "-", "-", "-", "-", "-"]
    return [r["value"], r["controller"], r["status"], r["Ae_h"], r["Ae_a"],
            max(r["Me_h"], r["Me_a"]), max(r["uh_cmd_max"], r["ua_cmd_max"]),
            f"{100 * r['saturated_fraction']:.1f} %"]


def _render_sweeps(doc, study):
    doc.heading("Sweeps")
    doc.para(f"From the base configuration (`REALISTIC`), one thing changed at a time; "
             "positioning "
             f"command on the road, {study.meta['T_sweep']:g} s. Ae per axis (mrad), the "
             "largest commanded voltage (the voltage the controller needs), the share of "
             "samples at the limit, and the run's status (`tceas_ctrl.outcomes`: ok, "
             f"saturated above {100 * SATURATED_SHARE:g} % of the samples at the limit, "
             "limit-cycle for an oscillation held by the limit, unstable; the cause in "
             "`sweeps.csv`).")
    for name, title in _SWEEP_TITLES.items():
        doc.heading(title, 3)
        doc.table(["value", "controller", "status", "Ae h", "Ae a", "max Me", "max |u_cmd| (V)",
                   "at limit"], [_sweep_row(r) for r in study.sweeps if r["sweep"] == name])


def _render_tables(doc, study):
    doc.heading(f"The paper's tables under {_base_name(study)}")
    doc.para(f"Both commands on the road, {study.meta['T_claims']:g} s, "
             f"{_configuration(study.base, study.base_scale)}. Ours beside the paper's (mrad).")
    for number, table in study.tables().items():
        reference, axis = TABLE_RUNS[number]
        doc.para(f"Table {number} ({reference}, {AXES[axis]} axis):")
        doc.table(["controller", "Me", "Ae", "Se", "paper Me", "paper Ae", "paper Se"],
                  [[c, *table[c], *PAPER_TABLES[number][c]] for c in CONTROLLERS])


def _render_claims(doc, study):
    doc.heading("The paper's claims, re-checked")
    doc.para(f"'tie' means the deciding difference is below {TIE:.0%}.")
    doc.table(["claim", "paper's numbers", "ours", "detail"],
              [[c["claim"], {True: "yes", False: "no", None: "figures"}[c["paper"]], c["ours"],
                c["detail"]] for c in study.claims])


def _render_not_modelled(doc, study):
    doc.heading("Not modelled")
    doc.para("The quantities here come from the base configuration's choices, which "
             "are stated in `tceas_ctrl.digital.design`. Current loops and the amplifier's "
             "bandwidth, encoder interpolation errors, structural modes, backlash and the "
             "co-simulation's multibody effects; the linear analysis takes exact angles and "
             "an inactive voltage limit.")


def render_digital_report(study):
    """The report as a :class:`~tceas_ctrl.reporting.Document`, computing nothing.

    Parameters
    ----------
    study : DigitalStudy
        From :func:`~tceas_ctrl.digital.run_study`.

    Returns
    -------
    tceas_ctrl.reporting.Document
        ``.markdown()`` is ``digital_report.md``.
    """
    doc = Document()
    for section in (_render_header, _render_answer, _render_stability, _render_design_rule,
                    _render_sweeps, _render_tables, _render_claims, _render_not_modelled):
        section(doc, study)
    return doc


def write_digital_report(study, out_dir):
    """Write ``digital_report.md``.

    Parameters
    ----------
    study : DigitalStudy
    out_dir : str or pathlib.Path

    Returns
    -------
    pathlib.Path
        The file written.
    """
    path = Path(out_dir) / "digital_report.md"
    path.write_text(render_digital_report(study).markdown())
    return path
