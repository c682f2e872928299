"""tceas-ctrl beside its fastest peer, CasADi + CVODES, on the paper's loop; the other targets.

The loop: the paper's ARSTC positioning loop, 10 s, no disturbance, outputs
on the 1 ms grid. Each runner is run at a ladder of tolerance settings
(every tolerance times 1, 10, 100, ...); "equal accuracy" is its loosest
setting at which both axes' ``Me`` (the largest ``|z1|`` on the grid) are
within 1 % of a reference solution. The reference is tceas-ctrl's LSODA at
rtol 1e-13 and tenfold tighter absolute tolerances; CasADi's CVODES at
reltol 1e-14 is printed beside it, as a check of the reference.

The peer gets the same model: CasADi traces the same kernels
(:func:`tceas_ctrl.symbolic.loop_rhs`), its CVODES gets the exact Jacobian
by CasADi's automatic differentiation, and the states are scaled so that
its single absolute tolerance is the per-state one of tceas-ctrl. Its
integrator is built once (a parameter vector carries the numbers), as
tceas-ctrl compiles once; each timed call is one whole run. tceas-ctrl's
time is one whole :func:`tceas_ctrl.simulate` call (checks, initial state,
the integration, and the outputs reconstructed on the grid).

scikit-sundae's own Python API is timed too (the same compiled right-hand
side called back from its CVODE, which forms the Jacobian by difference
quotients), as the measurement behind calling SUNDIALS' C API directly.

Interleaved, best of 3. Then the other targets of issue 19: a 10 s class E
road run, and a fresh Python process from ``import tceas_ctrl`` to the first
10 s result (the numba cache warm).

Run: ``python benchmarks/bench_peers.py`` (needs ``pip install casadi``,
which the ``fast`` extra brings). About a minute.
"""

import subprocess
import sys
import time

import numpy as np

import tceas_ctrl as tc
from tceas_ctrl.engine import compile_loop
from tceas_ctrl.jit_loop import packed_constants
from tceas_ctrl.solver_plan import DEFAULT_SOLVER
from tceas_ctrl.symbolic import loop_rhs
from tceas_ctrl.wiring import absolute_tolerances

ROUNDS = 3
FACTORS = (1, 10, 100, 1000, 10_000)
#: The floor of issue 19: about 600 evaluations and 60 Jacobians at about 1 us and 5 us
#: each, "so 1 to 2 ms"; the target is at most five times it.
FLOOR_S = 2e-3


def scaled(factor):
    return {"rtol": DEFAULT_SOLVER["rtol"] * factor,
            "atol": {k: v * factor for k, v in DEFAULT_SOLVER["atol"].items()}}


def me_of(qh, qa, xdh, xda):
    return np.array([np.abs(qh - xdh).max(), np.abs(qa - xda).max()])


class Tceas:
    name = "tceas-ctrl (default: CVODE in machine code, exact Jacobian)"

    def __init__(self, loop, method=None):
        self.loop, self.method = loop, method
        if method:
            self.name = f"tceas-ctrl, method={method!r}"

    def run(self, factor):
        resp = tc.simulate(self.loop, T=10.0, method=self.method, **scaled(factor))
        out = dict(zip(resp.output_labels, resp.outputs))
        self.last = resp.solver
        return me_of(out["qh"], out["qa"], out["xdh"], out["xda"])

    def cost(self):
        s = self.last
        extra = f" + {s['njev']} Jacobians" if "njev" in s else ""
        return f"{s['nfev']} evaluations{extra}"


class Casadi:
    name = "CasADi + CVODES (exact Jacobian by AD, states scaled to one atol)"

    def __init__(self, loop, reference_outputs):
        import casadi as ca
        self.ca = ca
        compiled = compile_loop(loop)
        f = loop_rhs(compiled.program)
        self.P = packed_constants(compiled.program)
        n = loop.nstates
        self.atol_ref = absolute_tolerances(loop, DEFAULT_SOLVER["atol"])
        scale = self.atol_ref / self.atol_ref.min()
        z, t, p = ca.SX.sym("z", n), ca.SX.sym("t"), ca.SX.sym("p", self.P.size)
        ode = f(t, z * scale, ca.SX(0, 1), p) / scale
        self.dae, self.scale = {"x": z, "t": t, "p": p, "ode": ode}, scale
        self.X0 = tc.initial_state(loop, 0.0)
        self.grid = np.linspace(0.0, 10.0, 10_001)
        self.xd = reference_outputs
        self.integrators = {}

    def integrator(self, factor, reltol=None):
        key = (factor, reltol)
        if key not in self.integrators:
            opts = {"abstol": float(self.atol_ref.min() * factor),
                    "reltol": reltol or DEFAULT_SOLVER["rtol"] * factor,
                    "max_num_steps": 100_000}
            self.integrators[key] = self.ca.integrator("F", "cvodes", self.dae, 0.0,
                                                       list(self.grid[1:]), opts)
        return self.integrators[key]

    def run(self, factor, reltol=None):
        F = self.integrator(factor, reltol)
        result = F(x0=self.X0 / self.scale, p=self.P)
        X = np.hstack([self.X0.reshape(-1, 1), np.asarray(result["xf"]) * self.scale[:, None]])
        self.last = F.stats()
        return me_of(X[0], X[1], self.xd["xdh"], self.xd["xda"])

    def cost(self):
        s = self.last
        return (f"{s.get('nfevals', '?')} evaluations + {s.get('n_call_jacF', '?')} Jacobians, "
                f"{s.get('nsteps', '?')} steps")


