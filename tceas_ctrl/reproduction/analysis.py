"""The reproduction's numbers: tables 1-4, the paper's claims checked, and the report's figures.

Analysis only: :func:`analyse_report` computes every number the report
prints into a :class:`ReportNumbers`, from the runs and the code's own
parameters; :mod:`~tceas_ctrl.reproduction.report` renders it. The only numbers typed in are the
paper's own (:mod:`~tceas_ctrl.reproduction.paper`). It imports no plotting:
python-control (which imports pyplot) only inside the functions that need a loop.
"""

import inspect
import math
import re
from dataclasses import dataclass, field

import numpy as np

from ..model.mechanics import dynamics_terms, matrices, plant_constants
from ..model.vehicle import VehicleParams
from ..params import AdaptationParams, ControllerGains, FrictionParams, THETA_NAMES
from ..signals.reference import PositioningReference, ServoReference
from ..signals.road import RoadProfile
from .paper import (AXES, CONTROLLERS, FIGURES, PAPER_HORIZON, PAPER_TABLES, REFERENCES,
                    TABLE_RUNS)

__all__ = ["TIE", "BOUNDS_SLACK", "THETA_UNITS", "table_rows", "study_controllers",
           "user_comparison", "check_claims", "estimate_bounds",
           "PredictionRow", "EstimateRow", "Difference", "ReportNumbers", "analyse_report",
           "critical_rates", "largest_difference", "figure_stem"]


_METRICS = ("Me", "Ae", "Se")


#: Differences below this relative size are ties: the metrics are converged to
#: well under 1 % (tightening every tolerance tenfold moves them by at most 0.14 %).
TIE = 0.01


#: Units of the estimated friction amplitudes (:class:`~tceas_ctrl.params.AxisFriction`).
THETA_UNITS = {"fs1": "N m", "fc1": "N m", "fb1": "N m s/rad"}


def _compare(a, b):
    """-1 if a < b, 1 if a > b, 0 if they agree within TIE."""
    if abs(a - b) <= TIE * max(abs(a), abs(b)):
        return 0
    return -1 if a < b else 1


def _verdict(pairs):
    """'yes' if every ``a < b`` beyond TIE, 'tie' if none fails but some tie, else 'no'."""
    outcomes = [_compare(a, b) for a, b in pairs]
    if 1 in outcomes:
        return "no"
    return "tie" if 0 in outcomes else "yes"


def _order(values):
    """Controllers in increasing order, '=' between ties: 'ARSTC = ARSC < ARC'."""
    names = sorted(values, key=values.get)
    return names[0] + "".join((" = " if _compare(values[a], values[b]) == 0 else " < ") + b
                              for a, b in zip(names, names[1:]))


def table_rows(results, number, scenario="road"):
    """Our rows of paper table `number`.

    Parameters
    ----------
    results : dict
        ``{(scenario, reference, controller): RunResult}``.
    number : int
        The paper's table, 1-4.
    scenario : str, optional

    Returns
    -------
    dict
        ``{controller: (Me, Ae, Se)}`` in mrad.
    """
    reference, axis = TABLE_RUNS[number]
    return {c: tuple(results[(scenario, reference, c)].metrics[axis][m] for m in _METRICS)
            for c in study_controllers(results, scenario)}


def study_controllers(results, scenario="road"):
    """The paper's three controllers, then those of yours in the runs of `scenario`.

    Yours (``reproduce(..., controllers=["module:function"])``) in the order
    they were run.
    """
    yours = [k[2] for k in results if k[0] == scenario and k[2] not in CONTROLLERS]
    return CONTROLLERS + tuple(dict.fromkeys(yours))


def user_comparison(tables):
    """Your controllers against ARSTC in every table: ``{controller: [(table, Me ratio, ...)]}``.

    Each entry holds ``(table, your Me / ARSTC's, your Ae / ARSTC's, your Se / ARSTC's)``.
    """
    yours = [c for c in next(iter(tables.values())) if c not in CONTROLLERS]
    return {c: [(n, *(tables[n][c][k] / tables[n]["ARSTC"][k] for k in range(3)))
                for n in tables] for c in yours}


