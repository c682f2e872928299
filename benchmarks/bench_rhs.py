"""Cost of one right-hand-side evaluation: compiled loop against python-control's interconnect.

Run: ``python benchmarks/bench_rhs.py``. Prints figures (best of five timings);
asserts nothing. The issue's target for the compiled right-hand side of the
paper's loop (ARSTC) is 5 us per evaluation.
"""

import itertools
import timeit

import numpy as np

import tceas_ctrl as tc

TARGET_US = 5.0


def per_call(function, number):
    """Best of five timings of `number` calls, in microseconds per call."""
    return min(timeit.repeat(function, number=number, repeat=5)) / number * 1e6


def at_times(f, x):
    """Call ``f(t, x)`` at a new time each call, as a solver does (defeats any cache per t)."""
    times = itertools.cycle(np.linspace(3.5, 4.5, 997).tolist())
    return lambda: f(next(times), x)


def main():
    cases = {
        "ARSTC servo, no disturbance": tc.closed_loop("ARSTC", "servo"),
        "ARSTC positioning, no disturbance": tc.closed_loop("ARSTC", "positioning"),
        "ARSTC servo, class E road (closed form)": tc.closed_loop(
            "ARSTC", "servo", tc.blocks.road_disturbance()),
        "ARSTC servo, class E road (state space)": tc.closed_loop(
            "ARSTC", "servo", tc.blocks.road_disturbance(vehicle_model="state_space")),
    }
    numba = tc.jit.available()
    print(f"{'loop':42s}{'interconnect':>14s}{'compiled':>11s}{'numba':>11s}{'speed-up':>10s}")
    for label, loop in cases.items():
        compiled = tc.compile_loop(loop)
        f = compiled.function()
        x = tc.initial_state(loop, t0=4.0) + 1e-6
        assert np.allclose(f(4.0, x), loop.dynamics(4.0, x, []), rtol=1e-12, atol=1e-12)
        slow = per_call(at_times(lambda t, x: loop.dynamics(t, x, []), x), 2000)
        fast = per_call(at_times(f, x), 20000)
        jitted = per_call(at_times(compiled.jitted().function(), x), 20000) if numba else None
        best = jitted if numba else fast
        print(f"{label:42s}{slow:11.1f} us{fast:8.1f} us"
              + (f"{jitted:8.1f} us" if numba else "       n/a") + f"{slow / best:9.1f}x")
    loop = cases["ARSTC servo, no disturbance"]
    compiled = tc.compile_loop(loop)
    fast = per_call(at_times(compiled.jitted().function() if numba else compiled.function(),
                             tc.initial_state(loop, t0=4.0)), 20000)
    print(f"target: compiled right-hand side of the paper's loop <= {TARGET_US:g} us "
          f"({'numba' if numba else 'Python, numba not installed'}): "
          f"{fast:.1f} us, {'met' if fast <= TARGET_US else 'NOT met'}")
    grid = np.linspace(0.0, 10.0, 10001)
    X = np.repeat(tc.initial_state(loop, t0=4.0)[:, None], grid.size, axis=1)
    compiled = tc.compile_loop(loop)
    vector = min(timeit.repeat(lambda: compiled.outputs(grid, X), number=3, repeat=5)) / 3
    point = per_call(lambda: loop.output(4.0, X[:, 0], []), 500) * grid.size * 1e-6
    print(f"outputs on a 10001-point grid: vectorized pass {vector * 1e3:.1f} ms, "
          f"python-control point by point {point * 1e3:.0f} ms")


if __name__ == "__main__":
    main()
