"""The digital study: its plan, its execution, and its results as numbers.

:func:`run_study` runs everything and returns a :class:`DigitalStudy` (no
text, no figures); :func:`digital_study` also writes the CSV files, the
figures (:mod:`~tceas_ctrl.digital.figures`) and ``digital_report.md``
(:mod:`~tceas_ctrl.digital.report`). :func:`digital_configuration` runs one
configuration and writes ``metrics.csv``.

The plan:

1. **Stability.** The critical sample rate of each controller at the
   paper's gains, exact sampled signals, no limit, delay 0 and 1: from the
   linearized loop in discrete time
   (:func:`~tceas_ctrl.linear.critical_sample_rate`) and by bisection on
   nonlinear runs of the positioning command
   (:func:`~tceas_ctrl.linear.simulated_critical_rate`).
2. **Sweeps** from the realistic configuration
   (:data:`~tceas_ctrl.digital.REALISTIC`, gains by the design rule of
   :mod:`~tceas_ctrl.digital.design`): encoder bits 14-24, the four speed
   estimators (same gains), the sample rate (gains by the design rule at each
   rate), the gain scale at 10 kHz, the voltage limit (270 V, 600 V, 1200 V,
   none); every controller,
   positioning command on the road, ``T_sweep`` seconds.
3. **The paper's claims** on its runs (both commands, road, 10 s) with the
   realistic configuration.
"""

import csv
import math
import time
from dataclasses import dataclass, field, replace

from .. import __version__
from ..linear.sampled import (critical_sample_rate, sampled_margins, sampled_point,
                              simulated_critical_rate)
from .._validation import check_range
from ..controllers import controller_block, is_user_controller
from ..hybrid import check_samples
from ..outputs import finish, prepare, writer
from ..params import ControllerGains
from ..parallel import Progress, available_cores, run_many, worker_pool
from ..reproduction.paper import CONTROLLERS, PAPER_TABLES, REFERENCES
from ..reproduction.analysis import check_claims, table_rows
from .design import (DESIGN_PHASE_MARGIN, REALISTIC, DesignError,
                     actuator_gain_scale, crossover_hz, design_gain_scale, phase_margins)
from .runs import METRICS_COLUMNS, DigitalRunSpec, execute_digital, metrics_rows

__all__ = ["DigitalStudy", "study_plan", "run_study", "digital_study", "digital_configuration",
           "SWEEPS"]

#: The swept values of each sweep.
SWEEPS = {
    "encoder_bits": (14, 16, 18, 20, 22, 24),
    "speed_estimator": ("exact", "difference", "filtered", "observer"),
    "rate": (2500.0, 5000.0, 10000.0, 20000.0),
    "gain_scale": (0.125, 0.25, 0.5, 1.0),
    "voltage_limit": (270.0, 600.0, 1200.0, math.inf),
}

#: Columns of ``sweeps.csv``.
SWEEP_COLUMNS = ("sweep", "value", "controller", "status", "rate_hz", "gain_scale",
                 "Me_h", "Ae_h", "Se_h", "Me_a", "Ae_a", "Se_a", "uh_max", "ua_max",
                 "uh_cmd_max", "ua_cmd_max", "saturated_fraction", "cause")


