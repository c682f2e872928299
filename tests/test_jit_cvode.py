"""The compiled CVODE solver: the default where it runs, equal to a tight reference; fallbacks."""

import re

import numpy as np
import pytest

import tceas_ctrl as tc
from tceas_ctrl import integrators, jit, sundials
from tceas_ctrl.blocks import (coulomb_viscous_friction_block, disturbance_block,
                               lugre_friction_block)

if not (jit.available() and sundials.available()):
    pytest.skip("the CVODE solver needs numba and SUNDIALS (the fast extra)",
                allow_module_level=True)

REFERENCE = {"method": "odeint", "rtol": 1e-13,
             "atol": {k: v / 10 for k, v in tc.DEFAULT_SOLVER["atol"].items()}}


def _user_gain_block():
    """A user's static block with no kernel of ours: python-control's functions only."""
    import control as ct
    return ct.nlsys(None, lambda t, x, u, params: [0.0 * u[0] + 1.5, 0.0, 0.0, 0.0],
                    inputs=["qh"], outputs=["dh", "da", "fc", "fs"], name="user")


def _user_linear_block():
    """A user's python-control state-space block: a lagged load on the elevation angle."""
    import control as ct
    return ct.ss([[-10.0]], [[10.0]], [[50.0], [0.0], [0.0], [0.0]], [[0.0]] * 4,
                 inputs=["qh"], outputs=["dh", "da", "fc", "fs"], states=["lag"], name="user")


LOOPS = {
    **{f"{c} {r}": (lambda c=c, r=r: tc.closed_loop(c, r))
       for c in ("ARSTC", "ARSC", "ARC") for r in ("positioning", "servo")},
    "road": lambda: tc.closed_loop("ARSTC", "positioning", tc.blocks.road_disturbance(seed=1)),
    "LuGre": lambda: tc.closed_loop("ARSTC", "servo", friction=lugre_friction_block()),
    "Coulomb-viscous": lambda: tc.closed_loop("ARC", "positioning",
                                              friction=coulomb_viscous_friction_block()),
    "disturbance": lambda: tc.closed_loop("ARSTC", "servo", disturbance_block(dh=40.0)),
    "user state-space block": lambda: tc.closed_loop("ARSTC", "servo", _user_linear_block()),
}


@pytest.mark.parametrize("name", list(LOOPS))
def test_cvode_equals_the_reference_within_the_convergence_rule(name):
    loop = LOOPS[name]()
    start = {} if name != "user state-space block" else {
        "X0": np.append(tc.initial_state(tc.closed_loop("ARSTC", "servo")), 0.0)}
    resp = tc.simulate(loop, T=3.0, **start)
    assert resp.solver["method"] == "cvode" and resp.solver["jacobian"] == "exact"
    assert resp.solver["njev"] > 0 and resp.solver["nsteps"] > 0
    reference = tc.simulate(loop, T=3.0, **REFERENCE, **start)
    ours, theirs = tc.tracking_metrics(resp), tc.tracking_metrics(reference)
    assert ours.relative_change(theirs) < 0.01, name
    tight = tc.simulate(loop, T=3.0, **start, rtol=tc.DEFAULT_SOLVER["rtol"] / 10,
                        atol={k: v / 10 for k, v in tc.DEFAULT_SOLVER["atol"].items()})
    assert tc.tracking_metrics(tight).relative_change(ours) < 0.01, name


@pytest.mark.parametrize("make, why", [
    (lambda: tc.closed_loop("ARSTC", "positioning", _user_gain_block()), "numba"),
    (lambda: tc.closed_loop("ARSTC", disturbance=disturbance_block(dh=lambda t: 5.0)),
     r"blocks \['disturbance'\] are evaluated in Python"),
])
def test_a_loop_cvode_cannot_run_starts_at_odeint_and_says_why(make, why):
    """A user's block without a kernel, a user's function of time."""
    loop = make()
    resp = tc.simulate(loop, T=0.5)
    assert resp.solver["method"] == "odeint"
    assert re.search(why, resp.solver["cvode_unavailable"])
    reference = tc.simulate(loop, T=0.5, **REFERENCE)
    assert tc.tracking_metrics(resp).relative_change(tc.tracking_metrics(reference)) < 0.01