class SkSundae:
    name = "scikit-sundae CVODE, Python callback of the compiled right-hand side"

    def __init__(self, loop, reference_outputs):
        from sksundae.cvode import CVODE
        from tceas_ctrl.evaluators import compiled_loop
        self.CVODE, self.loop, self.xd = CVODE, loop, reference_outputs
        self.f = compiled_loop(loop).jitted().function()
        self.X0 = tc.initial_state(loop, 0.0)
        self.grid = np.linspace(0.0, 10.0, 10_001)
        self.solvers, self.count = {}, [0]

    def run(self, factor):
        if factor not in self.solvers:
            f, count = self.f, self.count

            def rhs(t, y, yp):
                count[0] += 1
                yp[:] = f(t, y)
            settings = scaled(factor)
            self.solvers[factor] = self.CVODE(
                rhs, rtol=settings["rtol"], linsolver="dense", max_num_steps=100_000,
                atol=absolute_tolerances(self.loop, settings["atol"]))
        self.count[0] = 0
        sol = self.solvers[factor].solve(self.grid, self.X0)
        X = np.asarray(sol.y).T
        return me_of(X[0], X[1], self.xd["xdh"], self.xd["xda"])

    def cost(self):
        return f"{self.count[0]} evaluations (its Jacobian by difference quotients)"


def within(me, reference):
    return bool(np.all(np.abs(me / reference - 1.0) <= 0.01))


def peer_table():
    loop = tc.closed_loop("ARSTC", "positioning")
    tight = {"rtol": 1e-13, "atol": {k: v / 10 for k, v in DEFAULT_SOLVER["atol"].items()}}
    ref = tc.simulate(loop, T=10.0, method="odeint", **tight)
    out = dict(zip(ref.output_labels, ref.outputs))
    me_ref = me_of(out["qh"], out["qa"], out["xdh"], out["xda"])
    runners = [Tceas(loop), Tceas(loop, "odeint")]
    try:
        runners.append(SkSundae(loop, out))
    except ImportError:
        print("scikit-sundae is not installed: its runner is skipped")
    try:
        runners.append(Casadi(loop, out))
        me_casadi = runners[-1].run(1, reltol=1e-14)
        print(f"reference Me (rad): {me_ref[0]:.6e}, {me_ref[1]:.6e}; CasADi CVODES at "
              f"reltol 1e-14 differs by {np.abs(me_casadi / me_ref - 1).max():.2e} (relative)")
    except ImportError:
        print("CasADi is not installed: the peer is skipped (pip install casadi)")
    chosen = {}
    for runner in runners:
        runner.run(1)                                  # compile, build
        ok = [f for f in FACTORS if within(runner.run(f), me_ref)]
        chosen[runner] = max(ok) if ok else None
    best = {runner: float("inf") for runner in runners}
    costs = {}
    for _ in range(ROUNDS):                             # interleaved
        for runner, factor in chosen.items():
            if factor is None:
                continue
            start = time.perf_counter()
            runner.run(factor)
            best[runner] = min(best[runner], time.perf_counter() - start)
            costs[runner] = runner.cost()
    print(f"\n{'runner':68s} {'setting':>10s} {'wall':>10s}  cost")
    for runner, factor in chosen.items():
        if factor is None:
            print(f"{runner.name:68s} {'none within 1 %':>10s}")
            continue
        print(f"{runner.name:68s} {'x' + str(factor):>10s} {best[runner] * 1e3:8.2f} ms  "
              f"{costs[runner]}")
    ours = best[runners[0]]
    solve = integration_alone(loop, chosen[runners[0]])
    print(f"\nof tceas-ctrl's call, the integration alone (CvodeLoop.integrate, states on the "
          f"grid): {solve * 1e3:.2f} ms; the rest is the call's checks, the initial state, the "
          "outputs rebuilt on the grid and python-control's TimeResponseData")
    print(f"target: at most 5 times the floor (1 to 2 ms, plus the output interpolation): "
          f"the integration {solve * 1e3:.2f} ms, {'met' if solve <= 5 * FLOOR_S else 'NOT met'}"
          f"; the whole call {ours * 1e3:.2f} ms, "
          f"{'within' if ours <= 5 * FLOOR_S else 'above'} {5 * FLOOR_S * 1e3:.0f} ms")
    peer = next((r for r in runners if isinstance(r, Casadi)), None)
    if peer is not None and chosen[peer] is not None:
        ratio = best[peer] / ours
        print(f"target: at least as fast as CasADi + CVODES: {ratio:.1f}x faster, "
              f"{'met' if ratio >= 1 else 'NOT met'}")
    return loop


