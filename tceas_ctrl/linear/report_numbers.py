"""The linear report's numbers, computed by :func:`analyse_linear` into a :class:`LinearAnalysis`.

Analysis only, for ``tceas-ctrl linear-report``: operating points, margins
per point and loop-breaking point, robustness measures, the sampled loop's
margins, the margin map, the friction's local slope and the open-loop
plant's poles. :mod:`tceas_ctrl.linear.report` renders them.
"""

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import control as ct
import numpy as np

from .._validation import as_vector, check_choice, check_range
from ..controllers import controller_block, controller_factory, is_user_controller
from ..laws.tracking import VARIANTS
from ..model.mechanics import matrices
from ..parallel import Progress
from ..params import ControllerGains, DigitalParams
from .analytic import analytic_loop, analytic_loop_system
from .linearize import linear_blocks, linear_plant, loop_transfer, loop_transfer_matrix
from .maps import friction_slope, margin_map
from .margins import DEFAULT_OMEGA, is_stable, loop_margins, loop_robustness, zoh_sample_rate
from .points import frozen_point, static_equilibrium
from .sampled import critical_sample_rate, sampled_margins, sampled_point, sampled_poles

__all__ = ["LinearReportConfig", "LinearAnalysis", "LoopRow", "SampledRow", "analyse_linear",
           "SAMPLED_RATES", "FRICTION_SPEEDS", "RESOLUTION_STEPS", "PLANT_SPEEDS"]


#: Sample rates of the report's discrete-time margins, Hz.
SAMPLED_RATES = (10000.0, 20000.0, 50000.0)


#: Speeds of the friction-slope table, rad/s.
FRICTION_SPEEDS = (0.0, 1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.3, 1.0)


#: Relative finite-difference steps of the two linearizations whose difference is the
#: resolution of ``L`` (the tolerance of "identical" loops).
RESOLUTION_STEPS = (1e-7, 1e-6)


#: Speeds (both axes) of the open-loop plant's Bode plot and poles, rad/s.
PLANT_SPEEDS = (0.0, 0.01, 0.5)


@dataclass
class LinearReportConfig:
    """What the linear report analyses.

    Attributes
    ----------
    controller : str
        'ARSTC', 'ARSC' or 'ARC', or yours as ``"module:function"`` (a
        function that returns a controller block, see
        :mod:`tceas_ctrl.controllers`): then the report leaves out what only
        the paper's law has (the analytic loop, the gains, the sampled loop).
    gains : ControllerGains
        Of the paper's controller (the paper's for yours).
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
        if not is_user_controller(self.controller):
            self.controller = check_choice("controller", self.controller, tuple(VARIANTS))
        else:
            controller_factory(self.controller)         # found now, not after the first point
        if isinstance(self.gains, dict):
            self.gains = ControllerGains.from_dict(self.gains)
        if not isinstance(self.gains, ControllerGains):
            raise TypeError(f"gains = {self.gains!r} is not allowed: must be a "
                            "ControllerGains or a dict of its fields")
        if not self.paper and self.gains != ControllerGains():
            raise ValueError(f"gains are given but the controller is {self.controller!r}: "
                             "gains configure the paper's controllers; set your block's own "
                             "parameters instead")
        for name in ("points", "qh_grid", "speeds"):
            value = getattr(self, name)
            if isinstance(value, (str, bytes, dict)) or not hasattr(value, "__iter__"):
                raise ValueError(f"{name} = {value!r} is not allowed: must be a list")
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

    @property
    def paper(self):
        """Whether the controller is one of the paper's."""
        return not is_user_controller(self.controller)

    def loop_arguments(self):
        """``(controller, keyword arguments)`` for :func:`~tceas_ctrl.linear.frozen_point`."""
        if self.paper:
            return self.controller, {"gains": self.gains}
        return controller_block(self.controller), {}

    @classmethod
    def from_file(cls, path):
        """Read a JSON config: keys are the attribute names (all optional)."""
        path = Path(path)
        if path.suffix != ".json":
            raise ValueError(f"config {str(path)!r} is not allowed: the config is a JSON file "
                             "(.json)")
        try:
            data = json.loads(path.read_text())
        except (ValueError, UnicodeDecodeError) as exc:
            raise ValueError(f"config {str(path)!r} is not valid JSON: {exc}") from None
        if not isinstance(data, dict):
            raise ValueError(f"config {path}: must hold a JSON object")
        known = set(cls.__dataclass_fields__)
        unknown = sorted(set(data) - known)
        if unknown:
            raise ValueError(f"config {path}: unknown key(s) {unknown}; allowed: {sorted(known)}")
        try:
            return cls(**data)
        except (ValueError, TypeError) as exc:
            raise type(exc)(f"config {path}: {exc}") from None

    def to_dict(self):
        return {"controller": self.controller, "gains": self.gains.to_dict(),
                "points": [list(p) for p in self.points], "qh_grid": self.qh_grid,
                "speeds": self.speeds, "qa": self.qa,
                "remaining_phase_margin": self.remaining_phase_margin}