def _limit_note(results, scenario, reference):
    """How the voltages were limited, for the 'bounded inputs' claim."""
    shares = [results[(scenario, reference, c)].extra.get("saturated_fraction")
              for c in CONTROLLERS]
    if any(share is None for share in shares):
        return " (no saturation is modelled; the paper gives no rating)"
    return " (applied voltages, limited; samples at the limit: " + ", ".join(
        f"{c} {100 * share:.1f} %" for c, share in zip(CONTROLLERS, shares)) + ")"


#: Slack of the bounds check, in the estimates' units: the projection keeps the
#: states in the box up to the solver's tolerance on them.
BOUNDS_SLACK = 1e-9


_STATE_INDEX = re.compile(r"thetahat\[(\d+)\]$")


def _estimate_array(run):
    """A run's raw estimate states as a (6, samples) array in THETA_NAMES order, or None."""
    by_index = {int(m.group(1)): values for name, values in run.states.items()
                if (m := _STATE_INDEX.search(name))}
    if not by_index:
        return None
    if sorted(by_index) != list(range(len(THETA_NAMES))):
        raise ValueError(f"a run of {run.spec} stores the estimates {sorted(by_index)}: "
                         f"expected the indices 0-{len(THETA_NAMES) - 1}")
    return np.vstack([np.asarray(by_index[i], dtype=float) for i in range(len(THETA_NAMES))])


def estimate_bounds(results, scenario="road", box=None):
    """Check every stored value of every run's estimates against ``[theta_min, theta_max]``.

    Parameters
    ----------
    results : dict
        ``{(scenario, reference, controller): RunResult}``.
    scenario : str, optional
    box : AdaptationParams, optional
        The bounds; the paper's by default.

    Returns
    -------
    dict
        ``inside`` (every value within the box up to :data:`BOUNDS_SLACK`,
        and at least one run checked), ``runs`` and ``samples`` checked,
        ``below`` and ``above``: the largest excursion under ``theta_min`` and
        over ``theta_max`` (0 if none), ``worst``: ``(run key, estimate
        name, time)`` of the largest excursion or None, ``largest_change``:
        the largest ``|theta_hat(t) - theta_hat(0)|`` of any estimate.
    """
    box = box or AdaptationParams()
    lo = np.asarray(box.theta_min, dtype=float)[:, None]
    hi = np.asarray(box.theta_max, dtype=float)[:, None]
    out = {"runs": 0, "samples": 0, "below": 0.0, "above": 0.0, "worst": None,
           "largest_change": 0.0}
    worst = 0.0
    for key, run in results.items():
        x = _estimate_array(run) if key[0] == scenario else None
        if x is None:
            continue
        out["runs"] += 1
        out["samples"] += x.size
        excursion = np.maximum(lo - x, x - hi)
        out["below"] = max(out["below"], float(np.max(lo - x, initial=0.0)))
        out["above"] = max(out["above"], float(np.max(x - hi, initial=0.0)))
        i, k = np.unravel_index(np.argmax(excursion), excursion.shape)
        if excursion[i, k] > worst:
            worst = float(excursion[i, k])
            # sampled runs store the estimates on the sample grid, not on run.time
            when = float(run.time[k]) if x.shape[1] == np.size(run.time) else math.nan
            out["worst"] = (key, THETA_NAMES[i], when)
        out["largest_change"] = max(out["largest_change"],
                                    float(np.max(np.abs(x - x[:, :1]))))
    out["inside"] = out["runs"] > 0 and worst <= BOUNDS_SLACK
    return out


