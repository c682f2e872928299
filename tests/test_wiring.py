"""Wiring: closed loops have the documented signals and equal the loop wired by hand."""

import warnings

import control as ct
import numpy as np
import pytest

import tceas_ctrl as tc
from tceas_ctrl.blocks import (adaptation_block, controller_block, disturbance_block,
                               lugre_friction_block, plant_block, reference_block,
                               tanh_friction_block)
from hand_wired import fused_closed_loop

PLANT = ["plant_qh", "plant_qa", "plant_wh", "plant_wa"]


@pytest.mark.parametrize("controller, adaptive", [("ARSTC", True), ("ARSC", False),
                                                  ("ARC", True)])
def test_states_and_outputs(controller, adaptive):
    with warnings.catch_warnings():
        warnings.simplefilter("error")          # no unused or duplicated signals
        loop = tc.closed_loop(controller, "servo")
    theta = [f"adaptation_thetahat[{i}]" for i in range(6)]
    assert loop.state_labels == PLANT + (theta if adaptive else [])
    assert loop.ninputs == 0
    for name in ("qh", "qa", "xdh", "xda", "z1h", "z1a", "z2h", "uh", "ua", "Tfh", "dh"):
        assert name in loop.output_labels
    assert ("thetahat[0]" in loop.output_labels) == adaptive
    assert loop.name == f"{controller}_loop"


