"""The linear analysis report: ``tceas-ctrl linear-report --out DIR``.

Writes a self-contained ``report.html`` (figures embedded, opens offline),
the same content as ``report.md`` (figures as PNG files beside it), and the
tables as CSV: operating points, margins per point and loop-breaking point,
the margin map, the friction's local slope.
"""

import csv
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import __version__
from .._validation import as_vector, check_choice, check_range
from ..laws.tracking import VARIANTS
from ..model.mechanics import matrices
from ..outputs import finish, prepare
from ..params import ControllerGains, DigitalParams
from ..reporting import Document, format_number as _f
from .analytic import analytic_loop, analytic_loop_system
from .linearize import linear_blocks, linear_plant, loop_transfer, loop_transfer_matrix
from .maps import friction_slope, margin_map
from .margins import loop_margins, zoh_sample_rate
from .plots import (bode_figure, friction_slope_figure, margin_map_figure, nyquist_figure,
                    plant_bode_figure, singular_values_figure)
from .points import frozen_point, static_equilibrium
from .sampled import (critical_sample_rate, is_stable, sampled_margins, sampled_point,
                      sampled_poles)

__all__ = ["LinearReportConfig", "linear_report", "SAMPLED_RATES"]

#: Sample rates of the report's discrete-time margins, Hz.
SAMPLED_RATES = (10000.0, 20000.0, 50000.0)


@dataclass
class LinearReportConfig:
    """What the linear report analyses.

    Attributes
    ----------
    controller : str
        'ARSTC', 'ARSC' or 'ARC'.
    gains : ControllerGains
    points : list of 4-tuples
        ``(qh, qa, wh, wa)`` operating points for the detailed analysis.
    qh_grid : list of float
        Elevation angles of the margin map, rad.
    speeds : list of float
        Axis speeds of the margin map, rad/s.
    qa : float
        Azimuth angle of the margin map, rad.
    remaining_phase_margin : float
        Phase margin a sampled implementation must keep, deg.
    """

    controller: str = "ARSTC"
    gains: ControllerGains = field(default_factory=ControllerGains)
    points: list = field(default_factory=lambda: [(0.1, 0.6, 0.0, 0.0), (0.1, 0.6, 0.1, 0.1),
                                                  (0.5, 1.0, 0.0, 0.0), (0.5, 1.0, 0.5, 0.5)])
    qh_grid: list = field(default_factory=lambda: list(np.round(np.linspace(-0.1, 0.6, 8), 4)))
    speeds: list = field(default_factory=lambda: [0.0, 0.01, 0.1, 0.5])
    qa: float = 0.6
    remaining_phase_margin: float = 45.0

    def __post_init__(self):
        self.controller = check_choice("controller", self.controller, tuple(VARIANTS))
        if isinstance(self.gains, dict):
            self.gains = ControllerGains.from_dict(self.gains)
        if not isinstance(self.gains, ControllerGains):
            raise TypeError(f"gains = {self.gains!r} is not allowed: must be a "
                            "ControllerGains or a dict of its fields")
        self.points = [as_vector(f"points[{i}]", p, 4) for i, p in enumerate(self.points)]
        if not self.points:
            raise ValueError("points is empty: give at least one (qh, qa, wh, wa)")
        for name in ("qh_grid", "speeds"):
            if not list(getattr(self, name)):
                raise ValueError(f"{name} is empty: give at least one value")
        self.qh_grid = [check_range(f"qh_grid[{i}]", q, -0.7, 2.4, unit="rad")
                        for i, q in enumerate(self.qh_grid)]
        self.speeds = [check_range(f"speeds[{i}]", w, unit="rad/s")
                       for i, w in enumerate(self.speeds)]
        self.qa = check_range("qa", self.qa, unit="rad")
        self.remaining_phase_margin = check_range(
            "remaining_phase_margin", self.remaining_phase_margin, 0.0, 90.0, unit="deg")

    @classmethod
    def from_file(cls, path):
        """Read a JSON config: keys are the attribute names (all optional)."""
        data = json.loads(Path(path).read_text())
        if not isinstance(data, dict):
            raise ValueError(f"config {path}: must hold a JSON object")
        known = set(cls.__dataclass_fields__)
        unknown = sorted(set(data) - known)
        if unknown:
            raise ValueError(f"config {path}: unknown key(s) {unknown}; allowed: {sorted(known)}")
        return cls(**data)

    def to_dict(self):
        return {"controller": self.controller, "gains": self.gains.to_dict(),
                "points": [list(p) for p in self.points], "qh_grid": self.qh_grid,
                "speeds": self.speeds, "qa": self.qa,
                "remaining_phase_margin": self.remaining_phase_margin}


def _write_csv(path, rows):
    with open(path, "w", newline="") as f:
        writer = csv.DictWriter(f, fieldnames=list(rows[0]))
        writer.writeheader()
        writer.writerows(rows)


