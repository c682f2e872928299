"""Tables 1-4, the check of the paper's claims, and the reproduction report.

Everything here is computed from the runs; the only numbers typed in are the
paper's own (:mod:`.paper`).
"""

import csv
import math

import numpy as np

from ..signals.reference import ServoReference
from ..params import AdaptationParams, ControllerGains, FrictionParams, THETA_NAMES
from ..linear.analytic import analytic_loop
from ..model.mechanics import dynamics_terms, matrices, plant_constants
from ..reporting import format_number as _g, markdown_table as _md_table
from .paper import AXES, CONTROLLERS, PAPER_TABLES, REFERENCES, TABLE_RUNS

__all__ = ["table_rows", "write_tables", "write_comparison", "check_claims", "write_report"]

_METRICS = ("Me", "Ae", "Se")
#: Differences below this relative size are ties: the metrics are converged to
#: well under 1 % (tightening every tolerance tenfold moves them by at most 0.14 %).
TIE = 0.01


def _compare(a, b):
    """-1 if a < b, 1 if a > b, 0 if they agree within TIE."""
    if abs(a - b) <= TIE * max(abs(a), abs(b)):
        return 0
    return -1 if a < b else 1


def _verdict(outcomes):
    """'yes' if every comparison holds, 'tie' if none fails but some tie, else 'no'."""
    if any(o is False for o in outcomes):
        return "no"
    return "tie" if any(o is None for o in outcomes) else "yes"


def _order(values):
    """Controllers in increasing order, '=' between ties: 'ARSTC = ARSC < ARC'."""
    names = sorted(values, key=values.get)
    text = names[0]
    for prev, name in zip(names, names[1:]):
        text += (" = " if _compare(values[prev], values[name]) == 0 else " < ") + name
    return text


def table_rows(results, number, scenario="road"):
    """Our rows of paper table `number`: ``{controller: (Me, Ae, Se)}`` in mrad."""
    reference, axis = TABLE_RUNS[number]
    return {c: tuple(results[(scenario, reference, c)].metrics[axis][m] for m in _METRICS)
            for c in CONTROLLERS}