def _bounds_detail(box):
    if not box["runs"]:
        return "no run of this scenario stored its estimates: nothing was checked"
    text = (f"checked all {box['samples']} stored values of the raw estimate states of "
            f"{box['runs']} run(s) against the box (slack {BOUNDS_SLACK:g}); largest "
            f"excursion below theta_min {box['below']:.3g}, above theta_max "
            f"{box['above']:.3g}")
    if not box["inside"]:
        key, name, t = box["worst"]
        text += f" (worst: {name} of {' '.join(map(str, key))}" + (
            f" at t = {t:g} s)" if math.isfinite(t) else ")")
    return text + f"; largest change of an estimate in a run: {box['largest_change']:.3g}"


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
    tables = {n: table_rows(results, n, scenario) for n in TABLE_RUNS}
    best, friction, worst = [], [], []        # claims 1-3, each over the four tables
    for number, ours in tables.items():
        paper = PAPER_TABLES[number]
        # 1. ordering of the controllers in every table, per metric
        for k, metric in enumerate(_METRICS):
            o = {c: ours[c][k] for c in CONTROLLERS}
            p = {c: paper[c][k] for c in CONTROLLERS}
            best.append({
                "claim": f"Table {number} {metric}: ARSTC is the best of the three",
                "paper": min(p, key=p.get) == "ARSTC",
                "ours": _verdict([(o["ARSTC"], o[c]) for c in ("ARSC", "ARC")]),
                "detail": f"ours {_order(o)}; paper {_order(p)}"})
        # 2. friction compensation lowers the error: ARSTC below ARSC everywhere
        friction.append({
            "claim": f"Table {number}: friction compensation lowers Me, Ae and Se "
                     "(ARSTC < ARSC)",
            "paper": all(paper["ARSTC"][k] < paper["ARSC"][k] for k in range(3)),
            "ours": _verdict(zip(ours["ARSTC"], ours["ARSC"])),
            "detail": "ours ARSTC/ARSC = " + ", ".join(
                f"{m} {a / b:.6f}" for m, a, b in zip(_METRICS, ours["ARSTC"], ours["ARSC"]))})
        # 3. ARC worst in Me and Ae
        worst.append({
            "claim": f"Table {number}: ARC has the largest Me and Ae",
            "paper": all(max(CONTROLLERS, key=lambda c: paper[c][k]) == "ARC"
                         for k in range(2)),
            "ours": _verdict([(ours[c][k], ours["ARC"][k]) for k in range(2)
                              for c in ("ARSTC", "ARSC")]),
            "detail": f"ours ARC/ARSTC Me {ours['ARC'][0] / ours['ARSTC'][0]:.3f}; paper "
                      f"{paper['ARC'][0] / paper['ARSTC'][0]:.3f}"})
    claims = best + friction + worst
    # 4. chattering: ARSTC's inputs vary less than ARSC's
    for reference in REFERENCES:
        arstc, arsc = (results[(scenario, reference, c)].extra for c in ("ARSTC", "ARSC"))
        pairs = [(arstc[f"{u}_variation"], arsc[f"{u}_variation"]) for u in ("uh", "ua")]
        claims.append({
            "claim": f"{reference}: ARSTC's control inputs chatter less than ARSC's "
                     "(total variation per second)",
            "paper": None, "ours": _verdict(pairs),
            "detail": f"ARSTC/ARSC: uh {pairs[0][0] / pairs[0][1]:.6f}, "
                      f"ua {pairs[1][0] / pairs[1][1]:.6f}"})
    # 5. bounded inputs
    for reference in REFERENCES:
        peaks = {c: (results[(scenario, reference, c)].extra["uh_max"],
                     results[(scenario, reference, c)].extra["ua_max"]) for c in CONTROLLERS}
        finite = all(math.isfinite(v) for p in peaks.values() for v in p)
        claims.append({
            "claim": f"{reference}: control inputs stay bounded",
            "paper": None, "ours": "yes" if finite else "no",
            "detail": "; ".join(f"{c} peak uh {p[0]:.1f} V, peak ua {p[1]:.1f} V"
                                for c, p in peaks.items()) + _limit_note(results, scenario,
                                                                         reference)})
    # 6. estimates in the box: every stored value of every run's raw states
    box = estimate_bounds(results, scenario)
    claims.append({"claim": "the estimates stay in [theta_min, theta_max]", "paper": None,
                   "ours": "yes" if box["inside"] else "no", "detail": _bounds_detail(box)})
    # 7. servo tracking is less accurate than positioning
    for axis, (pos, servo) in {"h": (1, 3), "a": (2, 4)}.items():
        ours_p, ours_s = tables[pos], tables[servo]
        paper_ok = all(PAPER_TABLES[servo][c][1] > PAPER_TABLES[pos][c][1] for c in CONTROLLERS)
        claims.append({
            "claim": f"{AXES[axis]} axis: servo errors (Ae) exceed positioning errors",
            "paper": paper_ok,
            "ours": _verdict([(ours_p[c][1], ours_s[c][1]) for c in CONTROLLERS]),
            "detail": "ours Ae servo/positioning: " + ", ".join(
                f"{c} {ours_s[c][1] / ours_p[c][1]:.3g}" for c in CONTROLLERS)})
    # 8. peak positioning errors below 0.5 mrad on the road (the paper: class E)
    peak = max(tables[n]["ARSTC"][0] for n in (1, 2))
    claims.append({"claim": "ARSTC's peak positioning error stays below 0.5 mrad on the "
                            "road", "paper": True,
                   "ours": "yes" if peak < 0.5 else "no",
                   "detail": f"ours {peak:.3g} mrad"})
    return claims


