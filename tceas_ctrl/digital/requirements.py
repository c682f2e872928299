"""What hardware reaches an error: the cheapest digital configurations that meet a target Me.

:func:`search_requirements` answers "what rate, encoder, speed estimator,
delay and bus voltage do I need to reach an error of X on this road?". It
walks a grid of configurations (:class:`RequirementGrid`) from the cheapest
up, in a documented cost order; at each it designs the gains that respect
the actuator (:func:`~tceas_ctrl.digital.actuator_gain_scale`), runs both
of the paper's commands on the road with them, and calls the configuration
feasible when every run is ``ok`` (:mod:`tceas_ctrl.outcomes`) and its peak
error ``Me`` is at most the target on the axes asked for. It stops once it
holds the `count` cheapest feasible configurations (every cheaper one has
been tried), and says "not reachable with these grids" when none is.

Cost order (:data:`COST_ORDER`, changeable): fewest encoder bits, then the
lowest rate, then the lowest bus voltage, then the simplest speed estimator
(:data:`ESTIMATOR_COST`), then the most samples of delay the computation
is allowed (a slower processor is cheaper). The
configurations are evaluated in batches through the campaign's executor
(:func:`tceas_ctrl.campaign.runner.executor`), in local processes or on Dask.

Examples
--------
>>> grid = RequirementGrid(rates=(10000.0,), bits=(18, 20), estimators=("observer",),
...                        delays=(1,), voltages=(1200.0,))
>>> [(c.encoder_bits, c.rate) for c in grid.configurations()]
[(18, 10000.0), (20, 10000.0)]
"""

import math
from dataclasses import dataclass, field

from .._validation import check_choice, check_range
from ..outputs import writer
from ..params import DigitalParams

__all__ = ["RequirementGrid", "COST_ORDER", "ESTIMATOR_COST", "cost_key", "write_requirements",
           "evaluate_configuration", "search_requirements", "RequirementSearch"]

#: What "cheaper" means, most important first: the keys of :func:`cost_key`.
COST_ORDER = ("encoder_bits", "rate", "voltage", "estimator", "delay")
#: Speed estimators from the cheapest to compute to the dearest (``'exact'``: an ideal
#: speed sensor).
ESTIMATOR_COST = ("difference", "filtered", "observer", "exact")


@dataclass(frozen=True)
class RequirementGrid:
    """The configurations searched: every combination of these values.

    Attributes
    ----------
    rates : tuple of float
        Sample rates, Hz.
    bits : tuple of int
        Encoder bits per revolution.
    estimators : tuple of str
        Speed estimators (:class:`~tceas_ctrl.DigitalParams`).
    delays : tuple of int
        Samples of computation delay.
    voltages : tuple of float
        Bus voltages: the limit of both axes, V.
    """

    rates: tuple = (5000.0, 10000.0, 20000.0)
    bits: tuple = (16, 18, 20, 22)
    estimators: tuple = ("difference", "filtered", "observer")
    delays: tuple = (1,)
    voltages: tuple = (600.0, 1200.0)

    def __post_init__(self):
        for name in ("rates", "bits", "estimators", "delays", "voltages"):
            values = tuple(getattr(self, name))
            if not values:
                raise ValueError(f"{name} is empty: give at least one value")
            object.__setattr__(self, name, values)
        for rate in self.rates:
            check_range("rates[]", rate, 0.0, low_open=True, unit="Hz")
        for estimator in self.estimators:
            check_choice("estimators[]", estimator, ESTIMATOR_COST)

    def configurations(self, order=COST_ORDER):
        """Every configuration as :class:`~tceas_ctrl.DigitalParams`, the cheapest first."""
        configs = [DigitalParams(rate=r, encoder_bits=b, speed_estimator=e, delay_samples=d,
                                 voltage_limit=(v, v))
                   for r in self.rates for b in self.bits for e in self.estimators
                   for d in self.delays for v in self.voltages]
        return sorted(configs, key=lambda c: cost_key(c, order))


def cost_key(digital, order=COST_ORDER):
    """The sort key of a configuration: cheaper sorts first (see :data:`COST_ORDER`)."""
    parts = {"encoder_bits": digital.encoder_bits or 64, "rate": digital.rate,
             "voltage": max(digital.voltage_limit or (math.inf,)),
             "estimator": ESTIMATOR_COST.index(digital.speed_estimator),
             "delay": -digital.delay_samples}
    unknown = [k for k in order if k not in parts]
    if unknown or len(set(order)) != len(order):
        raise ValueError(f"order = {list(order)} is not allowed: must name each of "
                         f"{list(parts)} at most once")
    return tuple(parts[k] for k in order) + tuple(parts[k] for k in parts if k not in order)


