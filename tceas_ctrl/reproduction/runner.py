"""Run the paper's study and write its figures, tables and report."""

import time
from collections import deque
from concurrent.futures import FIRST_COMPLETED, wait

from .. import __version__
from ..controllers import controller_block, is_user_controller
from ..outputs import finish, prepare, writer
from ..parallel import WAKE, Progress, available_cores, check_interrupted, worker_pool
from ..simulation import DEFAULT_SOLVER
from .analysis import critical_rates
from .figures import figure_runs, save_figure
from .paper import CONTROLLERS, FIGURES, PAPER_TABLES, REFERENCES
from .report import write_comparison, write_reproduction_report, write_tables
from .runs import RunSpec, execute

__all__ = ["reproduce", "study_specs"]


def study_specs(T=10.0, seed=0, road_class="E", scenarios=("road", "ideal"), scale=1.0,
                controllers=()):
    """The runs of the study: every controller (the paper's, then `controllers`) on every
    command, per scenario."""
    return [RunSpec(c, r, scenario=s, seed=seed, T=T, road_class=road_class,
                    scale=scale if s == "calibrated" else 1.0)
            for s in scenarios for r in REFERENCES for c in CONTROLLERS + tuple(controllers)]


def _check_controllers(controllers):
    """Your controllers' names, checked: each found and giving a controller block, once."""
    if isinstance(controllers, str):
        controllers = (controllers,)
    controllers = tuple(controllers)
    for name in controllers:
        if not is_user_controller(name):
            raise ValueError(f"controllers: {name!r} is not allowed: the paper's three always "
                             "run; add yours as 'module:function'")
        controller_block(name)           # found, and fits the contract, before any run
    if len(set(controllers)) != len(controllers):
        raise ValueError(f"controllers = {list(controllers)!r} name one twice")
    return controllers


def _timed_save_figure(number, results, out_dir, scenario):
    """:func:`save_figure` in a worker: the file names, the wall and the CPU time it took."""
    start, cpu = time.perf_counter(), time.process_time()
    names = save_figure(number, results, out_dir, scenario)
    return names, time.perf_counter() - start, time.process_time() - cpu


def _run_all(specs, pool, jobs, progress, figures_to=None, timing=None):
    """Run `specs`, in `pool` of `jobs` workers or in-process if it is None.

    With `figures_to` (a directory), also write figures 4-15 of every
    scenario of `specs` there. In a pool each figure is submitted as soon as the runs
    it draws are done, ahead of the runs not yet started, so the drawing
    overlaps the simulations; in-process they are drawn after the runs.

    Returns
    -------
    results : dict
        ``{key: RunResult}`` in the order of `specs` (whatever order the
        runs finished in).
    files : list of str
        Figure files written, in figure order.
    """
    bar = Progress(len(specs), enabled=progress)
    timing = {} if timing is None else timing
    start = time.perf_counter()
    results, drawn = {}, {}
    scenarios = list(dict.fromkeys(spec.scenario for spec in specs))
    figures = [] if figures_to is None else [(s, n) for s in scenarios for n in FIGURES]
    extra = tuple(dict.fromkeys(spec.controller for spec in specs
                                if spec.controller not in CONTROLLERS))
    if pool is None:
        for spec in specs:
            results[spec.key] = execute(spec)
            check_interrupted()       # one that compiled code's callback swallowed (numba's)
            bar.step(" ".join(spec.key))
        timing["runs"] = time.perf_counter() - start
        if figures_to is not None:
            for scenario, number in figures:
                drawn[scenario, number] = _timed_save_figure(number, results, figures_to,
                                                             scenario)
                check_interrupted()
    else:
        waiting = {f: set(figure_runs(f[1], f[0], extra)) for f in figures}
        queue, running = deque(specs), {}
        while queue or running:
            # keep every worker busy with a run; ready figures were submitted
            # already and so go first
            while queue and sum(kind == "run" for kind, _ in running.values()) < jobs:
                spec = queue.popleft()
                running[pool.submit(execute, spec)] = ("run", spec)
            done, _ = wait(running, timeout=WAKE, return_when=FIRST_COMPLETED)
            check_interrupted()         # one a finalizer swallowed too
            for future in done:
                kind, item = running.pop(future)
                if kind == "figure":
                    drawn[item] = future.result()
                    continue
                results[item.key] = future.result()
                bar.step(" ".join(item.key))
                if len(results) == len(specs):
                    timing["runs"] = time.perf_counter() - start
                for (scenario, number), needed in list(waiting.items()):
                    needed.discard(item.key)
                    if not needed:
                        del waiting[scenario, number]
                        subset = {k: results[k]
                                  for k in figure_runs(number, scenario, extra)}
                        running[pool.submit(_timed_save_figure, number, subset, figures_to,
                                            scenario)] = ("figure", (scenario, number))
    timing.setdefault("runs", time.perf_counter() - start)
    files = []
    if figures_to is not None:
        timing["figures_summed"] = sum(wall for _, wall, _ in drawn.values())
        # the wall times above grow with whatever else the cores run
        timing["figures_cpu"] = sum(cpu for _, _, cpu in drawn.values())
        timing["figures_after_runs"] = time.perf_counter() - start - timing["runs"]
        files = [name for f in figures for name in drawn[f][0]]
    return {spec.key: results[spec.key] for spec in specs}, files