@dataclass
class DigitalStudy:
    """The numbers of the digital study (rendered by :mod:`~tceas_ctrl.digital.report`).

    Attributes
    ----------
    base : DigitalParams
        The realistic configuration.
    base_scale : float
        Its gain scale: the actuator-aware design's
        (:func:`~tceas_ctrl.digital.actuator_gain_scale`), or the phase
        rule's when no scale makes the configuration work.
    design : ActuatorDesign or None
        That design (None when none works; ``meta['design_error']`` says why).
    stability : list of dict
        Rows of ``stability.csv``.
    sweeps : list of dict
        Rows of ``sweeps.csv`` (:data:`SWEEP_COLUMNS`).
    realistic : dict
        ``{(scenario, reference, controller): RunResult}`` of the paper's runs
        under the realistic configuration (scenario ``'digital'``).
    claims : list of dict
        :func:`~tceas_ctrl.reproduction.analysis.check_claims` on `realistic`.
    margins : dict
        Discrete margins of the realistic configuration's linear loop per
        axis (``'h'``, ``'a'``): phase margin (deg), crossover (rad/s), delay
        margin (s), gain margin.
    boundary : list of dict
        Linear critical rate against gain scale, delay 0 and 1.
    crossover_hz : float
        Crossover of the faster axis at the paper's gains, Hz.
    meta : dict
        Settings, versions, wall times.
    """

    base: object
    base_scale: float
    stability: list
    sweeps: list
    realistic: dict
    claims: list
    margins: dict
    boundary: list
    crossover_hz: float
    design: object = None
    meta: dict = field(default_factory=dict)

    def base_statuses(self):
        """``[(controller, reference, status, limited share, peak command V, cause)]`` of the
        paper's runs under the base configuration (:mod:`tceas_ctrl.outcomes`)."""
        return [(key[2], key[1], r.extra["status"], r.extra.get("limited_share", math.nan),
                 max(r.extra.get("peak_command_h", math.nan),
                     r.extra.get("peak_command_a", math.nan)), r.extra.get("cause", ""))
                for key, r in self.realistic.items()]

    def base_works(self):
        """Whether every paper run under the base configuration is 'ok' (none at its limit)."""
        return all(s[2] == "ok" for s in self.base_statuses())

    def tables(self):
        """Our tables 1-4 under the realistic configuration: ``{n: {controller: (Me, Ae, Se)}}``."""
        return {n: table_rows(self.realistic, n, "digital") for n in PAPER_TABLES}

    def magnitude_answer(self):
        """Whether realistic configurations reach the paper's error magnitudes, as numbers.

        Returns
        -------
        dict
            ``paper_me`` and ``paper_ae`` (the paper's smallest and largest Me
            and Ae over its tables, mrad), ``ours_me`` and ``ours_ae`` (ours
            over the realistic runs), ``ratio_ae`` (the paper's smallest Ae
            over our largest realistic Ae) and ``in_band``: the completed
            sweep runs whose Ae on both axes lies within the paper's Ae range.
        """
        def span(tables, k):       # smallest and largest Me (k = 0) or Ae (k = 1)
            values = [v[k] for table in tables.values() for v in table.values()]
            return min(values), max(values)

        low, high = span(PAPER_TABLES, 1)
        ours = self.tables()
        return {"paper_me": span(PAPER_TABLES, 0), "paper_ae": (low, high),
                "ours_me": span(ours, 0), "ours_ae": span(ours, 1),
                "ratio_ae": low / span(ours, 1)[1],
                "in_band": [r for r in self.sweeps if r["status"] == "ok"
                            and all(low <= r[f"Ae_{axis}"] <= high for axis in ("h", "a"))]}


def _design_scale(digital):
    return digital.rate, design_gain_scale(digital)


def study_plan(base=REALISTIC, T_sweep=1.5, T_claims=10.0, seed=0, road_class="E",
               scales=None, base_scale=None):
    """The runs of the sweeps and of the claims.

    Parameters
    ----------
    scales : dict, optional
        ``{rate: gain scale}`` of the phase-margin design rule for the base
        and the swept rates, if already computed (:func:`run_study` computes
        them in its worker pool). The rate sweep takes them.
    base_scale : float, optional
        The base configuration's gain scale (the paper's runs and the other
        sweeps); the phase rule's at its rate if omitted.

    Returns
    -------
    sweeps : list of (sweep, value, DigitalRunSpec)
    claims : list of DigitalRunSpec
    """
    scales = dict(scales or {})

    def design(digital):
        if digital.rate not in scales:
            scales[digital.rate] = design_gain_scale(digital)
        return scales[digital.rate]

    scale = design(base) if base_scale is None else base_scale
    common = {"reference": "positioning", "T": T_sweep, "seed": seed, "road_class": road_class}
    sweeps = []
    for name, values in SWEEPS.items():
        for value in values:
            if name == "gain_scale":
                digital, gain = base, value
            else:
                setting = value if name != "voltage_limit" else (
                    None if math.isinf(value) else (value, value))
                digital = replace(base, **{name: setting})
                gain = design(digital) if name == "rate" else scale
            for controller in CONTROLLERS:
                sweeps.append((name, value, DigitalRunSpec(
                    controller, digital=digital, gain_scale=gain, study=name, value=value,
                    **common)))
    claims = [DigitalRunSpec(c, r, digital=base, gain_scale=scale, T=T_claims, seed=seed,
                             road_class=road_class, study="claims", value=r)
              for r in REFERENCES for c in CONTROLLERS]
    return sweeps, claims