def integration_alone(loop, factor):
    """Best of 3 of the CVODE integration alone, at the runner's setting."""
    from tceas_ctrl.evaluators import compiled_loop
    cvode = compiled_loop(loop).cvode()
    settings = scaled(factor)
    timepts = np.linspace(0.0, 10.0, 10_001)
    X0 = tc.initial_state(loop, 0.0)
    atol = absolute_tolerances(loop, settings["atol"])
    return min(_timed(lambda: cvode.integrate(timepts, X0, rtol=settings["rtol"], atol=atol))
               for _ in range(ROUNDS))


def road_run():
    loop = tc.closed_loop("ARSTC", "positioning", tc.blocks.road_disturbance())
    tc.simulate(loop, T=10.0)
    wall = min(_timed(lambda: tc.simulate(loop, T=10.0)) for _ in range(ROUNDS))
    resp = tc.simulate(loop, T=10.0)
    print(f"target: a 10 s class E road run at most 0.1 s: {wall:.3f} s "
          f"({resp.solver['method']}, {resp.solver['nfev']} evaluations), "
          f"{'met' if wall <= 0.1 else 'NOT met'}")


def _timed(function):
    start = time.perf_counter()
    function()
    return time.perf_counter() - start


FRESH = ("import time; s = time.perf_counter(); import tceas_ctrl as tc; "
         "loop = tc.closed_loop('ARSTC', 'positioning'); i = time.perf_counter(); "
         "r = tc.simulate(loop); e = time.perf_counter(); print(i - s, e - i)")
CONTROL = ("import time; s = time.perf_counter(); import control; "
           "print(time.perf_counter() - s)")


def fresh_process():
    """Fresh processes, the machine-code cache warm: best of 3 (and python-control's import)."""
    subprocess.run([sys.executable, "-c", FRESH], check=True, capture_output=True)   # warm
    walls, controls = [], []
    for _ in range(ROUNDS):
        done = subprocess.run([sys.executable, "-c", FRESH], check=True, capture_output=True,
                              text=True)
        walls.append(tuple(map(float, done.stdout.split())))
        done = subprocess.run([sys.executable, "-c", CONTROL], check=True, capture_output=True,
                              text=True)
        controls.append(float(done.stdout))
    imports, first = min(walls, key=sum)
    print(f"target: a fresh process, import to the first 10 s result, at most 1.5 s: "
          f"{imports + first:.2f} s (import and closed_loop {imports:.2f} s, of which "
          f"python-control's own import alone takes {min(controls):.2f} s; the first "
          f"simulate {first:.2f} s, mostly numba's start), "
          f"{'met' if imports + first <= 1.5 else 'NOT met'}")


def speed_probe():
    """Seconds for 5 000 000 additions in a Python loop: how fast the machine is right now.

    Measured here: 0.35 s to 0.66 s within one hour (a shared machine); every
    runner's time moves with it.
    """
    start = time.perf_counter()
    total = 0
    for i in range(5_000_000):
        total += i
    return time.perf_counter() - start


if __name__ == "__main__":
    print(f"tceas-ctrl {tc.__version__}, {time.strftime('%Y-%m-%d %H:%M')}; "
          f"load average {open('/proc/loadavg').read().split()[:3]}; speed probe "
          f"{speed_probe():.2f} s")
    peer_table()
    print()
    road_run()
    fresh_process()
    print(f"speed probe at the end: {speed_probe():.2f} s")