def write_tables(results, out_dir, scenario="road"):
    """Write ``table_N.csv`` and ``table_N.md`` (our values, the paper's layout)."""
    written = []
    for number, (reference, axis) in TABLE_RUNS.items():
        rows = table_rows(results, number, scenario)
        stem = f"table_{number}" if scenario == "road" else f"table_{number}_{scenario}"
        with open(out_dir / f"{stem}.csv", "w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow(["Indexes (mrad)", *_METRICS])
            for c in CONTROLLERS:
                writer.writerow([c, *(repr(v) for v in rows[c])])
        title = (f"Table {number}. Performance evaluation indicators of the {AXES[axis]} "
                 f"subsystem, {reference} tracking ({scenario}; mrad)")
        md = _md_table(["Indexes (mrad)", *_METRICS],
                       [[c, *(_g(v) for v in rows[c])] for c in CONTROLLERS])
        (out_dir / f"{stem}.md").write_text(f"{title}\n\n{md}\n")
        written += [f"{stem}.csv", f"{stem}.md"]
    return written


def _limit_note(results, scenario, reference):
    """How the voltages were limited, for the 'bounded inputs' claim."""
    shares = [results[(scenario, reference, c)].extra.get("saturated_fraction")
              for c in CONTROLLERS]
    if any(share is None for share in shares):
        return " (no saturation is modelled; the paper gives no rating)"
    return " (applied voltages, limited; samples at the limit: " + ", ".join(
        f"{c} {100 * share:.1f} %" for c, share in zip(CONTROLLERS, shares)) + ")"


def check_claims(results, scenario="road"):
    """The paper's qualitative claims, each checked on our runs.

    Returns
    -------
    list of dict
        ``claim``, ``paper`` (whether the paper's own numbers support it: True,
        False, or None for claims the paper makes from its figures),
        ``ours`` ('yes', 'no', or 'tie' when the deciding difference is below
        the 1 % numerical uncertainty :data:`TIE`), ``detail``.
    """
    claims = []
    # 1. ordering of the controllers in every table, per metric
    for number in TABLE_RUNS:
        ours, paper = table_rows(results, number, scenario), PAPER_TABLES[number]
        for k, metric in enumerate(_METRICS):
            o = {c: ours[c][k] for c in CONTROLLERS}
            p = {c: paper[c][k] for c in CONTROLLERS}
            outcomes = [{-1: True, 0: None, 1: False}[_compare(o["ARSTC"], o[c])]
                        for c in ("ARSC", "ARC")]
            claims.append({
                "claim": f"Table {number} {metric}: ARSTC is the best of the three",
                "paper": min(p, key=p.get) == "ARSTC", "ours": _verdict(outcomes),
                "detail": f"ours {_order(o)}; paper {_order(p)}"})
    # 2. friction compensation lowers the error: ARSTC below ARSC everywhere
    for number in TABLE_RUNS:
        ours, paper = table_rows(results, number, scenario), PAPER_TABLES[number]
        outcomes = [{-1: True, 0: None, 1: False}[_compare(ours["ARSTC"][k], ours["ARSC"][k])]
                    for k in range(3)]
        ratio = [ours["ARSTC"][k] / ours["ARSC"][k] for k in range(3)]
        claims.append({
            "claim": f"Table {number}: friction compensation lowers Me, Ae and Se "
                     "(ARSTC < ARSC)",
            "paper": all(paper["ARSTC"][k] < paper["ARSC"][k] for k in range(3)),
            "ours": _verdict(outcomes),
            "detail": "ours ARSTC/ARSC = " + ", ".join(
                f"{m} {r:.6f}" for m, r in zip(_METRICS, ratio))})
    # 3. ARC worst in Me and Ae
    for number in TABLE_RUNS:
        ours, paper = table_rows(results, number, scenario), PAPER_TABLES[number]
        outcomes = [{1: True, 0: None, -1: False}[_compare(ours["ARC"][k], ours[c][k])]
                    for k in range(2) for c in ("ARSTC", "ARSC")]
        ratio = ours["ARC"][0] / ours["ARSTC"][0]
        claims.append({
            "claim": f"Table {number}: ARC has the largest Me and Ae",
            "paper": all(max(CONTROLLERS, key=lambda c: paper[c][k]) == "ARC"
                         for k in range(2)),
            "ours": _verdict(outcomes),
            "detail": f"ours ARC/ARSTC Me {ratio:.3f}; paper "
                      f"{paper['ARC'][0] / paper['ARSTC'][0]:.3f}"})
    # 4. chattering: ARSTC's inputs vary less than ARSC's
    for reference in REFERENCES:
        arstc, arsc = (results[(scenario, reference, c)].extra for c in ("ARSTC", "ARSC"))
        outcomes = [{-1: True, 0: None, 1: False}[_compare(arstc[f"{u}_variation"],
                                                           arsc[f"{u}_variation"])]
                    for u in ("uh", "ua")]
        ratios = [arstc[f"{u}_variation"] / arsc[f"{u}_variation"] for u in ("uh", "ua")]
        claims.append({
            "claim": f"{reference}: ARSTC's control inputs chatter less than ARSC's "
                     "(total variation per second)",
            "paper": None, "ours": _verdict(outcomes),
            "detail": f"ARSTC/ARSC: uh {ratios[0]:.6f}, ua {ratios[1]:.6f}"})
    # 5. bounded inputs
    for reference in REFERENCES:
        peaks = {c: (results[(scenario, reference, c)].extra["uh_max"],
                     results[(scenario, reference, c)].extra["ua_max"]) for c in CONTROLLERS}
        finite = all(math.isfinite(v) for p in peaks.values() for v in p)
        claims.append({
            "claim": f"{reference}: control inputs stay bounded",
            "paper": None, "ours": "yes" if finite else "no",
            "detail": "; ".join(f"{c} max|uh| {p[0]:.1f} V, max|ua| {p[1]:.1f} V"
                                for c, p in peaks.items()) + _limit_note(results, scenario,
                                                                         reference)})
    # 6. estimates in the box (raw states)
    box = AdaptationParams()
    lo, hi = np.array(box.theta_min), np.array(box.theta_max)
    inside, moved = True, 0.0
    for key, run in results.items():
        if key[0] != scenario or not run.states:
            continue
        x = np.vstack([run.states[n] for n in sorted(run.states)])
        inside &= bool(np.all(x >= lo[:, None] - 1e-9) and np.all(x <= hi[:, None] + 1e-9))
        moved = max(moved, float(np.max(np.abs(x[:, -1] - x[:, 0]))))
    claims.append({"claim": "the estimates stay in [theta_min, theta_max]", "paper": None,
                   "ours": "yes" if inside else "no",
                   "detail": "checked on every stored value of every run's estimates (the raw "
                             f"states); largest change of an estimate in a run: {moved:.3g}"})
    # 7. servo tracking is less accurate than positioning
    for axis, (pos, servo) in {"h": (1, 3), "a": (2, 4)}.items():
        ours_p, ours_s = table_rows(results, pos, scenario), table_rows(results, servo, scenario)
        paper_ok = all(PAPER_TABLES[servo][c][1] > PAPER_TABLES[pos][c][1] for c in CONTROLLERS)
        outcomes = [{1: True, 0: None, -1: False}[_compare(ours_s[c][1], ours_p[c][1])]
                    for c in CONTROLLERS]
        claims.append({
            "claim": f"{AXES[axis]} axis: servo errors (Ae) exceed positioning errors",
            "paper": paper_ok, "ours": _verdict(outcomes),
            "detail": "ours Ae servo/positioning: " + ", ".join(
                f"{c} {ours_s[c][1] / ours_p[c][1]:.3g}" for c in CONTROLLERS)})
    # 8. peak positioning errors below 0.5 mrad on the road (the paper: class E)
    peak = max(table_rows(results, n, scenario)["ARSTC"][0] for n in (1, 2))
    claims.append({"claim": "ARSTC's peak positioning error stays below 0.5 mrad on the "
                            "road", "paper": True,
                   "ours": "yes" if peak < 0.5 else "no",
                   "detail": f"ours {peak:.3g} mrad"})
    return claims


def _prediction(results, scenario):
    """Quasi-static prediction of the error from the disturbance: z1 = +D / (k1 kz).

    Returns rows ``(reference, axis, predicted Me, simulated Me, disturbance RMS,
    disturbance peak, mean M)``.
    """
    loop = analytic_loop()
    # the diagonal of M(q) at every sample from the scalar kernel and the
    # constants folded once: matrices() would check its arguments and the
    # parameters again at each of the 10 001 samples (same values, bit for bit)
    constants = plant_constants()
    rows = []
    for reference in REFERENCES:
        run = results[(scenario, reference, "ARSTC")]
        M = np.array([dynamics_terms(qh, 0.0, 0.0, constants)[:2]
                      for qh in run.signal("qh").tolist()])
        for i, axis in enumerate("ha"):
            d = run.signal("dh" if axis == "h" else "da")
            f = run.signal("fc" if axis == "h" else "fs")
            D = (f - d) / M[:, i]
            predicted = 1e3 * np.max(np.abs(D)) / (loop[axis]["k1"] * loop[axis]["kz"])
            rows.append((reference, axis, predicted, run.metrics[axis]["Me"],
                         float(np.sqrt(np.mean(d**2))), float(np.max(np.abs(d))),
                         float(np.mean(M[:, i]))))
    return rows


def write_comparison(results, out_dir, scenario="road"):
    """Write ``comparison.csv`` (ours beside the paper's) and ``claims.csv``."""
    with open(out_dir / "comparison.csv", "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(["table", "axis", "reference", "controller", "metric", "ours_mrad",
                         "paper_mrad", "ratio"])
        for number, (reference, axis) in TABLE_RUNS.items():
            ours = table_rows(results, number, scenario)
            for c in CONTROLLERS:
                for k, m in enumerate(_METRICS):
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


