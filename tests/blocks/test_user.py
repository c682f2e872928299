"""Your own blocks: user_block, the role contracts, and every tool on a loop that has them.

The PD and computed-torque controllers are in ``tests/user_controllers.py``
and the other kernels at the top level of this module, as a reader's would
be in theirs: numba compiles them with the rest of the loop.
"""

import warnings

import control as ct
import numpy as np
import pytest

import tceas_ctrl as tc
from tceas_ctrl import jit
from tceas_ctrl.blocks import (PLANT_STATES, REFERENCE_SIGNALS, ContractError, check_role,
                               params_type, user_block)
from tceas_ctrl.blocks.plant import plant_rates
from tceas_ctrl.model.mechanics import plant_constants
from tceas_ctrl.wiring import blocks_by_role
from user_controllers import PD, make_computed_torque, make_pd, pd_output

needs_numba = pytest.mark.skipif(not jit.available(), reason="numba is not installed")



def pi_rates(t, x, u, p, xp):
    """Integral of the two angle errors."""
    return (u[0] - u[6], u[1] - u[7])


def pid_output(t, x, u, p, xp):
    uh, ua = pd_output(t, x, u, p, xp)
    return (uh + p.ki * x[0], ua + p.ki * x[1])


def branchy_output(t, x, u, p, xp):
    # a Python branch on a signal: runs on floats and in numba, but not on arrays or symbols
    if u[0] > 0.0:
        return (2.0 * u[0], 0.0)
    return (0.0, 0.0)


_pd, _computed_torque = make_pd, make_computed_torque


def _pid():
    return user_block(update=pi_rates, output=pid_output, inputs=REFERENCE_SIGNALS + PLANT_STATES,
                      outputs=("uh", "ua"), states=("ih", "ia"), params={**PD, "ki": 2e4},
                      role="controller", name="pid", state_kinds=("angle", "angle"))


def _loops():
    return {"pd": tc.closed_loop(_pd(), "positioning"),
            "computed torque, road": tc.closed_loop(_computed_torque(), "servo",
                                                    tc.blocks.road_disturbance(seed=1)),
            "pid": tc.closed_loop(_pid(), "servo")}


# --- user_block -------------------------------------------------------------------------

def test_user_block_is_a_plain_block_with_its_metadata():
    pd = _pd()
    assert isinstance(pd, ct.NonlinearIOSystem) and pd.params == {}
    assert pd.tceas.role == "controller" and pd.tceas.extra["jit_note"] is None
    assert pd.tceas.kernel.jit.output is pd_output
    assert pd.tceas.params.kp_h == PD["kp_h"]
    u = [0.1, 0.6, 0.0, 0.0, 0.0, 0.0, 0.09, 0.6, 0.5, 0.0]
    expected = [PD["kp_h"] * 0.01 - PD["kd_h"] * 0.5 + PD["g_over_k"], 0.0]
    np.testing.assert_allclose(pd.output(0.0, [], u), expected, rtol=1e-14)
    # the vectorized form gives the same, a row per time
    rows = pd.tceas.kernel.output_many(np.zeros(3), [], [np.full(3, v) for v in u])
    np.testing.assert_allclose(np.broadcast_arrays(*rows)[0], expected[0], rtol=1e-14)


def test_parameter_classes_are_found_by_name_in_any_process():
    from tceas_ctrl.blocks import user
    cls = params_type(("kp", "kd"))
    assert user.Params__kp__kd is cls and cls(1.0, 2.0).kd == 2.0
    with pytest.raises(AttributeError, match="has no attribute 'Other'"):
        user.Other


