"""Solver study: cost and metric convergence of the paper's six runs.

For each of ARSTC, ARSC, ARC on the positioning and servo commands (10 s, no
disturbance) this runs

* the defaults of :func:`tceas_ctrl.simulate`,
* the same with every tolerance tightened tenfold (the convergence check),
* other methods at the default tolerances (Radau with SciPy's own Jacobian,
  BDF, LSODA),

and prints wall time, right-hand-side evaluations and the largest relative
change of the six metrics (Me, Ae, Se per axis) against the tightened run.

Run: ``python benchmarks/bench_solvers.py [--quick]`` (``--quick``: ARSTC
positioning only). Takes a few minutes.
"""

import sys
import time

import tceas_ctrl as tc

DEFAULT = tc.DEFAULT_SOLVER
TIGHTER = {"rtol": DEFAULT["rtol"] / 10, "atol": {k: v / 10 for k, v in DEFAULT["atol"].items()}}
ALTERNATIVES = {
    "Radau, SciPy Jacobian": {"jacobian": "solver"},
    "BDF, constant Jacobian": {"method": "BDF"},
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
    cases = [("ARSTC", "positioning")] if quick else [
        (c, r) for r in ("positioning", "servo") for c in ("ARSTC", "ARSC", "ARC")]
    print(f"defaults: {DEFAULT}")
    print(f"{'run':24s}{'settings':28s}{'wall s':>8s}{'nfev':>9s}{'max rel. change':>17s}")
    worst = 0.0
    for controller, reference in cases:
        loop = tc.closed_loop(controller, reference)
        tight, wall_t, _ = run(loop, **TIGHTER)
        reference_metrics = tc.tracking_metrics(tight)
        label = f"{controller} {reference}"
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
        print(f"{'':24s}metrics (mrad): {reference_metrics.as_dict()}")
    print(f"largest change of a metric, defaults vs tolerances / 10: {worst:.2e} "
          f"({'converged' if worst < 0.01 else 'NOT converged'} at 1 %)")


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