@dataclass(frozen=True)
class PredictionRow:
    """The quasi-static prediction ``z1 = +D / (k1 kz)`` beside one ARSTC run.

    ``residual_plus`` and ``residual_minus`` are ``max |z1 -/+ D / (k1 kz)|``
    over the run relative to ``max |z1|``: the sign that fits gives the
    smaller one.
    """

    reference: str
    axis: str
    predicted_Me: float
    simulated_Me: float
    disturbance_rms: float
    disturbance_peak: float
    mean_M: float
    residual_plus: float
    residual_minus: float


def _prediction(results, scenario):
    """Quasi-static prediction of the error from the disturbance: z1 = +D / (k1 kz).

    With ``D = (f - d) / M`` the closed loop ``z2' = -kz z2 + D`` settles at
    ``z2 = D / kz`` and ``z2 = z1' + k1 z1`` at ``z1 = z2 / k1``, both with
    a plus sign (``z1 = q - xd``).

    Returns
    -------
    list of PredictionRow
        Per reference and axis of the ARSTC runs; Me in mrad, torques in N m,
        the mean inertia in kg m^2.
    """
    from ..linear.analytic import analytic_loop       # lazy: python-control imports pyplot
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
            gain = loop[axis]["k1"] * loop[axis]["kz"]
            z1 = run.signal(f"z1{axis}")
            peak = float(np.max(np.abs(z1)))
            rows.append(PredictionRow(
                reference, axis, 1e3 * np.max(np.abs(D)) / gain, run.metrics[axis]["Me"],
                float(np.sqrt(np.mean(d**2))), float(np.max(np.abs(d))),
                float(np.mean(M[:, i])),
                float(np.max(np.abs(z1 - D / gain))) / peak if peak else math.nan,
                float(np.max(np.abs(z1 + D / gain))) / peak if peak else math.nan))
    return rows


@dataclass(frozen=True)
class EstimateRow:
    """One friction estimate of ARSTC's positioning run: how far it moved and why."""

    name: str
    unit: str
    gamma: float
    change: float
    true_value: float
    time_constant: float


@dataclass(frozen=True)
class Difference:
    """The largest difference of a signal between two runs, beside the signal's peak."""

    figures: str
    signal: str
    largest: float
    peak: float
    unit: str


