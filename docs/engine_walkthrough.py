"""Write the generated pieces that docs/engine.rst shows, from the running package.

Called by conf.py at build time, so every listing on the page is what this
version of tceas-ctrl generates, not a copy typed in.
"""

import warnings
from pathlib import Path


def write_walkthrough(out):
    """Write ``engine_*.txt`` listings into the directory `out`."""
    import tceas_ctrl as tc
    from tceas_ctrl.evaluators import continuous_evaluator
    from tceas_ctrl.program import loop_program
    from tceas_ctrl.solver_plan import solver_plan
    from tceas_ctrl.tableaux import RK4

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    loop = tc.closed_loop("ARSTC", "positioning")
    program = loop_program(loop)
    blocks = [f"{b.name:11s} states {list(b.states)!s:22s} inputs {len(b.inputs):2d}  "
              f"outputs {len(b.outputs):2d}  feedthrough {b.feedthrough}"
              for b in program.blocks]
    steps = [f"{type(s).__name__:13s} {program.blocks[s.block].name}" for s in program.steps]
    (out / "engine_program.txt").write_text("\n".join(blocks + [""] + steps) + "\n")
    compiled = tc.compile_loop(loop)
    (out / "engine_python.txt").write_text(compiled.source)
    evaluator = continuous_evaluator(loop, "auto", [])
    plan = solver_plan(loop, evaluator.engine, cvode=evaluator.cvode_unavailable())
    lines = [f"attempt {i}: method {a.method!r}, implicit {a.implicit}, jacobian "
             f"{a.jacobian!r}, rtol {a.rtol:g}" for i, a in enumerate(plan.attempts)]
    lines.append(f"evaluator: engine {evaluator.engine!r}")
    if "cvode_unavailable" in plan.settings:
        lines.append(f"CVODE cannot run here: {plan.settings['cvode_unavailable']}")
    (out / "engine_plan.txt").write_text("\n".join(lines) + "\n")
    from tceas_ctrl import symbolic
    if symbolic.available():
        jacobian = symbolic.loop_jacobian(program)
        source = jacobian.source()
        head = [f"# {len(source)} lines; {jacobian.nonzeros} of the {program.nstates ** 2} "
                "entries of J are not structurally zero; the first lines:"]
        (out / "engine_jacobian.txt").write_text("\n".join(head + source[:24]) + "\n")
    else:
        (out / "engine_jacobian.txt").write_text("(CasADi is not installed in this docs build)\n")
    (out / "engine_rk4.txt").write_text(
        "\n".join(RK4.stage_source("array", "crhs({t}, {x}, uc, tab_c[i + {s}], Pc)", t="tj"))
        + "\n")
    if not tc.jit.available():
        note = "(numba is not installed in this docs build)\n"
        (out / "engine_numba.txt").write_text(note)
        (out / "engine_asm.txt").write_text(note)
        return
    import numba
    jitted = compiled.jitted()
    (out / "engine_numba.txt").write_text(jitted.source)
    # machine code of a fresh, uncached compilation of the same function (numba does not
    # keep the assembly of code it loads from its cache)
    fresh = numba.njit(jitted.dispatcher.py_func)
    fresh(0.1, tc.initial_state(loop), jitted.constants[:0], jitted.constants[:0],
          jitted.constants, jitted.constants[:12].copy())
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        asm = fresh.inspect_asm(fresh.signatures[0]).splitlines()
    body = [line for line in asm if line.startswith("\t") and not line.startswith("\t.")]
    first = next((i for i, line in enumerate(body) if "tanh" in line), 0)
    head = [f"{len(body)} instructions in the module of rhs; the friction's first tanh call:"]
    (out / "engine_asm.txt").write_text(
        "\n".join(head + body[max(0, first - 12):first + 8]) + "\n")