@pytest.mark.parametrize("kwargs, error, match", [
    ({"output": lambda t, x, u: (0.0,)}, TypeError,
     r"output = .* must take five arguments output\(t, x, u, params, xp\)"),
    ({"output": 3.0}, TypeError, r"output = 3\.0 is not allowed: must be a function"),
    ({}, ValueError, "neither update nor output is given"),
    ({"output": pd_output, "outputs": ("uh",)}, ValueError,
     r"user block .*: output = pd_output returns 2 values .* must return 1, one per output"),
    ({"update": pi_rates, "output": pd_output}, ValueError,
     r"update is given but the block has no states"),
    ({"output": pd_output, "states": ("a",)}, ValueError, r"states \['a'\] are given but no "
                                                          "update function"),
    ({"output": pd_output, "params": {"kp_h": "big"}}, TypeError,
     r"params\['kp_h'\] = 'big' is not allowed"),
    ({"output": pd_output, "params": {"kp_h": float("nan")}}, ValueError,
     r"params\['kp_h'\] = nan is not allowed: must be finite"),
    ({"output": pd_output, "params": {"_k": 1.0}}, ValueError, r"parameter name '_k'"),
    ({"output": pd_output, "params": [1.0]}, TypeError, r"params = \[1\.0\] is not allowed"),
    ({"output": pd_output, "role": "boss"}, ValueError, r"role = 'boss' is not allowed"),
    ({"output": pd_output, "dt": -1.0}, ValueError, r"dt = -1\.0 is not allowed"),
    ({"output": pd_output, "feedthrough": 1}, TypeError, r"feedthrough = 1 is not allowed"),
    ({"output": pd_output, "outputs": ("uh", "uh")}, ValueError, r"outputs \['uh', 'uh'\] "
                                                                 "repeat a name"),
])
def test_user_block_arguments_are_checked(kwargs, error, match):
    arguments = {"inputs": REFERENCE_SIGNALS + PLANT_STATES, "outputs": ("uh", "ua"),
                 "params": PD, **kwargs}
    with pytest.raises(error, match=match):
        user_block(**arguments)


def test_a_lambda_runs_in_python_and_says_why_it_is_not_compiled():
    block = user_block(output=lambda t, x, u, p, xp: (10.0 * u[0], 10.0 * u[1]),
                       inputs=("wh", "wa"), outputs=("Tfh", "Tfa"), role="friction",
                       name="viscous")
    assert block.tceas.kernel.jit is None
    assert "cannot be imported by name from its module" in block.tceas.extra["jit_note"]
    loop = tc.closed_loop("ARSC", friction=block)
    assert tc.simulate(loop, 0.05).solver["engine"] == "compiled"
    if jit.available():
        with pytest.raises(ValueError, match=r"cannot compile \['viscous'\].*user_block"):
            tc.simulate(loop, 0.05, engine="numba")


def test_a_branch_on_a_signal_evaluates_point_by_point():
    block = user_block(output=branchy_output, inputs=("wh", "wa"), outputs=("Tfh", "Tfa"),
                       role="friction", name="branchy")
    assert block.tceas.kernel.output_many is None          # arrays refuse the `if`
    loop = tc.closed_loop("ARSC", friction=block)
    compiled = tc.compile_loop(loop)
    x = tc.initial_state(loop) + [0, 0, 0.3, 0.0]
    np.testing.assert_allclose(compiled.rhs(0.1, x), loop.dynamics(0.1, x, []), rtol=1e-13)


# --- the engines agree on user loops ---------------------------------------------------

@pytest.mark.parametrize("name", list(_loops()))
def test_python_engines_agree_on_user_loops(name):
    loop = _loops()[name]
    compiled = tc.compile_loop(loop)
    rng = np.random.default_rng(3)
    for t in (0.0, 0.4, 2.7):
        x = tc.initial_state(loop, t0=t) + 1e-3 * rng.standard_normal(loop.nstates)
        np.testing.assert_allclose(compiled.rhs(t, x), loop.dynamics(t, x, []), rtol=1e-12,
                                   atol=1e-9)


@needs_numba
@pytest.mark.parametrize("name", list(_loops()))
def test_numba_compiles_user_blocks_with_the_loop(name):
    loop = _loops()[name]
    compiled = tc.compile_loop(loop)
    jitted = compiled.jitted()
    assert jitted.python_sources == ()                    # nothing left in Python
    f = jitted.function()
    rng = np.random.default_rng(4)
    for t in (0.0, 0.4, 2.7):
        x = tc.initial_state(loop, t0=t) + 1e-3 * rng.standard_normal(loop.nstates)
        np.testing.assert_allclose(f(t, x), compiled.rhs(t, x), rtol=1e-12, atol=1e-12)
    resp = tc.simulate(loop, 1.0, engine="numba")
    assert resp.solver["engine"] == "numba"
    slow = tc.simulate(loop, 1.0, engine="compiled", method=resp.solver["method"]
                       if resp.solver["method"] != "cvode" else "odeint")
    change = tc.tracking_metrics(resp).relative_change(tc.tracking_metrics(slow))
    assert change < 0.01, change


