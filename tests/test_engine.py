"""The compiled loop: equal to python-control's interconnect, ordered, thread-safe."""

import threading
import warnings

import control as ct
import numpy as np
import pytest

import tceas_ctrl as tc
from tceas_ctrl.blocks import (coulomb_viscous_friction_block, disturbance_block,
                               lugre_friction_block, road_disturbance)
from tceas_ctrl.engine import AlgebraicLoopError, compile_loop


def _user_disturbance():
    """A user block without a kernel: python-control's functions only, state dependent."""
    return ct.nlsys(None, lambda t, x, u, p: [300.0 * np.cos(u[0]) + 50.0 * np.sin(3 * t),
                                              -20.0 * u[1], 0.0, 0.0],
                    inputs=["qh", "wa"], outputs=["dh", "da", "fc", "fs"], name="user")


def _user_mount_loads():
    """The road's mount loads as a user block (no kernel): python-control functions only."""
    loads = road_disturbance(seed=3)[1]
    return ct.nlsys(None, lambda t, x, u, p: loads.output(t, x, u), inputs=loads.input_labels,
                    outputs=loads.output_labels, name="user_loads")


def _user_stateful_disturbance():
    """A user block with a state and no output function (outputs = states), plus a gain."""
    lag = ct.nlsys(lambda t, x, u, p: [-50.0 * x[0] + 50.0 * 400.0 * u[0]], None,
                   inputs=["wh"], outputs=["dh"], states=["lag"], name="lag")
    rest = ct.nlsys(None, lambda t, x, u, p: [0.0, 0.0, 0.0], inputs=[],
                    outputs=["da", "fc", "fs"], name="rest")
    return [lag, rest]


LOOPS = {
    **{f"{c}-{r}": (lambda c=c, r=r: tc.closed_loop(c, r))
       for c in ("ARSTC", "ARSC", "ARC") for r in ("positioning", "servo")},
    "road closed form": lambda: tc.closed_loop("ARSTC", "servo", road_disturbance(seed=2)),
    "road state space": lambda: tc.closed_loop(
        "ARC", "positioning", road_disturbance(seed=2, vehicle_model="state_space",
                                               fc=lambda t: 3.0 * t)),
    "LuGre": lambda: tc.closed_loop("ARSTC", "servo", friction=lugre_friction_block()),
    "Coulomb-viscous": lambda: tc.closed_loop("ARSC", "servo",
                                              friction=coulomb_viscous_friction_block()),
    "user disturbance": lambda: tc.closed_loop("ARSTC", "servo", _user_disturbance()),
    "user states": lambda: tc.closed_loop("ARC", "servo", _user_stateful_disturbance()),
    "time disturbance": lambda: tc.closed_loop("ARSTC", "positioning", disturbance_block(
        dh=lambda t: 2e3 * np.sin(5 * t), fs=-40.0)),
    "model mismatch": lambda: tc.closed_loop(
        "ARSTC", "servo", controller_model=tc.PlantParams(mh=2300.0, La=1.1),
        controller_friction=tc.FrictionParams().with_theta([40, 20, 10, 80, 25, 15]),
        gains=tc.ControllerGains(robust="both", eps=50.0, delta_d=0.5)),
}


def _states(loop, rng, n=6):
    """Initial states along the run, perturbed, with every LuGre or lag state exercised."""
    for _ in range(n):
        t = float(rng.uniform(0.0, 10.0))
        x = tc.initial_state(loop, t0=t) if all(
            tc.blocks.block_info(b) is not None for b in loop.syslist if b.nstates) else None
        if x is None:
            x = np.zeros(loop.nstates)
            x[:4] = tc.initial_state(tc.closed_loop("ARSC", "servo"), t0=t)
        x = x + rng.normal(scale=1e-3, size=loop.nstates) * np.maximum(1.0, np.abs(x))
        yield t, x


@pytest.mark.parametrize("name", list(LOOPS))
def test_compiled_equals_interconnect(name, rng):
    loop = LOOPS[name]()
    compiled = compile_loop(loop)
    ts, xs = [], []
    for t, x in _states(loop, rng):
        np.testing.assert_allclose(compiled.rhs(t, x), loop.dynamics(t, x, []), rtol=1e-12,
                                   atol=1e-12 * np.abs(loop.dynamics(t, x, [])).max())
        ts.append(t)
        xs.append(x)
    # outputs, one vectorized pass over all the points at once
    Y = compiled.outputs(np.array(ts), np.array(xs).T)
    for k, (t, x) in enumerate(zip(ts, xs)):
        expected = loop.output(t, x, [])
        np.testing.assert_allclose(Y[:, k], expected, rtol=1e-12,
                                   atol=1e-12 * max(1.0, np.abs(expected).max()))


