"""Road blocks: the vehicle starts on its steady state; the road drives the loop."""

import control as ct
import numpy as np
import pytest

import tceas_ctrl as tc
from tceas_ctrl.blocks import (road_block, road_disturbance, road_vehicle_block,
                               vehicle_block)
from tceas_ctrl.signals.road import RoadProfile


def test_vehicle_starts_on_its_periodic_steady_state():
    road, vehicle = road_block(), vehicle_block()
    system = ct.interconnect([road, vehicle], inputs=[], outputs=list(vehicle.output_labels))
    x0 = tc.initial_state(system)
    x_late = tc.initial_state(system, t0=3.0)
    resp = tc.simulate(system, T=3.0, X0=x0, method="RK45", rtol=1e-10,
                       atol={"vehicle": 1e-12, "other": 1e-12})
    # no start-up transient: the simulated state at 3 s equals the steady state at 3 s
    np.testing.assert_allclose(resp.states[:, -1], x_late, atol=1e-6 * np.abs(x_late).max())
    assert np.abs(x0).max() > 1e-3          # and that state is not trivially zero


def test_closed_form_hull_motion_equals_the_state_space_vehicle():
    """The steady-state harmonic sum equals the 22-state vehicle integrated from its steady state."""
    profile = RoadProfile("E", seed=4)
    road, vehicle = road_block(profile), vehicle_block()
    system = ct.interconnect([road, vehicle], inputs=[], outputs=list(vehicle.output_labels))
    resp = tc.simulate(system, T=2.0, method="RK45", rtol=1e-11,
                       atol={"vehicle": 1e-13, "other": 1e-13})
    closed = road_vehicle_block(profile)
    assert closed.nstates == 0 and closed.output_labels == vehicle.output_labels
    expected = tc.compile_loop(closed).outputs(resp.time, np.zeros((0, resp.time.size)))
    for i, name in enumerate(vehicle.output_labels):
        scale = np.abs(expected[i]).max()
        assert scale > 0
        np.testing.assert_allclose(resp.outputs[i], expected[i], atol=1e-7 * scale,
                                   err_msg=name)
    # the scalar path (inside the right-hand side) gives the same numbers
    np.testing.assert_allclose(closed.output(0.37, [], []), tc.compile_loop(closed).output(
        0.37, []), rtol=1e-12, atol=1e-15)


def test_both_vehicle_models_give_the_same_run():
    runs = {}
    for model in ("closed_form", "state_space"):
        loop = tc.closed_loop("ARSTC", "positioning",
                              road_disturbance(seed=1, vehicle_model=model))
        runs[model] = tc.tracking_metrics(tc.simulate(loop, T=1.0))
    assert runs["closed_form"].relative_change(runs["state_space"]) < 1e-4
    with pytest.raises(ValueError, match="vehicle_model = 'rigid' is not allowed"):
        road_disturbance(vehicle_model="rigid")


def test_road_disturbance_in_the_loop():
    loop = tc.closed_loop("ARSTC", "positioning", road_disturbance(seed=1))
    assert loop.nstates == 10 and "hull_pitch_acc" in loop.output_labels
    loop = tc.closed_loop("ARSTC", "positioning",
                          road_disturbance(seed=1, vehicle_model="state_space"))
    assert "vehicle_z" in loop.state_labels and "hull_pitch_acc" in loop.output_labels
    resp = tc.simulate(loop, T=1.0)
    dh = resp.outputs[resp.output_labels.index("dh")]
    assert 1e3 < np.std(dh) < 1e5                # kN m: the scale of the hull's inertial loads
    m = tc.tracking_metrics(resp)
    assert 0 < m.h.Me < 1e-2                     # mrad: tiny, as spec section 12 says


def test_road_disturbance_passes_actuator_errors():
    blocks = road_disturbance(fc=lambda t: 5.0, fs=2.0)
    out = blocks[-1].output(0.0, [], np.zeros(7))
    np.testing.assert_allclose(out, [0.0, 0.0, 5.0, 2.0])


def test_road_block_rejects_a_wrong_profile():
    with pytest.raises(TypeError, match="must be a RoadProfile"):
        road_block(road_profile="E")
