"""Blocks: named signals, own parameters, same math as the pure functions."""

import math
import warnings

import control as ct
import numpy as np
import pytest

import tceas_ctrl as tc
from tceas_ctrl.blocks import (CONTROL_INPUTS, ERRORS, PLANT_INPUTS, PLANT_STATES,
                               REFERENCE_SIGNALS, IgnoredParamsWarning, THETA_HAT, adaptation_block,
                               controller_block, coulomb_viscous_friction_block,
                               disturbance_block, lugre_friction_block, plant_block,
                               reference_block, tanh_friction_block)
from tceas_ctrl.laws import AdaptiveLaw, ControlLaw
from tceas_ctrl.model import forward_dynamics, friction_torque
from tceas_ctrl.params import AdaptationParams, FrictionParams, PlantParams
from tceas_ctrl.wiring import closed_loop, initial_state

ALL_BLOCKS = [plant_block, tanh_friction_block, coulomb_viscous_friction_block,
              lugre_friction_block, reference_block, controller_block, adaptation_block,
              disturbance_block]


@pytest.mark.parametrize("factory", ALL_BLOCKS)
def test_blocks_are_nonlinear_systems_with_no_shared_params(factory):
    block = factory()
    assert isinstance(block, ct.NonlinearIOSystem)
    assert block.params == {}
    assert block.tceas.role


def test_signal_names():
    assert plant_block().input_labels == list(PLANT_INPUTS)
    assert plant_block().state_labels == plant_block().output_labels == list(PLANT_STATES)
    assert reference_block().output_labels == list(REFERENCE_SIGNALS)
    assert controller_block("ARSTC").input_labels == list(REFERENCE_SIGNALS + PLANT_STATES
                                                          + THETA_HAT)
    assert controller_block("ARSC").input_labels == list(REFERENCE_SIGNALS + PLANT_STATES)
    assert controller_block().output_labels == list(CONTROL_INPUTS + ERRORS)
    assert adaptation_block().state_labels == list(THETA_HAT)
    assert lugre_friction_block().state_labels == ["zh", "za"]


def test_two_blocks_with_different_parameters_keep_their_own():
    """python-control merges params across an interconnect; our blocks bind theirs."""
    weak = tanh_friction_block(FrictionParams().with_theta([1, 1, 1, 1, 1, 1]), name="weak")
    strong = tanh_friction_block(name="strong")
    both = ct.interconnect([weak, strong], inputs=["wh", "wa"],
                           outlist=["weak.Tfh", "strong.Tfh"], outputs=["weak_Tfh", "strong_Tfh"],
                           check_unused=False)
    w = [0.3, -0.2]
    out = both.output(0.0, [], w)
    assert out[0] == pytest.approx(friction_torque(w, weak.tceas.params)[0])
    assert out[1] == pytest.approx(friction_torque(w)[0])
    # python-control's params argument cannot change a block: it says so, once
    with pytest.warns(IgnoredParamsWarning, match=r"params \['fs1'\] reached block "
                      r"'(weak|strong)' and are ignored"):
        again = both.output(0.0, [], w, params={"fs1": 0.0})
    np.testing.assert_array_equal(out, again)
    # names that are none of the blocks' parameters belong to other (user) blocks
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        np.testing.assert_array_equal(out, both.output(0.0, [], w, params={"k": 5.0}))


def test_params_of_input_output_response_are_ignored_with_a_warning():
    loop = closed_loop("ARC", "positioning")
    t = np.linspace(0.0, 0.01, 3)
    plain = ct.input_output_response(loop, t, 0.0, initial_state(loop))
    with pytest.warns(IgnoredParamsWarning, match="build a new loop instead of passing params="):
        passed = ct.input_output_response(loop, t, 0.0, initial_state(loop), params={"mh": 2.0})
    np.testing.assert_array_equal(plain.outputs, passed.outputs)


def test_a_user_block_with_params_runs_on_both_engines():
    """python-control hands its params to every block: a warning at most, never a failure."""
    user = ct.nlsys(None, lambda t, x, u, params: [params["k1"], 0.0, 0.0, 0.0], inputs=[],
                    outputs=["dh", "da", "fc", "fs"], params={"k1": 1.0}, name="user")
    loop = closed_loop("ARC", "positioning", disturbance=user)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", IgnoredParamsWarning)
        compiled = tc.simulate(loop, T=0.01, method="BDF")          # the interconnect's
        interconnect = tc.simulate(loop, T=0.01, engine="interconnect")
    np.testing.assert_allclose(compiled.outputs, interconnect.outputs, rtol=1e-7, atol=1e-9)