@writer
def reproduce(out, T=10.0, seed=0, road_class="E", jobs=None, calibrated=False,
              progress=True, command="tceas-ctrl reproduce", controllers=()):
    """Run the study and write figures 4-15 (road and ideal), tables 1-4 and ``report.md``.

    Parameters
    ----------
    out : str or path
        Output directory (created if needed).
    T : float, optional
        Horizon of every run, s (the paper's 10 by default).
    seed : int, optional
        Road seed.
    road_class : str, optional
        ISO 8608 class (the paper's 'E').
    jobs : int, optional
        Worker processes; the number of available cores if omitted, and never
        more than the cores or the runs.
    calibrated : bool, optional
        Also run the labelled "calibrated" scenario: the road scaled by the one
        factor that makes ARSTC's table-1 Me equal the paper's.
    progress : bool, optional
        Show a progress bar on stderr.
    command : str, optional
        Command line recorded in the report.
    controllers : sequence of str, optional
        Controllers of yours, as ``"module:function"`` (a function that
        returns a controller block, see :mod:`tceas_ctrl.controllers`), run
        beside the paper's three in every scenario and drawn in the tables,
        the figures of every controller (6, 7, 10, 13-15) and the report.

    Returns
    -------
    dict
        ``results`` (``{(scenario, reference, controller): RunResult}``, in
        a fixed order), ``files`` written, ``wall`` time in s and
        ``timings``, wall times in s: ``runs`` (from the first run started
        to the last one done, figures drawn alongside in a pool),
        ``figures_summed`` (the figures' drawing times added up),
        ``figures_cpu`` (their CPU times added up),
        ``figures_after_runs`` (from the last run done to the last figure
        written), ``calibrated_runs`` (if any), ``report`` (tables,
        comparison and report) and ``wall``.
    """
    start = time.perf_counter()
    controllers = _check_controllers(controllers)
    out = prepare(out, command)
    specs = study_specs(T, seed, road_class, controllers=controllers)
    jobs = min(jobs or available_cores(), available_cores(), len(specs))
    specs.sort(key=lambda s: s.scenario != "road")        # the long runs first
    timings = {}
    # one pool for every batch; with one job everything runs in this process
    with worker_pool(jobs) as pool:
        # the report's sampled-loop analysis needs no run (0.3 to 1 s of CPU):
        # done in a worker while the runs go on, not after the last figure
        rates = None if pool is None else pool.submit(critical_rates)
        results, files = _run_all(specs, pool, jobs, progress, figures_to=out, timing=timings)
        rates = None if rates is None else rates.result()
        meta = {"command": command, "version": __version__, "T": T, "dt": specs[0].dt,
                "seed": seed, "road_class": road_class, "jobs": jobs,
                "solver": {**DEFAULT_SOLVER, "atol": dict(DEFAULT_SOLVER["atol"])}}
        if calibrated:
            ours = results[("road", "positioning", "ARSTC")].metrics["h"]["Me"]
            scale = PAPER_TABLES[1]["ARSTC"][0] / ours
            more = study_specs(T, seed, road_class, scenarios=("calibrated",), scale=scale)
            more_timing = {}
            results.update(_run_all(more, pool, jobs, progress, timing=more_timing)[0])
            timings["calibrated_runs"] = more_timing["runs"]
            meta["calibration"] = {"scale": scale}
    report_start = time.perf_counter()
    files += write_tables(results, out)
    files += write_tables(results, out, scenario="ideal")
    files += write_comparison(results, out)
    meta["runs"] = len(results)
    meta["sim_wall"] = sum(r.wall_time for r in results.values())
    meta["wall"] = time.perf_counter() - start
    files.append(write_reproduction_report(results, out, meta, rates=rates).name)
    finish(out, files, seed=seed, T=T, road_class=road_class)
    end = time.perf_counter()
    timings.update(report=end - report_start, wall=end - start)
    return {"results": results, "files": files, "wall": end - start, "timings": timings}
