"""Wall time and convergence of the sampled-data simulation.

Run: ``python benchmarks/bench_sampled.py``. Prints figures; asserts nothing.
Target of the digital issue on a quiet 2-core machine: one 10 s run at
10 kHz with the road in at most 2 s.

1. Wall time of 10 s runs at 10 kHz (best of two), with and without the
   road, with the cost per sample period and its split between the digital
   diagram and the plant's integration.
2. Convergence of the integrator: metrics and states of one road run
   against RK4 with 8 steps per period.
3. With ``--study``: the wall time of the full ``tceas-ctrl digital`` study
   (target: at most 3 min on 2 cores).
"""

import time
import timeit

import numpy as np

import tceas_ctrl as tc
from _timing import best_of
from tceas_ctrl.blocks import road_disturbance
from tceas_ctrl.digital import REALISTIC, design_gain_scale

TARGET = 2.0
#: the digital study's realistic configuration, gains by its design rule
GAINS = tc.ControllerGains().scaled(design_gain_scale(REALISTIC))


def split(loop):
    """Microseconds per period: digital step, one continuous right-hand side."""
    dig = tc.compile_loop(loop.digital)
    cont = tc.compile_loop(loop.continuous)
    xc, xd = tc.sampled_initial_state(loop)
    d_step = dig.generated(tabulated=True, outputs=True)
    s_d = tuple(dig.source_table([0.0])[:, 0])
    f = cont.generated(tabulated=True)
    s_c = tuple(cont.source_table([0.0])[:, 0])
    u_in = tuple(xc[:len(dig.input_labels)].tolist())
    xd, xc = xd.tolist(), xc.tolist()
    n = 20000
    t_d = min(timeit.repeat(lambda: d_step(0.0, xd, u_in, s_d), number=n, repeat=3)) / n
    t_c = min(timeit.repeat(lambda: f(0.0, xc, (40.0, 1.0), s_c), number=n, repeat=3)) / n
    return 1e6 * t_d, 1e6 * t_c


def main():
    print("(wall and us/period: simulate_sampled's default engine, numba if installed; digital "
          "us and rhs us: one digital step and one plant right-hand side in the Python engine)")
    print(f"{'10 s run at 10 kHz':40s}{'method':>7s}{'wall s':>9s}{'us/period':>11s}"
          f"{'digital us':>12s}{'rhs us':>8s}")
    worst = 0.0
    for scenario in ("ideal", "road"):
        for controller in ("ARSTC", "ARSC", "ARC"):
            for method in ("rk4", "rk2"):
                if method == "rk2" and controller != "ARSTC":
                    continue
                disturbance = road_disturbance() if scenario == "road" else None
                loop = tc.sampled_loop(controller, "servo", disturbance, digital=REALISTIC,
                                       gains=GAINS)
                wall, resp = best_of(2, lambda: tc.simulate_sampled(loop, T=10.0,
                                                                    method=method))
                if method == "rk4":
                    worst = max(worst, wall) if scenario == "road" else worst
                t_d, t_c = split(loop)
                print(f"{controller + ' servo ' + scenario:40s}{method:>7s}{wall:9.3f}"
                      f"{1e6 * wall / resp.solver['samples']:11.1f}{t_d:12.1f}{t_c:8.1f}")
    print(f"target: 10 s road run at 10 kHz <= {TARGET:g} s: {worst:.3f} s, "
          f"{'met' if worst <= TARGET else 'NOT met'}")

    print("\nintegrator convergence, ARSTC servo road, realistic configuration, T = 4 s:")
    loop = tc.sampled_loop("ARSTC", "servo", road_disturbance(), digital=REALISTIC,
                           gains=GAINS)
    reference = tc.simulate_sampled(loop, T=4.0, substeps=8)
    m_ref = tc.tracking_metrics(reference)
    print(f"{'method':>8s}{'steps/Ts':>9s}{'max |dq| rad':>14s}{'max |dw| rad/s':>16s}"
          f"{'metric change':>15s}")
    for method in ("rk2", "rk4"):
        for substeps in (1, 2, 4):
            resp = tc.simulate_sampled(loop, T=4.0, method=method, substeps=substeps)
            dx = np.abs(np.asarray(resp.states) - np.asarray(reference.states)).max(axis=1)
            change = tc.tracking_metrics(resp).relative_change(m_ref)
            print(f"{method:>8s}{substeps:9d}{dx[:2].max():14.2e}{dx[2:4].max():16.2e}"
                  f"{change:15.2e}")


def study():
    import subprocess
    import sys
    import tempfile
    with tempfile.TemporaryDirectory() as out:
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "tceas_ctrl", "digital", "--out", out,
                        "--no-progress"], check=True)
        wall = time.perf_counter() - start
    print(f"target: full digital study <= 180 s on 2 cores: {wall:.0f} s, "
          f"{'met' if wall <= 180 else 'NOT met'}")


if __name__ == "__main__":
    import sys
    main()
    if "--study" in sys.argv:
        study()