@needs_numba
def test_user_loops_get_the_exact_jacobian():
    pytest.importorskip("casadi")
    from tceas_ctrl import sundials
    if not sundials.available():
        pytest.skip("SUNDIALS (scikit-sundae) is not installed")
    resp = tc.simulate(_loops()["computed torque, road"], 0.5)
    assert resp.solver["method"] == "cvode" and resp.solver["jacobian"] == "exact"


def test_the_pd_loop_tracks_and_arstc_tracks_better():
    resp = tc.simulate(_loops()["pd"], 2.0)
    m = tc.tracking_metrics(resp)                                   # mrad
    arstc = tc.tracking_metrics(tc.simulate(tc.closed_loop("ARSTC"), 2.0))
    # poles at -60 rad/s follow the positioning command to below 1 mrad; ARSTC's
    # feed-forward of the model and its high gains do far better
    assert 0.0 < m.h.Me < 1.0 and 0.0 < m.a.Me < 1.0
    assert arstc.h.Me < m.h.Me / 100 and arstc.a.Me < m.a.Me / 100
    assert resp.output_labels[:4] == list(PLANT_STATES)
    assert "z1h" in resp.output_labels and "z2h" not in resp.output_labels


# --- contracts ---------------------------------------------------------------------------

def _nl(inputs, outputs, name, dt=0, n=None):
    return ct.nlsys(None, lambda t, x, u, p: [0.0] * (n or len(outputs)), inputs=list(inputs),
                    outputs=list(outputs), name=name, dt=dt)


@pytest.mark.parametrize("call, match", [
    (lambda: tc.closed_loop(_nl(["xdh", "Tfh"], ["uh", "ua"], "c")),
     r"^controller block 'c': input 'Tfh' is not a signal a controller may read"),
    (lambda: tc.closed_loop(_nl(["xdh"], ["uh"], "c")),
     r"^controller block 'c' lacks the output 'ua'"),
    (lambda: tc.closed_loop(_nl(["xdh"], ["uh", "ua", "power"], "c")),
     r"^controller block 'c': output 'power' is not a signal a controller provides"),
    (lambda: tc.closed_loop(_nl(["xdh"], ["uh", "ua"], "c", dt=1e-3)),
     r"^controller block 'c' is discrete-time \(dt = 0\.001\)"),
    (lambda: tc.sampled_loop(_nl(["xdh"], ["uh_cmd", "ua_cmd"], "c")),
     r"^controller block 'c' is continuous-time: the digital diagram runs at Ts = 0\.0001 s"),
    (lambda: tc.sampled_loop(_nl(["xdh", "qh"], ["uh_cmd", "ua_cmd"], "c", dt=1e-4)),
     r"^controller block 'c': input 'qh' is not a signal a controller may read"),
    (lambda: tc.closed_loop("ARSTC", plant=_nl(["uh"], list(PLANT_STATES), "p")),
     r"^plant block 'p' lacks the input 'ua'"),
    (lambda: tc.closed_loop("ARSTC", adaptation=_nl(["qh"], ["gamma"], "a")),
     r"^adaptation block 'a': output 'gamma' is not a signal a adaptation provides"),
    (lambda: tc.closed_loop("ARSC", adaptation=_nl(["qh"], ["thetahat[0]"], "a")),
     r"^adaptation block 'a' is given but the controller 'ARSC' reads no estimates"),
    (lambda: tc.closed_loop(_pd(), gains=tc.ControllerGains()),
     r"^gains is given but the controller is the block 'pd'"),
    (lambda: tc.closed_loop(_pd(), controller_model=tc.PlantParams()),
     r"^controller_model is given but neither the controller 'pd' nor the adaptation"),
    (lambda: tc.closed_loop(_nl(["xdh"], ["uh", "ua", "z1h"], "c")),
     r"provides only one of z1h, z1a"),
])
def test_every_contract_violation_names_the_role_and_the_signal(call, match):
    with pytest.raises(ValueError, match=match) as info:
        call()
    assert "\n" not in str(info.value)