#: Initial kick of the simulated stability probes, rad.
STABILITY_KICK = 1e-5


def _stability_row(item):
    controller, delay, rtol = item
    return {"controller": controller, "delay_samples": delay,
            "critical_rate_linear_hz": critical_sample_rate(controller, delay),
            "critical_rate_simulated_hz": simulated_critical_rate(
                controller, delay, rtol=rtol, kick=STABILITY_KICK)}


def _boundary_row(item):
    scale, delay = item
    return {"gain_scale": scale, "delay_samples": delay,
            "critical_rate_linear_hz": critical_sample_rate(
                "ARSTC", delay, gains=ControllerGains().scaled(scale), rtol=1e-2)}


def _sweep_row(name, value, result):
    spec, extra, m = result.spec, result.extra, result.metrics
    return {"sweep": name, "value": value, "controller": spec.controller,
            "status": extra["status"], "rate_hz": spec.digital.rate,
            "gain_scale": spec.gain_scale, "cause": extra["cause"],
            **{f"{k}_{a}": m[a][k] if m else math.nan for a in "ha" for k in ("Me", "Ae", "Se")},
            **{key: extra.get(key, math.nan)
               for key in ("uh_max", "ua_max", "uh_cmd_max", "ua_cmd_max", "saturated_fraction")}}


