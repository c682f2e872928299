"""Run the paper's study and write its figures, tables and report."""

import os
import sys
import time
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

from .. import __version__
from ..simulation import DEFAULT_SOLVER
from .figures import save_figures
from .paper import CONTROLLERS, PAPER_TABLES, REFERENCES
from .report import write_comparison, write_report, write_tables
from .runs import RunSpec, execute

__all__ = ["reproduce", "study_specs"]


def study_specs(T=10.0, seed=0, road_class="E", scenarios=("road", "ideal"), scale=1.0):
    """The runs of the study: every controller on every command, per scenario."""
    return [RunSpec(c, r, scenario=s, seed=seed, T=T, road_class=road_class,
                    scale=scale if s == "calibrated" else 1.0)
            for s in scenarios for r in REFERENCES for c in CONTROLLERS]


class _Progress:
    """A one-line text progress bar on a stream (stderr by default)."""

    def __init__(self, total, stream=None, enabled=True):
        self.total, self.done, self.start = total, 0, time.perf_counter()
        self.stream, self.enabled = stream or sys.stderr, enabled
        self._draw("")

    def step(self, label):
        self.done += 1
        self._draw(label)

    def _draw(self, label):
        if not self.enabled:
            return
        width = 30
        filled = int(width * self.done / self.total)
        bar = "#" * filled + "-" * (width - filled)
        elapsed = time.perf_counter() - self.start
        end = "\n" if self.done == self.total else ""
        self.stream.write(f"\r[{bar}] {self.done}/{self.total} runs {elapsed:6.1f} s  "
                          f"{label:<32s}{end}")
        self.stream.flush()


def _run_all(specs, jobs, progress):
    bar = _Progress(len(specs), enabled=progress)
    results = {}
    if jobs == 1:
        for spec in specs:
            results[spec.key] = execute(spec)
            bar.step(" ".join(spec.key))
        return results
    with ProcessPoolExecutor(max_workers=jobs) as pool:
        # longest runs (road) first keeps the workers busy to the end
        futures = {pool.submit(execute, spec): spec for spec in specs}
        for future in as_completed(futures):
            spec = futures[future]
            results[spec.key] = future.result()
            bar.step(" ".join(spec.key))
    return results


def reproduce(out, T=10.0, seed=0, road_class="E", jobs=None, calibrated=False,
              progress=True, command="tceas-ctrl reproduce"):
    """Run the study and write figures 4-15, tables 1-4 and ``report.md`` to `out`.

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
        Worker processes; the number of available cores if omitted.
    calibrated : bool, optional
        Also run the labelled "calibrated" scenario: the road scaled by the one
        factor that makes ARSTC's table-1 Me equal the paper's.
    progress : bool, optional
        Show a progress bar on stderr.
    command : str, optional
        Command line recorded in the report.

    Returns
    -------
    dict
        ``results`` (``{(scenario, reference, controller): RunResult}``),
        ``files`` written, ``wall`` time in s.
    """
    start = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    if jobs is None:
        jobs = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (
            os.cpu_count() or 1)
    specs = study_specs(T, seed, road_class)
    specs.sort(key=lambda s: s.scenario != "road")        # the long runs first
    results = _run_all(specs, jobs, progress)
    meta = {"command": command, "version": __version__, "T": T, "dt": specs[0].dt, "seed": seed,
            "road_class": road_class, "jobs": jobs, "solver": DEFAULT_SOLVER}
    if calibrated:
        ours = results[("road", "positioning", "ARSTC")].metrics["h"]["Me"]
        scale = PAPER_TABLES[1]["ARSTC"][0] / ours
        more = study_specs(T, seed, road_class, scenarios=("calibrated",), scale=scale)
        results.update(_run_all(more, jobs, progress))
        meta["calibration"] = {"scale": scale}
    files = save_figures(results, out)
    files += write_tables(results, out)
    files += write_tables(results, out, scenario="ideal")
    files += write_comparison(results, out)
    meta["runs"] = len(results)
    meta["sim_wall"] = sum(r.wall_time for r in results.values())
    meta["wall"] = time.perf_counter() - start
    files.append(write_report(results, out, meta).name)
    return {"results": results, "files": files, "wall": time.perf_counter() - start}
