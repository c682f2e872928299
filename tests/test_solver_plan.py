"""The solver plan: every option checked and resolved once, the fallback as a second attempt."""

import numpy as np
import pytest
import scipy.integrate

import tceas_ctrl as tc
from tceas_ctrl.solver_plan import DEFAULT_SOLVER, solver_plan


@pytest.fixture(scope="module")
def loop():
    return tc.closed_loop("ARSTC", "servo")


def test_the_default_is_cvode_then_odeint_then_bdf(loop):
    plan = solver_plan(loop, "numba")
    cvode, first, fallback = plan.attempts
    assert cvode.method == "cvode" and cvode.jacobian == "exact" and cvode.solver is None
    factor = tc.solver_plan.CVODE_TOLERANCE_FACTOR
    assert np.allclose(cvode.atol, factor * tc.absolute_tolerances(loop, DEFAULT_SOLVER["atol"]))
    assert first.method == "odeint" and first.solver is None and first.jacobian == "solver"
    assert fallback.method == "BDF" and fallback.jacobian == "constant"
    assert np.array_equal(first.atol, tc.absolute_tolerances(loop, DEFAULT_SOLVER["atol"]))
    assert plan.settings["fallback"] == ("odeint", "BDF")


def test_without_cvode_the_default_is_odeint_then_bdf_and_says_why(loop):
    plan = solver_plan(loop, "compiled", cvode="no SUNDIALS")
    assert [a.method for a in plan.attempts] == ["odeint", "BDF"]
    assert plan.settings["cvode_unavailable"] == "no SUNDIALS"


def test_a_method_asked_for_has_no_fallback_and_interconnect_takes_bdf(loop):
    assert [a.method for a in solver_plan(loop, "auto", method="Radau").attempts] == ["Radau"]
    assert [a.method for a in solver_plan(loop, "interconnect").attempts] == ["BDF"]
    explicit = solver_plan(loop, "auto", method=scipy.integrate.RK45).attempts[0]
    assert not explicit.implicit and explicit.solver is scipy.integrate.RK45


def test_the_record_keeps_the_keys_of_resp_solver(loop):
    plan = solver_plan(loop, "auto", max_step=0.01, cvode="no SUNDIALS")
    record = plan.record(plan.attempts[1], "numba", 10, 1.0, fallback_from="odeint at ...")
    assert set(record) == {"method", "fallback", "rtol", "atol", "jacobian", "max_step",
                           "engine", "nfev", "t_reached", "fallback_from", "cvode_unavailable"}
    assert record["method"] == "BDF" and record["fallback"] is None


@pytest.mark.parametrize("options, match", [
    ({"method": "Euler"}, r"method = 'Euler' is not allowed: must be one of"),
    ({"rtol": 0.5}, r"rtol"),
    ({"atol": {"angle": 1e-9}}, r"atol has no entry 'speed'"),
    ({"max_step": -1.0}, r"max_step"),
    ({"jacobian": "exact", "method": "BDF"}, r"jacobian = 'exact' is not allowed"),
    ({"jacobian": np.eye(3), "method": "BDF"}, r"jacobian has shape \(3, 3\): must be a finite \(10, 10\) array"),
])
def test_bad_options_are_refused_by_name(loop, options, match):
    with pytest.raises(ValueError, match=match):
        solver_plan(loop, "auto", **options)


def test_a_tolerance_that_is_no_number_is_a_type_error(loop):
    with pytest.raises(TypeError, match="rtol = 'tight' is not allowed: must be a real number"):
        solver_plan(loop, "auto", rtol="tight")


def test_odeint_is_refused_on_the_interconnect_engine(loop):
    with pytest.raises(ValueError, match="method = 'odeint' is not allowed with "
                                         "engine='interconnect'"):
        solver_plan(loop, "interconnect", method="odeint")


@pytest.mark.parametrize("jacobian", ["constant", np.eye(10)])
def test_a_newton_matrix_cvode_does_not_take_skips_it_in_the_default_plan(loop, jacobian):
    plan = solver_plan(loop, "numba", jacobian=jacobian)
    assert [a.method for a in plan.attempts] == ["odeint", "BDF"]
    assert "CVODE takes 'exact' or 'solver'" in plan.settings["cvode_unavailable"]


def test_cvode_defaults_are_tighter_but_a_given_tolerance_is_used_as_is(loop):
    given = solver_plan(loop, "numba", rtol=1e-9).attempts[0]
    assert given.method == "cvode" and given.rtol == 1e-9
    assert np.allclose(given.atol, tc.solver_plan.CVODE_TOLERANCE_FACTOR
                       * tc.absolute_tolerances(loop, DEFAULT_SOLVER["atol"]))