def test_contract_errors_carry_role_block_and_signal():
    with pytest.raises(ContractError) as info:
        check_role("friction", _nl(["wh", "wa"], ["Tfh"], "f"))
    assert (info.value.role, info.value.block, info.value.signal) == ("friction", "f", "Tfa")
    with pytest.raises(TypeError, match=r"controller = 3 is not allowed"):
        tc.closed_loop(3)


def test_a_controller_that_reads_estimates_gets_the_papers_adaptive_law():
    arstc = tc.blocks.controller_block("ARSTC", name="mine")
    loop = tc.closed_loop(arstc)             # ARSTC as a block: the same loop as by name
    assert [b.name for b in loop.syslist] == [b.name for b in tc.closed_loop("ARSTC").syslist
                                              if b.name != "controller"] + ["mine"]
    by_name = tc.simulate(tc.closed_loop("ARSTC"), 0.5)
    as_block = tc.simulate(loop, 0.5)
    np.testing.assert_allclose(as_block.outputs, by_name.outputs, rtol=0, atol=1e-12)


def test_foreign_blocks_get_their_roles_from_the_loop():
    pd = ct.nlsys(None, lambda t, x, u, p: pd_output(t, x, u, params_type(tuple(PD))(**PD),
                                                     tc.backend.SCALAR),
                  inputs=list(REFERENCE_SIGNALS + PLANT_STATES), outputs=["uh", "ua"],
                  name="pd")
    loop = tc.closed_loop(pd)
    assert [b.name for b, _, _ in blocks_by_role(loop, "controller")] == ["pd"]
    resp = tc.simulate(loop, 0.5)
    assert resp.solver["engine"] == "compiled"
    np.testing.assert_allclose(resp.outputs, tc.simulate(_loops()["pd"], 0.5,
                                                         engine="compiled").outputs,
                               rtol=0, atol=1e-9)


# --- linear analysis of a user loop ------------------------------------------------------

def test_margins_of_the_pd_loop_equal_those_of_the_hand_built_series_loop():
    point = tc.linear.frozen_point(_pd(), qh=0.1, qa=0.6)
    assert point.label.startswith("pd ")
    ours = tc.linear.loop_margins(tc.linear.loop_transfer(point, "uh", other="open"))
    # by hand: the plant with its friction, linearized where the loop sits, in series with
    # the PD's gains on (qh, wh); the azimuth's voltage held
    plant = ct.interconnect([tc.blocks.plant_block(), tc.blocks.tanh_friction_block(),
                             tc.blocks.disturbance_block()], inputs=["uh", "ua"],
                            outputs=["qh", "wh"], check_unused=False)
    loop = point.loop
    y = loop.output(point.t, point.x, [])
    u0 = [y[loop.output_labels.index(s)] for s in ("uh", "ua")]
    P = ct.linearize(plant, point.x[:4], u0)[:, 0]
    K = ct.ss([], [], [], [[PD["kp_h"], PD["kd_h"]]])
    L = ct.series(P, K)
    with warnings.catch_warnings():
        # python-control compares a NaN when the phase never crosses -180 deg (no gain margin)
        warnings.filterwarnings("ignore", "invalid value encountered", RuntimeWarning)
        gm, pm, _, _, wgc, _ = ct.stability_margins(L)
    assert ours.phase_margin == pytest.approx(pm, rel=1e-6)
    assert ours.gain_crossover == pytest.approx(wgc, rel=1e-6)
    if np.isfinite(gm):
        assert ours.gain_margin == pytest.approx(gm, rel=1e-6)
    else:
        assert ours.gain_margin == np.inf