def run_study(base=REALISTIC, T_sweep=1.5, T_claims=10.0, seed=0, road_class="E", jobs=None,
              progress=True, stability_rtol=0.01, T_design=None):
    """Run the whole study and return its numbers.

    Parameters
    ----------
    base : DigitalParams, optional
        The realistic configuration the sweeps start from.
    T_sweep : float, optional
        Horizon of the sweep runs (positioning command), s.
    T_claims : float, optional
        Horizon of the paper's runs, s (the paper's 10).
    seed : int, optional
        Road seed.
    road_class : str, optional
    jobs : int, optional
        Worker processes (default: the available cores, at most the runs).
    progress : bool, optional
        Progress bar on stderr.
    stability_rtol : float, optional
        Relative tolerance of the simulated critical rate's bisection.
    T_design : float, optional
        Horizon of the runs that check the base's gains against its voltage
        limit (:func:`~tceas_ctrl.digital.actuator_gain_scale`), s; the
        sweeps' if omitted, so that the base configuration's sweep runs are
        judged on the horizon its gains were checked on (the share of samples
        at the limit of a start-up transient falls with the run's length).

    Returns
    -------
    DigitalStudy
    """
    start = time.perf_counter()
    stability_items = [(c, d, stability_rtol) for d in (0, 1) for c in CONTROLLERS]
    # the configurations whose gains the design rule sets: the base and the swept rates
    designs = [base] + [replace(base, rate=rate) for rate in SWEEPS["rate"] if rate != base.rate]
    n_runs = len(REFERENCES) * len(CONTROLLERS) + len(CONTROLLERS) * sum(
        len(v) for v in SWEEPS.values())
    jobs = min(jobs or available_cores(), available_cores(), n_runs)   # no more than the cores
    bar = Progress(n_runs + len(stability_items) + len(designs), enabled=progress,
                   unit="steps")
    with worker_pool(jobs) as pool:
        scales = dict(run_many(_design_scale, designs, pool, jobs, bar,
                               label=lambda d: f"design rule {d.rate:g} Hz"))
        # the base's gains: the phase rule's, lowered until its voltage stays inside the limit
        try:
            design = actuator_gain_scale(
                base, seed=seed, road_class=road_class,
                T=T_sweep if T_design is None else T_design,
                run_many=lambda f, specs: run_many(f, specs, pool, jobs))
            base_scale, design_error = design.scale, ""
        except DesignError as error:
            design, base_scale, design_error = None, scales[base.rate], str(error)
        sweeps, claims = study_plan(base, T_sweep, T_claims, seed, road_class, scales,
                                    base_scale)
        unique = dict.fromkeys(spec for _, _, spec in sweeps)   # equal configurations run once
        # the paper's long runs first, then the rest by length
        runs = list(claims) + sorted(unique, key=lambda s: -s.T * s.digital.rate)
        bar.total = len(runs) + len(stability_items) + len(designs)
        results = run_many(execute_digital, runs, pool, jobs, bar,
                           label=lambda spec: spec.label())
        stability = run_many(_stability_row, stability_items, pool, jobs, bar,
                             label=lambda item: f"stability {item[0]} delay {item[1]}")
        boundary = run_many(_boundary_row, [(scale, d) for d in (0, 1)
                                            for scale in SWEEPS["gain_scale"]], pool, jobs)
    by_spec = dict(zip(runs, results))
    realistic = {spec.key: by_spec[spec] for spec in claims}
    failed = [r for r in realistic.values() if r.extra["status"] == "unstable"]
    if failed:
        raise RuntimeError("the realistic configuration is unstable in the paper's runs: "
                           + "; ".join(r.extra["cause"] for r in failed))
    scale = base_scale
    gains = ControllerGains().scaled(scale)
    point = sampled_point("ARSTC", base, gains=gains)
    margins = {}
    for axis in ("h", "a"):
        m = sampled_margins(point, f"u{axis}")
        margins[axis] = {"phase_margin": m.phase_margin, "crossover": m.gain_crossover,
                         "delay_margin": m.delay_margin, "gain_margin": m.gain_margin}
    study = DigitalStudy(
        base=base, base_scale=scale, stability=stability,
        sweeps=[_sweep_row(name, value, by_spec[spec]) for name, value, spec in sweeps],
        realistic=realistic, claims=check_claims(realistic, "digital"), margins=margins,
        boundary=boundary, crossover_hz=crossover_hz(), design=design)
    ratio_scale = min(1.0, base.rate / (10.0 * crossover_hz()))
    study.meta = {"stability_kick": STABILITY_KICK, "stability_rtol": stability_rtol,
                  "fixed_ratio_scale": ratio_scale,
                  "fixed_ratio_margins": phase_margins(base, ratio_scale),
                  "version": __version__, "T_sweep": T_sweep, "T_claims": T_claims,
                  "seed": seed, "road_class": road_class, "jobs": jobs,
                  "design_phase_margin": DESIGN_PHASE_MARGIN, "runs": len(runs),
                  "phase_rule_scale": scales[base.rate], "design_error": design_error,
                  "sim_wall_summed": sum(r.wall_time for r in results),
                  "wall": time.perf_counter() - start}
    return study


def _write_csv(path, rows, columns=None):
    """`rows` (dicts) as a CSV file, the columns the first row's keys unless given; its name."""
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(columns or rows[0]), extrasaction="ignore")
        writer.writeheader()
        writer.writerows({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()}
                         for row in rows)
    return path.name


