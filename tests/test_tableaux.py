"""Runge-Kutta tableaux: consistent, of their order, the same on lists and arrays."""

import math

import numpy as np
import pytest

from tceas_ctrl.evaluators import python_step
from tceas_ctrl.tableaux import MIDPOINT, RK4, TABLEAUX


@pytest.mark.parametrize("tableau", list(TABLEAUX.values()), ids=list(TABLEAUX))
def test_weights_sum_to_one_and_rows_to_their_node(tableau):
    assert math.isclose(sum(tableau.b), 1.0)
    for row, c in zip(tableau.a, tableau.c):
        assert math.isclose(sum(row), c)
    assert tableau.points == 2


@pytest.mark.parametrize("tableau", [RK4, MIDPOINT], ids=["rk4", "rk2"])
def test_order_on_an_analytic_solution(tableau):
    """y' = -2 y + sin t: halving the step divides the global error by 2**order."""
    def f(t, x, u, s):
        return [-2.0 * x[0] + math.sin(t)]

    def exact(t):
        return (1.0 + 0.2) * math.exp(-2.0 * t) + (2.0 * math.sin(t) - math.cos(t)) / 5.0

    errors = []
    for n in (20, 40):
        h, x, step = 1.0 / n, [1.0], None
        step = python_step(tableau, f, h)
        for k in range(n):
            x = step(k * h, x, (), None, None, None)
        errors.append(abs(x[0] - exact(1.0)))
    assert errors[0] / errors[1] == pytest.approx(2 ** tableau.order, rel=0.15)


def test_list_and_array_forms_are_the_same_arithmetic():
    def f(t, x, u, s):
        return [math.tanh(v) - 0.3 * t for v in x]

    def f_array(t, x, u, s):
        return np.array(f(t, list(x), u, s))

    namespace = {"f": f_array, **RK4.scaled(1e-3)}
    exec("def step(t, x):\n" + "\n".join(RK4.stage_source("array", "f({t}, {x}, u, None)"))
         .replace("u, None", "(), None") + "\n    return x", namespace)
    x0 = [0.1, -0.7, 2.0]
    assert python_step(RK4, f, 1e-3)(0.5, x0, (), 0, 0, 0) == namespace["step"](
        0.5, np.array(x0)).tolist()
