"""Two source trees of tceas-ctrl timed side by side: the same cases, interleaved.

Run: ``python benchmarks/bench_side_by_side.py OLD_TREE NEW_TREE [--rounds 3]``,
for example a ``git worktree`` of the last release against this checkout.
Each round times every case once in a fresh process per tree, the trees
alternating, so both meet the same load; the figure of a case is its best
round. Prints the figures and the ratio new/old; asserts nothing. (The core
redesign of issue 18 had to stay within 5 % of the code before it.)
"""

import argparse
import json
import os
import subprocess
import sys

_CASES = r'''
import json, sys, time, timeit
import numpy as np
import tceas_ctrl as tc

def best(function, n=3):
    function()                       # warm: compilations and caches
    times = []
    for _ in range(n):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return min(times)

def rhs_us(loop, numba):
    compiled = tc.compile_loop(loop)
    f = compiled.jitted().function() if numba else compiled.function()
    x = tc.initial_state(loop, t0=4.0)
    ts = np.linspace(3.5, 4.5, 997).tolist()
    it = iter(ts * 100)
    return min(timeit.repeat(lambda: f(next(it), x), number=2000, repeat=5)) / 2000 * 1e6

road = tc.closed_loop("ARSTC", "servo", tc.blocks.road_disturbance())
ideal = tc.closed_loop("ARSTC", "positioning")
digital = tc.sampled_loop("ARSTC", "servo", tc.blocks.road_disturbance(),
                          digital=tc.DigitalParams(rate=10000, encoder_bits=20))
out = {
    "rhs, numba (us)": rhs_us(road, True),
    "rhs, Python (us)": rhs_us(road, False),
    "10 s road run, numba (s)": best(lambda: tc.simulate(road, T=10.0)),
    "10 s ideal run, numba (s)": best(lambda: tc.simulate(ideal, T=10.0)),
    "1 s road run, Python (s)": best(lambda: tc.simulate(road, T=1.0, engine="compiled")),
    "10 s sampled road run at 10 kHz, numba (s)": best(lambda: tc.simulate_sampled(digital,
                                                                                  T=10.0)),
    "0.2 s sampled road run at 10 kHz, Python (s)": best(
        lambda: tc.simulate_sampled(digital, T=0.2, engine="compiled")),
}
print(json.dumps(out))
'''


def _time(tree):
    env = {**os.environ, "PYTHONPATH": os.path.abspath(tree)}
    done = subprocess.run([sys.executable, "-c", _CASES], env=env, capture_output=True,
                          text=True, check=True)
    return json.loads(done.stdout.strip().splitlines()[-1])


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("old")
    parser.add_argument("new")
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    best = {"old": {}, "new": {}}
    for r in range(args.rounds):
        for which in ("old", "new") if r % 2 == 0 else ("new", "old"):
            for case, value in _time(getattr(args, which)).items():
                best[which][case] = min(value, best[which].get(case, float("inf")))
        print(f"round {r + 1} of {args.rounds} done", file=sys.stderr)
    print(f"load average at the end: {os.getloadavg()[0]:.2f}")
    print(f"{'case':46s}{'old':>10s}{'new':>10s}{'new/old':>9s}")
    for case, old in best["old"].items():
        new = best["new"][case]
        print(f"{case:46s}{old:10.4g}{new:10.4g}{new / old:9.3f}")


if __name__ == "__main__":
    main()
