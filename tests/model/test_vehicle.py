"""Vehicle model: static gains, modes, stability."""

import numpy as np
import pytest

from tceas_ctrl.model.vehicle import (HULL_SIGNALS, VehicleParams, vehicle_matrices,
                                      wheel_positions)


def _static(road):
    A, B, C, D = vehicle_matrices()
    x = np.linalg.solve(A, -B @ road)
    return dict(zip(HULL_SIGNALS, C @ x + D @ road))


def test_lifting_every_wheel_lifts_the_hull():
    y = _static(np.full(8, 0.1))
    assert y["hull_z"] == pytest.approx(0.1)
    assert y["hull_pitch"] == pytest.approx(0.0, abs=1e-12)
    assert y["hull_roll"] == pytest.approx(0.0, abs=1e-12)
    assert y["hull_z_acc"] == pytest.approx(0.0, abs=1e-9)


def test_a_tilted_road_tilts_the_hull():
    pos = wheel_positions(VehicleParams())
    theta, phi = 0.02, -0.01        # nose down, right side up
    y = _static(-pos[:, 0] * theta + pos[:, 1] * phi)
    assert y["hull_pitch"] == pytest.approx(theta)
    assert y["hull_roll"] == pytest.approx(phi)
    assert y["hull_z"] == pytest.approx(0.0, abs=1e-12)


def test_modes_are_stable_and_where_documented():
    A = vehicle_matrices()[0]
    assert np.all(np.linalg.eigvals(A).real < 0)
    from tceas_ctrl.model.vehicle import _modal_frequencies
    f = _modal_frequencies()
    assert f[0] == pytest.approx(0.87, abs=0.02)       # pitch
    assert f[1] == pytest.approx(1.17, abs=0.02)       # heave
    assert f[2] == pytest.approx(1.38, abs=0.02)       # roll
    assert np.all((f[3:] > 8.5) & (f[3:] < 9.2))         # wheel hop


def test_acceleration_outputs_are_second_derivatives(rng):
    A, B, C, D = vehicle_matrices()
    x, u = rng.normal(size=22) * 0.01, rng.normal(size=8) * 0.01
    xdot = A @ x + B @ u
    # d/dt of (z, theta, phi) rates are rows 11..13 of xdot
    np.testing.assert_allclose(C[3:] @ x, xdot[11:14], rtol=1e-12)


@pytest.mark.parametrize("kwargs, pattern", [
    ({"speed": 0.0}, r"VehicleParams\.speed = 0\.0"),
    ({"axle_positions": (1.0, 2.0, -1.0, -2.0)}, r"strictly decreasing"),
    ({"mount": (0.0, 0.0)}, r"VehicleParams\.mount has shape"),
    ({"suspension_damping": -1.0}, r"suspension_damping = -1\.0"),
])
def test_bad_parameters(kwargs, pattern):
    with pytest.raises(ValueError, match=pattern):
        VehicleParams(**kwargs)
