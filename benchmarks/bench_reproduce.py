"""Wall time of the full reproduction (12 runs of 10 s, figures, tables, report).

Run: ``python benchmarks/bench_reproduce.py [--jobs N]``. Prints figures; the
issue's target is 60 s on a 2-core machine.
"""

import os
import sys
import tempfile
import time

from tceas_ctrl.reproduction import reproduce


def main():
    jobs = int(sys.argv[sys.argv.index("--jobs") + 1]) if "--jobs" in sys.argv else None
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        summary = reproduce(out, jobs=jobs, progress=False)
        wall = time.perf_counter() - start
    runs = summary["results"].values()
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    print(f"full reproduction: {wall:.1f} s wall on {jobs or cores} worker(s) "
          f"({cores} cores available)")
    print(f"  simulation CPU time {sum(r.wall_time for r in runs):.1f} s in {len(runs)} runs; "
          "slowest runs:")
    for r in sorted(runs, key=lambda r: -r.wall_time)[:4]:
        print(f"    {' '.join(r.spec.key):28s} {r.wall_time:5.1f} s, {r.solver['nfev']} "
              "right-hand-side evaluations")


if __name__ == "__main__":
    main()