def linear_report(out, config=None, command="tceas-ctrl linear-report"):
    """Write the linear analysis report to `out`.

    Parameters
    ----------
    out : str or path
    config : LinearReportConfig, optional
    command : str, optional
        Recorded in the report.

    Returns
    -------
    dict
        ``files`` written and the computed ``margins`` rows.
    """
    cfg = config or LinearReportConfig()
    out = prepare(out, command)
    doc = Document(out)
    kw = {"gains": cfg.gains}
    doc.heading(f"Linear analysis of the {cfg.controller} loop", 1)
    doc.para(f"Command: {command}. tceas-ctrl {__version__}. Gains k1 = {cfg.gains.k1}, "
             f"k2 = {cfg.gains.k2}, k2s = {cfg.gains.k2s}.")

    # operating points
    doc.heading("Operating points")
    doc.para("Static equilibria (control.find_operating_point on the plant with its friction, "
             "result checked) and the frozen points analysed below: the loop tracks a ramp "
             "through (q, qdot) with zero error, so the speeds need not be zero.")
    op_rows = []
    for qh, qa, wh, wa in cfg.points:
        eq = static_equilibrium(qh, qa)
        op_rows.append({"qh": qh, "qa": qa, "wh": wh, "wa": wa,
                        "uh_hold": float(eq.inputs[0]), "ua_hold": float(eq.inputs[1])})
    _write_csv(out / "operating_points.csv", op_rows)
    doc.table(["qh (rad)", "qa (rad)", "wh (rad/s)", "wa (rad/s)", "uh at rest (V)",
               "ua at rest (V)"],
              [[r["qh"], r["qa"], r["wh"], r["wa"], _f(r["uh_hold"]), _f(r["ua_hold"])]
               for r in op_rows])

    # margins at every point and loop-breaking point
    doc.heading("Margins per axis and loop-breaking point")
    analytic = analytic_loop(cfg.gains, cfg.controller)
    margin_rows, first = [], None
    for qh, qa, wh, wa in cfg.points:
        point = frozen_point(cfg.controller, qh, qa, wh, wa, **kw)
        blocks = linear_blocks(point)
        if first is None:
            first = (point, blocks)
        for at, axis in (("uh", "h"), ("ua", "a")):
            for other in ("closed", "open"):
                m = loop_margins(loop_transfer(point, at, other, blocks))
                margin_rows.append({
                    "qh": qh, "qa": qa, "wh": wh, "wa": wa, "break_at": at,
                    "other_loop": other, "gain_crossover_rad_s": m.gain_crossover,
                    "phase_margin_deg": m.phase_margin, "delay_margin_us": 1e6 * m.delay_margin,
                    "gain_margin": m.gain_margin, "lower_gain_margin": m.lower_gain_margin,
                    "zoh_min_rate_hz": zoh_sample_rate(m, cfg.remaining_phase_margin),
                    "note": m.note,
                    "analytic_crossover_rad_s": analytic[axis]["crossover"],
                    "analytic_phase_margin_deg": analytic[axis]["phase_margin"]})
    _write_csv(out / "margins.csv", margin_rows)
    doc.table(["point (qh, qa, wh, wa)", "break at", "other loop", "crossover (rad/s)",
               "PM (deg)", "delay margin (us)", "GM", "lower GM",
               f"ZOH rate for PM {cfg.remaining_phase_margin:g} deg (kHz)"],
              [[f"({r['qh']:g}, {r['qa']:g}, {r['wh']:g}, {r['wa']:g})", r["break_at"],
                r["other_loop"], r["note"] or _f(r["gain_crossover_rad_s"], 6),
                *(["-"] * 5 if r["note"] else [
                    _f(r["phase_margin_deg"], 6), _f(r["delay_margin_us"]), _f(r["gain_margin"]),
                    _f(r["lower_gain_margin"]), _f(r["zoh_min_rate_hz"] / 1e3)])]
               for r in margin_rows])
    doc.para("Margins are computed on the state-space model: its frequency response on a "
             "dense grid, each crossing refined by root finding on L(jw), cross-checked "
             "against control.stability_margins on the same response (a transfer-function "
             "conversion of the linearized loop is avoided). A lower gain margin below 1 "
             "marks a phase crossover where |L| > 1: the loop would go unstable if its gain "
             "fell by that factor.")

    # analytic cross-check
    doc.heading("Cross-check against the exact-cancellation loop (spec section 12)")
    rows = []
    for at, axis in (("uh", "h"), ("ua", "a")):
        lin = [r for r in margin_rows if r["break_at"] == at]
        worst_w = max(abs(r["gain_crossover_rad_s"] / analytic[axis]["crossover"] - 1)
                      for r in lin)
        worst_pm = max(abs(r["phase_margin_deg"] - analytic[axis]["phase_margin"]) for r in lin)
        rows.append([at, _f(analytic[axis]["crossover"], 6),
                     _f(analytic[axis]["phase_margin"], 5),
                     _f(1e6 * analytic[axis]["delay_margin"]), f"{worst_w:.2e}",
                     f"{worst_pm:.2e}"])
    doc.table(["loop", "analytic crossover (rad/s)", "analytic PM (deg)",
               "analytic delay margin (us)", "largest relative crossover difference",
               "largest PM difference (deg)"], rows)

    # friction slope
    doc.heading("The friction's local slope")
    speeds = [0.0, 1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.3, 1.0]
    slopes = friction_slope(speeds)
    _write_csv(out / "friction_slope.csv", [{"speed": w, "slope_h": slopes[0, k],
                                              "slope_a": slopes[1, k]}
                                             for k, w in enumerate(speeds)])
    doc.table(["speed (rad/s)", "dTfh/dwh (N m s/rad)", "dTfa/dwa (N m s/rad)"],
              [[w, _f(slopes[0, k]), _f(slopes[1, k])] for k, w in enumerate(speeds)])
    grid = np.logspace(-4, 1, 300)
    doc.figure(friction_slope_figure(grid, np.abs(friction_slope(grid))), "friction_slope",
               "Magnitude of the friction's local slope against speed (negative in the "
               "Stribeck dip)")

    # plots at the first point
    point, blocks = first
    L = {f"L at {at} (other loop closed)": loop_transfer(point, at, "closed", blocks)
         for at in ("uh", "ua")}
    L["analytic L (h)"] = analytic_loop_system("h", cfg.gains, cfg.controller)
    L["analytic L (a)"] = analytic_loop_system("a", cfg.gains, cfg.controller)
    doc.heading(f"Loop transfers at {point.label}")
    doc.figure(bode_figure(L), "bode", "Bode plot of the loop transfers, crossover and phase "
                                       "margin marked")
    doc.figure(nyquist_figure({k: v for k, v in L.items() if not k.startswith("analytic")}),
               "nyquist", "Nyquist curves near -1 (dashed: negative frequencies)")
    doc.figure(singular_values_figure(loop_transfer_matrix(point, blocks)), "singular_values",
               "Singular values of the 2x2 loop L, its sensitivity S and complementary "
               "sensitivity T")
    plants = {}
    for qh, qa, wh, wa in ((0.1, 0.6, 0.0, 0.0), (0.1, 0.6, 0.01, 0.01),
                           (0.1, 0.6, 0.5, 0.5)):
        p = frozen_point(cfg.controller, qh, qa, wh, wa, **kw)
        plants[f"speed {wh:g} rad/s"] = linear_plant(p)
    doc.figure(plant_bode_figure(plants), "plant_bode",
               "Open-loop plant with friction, at rest and moving (qh = 0.1, qa = 0.6 rad)")
    poles = {k: np.sort(np.linalg.eigvals(P.A).real) for k, P in plants.items()}

    # margin map
    doc.heading("Margin map over operating points")
    mmap = margin_map(cfg.controller, cfg.qh_grid, cfg.speeds, cfg.qa, **kw)
    _write_csv(out / "margin_map.csv", mmap.rows())
    doc.figure(margin_map_figure(mmap), "margin_map", "Phase and delay margins over qh and "
                                                      "axis speed")
    pm_all = np.concatenate([mmap.field(at, "phase_margin").ravel() for at in ("uh", "ua")])

    # the sampled loop, exactly in discrete time
    doc.heading("The sampled loop in discrete time")
    qh0, qa0 = cfg.points[0][:2]
    critical = {d: critical_sample_rate(cfg.controller, d, qh=qh0, qa=qa0, gains=cfg.gains,
                                        rtol=1e-3) for d in (0, 1)}
    sampled_rows = []
    for rate in SAMPLED_RATES:
        for delay in (0, 1):
            spoint = sampled_point(cfg.controller, DigitalParams(rate=rate, delay_samples=delay),
                                   qh=qh0, qa=qa0, gains=cfg.gains)
            stable = is_stable(sampled_poles(spoint))
            row = {"rate_hz": rate, "delay_samples": delay, "stable": stable}
            for at in ("uh", "ua"):
                m = sampled_margins(spoint, at) if stable else None
                row[f"pm_{at}_deg"] = m.phase_margin if m else math.nan
                row[f"crossover_{at}_rad_s"] = m.gain_crossover if m else math.nan
                row[f"delay_margin_{at}_s"] = m.delay_margin if m else math.nan
            sampled_rows.append(row)
    _write_csv(out / "sampled_margins.csv", sampled_rows)
    doc.para(f"The linearized plant (with friction) discretized with the zero-order hold, the "
             f"digital controller linearized at its samples with the delay as its delay line "
             f"(z^-d), closed at qh = {qh0:g}, qa = {qa0:g} rad at rest, exact sampled angles "
             f"and speeds: the loop is stable from {critical[0] / 1e3:.4g} kHz without delay "
             f"and from {critical[1] / 1e3:.4g} kHz with one sample of delay (the lowest rate "
             "at which every closed-loop pole lies inside the unit circle, by bisection). "
             "Discrete-time margins, on the unit circle up to the Nyquist frequency, beside the "
             "continuous ones above:")
    doc.table(["rate (kHz)", "delay (samples)", "stable", "PM at uh (deg)", "PM at ua (deg)",
               "delay margin uh (us)", "delay margin ua (us)"],
              [[_f(r["rate_hz"] / 1e3), r["delay_samples"], "yes" if r["stable"] else "no",
                _f(r["pm_uh_deg"]), _f(r["pm_ua_deg"]), _f(1e6 * r["delay_margin_uh_s"]),
                _f(1e6 * r["delay_margin_ua_s"])] for r in sampled_rows])

    # interpretation
    doc.heading("Interpretation")
    h, a = analytic["h"], analytic["a"]
    rate_h = zoh_sample_rate(loop_margins(analytic_loop_system("h", cfg.gains,
                                                               cfg.controller)),
                             cfg.remaining_phase_margin)
    rate_a = zoh_sample_rate(loop_margins(analytic_loop_system("a", cfg.gains,
                                                               cfg.controller)),
                             cfg.remaining_phase_margin)
    k_loop = h["k1"] * h["kz"] * matrices([0.1, 0.6], [0.0, 0.0])[0][0, 0]
    doc.items([
        f"The controller cancels the model, so the loop is the analytic one at every point: "
        f"crossover {h['crossover']:.0f} rad/s ({h['crossover'] / (2 * math.pi):.0f} Hz) "
        f"vertical and {a['crossover']:.0f} rad/s ({a['crossover'] / (2 * math.pi):.0f} Hz) "
        f"horizontal, phase margin {h['phase_margin']:.1f} and {a['phase_margin']:.1f} deg. "
        + (f"Over the map the phase margin varies between {np.nanmin(pm_all):.4f} and "
         f"{np.nanmax(pm_all):.4f} deg" if np.isfinite(pm_all).any() else
         "No point of the map has a gain crossover in the frequency grid")
        + (f" ({int(np.sum(~np.isfinite(pm_all)))} of {pm_all.size} loops have no gain "
           "crossover in the grid or are unstable)." if not np.isfinite(pm_all).all() else "."),
        f"The delay margins are {1e6 * h['delay_margin']:.0f} us and "
        f"{1e6 * a['delay_margin']:.0f} us: a loop delay of "
        f"{1e6 * min(h['delay_margin'], a['delay_margin']):.0f} us destabilises the "
        f"{'vertical' if h['delay_margin'] < a['delay_margin'] else 'horizontal'} axis.",
        f"Keeping {cfg.remaining_phase_margin:g} deg of phase margin with a zero-order-hold "
        f"implementation needs at least {rate_h / 1e3:.3g} kHz (vertical) and "
        f"{rate_a / 1e3:.3g} kHz (horizontal); a 1 kHz zero-order hold (a delay of about "
        "half its period, 500 us) would "
        + ("exceed the delay margin: the loop would be unstable."
           if 500e-6 > min(h["delay_margin"], a["delay_margin"]) else
           "stay within the delay margin."),
        f"The friction's slope is {slopes[0, 0]:.0f} and {slopes[1, 0]:.0f} N m s/rad at rest "
        f"and only {slopes[0, -1]:.0f} and {slopes[1, -1]:.0f} at 1 rad/s; in the Stribeck dip "
        f"it turns negative ({slopes[1, 3]:.0f} N m s/rad at 0.01 rad/s, horizontal): the "
        "open-loop plant is then unstable (largest real part of its poles: "
        + ", ".join(f"{k}: {v[-1]:.3g} 1/s" for k, v in poles.items())
        + f"). Beside the loop's stiffness (k1 (k2 + k2s) M11 = {k_loop:.2g} N m/rad for the "
        "vertical axis) these slopes are negligible, which is why the margins do not move.",
    ])
    (out / "report.md").write_text(doc.markdown())
    (out / "report.html").write_text(doc.html_page("Linear analysis"))
    (out / "config.json").write_text(json.dumps(cfg.to_dict(), indent=2))
    files = doc.files + ["report.md", "report.html", "config.json", "operating_points.csv",
                         "margins.csv", "friction_slope.csv", "margin_map.csv",
                         "sampled_margins.csv"]
    finish(out, files)
    return {"files": files, "margins": margin_rows}
