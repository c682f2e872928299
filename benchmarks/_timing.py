"""Timing helper shared by the benchmarks."""

import time


def best_of(n, function):
    """``(smallest wall time of n calls, the last result)``."""
    times, result = [], None
    for _ in range(n):
        start = time.perf_counter()
        result = function()
        times.append(time.perf_counter() - start)
    return min(times), result