def _response(L, omega=DEFAULT_OMEGA):
    return ct.frequency_response(L, omega).complex.squeeze()


def _relative_difference(H1, H2):
    return float(np.max(np.abs(H1 - H2) / np.abs(H1)))


@dataclass
class LoopRow:
    """One loop of the margin tables: a point, where it is broken, the other loop.

    Attributes
    ----------
    point : tuple of float
        ``(qh, qa, wh, wa)``.
    break_at : {'uh', 'ua'}
    other : {'closed', 'open'}
    margins : LoopMargins
    robustness : LoopRobustness
    zoh_rate : float
        Hz, :func:`~tceas_ctrl.linear.zoh_sample_rate` (NaN with a note).
    same_as_closed : bool
        For an ``'open'`` row: its ``L`` equals the closed row's to within
        `tolerance` over the grid (the report prints the two as one row).
    difference : float
        Largest relative difference of ``L`` between other loop open and
        closed over :data:`~tceas_ctrl.linear.DEFAULT_OMEGA`.
    tolerance : float
        The linearization's resolution of ``L`` at this point: the largest
        relative change of the closed ``L`` over the grid between the relative
        finite-difference steps :data:`RESOLUTION_STEPS`.
    cause : str
        For an unstable row with the other loop open whose unstable pole is
        a pole of the held axis alone (its angle and speed block of the
        plant with friction): that pole, said in words; '' otherwise.
    """

    point: tuple
    break_at: str
    other: str
    margins: object
    robustness: object
    zoh_rate: float
    same_as_closed: bool = False
    difference: float = math.nan
    tolerance: float = math.nan
    cause: str = ""

    @property
    def note(self):
        """The margins' note, with the cause of an instability if it is known."""
        return self.margins.note + (f"; {self.cause}" if self.cause else "")

    @property
    def valid(self):
        """Whether its margins are margins (a stable loop with a crossover in the grid)."""
        return not self.margins.note

    def csv_row(self, analytic):
        """One row of ``margins.csv``: margins NaN (the reason in ``note``) when not margins."""
        m, r = self.margins, self.robustness
        ok, robust = self.valid, r.stable

        def keep(x, valid=ok):
            return x if valid else math.nan
        axis = "h" if self.break_at == "uh" else "a"
        qh, qa, wh, wa = self.point
        return {"qh": qh, "qa": qa, "wh": wh, "wa": wa, "break_at": self.break_at,
                "other_loop": self.other, "gain_crossover_rad_s": keep(m.gain_crossover),
                "phase_margin_deg": keep(m.phase_margin),
                "delay_margin_us": keep(1e6 * m.delay_margin),
                "gain_margin": keep(m.gain_margin),
                "lower_gain_margin": keep(m.lower_gain_margin),
                "lower_gain_margin_note": m.lower_gain_margin_note if ok else "",
                "zoh_min_rate_hz": self.zoh_rate, "note": self.note, "stable": m.stable,
                "ms": keep(r.ms, robust), "mt": keep(r.mt, robust),
                "disk_alpha": keep(r.disk_alpha, robust),
                "disk_gain_low": keep(r.disk_gain[0], robust),
                "disk_gain_high": keep(r.disk_gain[1], robust),
                "disk_phase_deg": keep(r.disk_phase, robust),
                "bandwidth_rad_s": keep(r.bandwidth, robust),
                "same_as_closed": self.same_as_closed,
                "difference_to_closed": self.difference, "identical_tolerance": self.tolerance,
                # NaN for a controller of yours, which has no analytic loop
                "analytic_crossover_rad_s": analytic[axis]["crossover"] if analytic
                else math.nan,
                "analytic_phase_margin_deg": analytic[axis]["phase_margin"] if analytic
                else math.nan}