def test_plant_block_is_forward_dynamics(rng):
    params = PlantParams(mh=1800.0)
    block = plant_block(params)
    for _ in range(5):
        x = np.r_[rng.uniform(-0.5, 2.0), rng.normal(size=3)]
        u = rng.normal(size=8) * 20
        expected = forward_dynamics(x[:2], x[2:], u[:2], u[2:4], u[4:6], u[6:8], params)
        np.testing.assert_allclose(block.dynamics(0.0, x, u), np.r_[x[2:], expected])
        np.testing.assert_array_equal(block.output(0.0, x, u), x)


def test_controller_block_is_the_law(rng):
    for variant in ("ARSTC", "ARSC", "ARC"):
        block = controller_block(variant)
        law = ControlLaw(variant)
        for _ in range(3):
            u = rng.normal(size=len(block.input_labels))
            u[6] = rng.uniform(-0.5, 2.0)              # qh within the cylinder's range
            theta = u[10:] if len(u) > 10 else None
            expected = law(u[6:8], u[8:10], u[0:2], u[2:4], u[4:6], theta)
            got = block.output(0.0, [], u)
            np.testing.assert_allclose(got, np.r_[expected.u, expected.z1, expected.z2])
            np.testing.assert_array_equal(got, block.output(0.0, [], u))   # deterministic


def test_adaptation_block_integrates_the_projected_law_and_clips():
    params = AdaptationParams(theta_hat0=[10, 10, 10, 10, 10, 10])
    block = adaptation_block(params)
    law = AdaptiveLaw(params)
    x = np.array([10.0, -1e-9, 201.0, 20.0, 0.0, 30.0])
    u = np.array([0.1, 0.05, 0.01, -1e-3, 2e-3])
    np.testing.assert_allclose(block.dynamics(0.0, x, u), law.derivative(*u, list(x)))
    np.testing.assert_array_equal(block.output(0.0, x, u), [10.0, 0.0, 200.0, 20.0, 0.0, 30.0])
    assert block.tceas.initial_state(0.0, {}) == [10.0] * 6


def test_reference_block_outputs_the_signal():
    block = reference_block("servo")
    t = 4.2
    np.testing.assert_array_equal(block.output(t, [], []), block.tceas.params.evaluate(t))


def test_disturbance_block_constants_and_callables():
    block = disturbance_block(dh=5.0, da=lambda t: 2.0 * t, fs=-1.0)
    np.testing.assert_array_equal(block.output(1.5, [], []), [5.0, 3.0, 0.0, -1.0])


@pytest.mark.parametrize("kwargs, pattern", [
    ({"dh": float("nan")}, r"dh = nan is not allowed"),
    ({"da": lambda t: float("inf")}, r"da\(0\.0\) = inf is not allowed"),
    ({"fc": lambda t: [1.0, 2.0]}, r"fc\(0\.0\) = \[1\.0, 2\.0\] is not allowed"),
    ({"fs": lambda t: 1 / 0}, r"fs\(0\.0\) raised ZeroDivisionError"),
])
def test_disturbance_block_rejects_bad_signals(kwargs, pattern):
    with pytest.raises(ValueError, match=pattern):
        disturbance_block(**kwargs)


def test_friction_alternatives_give_torques():
    w = [0.5, -0.5]
    cv = coulomb_viscous_friction_block().output(0.0, [], w)
    assert cv[0] == pytest.approx(23.0 + 6.0) and cv[1] == pytest.approx(-(20.0 + 10.0))
    lugre = lugre_friction_block()
    # at z = 0 the bristles only add damping sigma1 * v
    np.testing.assert_allclose(lugre.output(0.0, [0.0, 0.0], w), [
        (300.0 + 12.0) * 0.5, -(300.0 + 20.0) * 0.5])


def test_blocks_validate_their_parameters():
    with pytest.raises(TypeError, match="params = .* must be a PlantParams"):
        plant_block(FrictionParams())
    with pytest.raises(TypeError, match="must be a FrictionParams"):
        tanh_friction_block(PlantParams())
    with pytest.raises(ValueError, match="controller = 'arstc2'"):
        controller_block("arstc2")
    assert math.isfinite(controller_block("arstc").output(0.0, [], np.zeros(16))[0])
