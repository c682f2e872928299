"""Wall time of the full reproduction (12 runs of 10 s, figures, tables, report).

Run: ``python benchmarks/bench_reproduce.py [--jobs N] [--T SECONDS]``. Prints
the wall time of each phase and what overlaps, then times the whole command in
fresh processes. Targets: at most 10 s on this 2-core machine when it is quiet
(issue 8), the whole command at most 5 s with the machine code cached (issue 19).

Every time printed is a wall time but the figures' CPU time (which other
work on the machine disturbs less). The runs' own wall times are also
summed: with N workers that sum exceeds the simulation phase's wall time by
up to N times, it is not a CPU time.
"""

import os
import subprocess
import sys
import tempfile
import time

start = time.perf_counter()
from tceas_ctrl.reproduction import reproduce     # noqa: E402  (the import is timed)

IMPORT = time.perf_counter() - start


def _option(name, default, kind):
    return kind(sys.argv[sys.argv.index(name) + 1]) if name in sys.argv else default


def main():
    jobs = _option("--jobs", None, int)
    T = _option("--T", 10.0, float)
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        summary = reproduce(out, T=T, jobs=jobs, progress=False)
        wall = time.perf_counter() - start
    t = summary["timings"]
    runs = summary["results"].values()
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    workers = jobs or cores
    print(f"full reproduction, {len(runs)} runs of {T:g} s on {workers} worker(s) "
          f"({cores} cores available); wall times:")
    print(f"  import of tceas_ctrl.reproduction {IMPORT:6.1f} s (before the total below)")
    print(f"  simulation phase                  {t['runs']:6.1f} s  first run started to last "
          "run done" + (", figures drawn alongside" if workers > 1 else ""))
    figures = sum(n.startswith("figure_") and n.endswith(".png") for n in summary["files"])
    if workers > 1:
        print(f"  figures, drawn in the pool        {t['figures_summed']:6.1f} s  summed over "
              f"the {figures} figures, overlapping the runs; {t['figures_after_runs']:.2f} s of "
              "wall "
              "time after the last run")
    else:
        print(f"  figures, after the runs           {t['figures_after_runs']:6.1f} s")
    print(f"  figures' CPU time, summed         {t['figures_cpu']:6.1f} s  "
          f"{t['figures_cpu'] / figures:.2f} s a figure (PNG and SVG)")
    print(f"  tables + report                   {t['report']:6.1f} s")
    print(f"  total (reproduce)                 {t['wall']:6.1f} s  ({wall:.1f} s measured "
          "around the call)")
    print(f"  summed wall time of the runs      {sum(r.wall_time for r in runs):6.1f} s, "
          "not a CPU time; slowest runs:")
    for r in sorted(runs, key=lambda r: -r.wall_time)[:4]:
        print(f"    {' '.join(r.spec.key):28s} {r.wall_time:5.1f} s, {r.solver['nfev']} "
              "right-hand-side evaluations")
    if T == 10.0 and jobs is None:
        command()


def command(rounds=3):
    """The whole command, as a user runs it: ``python -m tceas_ctrl reproduce``, best of 3."""
    walls = []
    for _ in range(rounds):
        with tempfile.TemporaryDirectory() as out:
            start = time.perf_counter()
            subprocess.run([sys.executable, "-m", "tceas_ctrl", "reproduce", "--out", out,
                            "--no-progress"], check=True, capture_output=True)
            walls.append(time.perf_counter() - start)
    print(f"target of issue 19: the whole `tceas-ctrl reproduce`, machine code cached, at most "
          f"5 s: {min(walls):.1f} s (best of {rounds}; slowest {max(walls):.1f} s), "
          f"{'met' if min(walls) <= 5.0 else 'NOT met'}")


if __name__ == "__main__":
    main()