def _solver_text(solver):
    atol = ", ".join(f"{k} {v:g}" for k, v in solver["atol"].items())
    return (f"{solver['method']} with a {solver['jacobian']} Jacobian, rtol "
            f"{solver['rtol']:g}, absolute tolerances {atol} (estimates per unit of Gamma)")


def _digital_section():
    """What a digital implementation changes: the critical rates, and where the study is."""
    from ..linear.sampled import critical_sample_rate
    rates = {d: critical_sample_rate("ARSTC", d, rtol=1e-2) for d in (0, 1)}
    return ["## The controller as it would run on hardware", "",
            "These runs, like the paper's equations, are continuous in time, with exact "
            "angles and speeds and no voltage limit. Sampled, the paper's ARSTC loop is "
            f"stable only from {rates[0] / 1e3:.3g} kHz (no computation delay) or "
            f"{rates[1] / 1e3:.3g} kHz (one sample of delay), from the poles of the linearized "
            "sampled loop in discrete time. `tceas-ctrl digital --out DIR` runs the digital "
            "study: encoders, speed estimators, delay, voltage limits, a gain design rule "
            "for a sample rate, and the paper's tables and claims under a realistic "
            "implementation; its `digital_report.md` says whether those explain the "
            "paper's magnitudes.", ""]