@pytest.mark.parametrize("controller", ["ARSTC", "ARSC", "ARC"])
@pytest.mark.parametrize("reference", ["positioning", "servo"])
def test_both_engines_equal_the_hand_wired_dynamics(controller, reference, rng):
    dh = lambda t: 3e3 * np.sin(7 * t)          # noqa: E731
    loop = tc.closed_loop(controller, reference, disturbance_block(dh=dh))
    compiled = tc.compile_loop(loop)
    rhs = fused_closed_loop(controller, reference, dh=dh)
    for _ in range(10):
        t = rng.uniform(0, 10)
        x = tc.initial_state(loop, t0=t) + rng.normal(scale=1e-2, size=loop.nstates)
        np.testing.assert_allclose(loop.dynamics(t, x, []), rhs(t, x), rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(compiled.rhs(t, x), rhs(t, x), rtol=1e-12, atol=1e-12)


def test_non_default_parameters_reach_every_block(rng):
    """Plant, gains and adaptation given to closed_loop are the ones the blocks use."""
    plant = tc.PlantParams(mh=2300.0, La=1.0)
    gains = tc.ControllerGains(k1=(4000.0, 7000.0), k2=(900.0, 1500.0))
    adaptation = tc.AdaptationParams(gamma=[1e3] * 6)
    friction = tc.FrictionParams().with_theta([40, 20, 10, 80, 25, 15])
    kwargs = dict(plant_params=plant, friction_params=friction, gains=gains,
                  adaptation_params=adaptation)
    loop = tc.closed_loop("ARSTC", "servo", **kwargs)
    rhs = fused_closed_loop("ARSTC", "servo", **kwargs)
    for _ in range(5):
        t = rng.uniform(0, 10)
        x = tc.initial_state(loop, t0=t) + rng.normal(scale=1e-2, size=loop.nstates)
        np.testing.assert_allclose(loop.dynamics(t, x, []), rhs(t, x), rtol=1e-12,
                                   atol=1e-12)
    controller, adaptation_block_ = loop.syslist[-1], loop.syslist[1]
    assert controller.tceas.law.model is plant and adaptation_block_.tceas.law.model is plant
    assert controller.tceas.law.gains is gains
    # and they differ from the defaults' dynamics
    x = tc.initial_state(loop, t0=4.0) + 1e-3
    assert not np.allclose(loop.dynamics(4.0, x, []), tc.closed_loop("ARSTC", "servo").dynamics(
        4.0, x, []))


def test_wired_by_hand_equals_closed_loop(rng):
    blocks = [plant_block(), adaptation_block(), tanh_friction_block(), disturbance_block(),
              reference_block("servo"), controller_block("ARSTC")]
    by_hand = ct.interconnect(blocks, inputs=[], outputs=list(tc.LOOP_OUTPUTS))
    loop = tc.closed_loop("ARSTC", "servo")
    x = tc.initial_state(loop, t0=4.0) + rng.normal(scale=1e-3, size=loop.nstates)
    np.testing.assert_array_equal(by_hand.dynamics(4.0, x, []), loop.dynamics(4.0, x, []))
    np.testing.assert_array_equal(tc.initial_state(by_hand), tc.initial_state(loop))


def test_reference_as_block_or_callable():
    block = reference_block("servo")
    assert tc.closed_loop("ARC", block).syslist[-2] is block
    loop = tc.closed_loop("ARC", lambda t: ((0.1 * t, 0.0), (0.1, 0.0), (0.0, 0.0)))
    assert loop.syslist[-2].tceas.params.evaluate(2.0)[0] == pytest.approx(0.2)


def test_blocks_by_role_gives_blocks_infos_and_state_slices():
    from tceas_ctrl.wiring import blocks_by_role
    loop = tc.closed_loop("ARSTC", friction=lugre_friction_block())
    found = blocks_by_role(loop, ("friction", "plant"))
    assert [(b.name, info.role, s) for b, info, s in found] == [
        ("plant", "plant", slice(0, 4)), ("friction", "friction", slice(10, 12))]
    assert [b.name for b, _, _ in blocks_by_role(plant_block(), "plant")] == ["plant"]
    assert blocks_by_role(tc.closed_loop("ARSC"), "adaptation") == []
    with pytest.raises(ValueError, match="role = 'plnat' is not allowed"):
        blocks_by_role(loop, "plnat")


def test_friction_block_can_be_swapped():
    loop = tc.closed_loop("ARSTC", friction=lugre_friction_block())
    assert loop.state_labels[-2:] == ["friction_zh", "friction_za"]


def test_controller_knows_its_own_model():
    wrong = tc.PlantParams(mh=2300.0)
    loop = tc.closed_loop("ARSTC", controller_model=wrong)
    assert loop.syslist[-1].tceas.law.model is wrong
    assert loop.syslist[0].tceas.params == tc.PlantParams()


@pytest.mark.parametrize("kwargs, error, pattern", [
    ({"controller": "LQR"}, ValueError, r"controller = 'LQR' is not allowed"),
    ({"reference": "triangle"}, ValueError, r"reference = 'triangle' is not allowed"),
    ({"disturbance": 5.0}, TypeError, r"disturbance = 5\.0 is not allowed"),
    ({"disturbance": tanh_friction_block(name="d")}, ValueError,
     r"disturbance block 'd': output 'Tfh' is a signal of another role"),
    ({"disturbance": ct.nlsys(None, lambda t, x, u, p: [0.0, 0.0], inputs=[],
                              outputs=["dh", "da"], name="d")}, ValueError,
     r"disturbance block 'd' lacks the output 'fc'"),
    ({"friction": disturbance_block(name="f")}, ValueError,
     r"friction block 'f': output 'dh' is not a signal a friction provides"),
    ({"reference": plant_block(name="r")}, ValueError,
     r"reference block 'r': input 'uh' is not a signal a reference may read"),
    ({"plant_params": tc.FrictionParams()}, TypeError, r"plant_params = .* PlantParams"),
])
def test_bad_wiring_is_rejected(kwargs, error, pattern):
    with pytest.raises(error, match=pattern):
        tc.closed_loop(**kwargs)


def test_variant_objects_and_names():
    from tceas_ctrl.laws import Variant
    mine = Variant("fixed_ff", friction_feedforward=False, adaptive=False,
                   nonlinear_robust=False)
    loop = tc.closed_loop(mine, name="mine")
    assert loop.name == "mine" and loop.nstates == 4
    with pytest.raises(ValueError, match="adaptive=True needs friction_feedforward=True"):
        Variant("odd", friction_feedforward=False, adaptive=True, nonlinear_robust=True)
    with pytest.raises(TypeError, match="name = 3 is not allowed"):
        tc.closed_loop(name=3)
    with pytest.raises(ValueError, match=r"block name\(s\) \['plant'\] appear twice"):
        tc.closed_loop(disturbance=disturbance_block(name="plant"))


def test_block_needing_a_missing_signal_is_rejected():
    needy = ct.nlsys(None, lambda t, x, u, p: [u[0], 0, 0, 0], inputs=["hull_pitch"],
                     outputs=["dh", "da", "fc", "fs"], name="needy")
    with pytest.raises(ValueError, match=r"block 'needy' needs the input\(s\) \['hull_pitch'\]"):
        tc.closed_loop("ARSTC", disturbance=needy)


def test_state_dependent_disturbance_is_connected_by_name():
    unbalance = ct.nlsys(None, lambda t, x, u, p: [100.0 * np.cos(u[0]), 0.0, 0.0, 0.0],
                         inputs=["qh"], outputs=["dh", "da", "fc", "fs"], name="unbalance")
    loop = tc.closed_loop("ARSTC", disturbance=unbalance)
    x = tc.initial_state(loop)
    out = loop.output(0.0, x, [])
    assert out[loop.output_labels.index("dh")] == pytest.approx(100.0)


def test_road_loads_must_be_built_for_the_loops_plant():
    heavy = tc.PlantParams(mh=2300.0)
    road = tc.blocks.road_disturbance(seed=1)               # built for the default plant
    with pytest.raises(ValueError, match=r"'mount_loads' was built for other plant parameters"):
        tc.closed_loop("ARSTC", disturbance=road, plant_params=heavy)
    loop = tc.closed_loop("ARSTC", disturbance=tc.blocks.road_disturbance(
        seed=1, plant_params=heavy), plant_params=heavy)
    assert loop.syslist[0].tceas.params == heavy


def test_a_signal_driven_by_two_blocks_is_refused():
    from tceas_ctrl.blocks import disturbance_block, road_disturbance
    with pytest.raises(ValueError, match=r"signal 'dh' is an output of the blocks "
                                         r"\['mount_loads', 'disturbance'\]"):
        tc.closed_loop("ARC", disturbance=[*road_disturbance(), disturbance_block(dh=1.0)])


def test_disturbances_are_summed_when_asked():
    from tceas_ctrl.blocks import disturbance_block, road_disturbance
    road = road_disturbance(seed=1)
    alone = tc.closed_loop("ARC", "positioning", road)
    both = tc.closed_loop("ARC", "positioning", [*road, disturbance_block(dh=2.0, fs=0.5)],
                          sum_disturbances=True)
    x = tc.initial_state(alone, 0.3)
    outputs = {lab: i for i, lab in enumerate(both.output_labels)}
    y_alone, y_both = alone.output(0.3, x, []), both.output(0.3, x, [])
    assert y_both[outputs["dh"]] == pytest.approx(y_alone[outputs["dh"]] + 2.0, abs=1e-12)
    assert y_both[outputs["fs"]] == pytest.approx(0.5, abs=1e-12)
    # the compiled engine adds them as python-control does
    compiled = tc.compile_loop(both)
    np.testing.assert_allclose(compiled.rhs(0.3, x), both.dynamics(0.3, x, []), rtol=1e-12,
                               atol=1e-9)
    # a non-disturbance signal with two sources stays refused
    with pytest.raises(ValueError, match=r"disturbance block 'ref2': output 'xdh' is a signal "
                                         "of another role"):
        tc.closed_loop("ARC", "positioning",
                       [disturbance_block(), tc.blocks.reference_block(name="ref2")],
                       sum_disturbances=True)
    with pytest.raises(TypeError, match=r"sum_disturbances = 'yes' is not allowed"):
        tc.closed_loop("ARC", sum_disturbances="yes")


@pytest.mark.parametrize("kwargs, match", [
    ({"controller": "ARC", "gains": tc.ControllerGains(robust="smooth", eps=1.0, delta_d=1.0)},
     "gains.robust = 'smooth' is given but ARC has no nonlinear robust term"),
    ({"controller": "ARSC", "adaptation_params": tc.AdaptationParams()},
     "adaptation_params is given but ARSC has no adaptive law"),
])
def test_options_a_controller_would_ignore_are_refused(kwargs, match):
    with pytest.raises(ValueError, match=match):
        tc.closed_loop(**kwargs)


def test_a_non_finite_disturbance_is_reported_with_signal_and_time():
    from tceas_ctrl.blocks import disturbance_block
    blk = disturbance_block(dh=lambda t: 0.0 if t < 0.05 else float("nan"))
    with pytest.raises(tc.SimulationError, match=r"disturbance dh\(t = 0\.05\d*\) = nan"):
        tc.simulate(tc.closed_loop("ARC", disturbance=blk), T=0.1)
