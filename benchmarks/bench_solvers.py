"""Solver study on the default engine: cost and metric convergence of the paper's twelve runs.

For each candidate setting (a method and a tolerance set), every run of the
reproduction (ARSTC, ARSC, ARC on the positioning and servo commands, 10 s,
without disturbance and on the default class E road) is simulated

* with the candidate,
* with the candidate's tolerances tightened tenfold (the convergence rule:
  no metric may change by more than 1 %),

and compared with a reference run at the 0.1 release's tolerances tightened
tenfold (the "today's tables" rule: within 1 % of them); and each candidate
must not stall on the calibrated road (the road scaled to the paper's error
size). It prints wall
time, right-hand-side evaluations and the largest relative change of the six
metrics (Me, Ae, Se per axis), and the candidate that meets both rules in the
least total time.

Run: ``python benchmarks/bench_solvers.py [--quick]`` (``--quick``: two runs
per scenario). Takes about five minutes.
"""

import sys
import time

import numpy as np
import scipy.integrate

import tceas_ctrl as tc
from tceas_ctrl._compat import SOLVE_IVP_METHODS
from tceas_ctrl.solver_plan import CVODE_TOLERANCE_FACTOR

#: A run that needs more evaluations than this has stalled (a normal 10 s road run needs
#: about 15 000 to 40 000).
STALL = 400_000

#: The 0.1 release's defaults: BDF, rtol 1e-12, per-kind absolute tolerances.
RELEASE_0_1 = {"rtol": 1e-12, "atol": {"angle": 1e-13, "speed": 1e-10, "estimate": 1e-14,
                                       "vehicle": 1e-7, "other": 1e-9}}


def scaled(tolerances, factor, method):
    return {"method": method, "rtol": tolerances["rtol"] * factor,
            "atol": {k: v * factor for k, v in tolerances["atol"].items()}}


#: CVODE at the default plan's tolerances (a tenth of the 0.1 release's, see
#: tceas_ctrl.solver_plan.CVODE_TOLERANCE_FACTOR) and at the release's own; the other methods
#: at the release's tolerances and tenfold looser. "odeint" is LSODA driven from Fortran.
CANDIDATES = {
    **{f"cvode, tolerances x{factor:g}": scaled(RELEASE_0_1, factor, "cvode")
       for factor in (CVODE_TOLERANCE_FACTOR, 1)},
    **{f"{method}, tolerances x{factor:g}": scaled(RELEASE_0_1, factor, method)
       for method in ("odeint", "BDF", "LSODA", "Radau") for factor in (1, 10)}}


def run(loop, settings):
    start = time.perf_counter()
    resp = tc.simulate(loop, T=10.0, **settings)
    return resp, time.perf_counter() - start


class _Stalled(Exception):
    pass


def robustness(settings, T=2.0):
    """The calibrated road (every amplitude x 2950, errors near 0.2 mrad): time, or 'stalls'.

    Integrated with solve_ivp directly on the compiled loop, so that a solver
    that stalls can be stopped after STALL evaluations.
    """
    loop = tc.closed_loop("ARSTC", "servo", tc.blocks.road_disturbance(scale=2950.0))
    if settings["method"] in ("cvode", "odeint"):     # through simulate: its own step limit
        start = time.perf_counter()
        try:
            resp = tc.simulate(loop, T=T, **settings)
        except tc.SimulationError as exc:
            return f"stalls ({str(exc).split(': ', 1)[-1][:60]})"
        note = " after a fallback" if "fallback_from" in resp.solver else ""
        return f"{time.perf_counter() - start:.2f} s for {T:g} s{note}"
    compiled = tc.compile_loop(loop)
    f = compiled.jitted().function() if tc.jit.available() else compiled.function()
    x0 = tc.initial_state(loop)
    count = [0]

    def counted(t, x):
        count[0] += 1
        if count[0] > STALL:
            raise _Stalled
        return f(t, x)

    jac = compiled.jacobian(0.0, x0)
    method = settings["method"]
    start = time.perf_counter()
    try:
        scipy.integrate.solve_ivp(
            counted, (0.0, T), x0, method=SOLVE_IVP_METHODS.get(method, method),
            t_eval=np.linspace(0.0, T, int(round(T * 1000)) + 1), rtol=settings["rtol"],
            atol=tc.absolute_tolerances(loop, settings["atol"]),
            jac=(lambda t, y: jac) if method == "LSODA" else jac)
    except _Stalled:
        return f"stalls ({STALL} evaluations by t < {T:g} s)"
    return f"{time.perf_counter() - start:.2f} s for {T:g} s"


def main(quick=False):
    cases = [(c, r, d) for d in ("none", "road") for r in ("positioning", "servo")
             for c in ("ARSTC", "ARSC", "ARC")]
    if quick:
        cases = [case for case in cases if case[0] != "ARSC" and case[1] == "servo"]
    loops = {case: tc.closed_loop(case[0], case[1], tc.blocks.road_disturbance(seed=0)
                                  if case[2] == "road" else None) for case in cases}
    reference = {case: tc.tracking_metrics(run(loop, scaled(RELEASE_0_1, 0.1, "BDF"))[0])
                 for case, loop in loops.items()}
    print(f"{'candidate':26s}{'run':26s}{'wall s':>8s}{'nfev':>8s}{'vs /10':>10s}"
          f"{'vs 0.1':>10s}")
    summary = {}
    for name, settings in CANDIDATES.items():
        total, worst_tight, worst_ref = 0.0, 0.0, 0.0
        for case, loop in loops.items():
            try:
                resp, wall = run(loop, settings)
                tight, _ = run(loop, scaled(settings, 0.1, settings["method"]))
            except tc.SimulationError as exc:
                print(f"{name:26s}{' '.join(case):26s} FAILED: {exc}")
                total = float("inf")
                continue
            metrics = tc.tracking_metrics(resp)
            change_tight = metrics.relative_change(tc.tracking_metrics(tight))
            change_ref = metrics.relative_change(reference[case])
            total += wall
            worst_tight, worst_ref = max(worst_tight, change_tight), max(worst_ref, change_ref)
            print(f"{name:26s}{' '.join(case):26s}{wall:8.3f}{resp.solver['nfev']:8d}"
                  f"{change_tight:10.2e}{change_ref:10.2e}", flush=True)
        summary[name] = (total, worst_tight, worst_ref, robustness(settings))
    print("\nsummary (wall time of all runs, largest metric change, the calibrated road):")
    best = None
    for name, (total, tight, ref, robust) in summary.items():
        ok = tight < 0.01 and ref < 0.01 and not robust.startswith("stalls")
        print(f"  {name:26s}{total:8.2f} s   vs tightened {tight:.2e}   vs 0.1 {ref:.2e}   "
              f"calibrated road: {robust}   {'meets every rule' if ok else 'fails a rule'}")
        if ok and (best is None or total < summary[best][0]):
            best = name
    print(f"fastest setting that meets the rules and does not stall: {best}")
    print(f"current default: {tc.DEFAULT_SOLVER}")


if __name__ == "__main__":
    main(quick="--quick" in sys.argv)