def test_loops_break_at_any_named_signal():
    point = tc.linear.frozen_point("ARSC", qh=0.1, qa=0.6)
    at_q = tc.linear.loop_transfer(point, "qh")
    assert at_q.input_labels == ["qh_in"] and at_q.output_labels == ["qh"]
    # at the angle or at the voltage: one loop, the same closed-loop poles
    at_u = tc.linear.loop_transfer(point, "uh")
    poles = [np.sort_complex(ct.feedback(L, 1).poles()) for L in (at_q, at_u)]
    big = [p[np.abs(p) > 1.0] for p in poles]
    np.testing.assert_allclose(big[0], big[1], rtol=1e-6)
    held = tc.linear.loop_transfer(point, "uh", hold=["ua"])
    opened = tc.linear.loop_transfer(point, "uh", other="open")
    np.testing.assert_allclose(ct.frequency_response(held, [10.0, 100.0]).complex,
                               ct.frequency_response(opened, [10.0, 100.0]).complex,
                               rtol=1e-12)
    with pytest.raises(ValueError, match=r"at = 'nothing' is not allowed: must be a signal "
                                         "that one block of the loop provides"):
        tc.linear.loop_transfer(point, "nothing")
    with pytest.raises(ValueError, match=r"other = 'open' is for a loop broken at 'uh' or"):
        tc.linear.loop_transfer(point, "qh", other="open")


# --- python-control idioms ------------------------------------------------------------

def test_responses_plot_and_convert_to_pandas():
    pytest.importorskip("pandas")
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    resp = tc.simulate(_loops()["pd"], 0.1)
    with warnings.catch_warnings():
        warnings.filterwarnings("ignore", "Tight layout not applied")   # 20 rows in a figure
        plot = resp.plot()
    assert plot.axes.shape[0] == len(resp.output_labels)
    plt.close("all")
    frame = resp.to_pandas()
    assert list(frame["qh"]) == list(resp.outputs[0]) and len(frame) == resp.time.size


# --- the digital path ------------------------------------------------------------------

def _digital_pd(digital):
    return user_block(output=pd_output,
                      inputs=REFERENCE_SIGNALS + ("qh_meas", "qa_meas", "wh_est", "wa_est"),
                      outputs=("uh_cmd", "ua_cmd"), params=PD, role="controller", name="pd",
                      dt=digital.Ts)


def test_a_digital_controller_of_yours_runs_in_the_sampled_loop():
    digital = tc.DigitalParams(rate=5000, encoder_bits=18, speed_estimator="filtered")
    loop = tc.sampled_loop(_digital_pd(digital), "servo", digital=digital)
    assert "thetahat[0]" not in loop.digital.output_labels      # no adaptation
    assert "z1h_meas" not in loop.digital.output_labels         # the PD gives no errors
    slow = tc.simulate_sampled(loop, T=0.2, dt=2.5e-4, engine="compiled")
    # the sampled PD follows its continuous twin (5 kHz against poles at -60 rad/s)
    twin = tc.simulate(tc.closed_loop(_pd(), "servo"), 0.2, dt=2.5e-4)
    me_sampled, me_twin = tc.tracking_metrics(slow).h.Me, tc.tracking_metrics(twin).h.Me
    assert me_sampled == pytest.approx(me_twin, rel=0.1)
    if jit.available():
        fast = tc.simulate_sampled(loop, T=0.2, dt=2.5e-4, engine="numba")
        assert fast.solver["engine"] == "numba"
        assert np.array_equal(fast.states, slow.states)
    with pytest.raises(ValueError, match=r"^controller block 'pd' is at dt = 0\.0002: the "
                                         r"digital diagram runs at Ts = 0\.0001 s"):
        tc.sampled_loop(_digital_pd(digital))


def test_the_sampled_analysis_takes_your_controller_by_name():
    user = "user_controllers:make_pd"
    rate = 10_000.0
    point = tc.linear.sampled_point(user, tc.DigitalParams(rate=rate), qh=0.1, qa=0.6)
    sampled = tc.linear.sampled_margins(point, "uh")
    continuous = tc.linear.loop_margins(tc.linear.loop_transfer(
        tc.linear.frozen_point(make_pd(), qh=0.1, qa=0.6), "uh"))
    # the hold and the sampling cost about w_c Ts / 2 of phase at a crossover far below
    # Nyquist (the PD's is at 20 Hz)
    lag = np.degrees(continuous.gain_crossover / rate / 2)
    assert sampled.phase_margin == pytest.approx(continuous.phase_margin - lag, abs=0.1 * lag)
    critical = tc.linear.critical_sample_rate(user, qh=0.1, qa=0.6, low=10.0, high=1e4,
                                              rtol=1e-2)
    assert 10.0 < critical < rate