@dataclass(frozen=True)
class ReportNumbers:
    """Every number the reproduction report states, computed from the runs.

    :func:`analyse_report` fills it; :func:`~tceas_ctrl.reproduction.report.render_reproduction_report` only formats it.
    Errors in mrad unless named otherwise, times in s, torques in N m.
    """

    command: str
    version: str
    runs: int
    T: float
    dt: float
    jobs: int
    wall: float
    runs_wall_summed: float
    seed: int
    road_class: str
    solver: dict
    paper_T: float
    speed_kmh: float
    harmonics: int
    band: tuple
    coherence: float
    vehicle_mass: float
    wheels: int
    pitch_inertia: float
    axle_positions: tuple
    actuator_error_peak: float
    servo_switch: float
    operating_point: tuple
    gains: dict
    theta_hat0: tuple
    tables: dict
    ideal_tables: dict
    ideal_share: tuple
    ideal_gap: float
    claims: list
    loop: dict
    prediction: list
    paper_Me: float
    needed_acceleration: float
    M11: float
    needed_torque: float
    road_torque_peak: float
    estimates: list
    gamma_factor: float
    arc_factor: dict
    ours_arc: tuple
    paper_arc: tuple
    ratio_range: tuple
    delay_margins: tuple
    critical_rates: dict
    coincidence: list
    servo_vs_positioning: list
    command_gap_before_switch: float
    figure_stems: dict
    calibration: dict = field(default_factory=dict)
    #: Your controllers against ARSTC: :func:`user_comparison` of the tables.
    yours: dict = field(default_factory=dict)


def _road_settings(road_class, seed):
    """The road and vehicle a run uses (:func:`~tceas_ctrl.reproduction.runs.build_loop`)."""
    from ..blocks.road import road_disturbance      # lazy: python-control imports pyplot
    defaults = inspect.signature(road_disturbance).parameters
    profile = RoadProfile(road_class, seed=seed, n_bins=defaults["n_bins"].default,
                          coherence=defaults["coherence"].default)
    vehicle = VehicleParams()
    wheels = 2 * len(vehicle.axle_positions)
    return {"speed_kmh": 3.6 * vehicle.speed, "harmonics": profile.n_bins,
            "band": (profile.n_low, profile.n_high), "coherence": profile.coherence,
            "vehicle_mass": vehicle.sprung_mass + wheels * vehicle.unsprung_mass,
            "wheels": wheels, "pitch_inertia": vehicle.pitch_inertia,
            "axle_positions": tuple(vehicle.axle_positions)}


