"""Cost of the ARSTC loop's right-hand side, interconnected and fused, and of a 10 s run.

Run: ``python benchmarks/bench_rhs.py``. Prints figures; asserts nothing.
"""

import time
import timeit

import numpy as np

import tceas_ctrl as tc
from tceas_ctrl.fused import fused_closed_loop


def per_call(function, number):
    """Best of five timings of `number` calls, in microseconds per call."""
    return min(timeit.repeat(function, number=number, repeat=5)) / number * 1e6


def main():
    loop = tc.closed_loop("ARSTC", "servo")
    fused = fused_closed_loop("ARSTC", "servo")
    x = tc.initial_state(loop, t0=4.0) + 1e-6
    u = np.zeros(0)
    assert np.allclose(loop._rhs(4.0, x, u), fused(4.0, x), rtol=1e-12, atol=1e-12)
    n = 2000
    interconnect = per_call(lambda: loop._rhs(4.0, x, u), n)
    one_function = per_call(lambda: fused(4.0, x), n)
    output = per_call(lambda: loop._out(4.0, x, u), n)
    print("ARSTC loop, servo reference, one evaluation at t = 4 s")
    print(f"  interconnected right-hand side  {interconnect:8.1f} us")
    print(f"  fused right-hand side           {one_function:8.1f} us   "
          f"(interconnect overhead x{interconnect / one_function:.1f})")
    print(f"  interconnected outputs          {output:8.1f} us")
    for reference in ("positioning", "servo"):
        start = time.perf_counter()
        resp = tc.simulate(tc.closed_loop("ARSTC", reference), T=10.0)
        wall = time.perf_counter() - start
        print(f"10 s ARSTC {reference:11s} run: {wall:6.2f} s wall, {resp.solver['nfev']} "
              f"right-hand-side evaluations ({resp.solver['method']}, rtol "
              f"{resp.solver['rtol']:g})")


if __name__ == "__main__":
    main()