def test_cvode_that_cannot_finish_falls_back_and_says_why(monkeypatch):
    monkeypatch.setattr(integrators, "CVODE_MAX_STEPS", 1)
    resp = tc.simulate(tc.closed_loop("ARC", "servo"), T=0.2)
    assert resp.solver["method"] == "odeint"
    assert "CV_TOO_MUCH_WORK" in resp.solver["fallback_from"]
    assert resp.solver["fallback_from"].startswith("cvode at t = ")
    assert resp.solver["fallback"] == ("BDF",)


def test_a_stalled_cvode_run_is_cut_by_its_budget(monkeypatch):
    monkeypatch.setattr(tc.simulation, "ODEINT_MAX_EVALUATIONS_PER_POINT", 0)
    with pytest.raises(tc.SimulationError, match=r"CVODE failed: stalled: \d+ right-hand"):
        tc.simulate(tc.closed_loop("ARSC", "positioning"), T=0.05, method="cvode")


def test_a_failing_right_hand_side_is_reported_with_its_time():
    plant = tc.PlantParams()
    # an adaptation gain far beyond the paper's: the estimates run away and the run fails
    loop = tc.closed_loop("ARSTC", adaptation_params=tc.AdaptationParams(
        gamma=(1e100,) * 6))
    # a Newton iterate leaves the cylinder's range: the kernel raises inside the C callback,
    # which stops the run and names the time (the default would fall back to odeint)
    with pytest.raises(tc.SimulationError, match=r"CVODE failed: (the right-hand side raised|"
                                                 r"CV_\w+) at t = "):
        tc.simulate(loop, T=0.2, method="cvode")
    assert plant is not None


def test_difference_quotients_on_request():
    loop = tc.closed_loop("ARSTC", "servo")
    resp = tc.simulate(loop, T=1.0, jacobian="solver")
    assert resp.solver["jacobian"] == "difference quotients"
    assert resp.solver["jacobian_note"] == "exact=False"
    exact = tc.simulate(loop, T=1.0)
    assert tc.tracking_metrics(resp).relative_change(tc.tracking_metrics(exact)) < 0.01


def test_the_states_match_the_reference_closely():
    loop = tc.closed_loop("ARSTC", "positioning")
    resp = tc.simulate(loop, T=2.0)
    reference = tc.simulate(loop, T=2.0, **REFERENCE)
    z = resp.states[:2] - reference.states[:2]
    assert np.max(np.abs(z)) < 1e-11      # tracking errors are 1e-10 rad


@pytest.mark.parametrize("kwargs, match", [
    ({"method": "cvode", "engine": "compiled"}, r"method = 'cvode' is not allowed here: the "
                                                r"loop runs on the 'compiled' engine"),
    ({"method": "cvode", "engine": "interconnect"}, r"not allowed with engine='interconnect'"),
    ({"method": "cvode", "jacobian": "constant"}, r"jacobian = 'constant' is not allowed with "
                                                   r"method = 'cvode'"),
    ({"method": "cvode", "jacobian": np.eye(10)}, r"jacobian = <array> is not allowed"),
    ({"method": "BDF", "jacobian": "exact"}, r"jacobian = 'exact' is not allowed with method "
                                             r"= 'BDF'"),
])
def test_bad_cvode_options(kwargs, match):
    with pytest.raises(ValueError, match=match):
        tc.simulate(tc.closed_loop("ARSTC"), T=0.01, **kwargs)


def test_the_library_reports_its_version_and_flags():
    lib = sundials.library()
    assert lib.version[0] == 7
    assert lib.flag_name(-1) == "CV_TOO_MUCH_WORK"


@pytest.mark.parametrize("road", [False, True])
def test_the_outputs_in_machine_code_equal_the_vectorized_ones(road):
    from tceas_ctrl.engine import compile_loop
    loop = tc.closed_loop("ARSTC", "servo", tc.blocks.road_disturbance(seed=5) if road else None)
    resp = tc.simulate(loop, T=1.0)
    compiled = compile_loop(loop)
    vectorized = compiled.outputs(resp.time, resp.states)
    np.testing.assert_allclose(resp.outputs, vectorized, rtol=1e-12,
                               atol=1e-12 * np.abs(vectorized).max())