def evaluate_configuration(task):
    """One configuration: its gains, its runs, whether it meets the target (a row, a dict).

    `task` is ``(digital, target_me, axes, T, seed, road_class, road_speed)``.
    """
    from .design import DesignError, actuator_gain_scale
    digital, target, axes, T, seed, road_class, road_speed = task
    row = {"rate_hz": digital.rate, "encoder_bits": digital.encoder_bits,
           "speed_estimator": digital.speed_estimator, "delay_samples": digital.delay_samples,
           "voltage_v": max(digital.voltage_limit)}
    try:
        design = actuator_gain_scale(digital, T=T, seed=seed, road_class=road_class,
                                     road_speed=road_speed)
    except DesignError as error:
        return {**row, "feasible": False, "status": "no working gains", "gain_scale": math.nan,
                "pm_h": math.nan, "pm_a": math.nan, "Me_h": math.nan, "Me_a": math.nan,
                "peak_command_v": math.nan, "limited_share": math.nan, "cause": str(error)}
    # the design's own check runs at its scale: both commands, this road and horizon
    runs = design.runs
    ok = all(r["status"] == "ok" for r in runs)
    me = {a: max(r[f"Me_{a}"] for r in runs) for a in "ha"}
    meets = all(me[a] <= target for a in axes)
    status = ("feasible" if ok and meets else
              "not ok: " + ", ".join(sorted({r["status"] for r in runs})) if not ok
              else f"Me {max(me[a] for a in axes):.3g} mrad above the target")
    return {**row, "feasible": ok and meets, "status": status, "gain_scale": design.scale,
            "pm_h": design.margins[0], "pm_a": design.margins[1], "Me_h": me["h"],
            "Me_a": me["a"],
            "peak_command_v": max(max(r["peak_command_h"], r["peak_command_a"]) for r in runs),
            "limited_share": max(r["limited_share"] for r in runs), "cause": ""}


@dataclass
class RequirementSearch:
    """The outcome of :func:`search_requirements`.

    Attributes
    ----------
    target_me : float
        mrad.
    axes : tuple of str
    feasible : list of dict
        The cheapest feasible configurations found, cheapest first (rows of
        :func:`evaluate_configuration`).
    evaluated : list of dict
        Every configuration tried, in cost order.
    untried : int
        Configurations of the grid not tried (all dearer than those found).
    order : tuple of str
        The cost order.
    settings : dict
        Horizon, seed, road.
    """

    target_me: float
    axes: tuple
    feasible: list
    evaluated: list
    untried: int
    order: tuple
    settings: dict = field(default_factory=dict)

    @property
    def reachable(self):
        return bool(self.feasible)

    def answer(self):
        """One paragraph: the cheapest configuration, or why none is reachable."""
        axes = " and ".join({"h": "vertical", "a": "horizontal"}[a] for a in self.axes)
        if not self.feasible:
            # working: every run ok, the target missed
            working = [r for r in self.evaluated if r["status"].startswith("Me ")]
            best = min(working, key=lambda r: max(r[f"Me_{a}"] for a in self.axes),
                       default=None)
            tail = ("" if best is None else
                    f"; the smallest Me among the working ones is "
                    f"{max(best[f'Me_{a}'] for a in self.axes):.3g} mrad "
                    f"({_describe(best)})")
            return (f"Not reachable with these grids: no configuration of the "
                    f"{len(self.evaluated)} tried keeps every run ok with Me <= "
                    f"{self.target_me:g} mrad on the {axes} axis{tail}.")
        r = self.feasible[0]
        return (f"The cheapest configuration that reaches Me <= {self.target_me:g} mrad on the "
                f"{axes} axis: {_describe(r)}; gains x{r['gain_scale']:.3g} of the paper's "
                f"(phase margins {r['pm_h']:.3g} and {r['pm_a']:.3g} deg), Me {r['Me_h']:.3g} "
                f"and {r['Me_a']:.3g} mrad, peak command {r['peak_command_v']:.4g} V, "
                f"{100 * r['limited_share']:.2g} % of the samples at the limit.")


def _describe(r):
    return (f"{r['encoder_bits']}-bit encoders, {r['rate_hz']:g} Hz, {r['voltage_v']:g} V, "
            f"{r['speed_estimator']} speeds, {r['delay_samples']} sample(s) of delay")