def plant_of_yours(t, x, u, p, xp):
    """The package's plant kernel, on a mass 20 % above the paper's."""
    return plant_rates(t, x, u, p.c, xp)


def test_a_plant_of_yours_starts_on_the_command_and_compiles():
    heavy = tc.PlantParams().replace(mh=1.2 * tc.PlantParams().mh)
    plant = user_block(update=plant_of_yours, inputs=tc.blocks.PLANT_INPUTS,
                       outputs=PLANT_STATES, states=PLANT_STATES,
                       params={"c": plant_constants(heavy)}, role="plant",
                       feedthrough=False)
    mine = tc.closed_loop("ARSTC", plant=plant)
    theirs = tc.closed_loop("ARSTC", plant_params=heavy, controller_model=tc.PlantParams())
    np.testing.assert_allclose(tc.initial_state(mine), tc.initial_state(theirs), rtol=1e-15)
    assert tc.blocks.block_info(plant).state_kinds == ("angle", "angle", "speed", "speed")
    a, b = tc.simulate(mine, 0.5), tc.simulate(theirs, 0.5)
    np.testing.assert_allclose(a.outputs, b.outputs, rtol=0, atol=1e-9)


# --- found in review ------------------------------------------------------------------

def constant_reference(t, x, u, p, xp):
    return (0.1, 0.6, 0.0, 0.0, 0.0, 0.0)


def reduction_output(t, x, u, p, xp):
    # np.max over the inputs: on arrays it reduces over time too, so it is not vectorized
    return (np.max([u[0], u[1]]), 0.0)


def test_parameter_names_that_would_not_make_a_class_name_are_refused():
    with pytest.raises(ValueError, match=r"parameter name 'lambda_' is not allowed"):
        params_type(("lambda_", "kd"))
    block = user_block(output=pd_output, inputs=REFERENCE_SIGNALS + PLANT_STATES,
                       outputs=("uh", "ua"), params=PD)
    empty = user_block(output=constant_reference, outputs=REFERENCE_SIGNALS, params={},
                       role="reference", name="ref", feedthrough=False)
    assert empty.tceas.params == () and block.tceas.params.kp_h == PD["kp_h"]
    with pytest.raises(ValueError, match=r"outputs \['s1'\] without an output function are "
                                         r"the states \['s1', 's2'\], one each"):
        user_block(update=pi_rates, inputs=REFERENCE_SIGNALS + PLANT_STATES, outputs=("s1",),
                   states=("s1", "s2"))


def test_a_reduction_is_evaluated_point_by_point():
    block = user_block(output=reduction_output, inputs=("wh", "wa"), outputs=("Tfh", "Tfa"),
                       role="friction", name="reducing")
    assert block.tceas.kernel.output_many is None


@pytest.mark.parametrize("engine", ["auto", "compiled"])
def test_a_constant_reference_of_yours_and_a_static_state_space_controller(engine):
    ref = user_block(output=constant_reference, outputs=REFERENCE_SIGNALS, params={},
                     role="reference", name="ref", feedthrough=False)
    resp = tc.simulate(tc.closed_loop("ARSC", ref), 0.1, engine=engine)
    assert np.all(resp.outputs["xdh"] == 0.1)
    # a linear PD as a static ct.ss block: a gain D from (xdh, qh, vdh, wh, ...) to (uh, ua)
    K = np.zeros((2, 10))
    K[0, 0], K[0, 6], K[0, 2], K[0, 8] = PD["kp_h"], -PD["kp_h"], PD["kd_h"], -PD["kd_h"]
    K[1, 1], K[1, 7], K[1, 3], K[1, 9] = PD["kp_a"], -PD["kp_a"], PD["kd_a"], -PD["kd_a"]
    gain = ct.ss([], [], [], K, inputs=list(REFERENCE_SIGNALS + PLANT_STATES),
                 outputs=["uh", "ua"], name="linear_pd")
    resp = tc.simulate(tc.closed_loop(gain, "positioning"), 0.2, engine=engine)
    assert resp.outputs["uh"].size == 201
    if engine == "auto" and jit.available():
        assert resp.solver["engine"] == "numba"          # the gain kernel compiles
