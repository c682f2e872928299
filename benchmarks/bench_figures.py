"""CPU time of each of the reproduction's 24 figures, by phase.

Run: ``python benchmarks/bench_figures.py [--T SECONDS] [--repeat N]``. Runs
the 12 runs of the study once (in a pool), then draws every figure `N`
times in this process and prints, per figure, the best CPU time of: drawing
it (:func:`~tceas_ctrl.reproduction.figures.figure`), its layout, and
writing it as PNG and SVG (:func:`~tceas_ctrl.reproduction.figures.write_figure`,
which runs the layout once for both).

CPU times, best of `N`: other work on the machine slows a wall clock far
more than a process's CPU time.
"""

import sys
import tempfile
import time

import matplotlib

matplotlib.use("Agg")

from tceas_ctrl.parallel import available_cores, run_many, worker_pool  # noqa: E402
from tceas_ctrl.reproduction import execute, study_specs  # noqa: E402
from tceas_ctrl.reproduction.figures import figure, write_figure  # noqa: E402
from tceas_ctrl.reproduction.paper import FIGURES  # noqa: E402


def _option(name, default, kind):
    return kind(sys.argv[sys.argv.index(name) + 1]) if name in sys.argv else default


def _phases(number, results, scenario, out):
    """CPU times of drawing, laying out, and writing (layout included) one figure."""
    clock = time.process_time
    start = clock()
    fig = figure(number, results, scenario)
    drawn = clock()
    fig.set_dpi(120)                 # the files' dpi, as write_figure lays them out
    fig.get_layout_engine().execute(fig)
    laid = clock()
    fig = figure(number, results, scenario)
    again = clock()
    write_figure(fig, out, "figure")
    return drawn - start, laid - drawn, clock() - again


def main():
    T = _option("--T", 10.0, float)
    repeat = _option("--repeat", 3, int)
    specs = study_specs(T)
    jobs = min(available_cores(), len(specs))
    with worker_pool(jobs) as pool:
        runs = run_many(execute, specs, pool, jobs)
    results = {spec.key: run for spec, run in zip(specs, runs)}
    with tempfile.TemporaryDirectory() as out:
        _phases(4, results, "road", out)             # fonts and caches loaded once
        print(f"24 figures of runs of {T:g} s, best CPU time of {repeat}, ms:")
        print(f"  {'figure':16s} {'draw':>5s} {'layout':>6s} {'write PNG+SVG':>13s}")
        total = [0.0, 0.0, 0.0]
        for scenario in ("road", "ideal"):
            for number in FIGURES:
                best = [min(t) for t in zip(*(_phases(number, results, scenario, out)
                                                for _ in range(repeat)))]
                total = [a + b for a, b in zip(total, best)]
                print(f"  {number:2d} {scenario:5s} {FIGURES[number][0]:9s} {best[0] * 1e3:5.0f} "
                      f"{best[1] * 1e3:6.0f} {best[2] * 1e3:13.0f}")
    count = 2 * len(FIGURES)
    print(f"  mean             {total[0] / count * 1e3:5.0f} {total[1] / count * 1e3:6.0f} "
          f"{total[2] / count * 1e3:13.0f}")
    print(f"a figure drawn and written: {(total[0] + total[2]) / count * 1e3:.0f} ms of CPU; "
          f"all 24: {total[0] + total[2]:.1f} s")


if __name__ == "__main__":
    main()