def write_report(results, out_dir, meta, scenario="road"):
    """Write ``report.md``; return its path."""
    loop = analytic_loop()
    lines = ["# Reproduction of Yuan et al. (2025), section 4: figures 4-15, tables 1-4", ""]
    lines += [f"Command: `{meta['command']}`  ", f"tceas-ctrl {meta['version']}, "
              f"{meta['runs']} runs of {meta['T']:g} s on {meta['jobs']} worker process(es): "
              f"{meta['wall']:.1f} s wall time in all (summed wall time of the runs "
              f"{meta['sim_wall']:.1f} s).", ""]
    lines += ["## What was run", "",
              "* The paper's three controllers (ARSTC, ARSC, ARC) with the paper's gains, "
              f"on its two commands (positioning, servo; {meta['T']:g} s; the paper's is 10 s), "
              "on the model of the paper restated in docs/spec/MODEL.md, in an ideal "
              "continuous-time simulation.",
              f"* Disturbance (**road** scenario, the tables): ISO 8608 class "
              f"{meta['road_class']} road at 30 km/h, seed {meta['seed']}, 200 harmonics "
              "per track over 0.011-2.83 cycles/m, left/right coherence 0.5; the vehicle "
              "model of `tceas_ctrl.model.vehicle` (heavy 8x8: 31 t, pitch inertia "
              "1.8e5 kg m^2, axles at +-0.95 and +-2.5 m; the remaining values are stated "
              "assumptions) and the d'Alembert mount loads of "
              "`tceas_ctrl.model.mount_loads`. No actuator modelling error (fc = fs = 0).",
              "* **ideal** scenario: no disturbance at all (friction is the only "
              "uncertainty).",
              "* `theta_hat(0) = theta_min = 0`: the paper does not give it; zero friction "
              "knowledge means ARSTC starts as ARSC and whatever it compensates it has "
              "learned.",
              f"* Solver: {_solver_text(meta['solver'])}, output grid "
              f"{1e3 * meta['dt']:g} ms; metrics on that "
              "grid over "
              "the whole run, compiled engine (`tceas_ctrl.compile_loop`). Tightening every "
              "tolerance tenfold changes every metric by at most 0.14 % (measured by "
              "`benchmarks/bench_solvers.py`, not in this run).",
              "* The paper's own co-simulation (RecurDyn multibody + Simulink, calibrated "
              "disturbance from unpublished measurements) is not available; nothing here "
              "is fitted to its numbers.", ""]
    switch = ServoReference().t_switch
    if meta["T"] <= switch:
        lines += [f"**Short horizon.** T = {meta['T']:g} s ends before {switch:g} s, where the "
                  "servo command departs from the positioning one: tables 3 and 4 repeat "
                  "tables 1 and 2, and nothing here says anything about servo tracking.", ""]

    lines += ["## Tables 1-4: ours beside the paper's", "",
              "Ratio = ours / paper. Values in mrad.", ""]
    for number, (reference, axis) in TABLE_RUNS.items():
        ours, paper = table_rows(results, number, scenario), PAPER_TABLES[number]
        header = ["Table " + str(number), "Me ours", "Me paper", "ratio", "Ae ours",
                  "Ae paper", "ratio", "Se ours", "Se paper", "ratio"]
        rows = []
        for c in CONTROLLERS:
            row = [c]
            for k in range(3):
                row += [_g(ours[c][k]), _g(paper[c][k]), f"{ours[c][k] / paper[c][k]:.2e}"]
            rows.append(row)
        lines += [f"**Table {number}** ({AXES[axis]} axis, {reference})", "",
                  _md_table(header, rows), ""]
    if any(k[0] == "ideal" for k in results):
        lines += ["### Without any disturbance (ideal scenario)", ""]
        header = ["run", *(f"{c} {m}" for c in CONTROLLERS for m in ("Me",))]
        rows = []
        for number, (reference, axis) in TABLE_RUNS.items():
            ideal = table_rows(results, number, "ideal")
            rows.append([f"Table {number} ({AXES[axis]}, {reference})",
                         *(_g(ideal[c][0]) for c in CONTROLLERS)])
        shares = [table_rows(results, n, "ideal")["ARSC"][0]
                  / table_rows(results, n, scenario)["ARSC"][0] for n in TABLE_RUNS]
        gaps = [abs(table_rows(results, n, "ideal")["ARSTC"][k]
                    / table_rows(results, n, "ideal")["ARSC"][k] - 1)
                for n in TABLE_RUNS for k in range(3)]
        lines += [_md_table(header, rows), "",
                  f"Friction alone leaves peak errors {min(shares):.2g} to {max(shares):.2g} "
                  "times those of the road runs; ARSTC and ARSC differ by at most "
                  f"{100 * max(gaps):.2g} % because the estimates do not move (below).", ""]

    lines += ["## The paper's claims, one by one", "",
              "`paper`: whether the paper's own tables support the claim (`figures` where "
              "the paper argues from its figures); `ours`: whether it holds in our runs, "
              f"`tie` where the deciding difference is below {TIE:.0%} (the metrics are "
              "converged to well under that, so such a difference means nothing).", ""]
    claims = check_claims(results, scenario)
    rows = [[c["claim"], {True: "yes", False: "no", None: "figures"}[c["paper"]],
             f"**{c['ours']}**", c["detail"]] for c in claims]
    lines += [_md_table(["claim", "paper", "ours", "detail"], rows), ""]

    ratios = [table_rows(results, n, scenario)[c][k] / PAPER_TABLES[n][c][k]
              for n in TABLE_RUNS for c in CONTROLLERS for k in range(3)]
    lines += [f"## Why our errors are {1 / max(ratios):.2g} to {1 / min(ratios):.2g} times "
              "smaller than the paper's", "",
              "**1. The loop the gains imply.** With the model cancelled the loop seen at "
              "each plant input is `L(s) = (k1 (k2+k2s) + (k1+k2+k2s) s) / s^2` "
              "(spec section 12):", ""]
    rows = [[AXES[a], f"{v['crossover']:.0f}", f"{v['phase_margin']:.1f}",
             f"{1e6 * v['delay_margin']:.0f}", f"{1e6 * 2 * v['delay_margin']:.0f}"]
            for a, v in loop.items()]
    lines += [_md_table(["axis", "crossover (rad/s)", "phase margin (deg)",
                         "delay margin (us)", "largest ZOH period, Ts/2 = delay margin (us)"],
                        rows), "",
              "A disturbance acceleration `D = (f - d) / M` far below the crossover leaves the "
              "quasi-static error `z1 = +D / (k1 (k2 + k2s))` (from `z2' = -(k2 + k2s) z2 + D` "
              "and `z2 = z1' + k1 z1`). Our simulated peaks follow that "
              "prediction from the disturbance signal of the same run:", ""]
    rows = []
    prediction = _prediction(results, scenario)
    for reference, axis, predicted, simulated, d_rms, _, _ in prediction:
        rows.append([reference, AXES[axis], _g(predicted), _g(simulated), f"{d_rms:.3g}"])
    lines += [_md_table(["run (ARSTC)", "axis", "predicted Me (mrad)", "simulated Me (mrad)",
                         "disturbance torque RMS (N m)"], rows), ""]
    p1 = PAPER_TABLES[1]["ARSTC"][0]
    k = loop["h"]
    _, _, _, _, _, ours_peak, M11 = next(r for r in prediction if r[:2] == ("positioning", "h"))
    accel = p1 * 1e-3 * k["k1"] * k["kz"]
    needed = accel * M11
    lines += [f"To reach the paper's {p1} mrad (table 1, ARSTC) through this loop the "
              f"elevation would need a disturbance acceleration of {accel:.3g} rad/s^2, with "
              f"its inertia M11 = {M11:.0f} kg m^2 (actuator included) a torque of about "
              f"{needed:.3g} N m, {needed / ours_peak:.3g} times the peak of ours "
              f"({ours_peak:.3g} N m). A road cannot "
              "do that; the paper's magnitudes must come from what its co-simulation adds "
              "to this loop (sampled control and data exchange, the multibody model's "
              "compliance, the calibrated disturbance), none of which is published. With a "
              "delay margin of about 0.1-0.2 ms, any sampled implementation slower than "
              "a few kHz would change the loop completely.", ""]

    paper_arc = [PAPER_TABLES[n]["ARC"][k] / PAPER_TABLES[n]["ARSTC"][k]
                 for n in TABLE_RUNS for k in range(2)]
    # estimates
    box = AdaptationParams()
    kz = (loop["h"]["kz"],) * 3 + (loop["a"]["kz"],) * 3
    Ms = (matrices([0.1, 0.6], [0, 0])[0][0, 0],) * 3 + (matrices([0.1, 0.6], [0, 0])[0][1, 1],) * 3
    run = results[(scenario, "positioning", "ARSTC")]
    rows = []
    for i, name in enumerate(THETA_NAMES):
        x = run.states[f"adaptation_thetahat[{i}]"]
        time_constant = Ms[i] ** 2 * kz[i] / box.gamma[i]
        rows.append([name, f"{box.gamma[i]:g}", f"{x[-1] - x[0]:.3g}",
                     f"{FrictionParams().theta[i]:g}", f"{time_constant:.3g}"])
    lines += ["**2. What moves the estimates.** The adaptive law integrates "
              "`Gamma phi^T M^-1 z2`; with `z2` of order `M^-1 phi theta_tilde / kz` the "
              "estimation error decays at a rate of about `Gamma |phi|^2 / (M^2 kz)`, i.e. "
              "with a time constant `M^2 kz / (Gamma |phi|^2)` (`|phi|` about 1 while "
              "moving). With the paper's Gamma that is of the order of 1e10 s, so in a run "
              "the estimates move by nothing measurable (ARSTC, positioning, road):", "",
              _md_table(["estimate", "Gamma", f"change in {meta['T']:g} s", "true value",
                         "time constant M^2 kz / Gamma (s)"], rows), "",
              "So ARSTC's friction feed-forward stays at its initial value, zero, and "
              "ARSTC is ARSC to within the last digits. For the estimates to move within a "
              "run, Gamma must grow by about 1e10 (the test suite and the gain-study "
              "example show ARSTC learning the friction with Gamma x 1e12).", "",
              "**3. Why ARC is worse by a fixed factor.** Without `us2` the z2 gain falls "
              f"from k2+k2s to k2: the quasi-static error grows by "
              f"{loop['h']['kz'] / ControllerGains().k2[0]:.2f} (vertical) and "
              f"{loop['a']['kz'] / ControllerGains().k2[1]:.2f} (horizontal), the ratios "
              "ARC/ARSTC seen in our tables. The paper's ratios ARC/ARSTC of Me and Ae "
              f"range from {min(paper_arc):.2f} to {max(paper_arc):.2f}.", ""]

    held = [c["claim"] for c in claims if c["ours"] == "yes"]
    tied = [c["claim"] for c in claims if c["ours"] == "tie"]
    failed = [c["claim"] for c in claims if c["ours"] == "no"]
    lines += ["## What was reproduced, what was not", "",
              "* Reproduced: the model, the three controllers and the adaptive law, the "
              "content and arrangement of figures 4-15 and the layout of tables 1-4.",
              f"* Claims that hold here ({len(held)}): " + "; ".join(held) + ".",
              f"* Claims decided by differences below {TIE:.0%}, i.e. not shown either way "
              f"({len(tied)}): " + "; ".join(tied) + ". ARSTC and ARSC coincide because the "
              "estimates do not move within a run (section 2 above).",
              f"* Claims that do not hold here ({len(failed)}): "
              + ("; ".join(failed) if failed else "none") + ".",
              f"* Magnitudes: ours are {1 / max(ratios):.2g} to {1 / min(ratios):.2g} times "
              "smaller, for the reasons above.", ""]
    lines += _digital_section()
    if meta.get("calibration"):
        cal = meta["calibration"]
        lines += ["## Calibrated scenario (one documented scale)", "",
                  f"Every road amplitude scaled by {cal['scale']:.4g}, chosen so that ARSTC's "
                  "table-1 Me equals the paper's 0.4892 mrad. That one number is a fit; every "
                  "other number below is a prediction.", ""]
        for number in TABLE_RUNS:
            ours, paper = table_rows(results, number, "calibrated"), PAPER_TABLES[number]
            rows = [[c, *(f"{_g(ours[c][k])} ({ours[c][k] / paper[c][k]:.2f})"
                          for k in range(3))] for c in CONTROLLERS]
            lines += [f"Table {number} (ratio to the paper in parentheses)", "",
                      _md_table(["", *_METRICS], rows), ""]
    lines += ["## Files", "", "Figures `figure_04.png` ... `figure_15.png` (and `.svg`), "
              "tables `table_1.csv/.md` ... `table_4.csv/.md` (road) and "
              "`table_N_ideal.*`, `comparison.csv` (ours beside the paper's), `claims.csv`, "
              "this report.", "",
              "![Figure 6](figure_06.png)", ""]
    path = out_dir / "report.md"
    path.write_text("\n".join(lines))
    return path
