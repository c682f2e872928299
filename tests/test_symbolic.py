"""The symbolic backend: the exact Jacobian of every wired loop, traced from its kernels."""

import numpy as np
import pytest

import tceas_ctrl as tc
from tceas_ctrl.blocks import (coulomb_viscous_friction_block, disturbance_block,
                               lugre_friction_block)
from tceas_ctrl.engine import compile_loop
from tceas_ctrl.jit_loop import packed_constants

pytest.importorskip("casadi")
from tceas_ctrl import symbolic  # noqa: E402  (after the skip: CasADi is optional)


def _loops():
    loops = {f"{c} {r}": tc.closed_loop(c, r) for c in ("ARSTC", "ARSC", "ARC")
             for r in ("positioning", "servo")}
    loops["road"] = tc.closed_loop("ARSTC", "servo", tc.blocks.road_disturbance(seed=3))
    loops["state-space vehicle"] = tc.closed_loop(
        "ARSTC", "servo", tc.blocks.road_disturbance(seed=2, vehicle_model="state_space"))
    loops["LuGre"] = tc.closed_loop("ARSTC", "servo", friction=lugre_friction_block())
    loops["Coulomb-viscous"] = tc.closed_loop("ARC", "servo",
                                              friction=coulomb_viscous_friction_block())
    loops["constant disturbance"] = tc.closed_loop(
        "ARC", "positioning", disturbance_block(dh=30.0, fs=-5.0))
    return loops


def _time_values(program, jacobian, t):
    values = {}
    for b, block in enumerate(program.blocks):
        if set(block.outputs) & set(jacobian.time_outputs):
            values.update(zip(block.outputs, block.kernel.output(t, (), ())))
    return [values[k] for k in jacobian.time_outputs]


def _difference_jacobian(rhs, t, x, u):
    n = x.size
    J = np.empty((n, n))
    for j in range(n):
        h = 1e-6 * max(1.0, abs(x[j]))
        up, down = x.copy(), x.copy()
        up[j] += h
        down[j] -= h
        J[:, j] = (np.asarray(rhs(t, up, u)) - np.asarray(rhs(t, down, u))) / (2.0 * h)
    return J


@pytest.mark.parametrize("name", list(_loops()))
def test_the_traced_jacobian_equals_finite_differences(name, rng):
    """At random states near the run, to 1e-6 relative (of each row's largest entry)."""
    loop = _loops()[name]
    compiled = compile_loop(loop)
    jacobian = symbolic.loop_jacobian(compiled.program)
    P = packed_constants(compiled.program)
    u = np.zeros(loop.ninputs)
    inside = _inside_the_box(loop)
    for _ in range(4):
        t = float(rng.uniform(0.0, 10.0))
        x0 = tc.initial_state(loop, t)
        x = x0 + 1e-3 * rng.normal(size=x0.size) * np.maximum(1e-3, np.abs(x0))
        for index, low, high in inside:
            # estimates strictly inside their box: at a bound the projection switches within
            # a difference step, and finite differences mean nothing there
            x[index] = rng.uniform(low + 0.2 * (high - low), high - 0.2 * (high - low))
        f, J = jacobian.evaluate(t, x, u, _time_values(compiled.program, jacobian, t), P)
        np.testing.assert_allclose(f, compiled.rhs(t, x, u), rtol=1e-12, atol=1e-9)
        J_fd = _difference_jacobian(compiled.rhs, t, x, u)
        # rows that are zero (an estimate held at a bound) against the matrix's size
        scale = np.maximum(np.abs(J).max(axis=1, keepdims=True), 1e-9 * np.abs(J).max())
        assert np.max(np.abs(J - J_fd) / scale) < 1e-6, name


def _inside_the_box(loop):
    from tceas_ctrl.wiring import blocks_by_role
    found = []
    for _, info, where in blocks_by_role(loop, "adaptation"):
        params = info.params
        found += [(i, lo, hi) for i, lo, hi in zip(range(where.start, where.stop),
                                                    params.theta_min, params.theta_max)]
    return found


def test_the_whole_right_hand_side_traces_with_its_reference():
    loop = tc.closed_loop("ARSTC", "positioning")
    compiled = compile_loop(loop)
    f = symbolic.loop_rhs(compiled.program)
    x = tc.initial_state(loop, 0.7)
    value = np.asarray(f(0.7, x, np.zeros(0), packed_constants(compiled.program))).reshape(-1)
    np.testing.assert_allclose(value, compiled.rhs(0.7, x, np.zeros(0)), rtol=1e-13,
                               atol=1e-12)


def test_the_jacobian_source_is_straight_line_python():
    loop = tc.closed_loop("ARC", "servo")
    jacobian = symbolic.loop_jacobian(compile_loop(loop).program)
    lines = jacobian.source()
    n = loop.nstates
    assert sum(line.lstrip().startswith("J[") for line in lines) == n * n
    assert not any("if " in line and ":" in line.split("if ")[0] for line in lines)
    assert jacobian.nonzeros < n * n


def test_a_kernel_that_branches_on_a_signal_is_named():
    """A user's kernel with a Python ``if`` on a state cannot be traced: the error names it."""
    from tceas_ctrl.blocks._base import JitForm, Kernel, make_block

    def rate(t, x, u, k, xp):
        return (-x[0] if x[0] > 0.0 else -2.0 * x[0],)

    block = make_block(Kernel(update=lambda t, x, u: rate(t, x, u, (), None),
                              jit=JitForm(update=rate)),
                       (), ("s",), ("s",), "branchy", "other", feedthrough=False)
    with pytest.raises(symbolic.SymbolicTraceError, match=r"block 'branchy'.*truth value"):
        symbolic.loop_jacobian(compile_loop(block).program)


def test_symbolic_constants_keep_flags_and_slots():
    import casadi
    from tceas_ctrl.laws.tracking import ControlLaw
    constants = ControlLaw("ARSTC").constants
    P = casadi.SX.sym("P", 200)
    rebuilt, used = symbolic.symbolic_constants(constants, P)
    assert rebuilt.smooth is constants.smooth and rebuilt.feedforward is True
    assert isinstance(rebuilt.k1h, casadi.SX)
    from tceas_ctrl.jit_loop import _flatten
    values = []
    _flatten(constants, values)
    assert used == len(values)