def search_requirements(target_me, axes=("h", "a"), grid=None, order=COST_ORDER, count=3,
                        T=1.5, seed=0, road_class="E", road_speed=30.0, jobs=None,
                        scheduler=None, progress=False):
    """The cheapest digital configurations whose runs are ok and reach Me <= `target_me`.

    Parameters
    ----------
    target_me : float
        The largest peak error allowed, mrad (the paper's ``Me``).
    axes : sequence of {'h', 'a'}, optional
        The axes the target is for.
    grid : RequirementGrid, optional
        The default grid if omitted.
    order : sequence of str, optional
        The cost order (:data:`COST_ORDER`).
    count : int, optional
        How many feasible configurations to find.
    T : float, optional
        Horizon of the design's and of the evaluation's runs, s.
    seed : int, optional
    road_class : str, optional
    road_speed : float, optional
        km/h.
    jobs : int, optional
        Configurations evaluated at once (local workers, or Dask tasks).
    scheduler : str, optional
        A Dask scheduler's address (``'local'``: a local Dask cluster).
    progress : bool, optional

    Returns
    -------
    RequirementSearch
    """
    from ..campaign.runner import executor
    from ..parallel import Progress, available_cores
    target_me = check_range("target_me", target_me, 0.0, low_open=True, unit="mrad")
    axes = tuple(check_choice("axes[]", a, ("h", "a")) for a in axes)
    if not axes:
        raise ValueError("axes is empty: give 'h', 'a' or both")
    if isinstance(count, bool) or not isinstance(count, int) or count < 1:
        raise ValueError(f"count = {count!r} is not allowed: must be an integer >= 1")
    grid = grid or RequirementGrid()
    configs = grid.configurations(tuple(order))
    jobs = max(1, min(jobs or available_cores(), len(configs)))
    bar = Progress(len(configs), enabled=progress, unit="configurations")
    evaluated = []
    with executor(jobs, scheduler) as map_unordered:
        for start in range(0, len(configs), jobs):
            batch = configs[start:start + jobs]
            tasks = [(c, target_me, axes, T, seed, road_class, road_speed) for c in batch]
            done = list(map_unordered(evaluate_configuration, tasks))
            for _ in done:
                bar.step()
            evaluated += sorted(done, key=lambda r: cost_key(_digital_of(r), tuple(order)))
            # every configuration cheaper than the next batch has been tried
            if sum(r["feasible"] for r in evaluated) >= count:
                break
    bar.finish()
    feasible = [r for r in evaluated if r["feasible"]][:count]
    return RequirementSearch(target_me, axes, feasible, evaluated,
                             len(configs) - len(evaluated), tuple(order),
                             {"T": T, "seed": seed, "road_class": road_class,
                              "road_speed": road_speed})


def _digital_of(row):
    return DigitalParams(rate=row["rate_hz"], encoder_bits=row["encoder_bits"],
                         speed_estimator=row["speed_estimator"],
                         delay_samples=row["delay_samples"],
                         voltage_limit=(row["voltage_v"], row["voltage_v"]))


#: Columns of ``requirements.csv``.
COLUMNS = ("rate_hz", "encoder_bits", "speed_estimator", "delay_samples", "voltage_v",
           "feasible", "status", "gain_scale", "pm_h", "pm_a", "Me_h", "Me_a",
           "peak_command_v", "limited_share", "cause")


@writer
def write_requirements(search, out, command="tceas-ctrl requirements"):
    """Write ``requirements.md`` and ``requirements.csv`` of `search` to `out`; their names."""
    import csv

    from ..outputs import finish, prepare
    from ..reporting import Document
    out = prepare(out, command)
    with open(out / "requirements.csv", "w", newline="") as f:
        rows = csv.DictWriter(f, fieldnames=COLUMNS, extrasaction="ignore")
        rows.writeheader()
        rows.writerows(search.evaluated)
    doc = Document()
    doc.heading("Requirements: the cheapest hardware that reaches the target", 1)
    s = search.settings
    doc.para(f"Command: `{command}`. Target: Me <= {search.target_me:g} mrad on "
             f"{', '.join(search.axes)}; both of the paper's commands, ARSTC, the ISO 8608 "
             f"class {s['road_class']} road at {s['road_speed']:g} km/h (seed {s['seed']}), "
             f"{s['T']:g} s runs; at each configuration the gains of "
             "`tceas_ctrl.digital.actuator_gain_scale` (the largest that keep 45 deg of phase "
             "margin and every run ok). Cost order: " + ", then ".join(search.order) + ".")
    doc.para(search.answer())
    header = ["encoder bits", "rate (Hz)", "bus (V)", "speed estimator", "delay",
              "gain scale", "PM h (deg)", "PM a (deg)", "Me h (mrad)", "Me a (mrad)",
              "peak command (V)", "status"]

    def cells(r):
        return [r["encoder_bits"], r["rate_hz"], r["voltage_v"], r["speed_estimator"],
                r["delay_samples"], r["gain_scale"], r["pm_h"], r["pm_a"], r["Me_h"],
                r["Me_a"], r["peak_command_v"], r["status"]]

    if search.feasible:
        doc.heading("Feasible, cheapest first")
        doc.table(header, [cells(r) for r in search.feasible])
    doc.heading("Every configuration tried, in cost order")
    doc.table(header, [cells(r) for r in search.evaluated])
    if search.untried:
        doc.para(f"{search.untried} configurations of the grid were not tried: each is dearer "
                 "than those found.")
    (out / "requirements.md").write_text(doc.markdown())
    files = ["requirements.csv", "requirements.md"]
    finish(out, files)
    return files