def _gain(name, source, k):
    return ct.nlsys(None, lambda t, x, u, p: [k * u[0]], inputs=[source], outputs=[name],
                    name=f"gain_{name}")


def test_feedthrough_blocks_are_ordered_by_their_signals():
    """A chain listed backwards (c reads b reads a reads the state) is evaluated forwards."""
    source = ct.nlsys(lambda t, x, u, p: [-x[0] + u[0]], None, inputs=["yc"], outputs=["s"],
                      states=["xs"], name="source")
    blocks = [_gain("yc", "yb", 2.0), _gain("yb", "ya", 3.0), _gain("ya", "s", 5.0), source]
    diagram = ct.interconnect(blocks, inputs=[], outputs=["ya", "yb", "yc"])
    compiled = compile_loop(diagram, feedthrough={})
    assert compiled.order == ("source", "gain_ya", "gain_yb", "gain_yc")
    x = [0.7]
    np.testing.assert_allclose(compiled.output(0.0, x), [3.5, 10.5, 21.0])
    np.testing.assert_allclose(compiled.rhs(0.0, x), diagram.dynamics(0.0, x, []))
    # each block once: one call per block in the generated source
    assert all(compiled.source.count(f"out{b}(") == 1 for b in range(3))
    assert "rhs" in compiled.source and repr(compiled).startswith("<CompiledLoop")


def test_simulate_engines_agree():
    loop = tc.closed_loop("ARSTC", "servo", road_disturbance(seed=5))
    # the same solver (the interconnect's default is BDF: solve_ivp)
    fast = tc.simulate(loop, T=1.0, engine="compiled", method="BDF")
    slow = tc.simulate(loop, T=1.0, engine="interconnect", method="BDF")
    assert fast.output_labels == slow.output_labels and fast.state_labels == slow.state_labels
    assert fast.sysname == slow.sysname == loop.name
    assert fast.solver["engine"] == "compiled" and slow.solver["engine"] == "interconnect"
    # the same steps of the same solver on the same function: the same states ...
    np.testing.assert_allclose(fast.states, slow.states, rtol=1e-12, atol=1e-15)
    for name in ("z1h", "z1a", "uh", "ua", "dh", "thetahat[3]"):
        a, b = fast.outputs[fast.output_labels.index(name)], slow.outputs[
            slow.output_labels.index(name)]
        # ... and outputs up to roundoff: numpy's and math's sin differ by an ulp, which
        # z1 = q - xd carries (1e-16 rad beside 0.6 rad) and the gains amplify into u
        np.testing.assert_allclose(a, b, rtol=1e-6, atol=max(1e-9 * np.abs(b).max(), 1e-15),
                                   err_msg=name)
    assert tc.tracking_metrics(fast).relative_change(tc.tracking_metrics(slow)) < 1e-6
    with pytest.raises(ValueError, match="engine = 'fast' is not allowed"):
        tc.simulate(loop, T=0.1, engine="fast")


def test_simulate_from_several_threads_on_one_loop():
    """A road loop (its harmonic sum caches per t) with a user block (called through
    python-control): threads give a lone call's results and counts."""
    loop = tc.closed_loop("ARSTC", "positioning", [*road_disturbance(seed=3)[:1],
                                                   _user_mount_loads()])
    alone = tc.simulate(loop, T=0.5)
    results, errors = [None] * 4, []

    def run(i):
        try:
            results[i] = tc.simulate(loop, T=0.5)
        except Exception as exc:          # pragma: no cover - reported below
            errors.append(exc)

    threads = [threading.Thread(target=run, args=(i,)) for i in range(4)]
    for thread in threads:
        thread.start()
    for thread in threads:
        thread.join()
    assert not errors
    for resp in results:
        np.testing.assert_array_equal(resp.outputs, alone.outputs)
        assert resp.solver["nfev"] == alone.solver["nfev"]


def test_algebraic_loop_is_refused_naming_the_cycle():
    a = ct.nlsys(None, lambda t, x, u, p: [u[0] + 1.0], inputs=["b_out"], outputs=["a_out"],
                 name="a")
    b = ct.nlsys(None, lambda t, x, u, p: [0.5 * u[0]], inputs=["a_out"], outputs=["b_out"],
                 name="b")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        diagram = ct.interconnect([a, b], inputs=[], outputs=["a_out"])
    with pytest.raises(AlgebraicLoopError, match=r"'a' -> 'b' -> 'a'|'b' -> 'a' -> 'b'") as info:
        compile_loop(diagram)
    assert info.value.cycle[0] == info.value.cycle[-1]
    with pytest.raises(AlgebraicLoopError, match="algebraic loop"):
        tc.simulate(diagram, T=0.1, X0=[])


