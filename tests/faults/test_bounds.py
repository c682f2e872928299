"""Unbounded work is bounded: a loop made too stiff stops with the parameter that causes it."""

import re

import pytest

import tceas_ctrl as tc
from tceas_ctrl.errors import SimulationError
from tceas_ctrl.params import ControllerGains


@pytest.mark.parametrize("scale", [1e5, 1e9])
def test_gains_far_beyond_the_papers_stop_with_their_name(scale):
    loop = tc.closed_loop("ARSTC", "positioning", gains=ControllerGains().scaled(scale))
    with pytest.raises(SimulationError, match=r"stalled: \d+ right-hand-side evaluations .*"
                       "the controller gains k1 k2 k2s reach " + re.escape(f"{scale:.3g}")
                       + " times the paper's"):
        tc.simulate(loop, T=0.1)


def test_a_delay_line_too_long_for_numba_runs_in_python():
    loop = tc.sampled_loop("ARSTC", digital=tc.DigitalParams(delay_samples=1000, rate=10000))
    resp = tc.simulate_sampled(loop, T=0.2)
    assert resp.solver["engine"] in ("compiled", "numba") and resp.sampled.time.size == 2000


@pytest.mark.parametrize("engine", ["auto", "compiled"])
def test_a_stall_stops_soon_whatever_the_horizon(engine):
    # Gamma 1e30 times the paper's on the road: the steps collapse near 0.15 s. A budget
    # for the whole 10 s grid let this grind for 37 s; the stall rule stops it after the
    # first interval between output points that takes the window's evaluations
    import numpy as np
    gamma = tuple(np.array(tc.AdaptationParams().gamma) * 1e30)
    loop = tc.closed_loop("ARSTC", "servo", tc.blocks.road_disturbance(),
                          adaptation_params=tc.AdaptationParams(gamma=gamma))
    with pytest.raises(SimulationError, match=r"stalled: (\d+) right-hand-side evaluations by "
                       r"t = 0\.1\d+ s, the last \d+ without reaching the next output point"
                       r".*the adaptation gain Gamma reaches") as info:
        tc.simulate(loop, T=10.0, engine=engine)
    used = int(re.search(r"stalled: (\d+)", str(info.value)).group(1))
    from tceas_ctrl.integrators import SOLVE_IVP_BUDGET_FACTOR, STALL_POINTS
    from tceas_ctrl.simulation import ODEINT_MAX_EVALUATIONS_PER_POINT
    # the last fallback's own count: one window past the last output point it reached
    assert used < 2 * SOLVE_IVP_BUDGET_FACTOR * ODEINT_MAX_EVALUATIONS_PER_POINT * STALL_POINTS


def test_gains_of_the_wrong_kind_are_named():
    with pytest.raises(TypeError, match=r"gains = \{'k1': \(1, 2\)\} is not allowed: must be "
                                        r"a ControllerGains"):
        tc.closed_loop("ARC", gains={"k1": (1, 2)})


def test_a_config_list_given_as_text_is_named_with_its_file(tmp_path):
    from tceas_ctrl.linear.report_numbers import LinearReportConfig
    path = tmp_path / "config.json"
    path.write_text('{"qh_grid": "abc"}')
    with pytest.raises(ValueError, match=r"config .*config\.json: qh_grid = 'abc' is not "
                                         r"allowed: must be a list"):
        LinearReportConfig.from_file(path)