def _estimate_rows(results, scenario, loop, operating_point):
    box = AdaptationParams()          # the reproduction's runs use the paper's
    x = _estimate_array(results[(scenario, "positioning", "ARSTC")])
    if x is None:                     # a run that stored no estimates: no rows
        return []
    M = matrices(list(operating_point), [0.0, 0.0])[0]
    truth = FrictionParams().theta
    return [EstimateRow(name, THETA_UNITS[name[:3]], float(box.gamma[i]),
                        float(x[i, -1] - x[i, 0]), float(truth[i]),
                        float(M[i // 3, i // 3]**2 * loop["ha"[i // 3]]["kz"] / box.gamma[i]))
            for i, name in enumerate(THETA_NAMES)]


def largest_difference(results, scenario, reference, name, a="ARSTC", b="ARSC"):
    """``max |a - b|`` of signal `name` between two controllers' runs, and `a`'s peak.

    Parameters
    ----------
    results : dict
        ``{(scenario, reference, controller): RunResult}``.
    scenario, reference : str
        The runs compared.
    name : str
        A signal of the runs (``'z1h'``, ``'uh'``, ...).
    a, b : str, optional
        The controllers (ARSTC and ARSC by default).

    Returns
    -------
    difference, peak : float
    """
    x = results[(scenario, reference, a)].signal(name)
    y = results[(scenario, reference, b)].signal(name)
    return float(np.max(np.abs(x - y))), float(np.max(np.abs(x)))


def _figure_signals(kind, axis):
    """``(signal, unit)`` of the ARSTC - ARSC panels of a figure of `kind`."""
    return {"errors": ((f"z1{axis}", "rad"),), "inputs": (("uh", "V"), ("ua", "V"))}.get(kind, ())


def _twin(number):
    """The positioning figure of the kind and axis of figure `number`."""
    kind, _, axis, _ = FIGURES[number]
    return next(n for n, f in FIGURES.items() if f[:3] == (kind, "positioning", axis))


def _coincidence(results, scenario):
    """ARSTC - ARSC in every signal of the error and input figures."""
    return [Difference(f"{number}", name, *largest_difference(results, scenario, reference, name),
                       unit) for number, (kind, reference, axis, _) in FIGURES.items()
            for name, unit in _figure_signals(kind, axis)]


def _servo_vs_positioning(results, scenario):
    """Figures 13-15 against 6, 7 and 10: servo minus positioning, ARSTC."""
    pos, servo = (results[(scenario, r, "ARSTC")] for r in REFERENCES)
    return [Difference(f"{number} vs {_twin(number)}", name,
                       float(np.max(np.abs(servo.signal(name) - pos.signal(name)))),
                       float(np.max(np.abs(pos.signal(name)))), unit)
            for number, (kind, reference, axis, _) in FIGURES.items() if reference == "servo"
            for name, unit in _figure_signals(kind, axis)]


def _command_gap(results, scenario, switch):
    pos, servo = (results[(scenario, r, "ARSTC")] for r in REFERENCES)
    before = pos.time < switch
    return max(float(np.max(np.abs(servo.signal(f"xd{a}")[before] - pos.signal(f"xd{a}")[before]),
                                initial=0.0)) for a in "ha")


def _ideal_numbers(results, scenario):
    if not any(k[0] == "ideal" for k in results):
        return {}, (math.nan, math.nan), math.nan
    ideal = {n: table_rows(results, n, "ideal") for n in TABLE_RUNS}
    shares = [ideal[n]["ARSC"][0] / table_rows(results, n, scenario)["ARSC"][0]
              for n in TABLE_RUNS]
    gap = max(abs(ideal[n]["ARSTC"][k] / ideal[n]["ARSC"][k] - 1)
              for n in TABLE_RUNS for k in range(3))
    return ideal, (min(shares), max(shares)), gap


def _check_figure(number):
    if number not in FIGURES:
        raise ValueError(f"number = {number!r} is not allowed: the paper's figures are 4-15")


def figure_stem(number, scenario="road"):
    """The file name of figure `number` without extension: the road's have no suffix.

    Parameters
    ----------
    number : int
        The paper's figure, 4-15.
    scenario : str, optional

    Returns
    -------
    str

    Examples
    --------
    >>> figure_stem(6), figure_stem(6, "ideal")
    ('figure_06', 'figure_06_ideal')
    """
    _check_figure(number)
    return f"figure_{number:02d}" if scenario == "road" else f"figure_{number:02d}_{scenario}"


def critical_rates():
    """The lowest sample rates at which the report's sampled ARSTC loop is stable, Hz.

    The linearized loop at the positioning command's operating point,
    without and with one sample of delay. It needs no run, so
    :func:`~tceas_ctrl.reproduction.reproduce` computes it in its worker
    pool while the runs go on.

    Returns
    -------
    dict
        ``{0: rate, 1: rate}``, keyed by the delay in samples.
    """
    from ..linear.sampled import critical_sample_rate
    qh, qa = (float(v) for v in PositioningReference().amplitude)
    return {d: critical_sample_rate("ARSTC", d, qh=qh, qa=qa, rtol=1e-2) for d in (0, 1)}


def analyse_report(results, meta, scenario="road", rates=None):
    """Compute every number of ``report.md`` from the runs and their settings.

    Parameters
    ----------
    results : dict
        ``{(scenario, reference, controller): RunResult}``; needs the
        `scenario` runs of every controller and command, and uses the
        'ideal' and 'calibrated' ones if present.
    meta : dict
        ``command``, ``version``, ``runs``, ``T``, ``dt``, ``jobs``, ``wall``,
        ``sim_wall`` (the runs' wall times added up), ``seed``,
        ``road_class``, ``solver`` and optionally ``calibration``
        (``{'scale': ...}``), as :func:`~tceas_ctrl.reproduction.runner.reproduce` gives them.
    scenario : str, optional
    rates : dict, optional
        :func:`critical_rates`, if computed already; computed if omitted.

    Returns
    -------
    ReportNumbers
    """
    from ..linear.analytic import analytic_loop
    loop = analytic_loop()
    gains = ControllerGains()
    operating_point = tuple(float(v) for v in PositioningReference().amplitude)
    tables = {n: table_rows(results, n, scenario) for n in TABLE_RUNS}
    ideal, ideal_share, ideal_gap = _ideal_numbers(results, scenario)
    prediction = _prediction(results, scenario)
    first = next(r for r in prediction if (r.reference, r.axis) == ("positioning", "h"))
    paper_Me = PAPER_TABLES[1]["ARSTC"][0]
    accel = paper_Me * 1e-3 * loop["h"]["k1"] * loop["h"]["kz"]
    estimates = _estimate_rows(results, scenario, loop, operating_point)
    theta_hat0 = tuple(AdaptationParams().initial_estimate.tolist())
    ratios = [tables[n][c][k] / PAPER_TABLES[n][c][k]
              for n in TABLE_RUNS for c in CONTROLLERS for k in range(3)]
    ours_arc = [tables[n]["ARC"][0] / tables[n]["ARSTC"][0] for n in TABLE_RUNS]
    paper_arc = [PAPER_TABLES[n]["ARC"][k] / PAPER_TABLES[n]["ARSTC"][k]
                 for n in TABLE_RUNS for k in range(2)]
    road_runs = [r for k, r in results.items() if k[0] == scenario]
    switch = ServoReference().t_switch
    calibration = {"scale": meta["calibration"]["scale"],
                   "tables": {n: table_rows(results, n, "calibrated") for n in TABLE_RUNS}
                   } if meta.get("calibration") else {}
    scenarios = [s for s in ("road", "ideal") if any(k[0] == s for k in results)]
    return ReportNumbers(
        command=meta["command"], version=meta["version"], runs=meta["runs"], T=meta["T"],
        dt=meta["dt"], jobs=meta["jobs"], wall=meta["wall"],
        runs_wall_summed=meta["sim_wall"], seed=meta["seed"], road_class=meta["road_class"],
        solver=meta["solver"], paper_T=PAPER_HORIZON,
        **_road_settings(meta["road_class"], meta["seed"]),
        actuator_error_peak=max(float(np.max(np.abs(r.signal(n)))) for r in road_runs
                                for n in ("fc", "fs")),
        servo_switch=switch, operating_point=operating_point,
        gains={"k1": tuple(gains.k1), "k2": tuple(gains.k2), "k2s": tuple(gains.k2s)},
        theta_hat0=theta_hat0, tables=tables, ideal_tables=ideal, ideal_share=ideal_share,
        ideal_gap=ideal_gap, claims=check_claims(results, scenario), loop=loop,
        prediction=prediction, paper_Me=paper_Me, needed_acceleration=accel,
        M11=first.mean_M, needed_torque=accel * first.mean_M,
        road_torque_peak=first.disturbance_peak, estimates=estimates,
        gamma_factor=min(e.time_constant for e in estimates) / meta["T"],
        arc_factor={a: loop[a]["kz"] / gains.k2[i] for i, a in enumerate("ha")},
        ours_arc=(min(ours_arc), max(ours_arc)), paper_arc=(min(paper_arc), max(paper_arc)),
        ratio_range=(min(ratios), max(ratios)),
        delay_margins=(min(v["delay_margin"] for v in loop.values()),
                       max(v["delay_margin"] for v in loop.values())),
        critical_rates=critical_rates() if rates is None else rates,
        coincidence=_coincidence(results, scenario),
        servo_vs_positioning=_servo_vs_positioning(results, scenario),
        command_gap_before_switch=_command_gap(results, scenario, switch),
        figure_stems={s: (figure_stem(min(FIGURES), s), figure_stem(max(FIGURES), s))
                      for s in scenarios},
        calibration=calibration, yours=user_comparison(tables))