def test_assumed_feedthrough_can_be_declared():
    """A user plant with an output function is assumed to have feedthrough; told otherwise,
    the cycle it closes with a static controller compiles."""
    plant = ct.nlsys(lambda t, x, u, p: [x[1], u[0]], lambda t, x, u, p: [x[0]],
                     inputs=["f"], outputs=["y"], states=["p", "v"], name="user_plant")
    control = ct.nlsys(None, lambda t, x, u, p: [-4.0 * u[0]], inputs=["y"], outputs=["f"],
                       name="user_ctrl")
    diagram = ct.interconnect([plant, control], inputs=[], outputs=["y"])
    with pytest.raises(AlgebraicLoopError, match=r"\['user_plant', 'user_ctrl'\] are not "
                                                 r"tceas-ctrl blocks|\['user_ctrl', "
                                                 r"'user_plant'\] are not"):
        compile_loop(diagram)
    with pytest.raises(ValueError, match=r"feedthrough names \['nope'\]"):
        compile_loop(diagram, feedthrough={"nope": False})
    resp = tc.simulate(diagram, T=1.0, X0=[1.0, 0.0], method="RK45", rtol=1e-10, atol=1e-12,
                       feedthrough={"user_plant": False})
    np.testing.assert_allclose(resp.outputs[0], np.cos(2.0 * resp.time), atol=1e-8)
    slow = tc.simulate(diagram, T=1.0, X0=[1.0, 0.0], method="RK45", rtol=1e-10, atol=1e-12,
                       engine="interconnect")
    np.testing.assert_allclose(resp.states, slow.states, rtol=1e-12, atol=1e-15)


def test_compiled_loops_release_their_source_lines():
    import gc
    import linecache
    gc.collect()          # loops of earlier tests that only cycles keep (numba's) go first
    compiled = compile_loop(tc.closed_loop("ARSC", "servo"))
    names = [k for k in linecache.cache if k.startswith("<tceas-ctrl compiled loop")]
    assert names
    del compiled
    gc.collect()
    remaining = [k for k in linecache.cache if k.startswith("<tceas-ctrl compiled loop")]
    assert len(remaining) == len(names) - 1


def test_a_state_breaks_the_loop():
    """The same cycle through a block with a state (no feedthrough) compiles."""
    a = ct.nlsys(None, lambda t, x, u, p: [u[0] + 1.0], inputs=["b_out"], outputs=["a_out"],
                 name="a")
    b = ct.nlsys(lambda t, x, u, p: [-x[0] + u[0]], None, inputs=["a_out"], outputs=["b_out"],
                 states=["xb"], name="b")
    diagram = ct.interconnect([a, b], inputs=[], outputs=["a_out", "b_out"])
    compiled = compile_loop(diagram)
    assert compiled.order == ("b", "a")
    np.testing.assert_allclose(compiled.rhs(0.0, [2.0]), diagram.dynamics(0.0, [2.0], []))
    resp = tc.simulate(diagram, T=1.0, X0=[0.0], method="RK45", rtol=1e-10, atol=1e-12)
    # xb' = -xb + xb + 1 = 1
    np.testing.assert_allclose(resp.states[0], resp.time, atol=1e-9)


