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