@dataclass
class SampledRow:
    """The sampled loop at one rate and delay: stability and, if stable, its margins."""

    rate: float
    delay: int
    stable: bool
    margins: dict          # {'uh': LoopMargins or None, 'ua': ...}

    def csv_row(self):
        """One row of ``sampled_margins.csv`` (NaN margins when unstable or without crossover)."""
        row = {"rate_hz": self.rate, "delay_samples": self.delay, "stable": self.stable}
        for at in ("uh", "ua"):
            m = self.margins[at]
            ok = m is not None and not m.note
            row[f"pm_{at}_deg"] = m.phase_margin if ok else math.nan
            row[f"crossover_{at}_rad_s"] = m.gain_crossover if ok else math.nan
            row[f"delay_margin_{at}_s"] = m.delay_margin if ok else math.nan
        return row


@dataclass
class LinearAnalysis:
    """Every number of the linear report, computed by :func:`analyse_linear`.

    Attributes
    ----------
    config : LinearReportConfig
    operating_points : list of dict
        ``qh qa wh wa`` and the voltages holding the plant at rest there.
    loops : list of LoopRow
        Every point, both loop-breaking points, other loop closed and open.
    analytic : dict
        :func:`~tceas_ctrl.linear.analytic_loop`. This and the analytic,
        sampled, critical-rate and damping attributes are computed for the
        paper's controllers only (None or empty for a controller of yours).
    analytic_margins, analytic_robustness, analytic_zoh_rates : dict
        ``{'h': ..., 'a': ...}`` of the analytic loops (the rates in Hz, NaN
        with a note of the margins).
    friction_speeds : tuple of float
    friction_slopes : ndarray, shape (2, n)
        Signed local slope at `friction_speeds`, N m s/rad.
    plant_poles : dict
        ``{speed: poles}`` of the open-loop plant with friction at qh, qa of
        the first point.
    margin_map : MarginMap
    sampled : list of SampledRow
        At the first point's angles, at rest.
    continuous_at_rest : dict
        ``{'uh': LoopMargins, 'ua': ...}`` of the continuous loop (other
        loop closed) at those angles at rest, beside the sampled rows.
    critical_rates : dict
        ``{delay: Hz}``: lowest stable sample rate.
    loop_damping : tuple of float
        ``(k1 + k2 + k2s) M_ii`` of the vertical and horizontal axes at the
        first point at rest, N m s/rad: the damping the loop imposes, in the
        friction slope's units.
    figures : dict
        What the figures are drawn from: ``loops`` (the Bode and Nyquist
        loops, with the analytic ones), ``mimo`` (the 2x2 loop), ``plants``
        (``{speed: plant}``), ``friction`` (speeds and signed slopes) and
        labels.
    """

    config: object
    operating_points: list
    loops: list
    friction_speeds: tuple
    friction_slopes: np.ndarray
    plant_poles: dict
    margin_map: object
    # the paper's controllers only (None, or empty, for yours)
    analytic: dict = None
    analytic_margins: dict = None
    analytic_robustness: dict = None
    analytic_zoh_rates: dict = None
    sampled: list = field(default_factory=list)
    continuous_at_rest: dict = None
    critical_rates: dict = field(default_factory=dict)
    loop_damping: tuple = None
    figures: dict = field(default_factory=dict)

    @property
    def phase_resolution(self):
        """The phase margins' numerical resolution, deg: the largest linearization resolution
        of ``L`` over the points (relative, :data:`RESOLUTION_STEPS`) as a phase angle."""
        return float(np.degrees(max(r.tolerance for r in self.loops)))

    def rows(self, at=None, other=None, valid=None):
        """The loop rows, optionally only those broken at `at`, with `other`, valid or not."""
        return [r for r in self.loops if (at is None or r.break_at == at)
                and (other is None or r.other == other)
                and (valid is None or r.valid == valid)]

    def printed_rows(self):
        """The rows the margin tables print: an open row equal to its closed row is left out."""
        return [r for r in self.loops if not (r.other == "open" and r.same_as_closed)]

    def open_row(self, point, at):
        """The row of `point` broken at `at` with the other loop open."""
        return next(r for r in self.loops if r.point == point and r.break_at == at
                    and r.other == "open")

    def phase_margin_range(self, rows=None):
        """``(min, max)`` phase margin over `rows` with valid margins (NaN if none)."""
        pm = [r.margins.phase_margin for r in (rows if rows is not None else self.loops)
              if r.valid]
        return (min(pm), max(pm)) if pm else (math.nan, math.nan)

    def crosscheck(self, at):
        """Largest relative crossover and PM differences to the analytic loop (closed rows)."""
        axis = "h" if at == "uh" else "a"
        rows = self.rows(at=at, other="closed", valid=True)
        if not rows:
            return math.nan, math.nan
        ref = self.analytic[axis]
        return (max(abs(r.margins.gain_crossover / ref["crossover"] - 1) for r in rows),
                max(abs(r.margins.phase_margin - ref["phase_margin"]) for r in rows))


