"""Solver study: cost and metric convergence of the paper's runs.

For each of ARSTC, ARSC, ARC on the positioning and servo commands (10 s),
without disturbance and with the default class E road, this runs

* the defaults of :func:`tceas_ctrl.simulate`,
* the same with every tolerance tightened tenfold (the convergence check),
* other methods at the default tolerances (Radau and LSODA with the constant
  Jacobian, BDF with SciPy's own),

and prints wall time, right-hand-side evaluations and the largest relative
change of the six metrics (Me, Ae, Se per axis) against the tightened run.

Run: ``python benchmarks/bench_solvers.py [--quick]`` (``--quick``: ARSTC
positioning only). Takes about ten minutes.
"""

import sys
import time

import tceas_ctrl as tc

DEFAULT = tc.DEFAULT_SOLVER
TIGHTER = {"rtol": DEFAULT["rtol"] / 10, "atol": {k: v / 10 for k, v in DEFAULT["atol"].items()}}
ALTERNATIVES = {
    "Radau, constant Jacobian": {"method": "Radau"},
    "BDF, SciPy Jacobian": {"method": "BDF", "jacobian": "solver"},
    "LSODA, constant Jacobian": {"method": "LSODA"},
}


def run(loop, **settings):
    start = time.perf_counter()
    try:
        resp = tc.simulate(loop, T=10.0, **settings)
    except tc.SimulationError as exc:
        return None, time.perf_counter() - start, str(exc)
    return resp, time.perf_counter() - start, None


def main(quick=False):
    cases = [("ARSTC", "positioning", d) for d in ("none", "road")] if quick else [
        (c, r, d) for d in ("none", "road") for r in ("positioning", "servo")
        for c in ("ARSTC", "ARSC", "ARC")]
    print(f"defaults: {DEFAULT}")
    print(f"{'run':24s}{'settings':28s}{'wall s':>8s}{'nfev':>9s}{'max rel. change':>17s}")
    worst = 0.0
    for controller, reference, disturbance in cases:
        blocks = tc.blocks.road_disturbance(seed=0) if disturbance == "road" else None
        loop = tc.closed_loop(controller, reference, blocks)
        tight, wall_t, error = run(loop, **TIGHTER)
        label = f"{controller} {reference} {disturbance}"
        if error:
            print(f"{label:24s}{'tolerances / 10':28s}{wall_t:8.1f}   FAILED: {error}")
            continue
        reference_metrics = tc.tracking_metrics(tight)
        rows = [("defaults", {})] + list(ALTERNATIVES.items())
        for name, settings in rows:
            resp, wall, error = run(loop, **settings)
            if error:
                print(f"{label:24s}{name:28s}{wall:8.1f}   FAILED: {error}")
                continue
            change = tc.tracking_metrics(resp).relative_change(reference_metrics)
            if name == "defaults":
                worst = max(worst, change)
            print(f"{label:24s}{name:28s}{wall:8.1f}{resp.solver['nfev']:9d}{change:17.2e}")
        print(f"{label:24s}{'tolerances / 10':28s}{wall_t:8.1f}{tight.solver['nfev']:9d}"
              f"{'(reference)':>17s}")
        print(f"{'':24s}metrics (mrad): {reference_metrics.to_dict()}")
    print(f"largest change of a metric, defaults vs tolerances / 10: {worst:.2e} "
          f"({'converged' if worst < 0.01 else 'NOT converged'} at 1 %)")


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
