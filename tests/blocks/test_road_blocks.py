"""Road blocks: the vehicle starts on its steady state; the road drives the loop."""

import control as ct
import numpy as np
import pytest

import tceas_ctrl as tc
from tceas_ctrl.blocks import road_block, road_disturbance, vehicle_block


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


def test_road_disturbance_in_the_loop():
    loop = tc.closed_loop("ARSTC", "positioning", road_disturbance(seed=1))
    assert "vehicle_z" in loop.state_labels and "hull_pitch_acc" in loop.output_labels
    resp = tc.simulate(loop, T=1.0)
    dh = resp.outputs[resp.output_labels.index("dh")]
    assert 1e3 < np.std(dh) < 1e5                # kN m: the scale of the hull's inertial loads
    m = tc.tracking_metrics(resp)
    assert 0 < m.h.Me < 1e-2                     # mrad: tiny, as spec section 12 says


def test_road_disturbance_passes_actuator_errors():
    blocks = road_disturbance(fc=lambda t: 5.0, fs=2.0)
    out = blocks[2].output(0.0, [], np.zeros(7))
    np.testing.assert_allclose(out, [0.0, 0.0, 5.0, 2.0])


def test_road_block_rejects_a_wrong_profile():
    with pytest.raises(TypeError, match="must be a RoadProfile"):
        road_block(profile="E")