def _held_axis_poles(point, blocks, at):
    """Poles of the other axis alone (its angle-speed block of the plant with friction)."""
    P = linear_plant(point, blocks=blocks)
    names = ("qa", "wa") if at == "uh" else ("qh", "wh")
    idx = [next(i for i, s in enumerate(P.state_labels) if s.split("_")[-1] == n)
           for n in names]
    return np.linalg.eigvals(np.asarray(P.A)[np.ix_(idx, idx)])


def _cause(margins, held_poles, at):
    """Why a loop with the other axis open is unstable, if the held axis' own pole explains it."""
    if margins.stable or not math.isfinite(margins.unstable_pole):
        return ""
    p = margins.unstable_pole
    match = [z for z in held_poles if abs(z.real - p) <= 1e-3 * max(abs(p), 1e-12)]
    if not match:
        return ""
    axis = "horizontal" if at == "uh" else "vertical"
    return (f"the held {axis} axis' own mode: alone, its plant with friction has a pole at "
            f"s = {match[0].real:+.3g} 1/s")


def _operating_point(qh, qa, wh, wa):
    """A point with the voltages that hold the plant at rest at its angles."""
    eq = static_equilibrium(qh, qa)
    return {"qh": qh, "qa": qa, "wh": wh, "wa": wa, "uh_hold": float(eq.inputs[0]),
            "ua_hold": float(eq.inputs[1])}


def _point_rows(cfg, p, point, blocks):
    """The four rows of one point: broken at uh and ua, the other loop closed and open."""
    coarse = linear_blocks(point, eps=RESOLUTION_STEPS[1])
    rows = []
    for at in ("uh", "ua"):
        closed = loop_transfer(point, at, "closed", blocks)
        opened = loop_transfer(point, at, "open", blocks)
        Hc = _response(closed)
        tolerance = _relative_difference(Hc, _response(loop_transfer(point, at, "closed",
                                                                     coarse)))
        difference = _relative_difference(Hc, _response(opened))
        for other, L in (("closed", closed), ("open", opened)):
            m = loop_margins(L)
            cause = (_cause(m, _held_axis_poles(point, blocks, at), at)
                     if other == "open" and not m.stable else "")
            rows.append(LoopRow(
                tuple(float(v) for v in p), at, other, m, loop_robustness(L),
                zoh_sample_rate(m, cfg.remaining_phase_margin),
                same_as_closed=other == "open" and difference <= tolerance,
                difference=difference, tolerance=tolerance, cause=cause))
    return rows


def _analytic_loops(cfg):
    """The analytic loops per axis: systems, margins, robustness and zero-order-hold rates."""
    systems = {axis: analytic_loop_system(axis, cfg.gains, cfg.controller) for axis in "ha"}
    margins = {axis: loop_margins(L) for axis, L in systems.items()}
    return (systems, margins, {axis: loop_robustness(L) for axis, L in systems.items()},
            {axis: zoh_sample_rate(m, cfg.remaining_phase_margin) for axis, m in margins.items()})


def _sampled_row(cfg, rate, delay):
    """The sampled loop at the first point's angles, at rest: stability, margins if stable."""
    qh0, qa0 = cfg.points[0][:2]
    spoint = sampled_point(cfg.controller, DigitalParams(rate=rate, delay_samples=delay),
                           qh=qh0, qa=qa0, gains=cfg.gains)
    stable = is_stable(sampled_poles(spoint))
    return SampledRow(rate, delay, stable, {at: sampled_margins(spoint, at) if stable else None
                                            for at in ("uh", "ua")})


def _continuous_at_rest(cfg, loops, controller, kwargs):
    """The continuous margins beside the sampled rows: the rows' own if that point was analysed."""
    rest = (float(cfg.points[0][0]), float(cfg.points[0][1]), 0.0, 0.0)
    continuous = {at: next((r.margins for r in loops if r.point == rest and r.break_at == at
                            and r.other == "closed"), None) for at in ("uh", "ua")}
    if all(m is not None for m in continuous.values()):
        return continuous
    point = frozen_point(controller, *rest, **kwargs)
    blocks = linear_blocks(point)
    return {at: loop_margins(loop_transfer(point, at, "closed", blocks)) for at in ("uh", "ua")}


