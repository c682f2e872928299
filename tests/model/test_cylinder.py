"""Cylinder geometry: the kinematic ratio is the derivative of the motor angle."""

import numpy as np
import pytest

from tceas_ctrl.model import (hinge_distance, kinematic_ratio, kinematic_ratio_derivative,
                              motor_angle, rod_extension)
from tceas_ctrl.params import PlantParams


def _central(f, x, h=1e-6):
    return (f(x + h) - f(x - h)) / (2 * h)


@pytest.mark.parametrize("params", [PlantParams(), PlantParams(Ra=0.7, Rd=0.35, Nc=5.0)])
def test_ratio_is_derivative_of_motor_angle(params):
    q = np.linspace(-0.3, 1.0, 27)
    fd = _central(lambda x: motor_angle(x, params), q)
    np.testing.assert_allclose(kinematic_ratio(q, params), fd, rtol=1e-7)


def test_ratio_derivative_is_derivative_of_ratio():
    q = np.linspace(-0.3, 1.0, 27)
    fd = _central(kinematic_ratio, q, h=1e-5)
    np.testing.assert_allclose(kinematic_ratio_derivative(q), fd, rtol=1e-6, atol=1e-6)


def test_law_of_cosines_and_extension():
    p = PlantParams()
    # at b = pi the hinges are opposite: s = Ra + Rd
    assert hinge_distance(np.pi - p.alpha0, p) == pytest.approx(p.Ra + p.Rd)
    assert rod_extension(0.0) == pytest.approx(hinge_distance(0.0) - p.R0)


def test_bad_inputs():
    with pytest.raises(ValueError, match="qh"):
        hinge_distance(float("nan"))
    with pytest.raises(TypeError, match="PlantParams"):
        kinematic_ratio(0.0, params={"Ra": 1.0})