@writer
def digital_study(out, T_sweep=1.5, T_claims=10.0, seed=0, road_class="E", jobs=None,
                  progress=True, command="tceas-ctrl digital", T_design=None):
    """Run the full study and write its files to `out`.

    Writes ``stability.csv``, ``sweeps.csv``, ``tables_realistic.csv``,
    ``claims_realistic.csv``, the figures ``digital_error_vs_bits``,
    ``digital_error_vs_rate``, ``digital_stability_boundary``,
    ``digital_time_history`` (PNG and SVG) and ``digital_report.md``.

    Returns
    -------
    dict
        ``study`` (the :class:`DigitalStudy`), ``files``, ``wall`` (s).
    """
    from .figures import write_figures
    from .report import write_digital_report

    start = time.perf_counter()
    out = prepare(out, command)
    study = run_study(T_sweep=T_sweep, T_claims=T_claims, seed=seed, road_class=road_class,
                      jobs=jobs, progress=progress, T_design=T_design)
    files = [_write_csv(out / "stability.csv", study.stability),
             _write_csv(out / "sweeps.csv", study.sweeps, SWEEP_COLUMNS)]
    rows = [{"table": number, "controller": controller, **dict(zip(("Me", "Ae", "Se"), values)),
             **dict(zip(("paper_Me", "paper_Ae", "paper_Se"), PAPER_TABLES[number][controller]))}
            for number, table in study.tables().items() for controller, values in table.items()]
    files.append(_write_csv(out / "tables_realistic.csv", rows))
    files.append(_write_csv(out / "claims_realistic.csv", [
        {**c, "paper": {True: "yes", False: "no", None: "figures"}[c["paper"]]}
        for c in study.claims]))
    files += write_figures(study, out)
    study.meta["command"] = command
    study.meta["wall_before_report"] = time.perf_counter() - start
    files.append(write_digital_report(study, out).name)
    finish(out, files)
    return {"study": study, "files": files, "wall": time.perf_counter() - start}


@writer
def digital_configuration(out, digital, controllers=CONTROLLERS, references=REFERENCES,
                          gain_scale=1.0, T=10.0, seed=0, road=True, road_class="E",
                          jobs=None, progress=True, command="tceas-ctrl digital"):
    """Run one digital configuration for the given controllers and commands.

    `controllers` may name yours as ``"module:function"``: a function of
    ``digital`` that returns the discrete-time controller block at
    ``digital.Ts`` (see :mod:`tceas_ctrl.controllers`).

    Writes ``metrics.csv`` (:data:`~tceas_ctrl.digital.runs.METRICS_COLUMNS`;
    a failed run has status 'failed', empty metrics, and its cause printed).

    Returns
    -------
    dict
        ``results`` (``[RunResult]``), ``files``, ``wall`` (s).
    """
    start = time.perf_counter()
    for name in controllers:
        if is_user_controller(name):
            controller_block(name, digital=digital)     # found and fitting, before any run
            if gain_scale != 1.0:
                raise ValueError(f"gain_scale = {gain_scale!r} is given with the controller "
                                 f"{name!r}: it scales the paper's controllers' gains; "
                                 "set your block's own parameters instead")
        elif name not in CONTROLLERS:
            raise ValueError(f"controllers: {name!r} is not allowed: must be one of "
                             f"{', '.join(CONTROLLERS)} or 'module:function'")
    # the runs fit, before anything is written
    check_samples(digital.rate, check_range("T", T, 0.0, low_open=True, unit="s"))
    out = prepare(out, command)
    specs = [DigitalRunSpec(c, r, digital=digital, gain_scale=gain_scale, T=T, seed=seed,
                            road=road, road_class=road_class, study="configuration",
                            value=r) for r in references for c in controllers]
    jobs = min(jobs or available_cores(), available_cores(), len(specs))
    bar = Progress(len(specs), enabled=progress)
    with worker_pool(jobs) as pool:
        results = run_many(execute_digital, specs, pool, jobs, bar,
                           label=lambda spec: f"{spec.controller} {spec.reference}")
    rows = [row for result in results for row in metrics_rows(result)]
    files = [_write_csv(out / "metrics.csv", rows, METRICS_COLUMNS)]
    finish(out, files)
    return {"results": results, "files": files, "wall": time.perf_counter() - start}