def _figures(point, blocks, analytic_systems, plants, angles):
    """What the figures are drawn from, at the first point."""
    loops = {f"L at {at} (other loop closed)": loop_transfer(point, at, "closed", blocks)
             for at in ("uh", "ua")}
    loops.update({f"analytic L ({axis})": L for axis, L in (analytic_systems or {}).items()})
    speeds = np.logspace(-4, 1, 300)
    return {"loops": loops, "point_label": point.label,
            "mimo": loop_transfer_matrix(point, blocks), "plants": plants,
            "plant_angles": angles, "friction": (speeds, friction_slope(speeds))}


def analyse_linear(config=None, progress=False):
    """Compute every number of the linear report.

    Parameters
    ----------
    config : LinearReportConfig, optional
    progress : bool, optional
        A progress bar on stderr, a step per operating point, margin-map
        cell and sampled analysis.

    Returns
    -------
    LinearAnalysis

    Examples
    --------
    >>> cfg = LinearReportConfig(points=[(0.1, 0.6, 0.0, 0.0)], qh_grid=[0.1], speeds=[0.0])
    >>> analysis = analyse_linear(cfg)                      # doctest: +SKIP
    >>> round(analysis.loops[0].margins.phase_margin, 1)    # doctest: +SKIP
    78.3
    """
    cfg = config or LinearReportConfig()
    if not isinstance(cfg, LinearReportConfig):
        raise TypeError(f"config = {cfg!r} is not allowed: must be a LinearReportConfig")
    qh0, qa0 = cfg.points[0][:2]
    controller, kwargs = cfg.loop_arguments()
    cells = len(cfg.qh_grid) * len(cfg.speeds)
    paper_steps = len(SAMPLED_RATES) * 2 + 2 if cfg.paper else 0
    bar = Progress(len(cfg.points) + cells + paper_steps, enabled=progress, unit="steps")
    points, blocks, loops = [], [], []
    for p in cfg.points:
        points.append(frozen_point(controller, *p, **kwargs))
        blocks.append(linear_blocks(points[-1], eps=RESOLUTION_STEPS[0]))
        loops += _point_rows(cfg, p, points[-1], blocks[-1])
        bar.step(f"point {p}")
    plants = {w: linear_plant(frozen_point(controller, qh0, qa0, w, w, **kwargs))
              for w in PLANT_SPEEDS}
    common = dict(config=cfg, operating_points=[_operating_point(*p) for p in cfg.points],
                  loops=loops, friction_speeds=tuple(FRICTION_SPEEDS),
                  friction_slopes=friction_slope(FRICTION_SPEEDS),
                  plant_poles={w: np.linalg.eigvals(P.A) for w, P in plants.items()},
                  margin_map=margin_map(controller, cfg.qh_grid, cfg.speeds, cfg.qa,
                                        step=lambda: bar.step("margin map"), **kwargs))
    if not cfg.paper:
        # yours: no analytic loop, no gains, no digital form of the law to sample
        return LinearAnalysis(**common, figures=_figures(points[0], blocks[0], None, plants,
                                                         (qh0, qa0)))
    analytic = analytic_loop(cfg.gains, cfg.controller)
    systems, margins, robustness, rates = _analytic_loops(cfg)
    critical = {}
    for d in (0, 1):
        critical[d] = critical_sample_rate(cfg.controller, d, qh=qh0, qa=qa0, gains=cfg.gains,
                                           rtol=1e-3)
        bar.step(f"critical rate, delay {d}")
    sampled = []
    for rate in SAMPLED_RATES:
        for delay in (0, 1):
            sampled.append(_sampled_row(cfg, rate, delay))
            bar.step(f"sampled loop {rate:g} Hz, delay {delay}")
    M = matrices([qh0, qa0], [0.0, 0.0])[0]
    # the damping the loop imposes, (k1 + k2 + k2s) M_ii, beside the friction's slope
    damping = tuple(float((analytic[ax]["k1"] + analytic[ax]["kz"]) * M[i, i])
                    for i, ax in enumerate("ha"))
    return LinearAnalysis(
        **common, analytic=analytic, analytic_margins=margins, analytic_robustness=robustness,
        analytic_zoh_rates=rates,
        sampled=sampled,
        continuous_at_rest=_continuous_at_rest(cfg, loops, controller, kwargs),
        critical_rates=critical, loop_damping=damping,
        figures=_figures(points[0], blocks[0], systems, plants, (qh0, qa0)))