def test_external_inputs_and_a_lone_block():
    plant = tc.blocks.plant_block()
    compiled = compile_loop(plant)
    x, u = [0.1, 0.2, 0.01, -0.02], [40.0, 1.0, 0.5, -0.5, 10.0, 0.0, 0.0, 3.0]
    np.testing.assert_allclose(compiled.rhs(0.0, x, u), plant.dynamics(0.0, x, u), rtol=1e-14)
    np.testing.assert_allclose(compiled.output(0.0, x, u), plant.output(0.0, x, u))
    np.testing.assert_allclose(compiled.rhs(0.0, x), plant.dynamics(0.0, x, np.zeros(8)))
    with pytest.raises(ValueError, match="u has 3 values: 'plant' has 8 inputs"):
        compiled.rhs(0.0, x, [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match=r"x has 2 values: 'plant' has 4 states"):
        compiled.rhs(0.0, [1.0, 2.0])
    with pytest.raises(ValueError, match=r"U = \[\[1\.0, 2\.0\]\] is not allowed: 'ARSC_loop' has no inputs"):
        tc.simulate(tc.closed_loop("ARSC"), T=0.1, U=[[1.0, 2.0]])
    resp = tc.simulate(plant, T=0.01, X0=x, U=u)
    slow = tc.simulate(plant, T=0.01, X0=x, U=u, engine="interconnect")
    np.testing.assert_allclose(resp.states, slow.states, rtol=1e-9)
    assert resp.inputs.shape == (8, 11)


def test_inputs_that_vary_on_the_grid():
    """U on the output grid, linear in between, as input_output_response takes it."""
    integrator = ct.nlsys(lambda t, x, u, p: [u[0]], None, inputs=["u"], outputs=["y"],
                          states=["x"], name="integrator")
    grid = np.linspace(0.0, 1.0, 11)
    U = np.sin(3.0 * grid).reshape(1, -1)
    fast = tc.simulate(integrator, T=1.0, dt=0.1, X0=[0.0], U=U, method="RK45", rtol=1e-10,
                       atol=1e-12)
    slow = tc.simulate(integrator, T=1.0, dt=0.1, X0=[0.0], U=U, method="RK45", rtol=1e-10,
                       atol=1e-12, engine="interconnect")
    np.testing.assert_allclose(fast.states, slow.states, rtol=1e-9, atol=1e-12)
    # the integral of the piecewise-linear input, by the trapezoid rule
    expected = np.concatenate([[0.0], np.cumsum(0.5 * (U[0, 1:] + U[0, :-1]) * 0.1)])
    np.testing.assert_allclose(fast.states[0], expected, atol=1e-9)
    np.testing.assert_array_equal(np.atleast_2d(fast.inputs), U)
    with pytest.raises(ValueError, match=r"U has shape \(1, 5\)"):
        tc.simulate(integrator, T=1.0, dt=0.1, X0=[0.0], U=U[:, :5])


def test_an_array_jacobian_is_used_as_given():
    loop = tc.closed_loop("ARSC", "positioning")
    jac = tc.simulation.constant_jacobian(loop, 0.0, tc.initial_state(loop))
    given = tc.simulate(loop, T=0.2, jacobian=jac)
    default = tc.simulate(loop, T=0.2, jacobian="constant")       # the same matrix
    np.testing.assert_array_equal(given.states, default.states)
    assert given.solver["jacobian"] == "array"


def test_simulate_refuses_discrete_time():
    sampled = ct.ss([[0.5]], [[1.0]], [[1.0]], [[0.0]], dt=0.01, name="sampled")
    for engine in tc.simulation.ENGINES:
        with pytest.raises(ValueError, match="'sampled' is discrete-time .* use "
                                             "control.input_output_response"):
            tc.simulate(sampled, T=0.1, X0=[0.0], engine=engine)


def test_a_discrete_diagram_steps_as_python_control_updates_it():
    first = ct.ss([[0.5, 0.1], [0.0, 0.9]], [[1.0], [0.5]], [[1.0, 0.0]], [[0.2]], dt=0.01,
                  inputs="r", outputs="y", name="first")
    gain = ct.nlsys(None, lambda t, x, u, p: [np.tanh(u[0])], inputs="y", outputs="v",
                    dt=0.01, name="gain")
    diagram = ct.interconnect([first, gain], inputs="r", outputs=["y", "v"], name="digital")
    compiled = compile_loop(diagram)
    assert compiled.discrete and compiled.dt == 0.01
    x, u = np.array([0.3, -0.2]), [0.7]
    x_next, y = compiled.step(0.02, x, u)
    np.testing.assert_allclose(x_next, diagram.dynamics(0.02, x, u), rtol=1e-15)
    np.testing.assert_allclose(y, diagram.output(0.02, x, u), rtol=1e-15)


def test_sources_are_tabulated_and_read_back():
    loop = tc.closed_loop("ARSTC", "servo", tc.blocks.road_disturbance())
    compiled = compile_loop(loop)
    assert set(compiled.sources) == {"reference", "road_vehicle"}
    x = tc.initial_state(loop, t0=0.3)
    table = compiled.source_table([0.3, 0.4])
    tabulated = compiled.generated(tabulated=True)(0.3, x.tolist(), (), tuple(table[:, 0]))
    np.testing.assert_allclose(tabulated, compiled.rhs(0.3, x), rtol=1e-13, atol=1e-12)


def test_kernel_errors_are_reported_with_the_time():
    loop = tc.closed_loop("ARSTC", "positioning")
    x0 = tc.initial_state(loop)
    x0[0] = 3.0                       # beyond the cylinder's range
    with pytest.raises(tc.SimulationError, match=r"raised ValueError at t = 0 s: qh = 3\.0"):
        tc.simulate(loop, T=0.1, X0=x0)
