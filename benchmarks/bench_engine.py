"""Wall time of single 10 s runs with the compiled engine and with the interconnect.

Run: ``python benchmarks/bench_engine.py``. Prints figures (best of three);
asserts nothing. Targets of the engine issue on a quiet 2-core machine: a
10 s road run at most 1 s, a 10 s disturbance-free run at most 0.2 s.
"""

import itertools
import timeit

import numpy as np

import tceas_ctrl as tc
from _timing import best_of

TARGETS = {"road": 1.0, "ideal": 0.2}
#: the fastest engine first (its runs are held to the targets); numba if installed
ENGINES = (("numba",) if tc.jit.available() else ()) + ("compiled", "interconnect")


def rhs_cost(loop, engine):
    """Microseconds per right-hand-side call of `engine`, at a new time each call."""
    compiled = tc.compile_loop(loop)
    f = compiled.jitted().function() if engine == "numba" else compiled.function()
    x = tc.initial_state(loop, t0=4.0)
    times = itertools.cycle(np.linspace(3.5, 4.5, 997).tolist())
    return min(timeit.repeat(lambda: f(next(times), x), number=5000, repeat=5)) / 5000 * 1e6


def main():
    print(f"solver: {tc.DEFAULT_SOLVER}")
    print(f"{'run (10 s)':32s}{'engine':>14s}{'wall s':>9s}{'nfev':>8s}")
    print("(right-hand side: cost per call at a new time each call x evaluations; the numba "
          "engine computes blocks of time alone once per time, so a run that evaluates "
          "repeatedly at one time can show more than 100 %)")
    worst = {"road": 0.0, "ideal": 0.0}
    for scenario in ("ideal", "road"):
        for reference in ("positioning", "servo"):
            for controller in ("ARSTC", "ARSC", "ARC"):
                blocks = tc.blocks.road_disturbance() if scenario == "road" else None
                for engine in ENGINES:
                    if engine == "interconnect" and controller != "ARSTC":
                        continue         # one reference figure per command is enough
                    wall, resp = best_of(1 if engine == "interconnect" else 3, lambda: tc.simulate(
                        tc.closed_loop(controller, reference, blocks), T=10.0, engine=engine))
                    share = ""
                    if engine == ENGINES[0]:
                        worst[scenario] = max(worst[scenario], wall)
                    if engine != "interconnect":
                        cost = rhs_cost(tc.closed_loop(controller, reference, blocks), engine)
                        fraction = cost * 1e-6 * resp.solver["nfev"] / wall
                        share = (f"   right-hand side {cost:.1f} us x nfev = "
                                 f"{100 * fraction:.0f} % of the run")
                    print(f"{controller + ' ' + reference + ' ' + scenario:32s}{engine:>14s}"
                          f"{wall:9.3f}{resp.solver['nfev']:8d}{share}")
    for scenario, target in TARGETS.items():
        print(f"target: slowest 10 s {scenario} run <= {target:g} s: {worst[scenario]:.3f} s, "
              f"{'met' if worst[scenario] <= target else 'NOT met'}")


if __name__ == "__main__":
    main()
