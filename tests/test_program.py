"""The loop program: typed steps in signal order, what both back ends emit."""

import control as ct
import pytest

import tceas_ctrl as tc
from tceas_ctrl.program import (OutputCall, StateOutputs, TableRead, UpdateCall,
                                loop_program, render_sum)


def test_the_paper_loop_evaluates_blocks_without_feedthrough_first():
    program = loop_program(tc.closed_loop("ARSTC", "positioning"))
    kinds = [(type(s).__name__, program.blocks[s.block].name) for s in program.steps]
    assert kinds == [("StateOutputs", "plant"), ("OutputCall", "adaptation"),
                     ("OutputCall", "disturbance"), ("OutputCall", "reference"),
                     ("OutputCall", "friction"), ("OutputCall", "controller"),
                     ("UpdateCall", "plant"), ("UpdateCall", "adaptation")]
    assert program.order == tuple(n for k, n in kinds if k != "UpdateCall")
    assert [program.blocks[b].name for b in program.of_time_alone] == ["disturbance",
                                                                       "reference"]


def test_tabulated_blocks_become_table_reads_in_evaluation_order():
    program = loop_program(tc.closed_loop("ARC", "servo"))
    tabulated = program.tabulated(set(program.of_time_alone))
    reads = [s for s in tabulated.steps if isinstance(s, TableRead)]
    assert [s.column for s in reads] == [0, 4]          # disturbance (4 outputs), reference
    assert len(tabulated.steps) == len(program.steps)
    assert all(isinstance(s, (OutputCall, StateOutputs, UpdateCall, TableRead))
               for s in tabulated.steps)


def test_sums_render_gains_and_inputs():
    assert render_sum(()) == "0.0"
    assert render_sum((("y", 3, 1.0),)) == "y3"
    assert render_sum((("y", 1, 1.0), ("u", 0, 2.0))) == "(y1 + 2.0 * u[0])"


def test_a_lone_block_is_a_program_and_a_non_system_is_refused():
    block = ct.nlsys(lambda t, x, u, p: -x, None, inputs=0, outputs=["y"], states=["x"],
                     name="decay")
    program = loop_program(block)
    assert [type(s).__name__ for s in program.steps] == ["StateOutputs", "UpdateCall"]
    with pytest.raises(TypeError, match="must be a control.NonlinearIOSystem"):
        loop_program("plant")


def test_params_that_no_block_reads_are_refused_not_ignored():
    import numpy as np
    loop = tc.closed_loop("ARSTC", "positioning")
    loop.params = {"k1": 3.0}
    with pytest.raises(ValueError, match=r"ARSTC_loop\.params sets \['k1'\], which no block "
                       r"of the loop reads"):
        tc.simulate(loop, T=0.1)
    mine = ct.nlsys(None, lambda t, x, u, p: np.full(4, p["amp"]), inputs=0,
                    outputs=["dh", "da", "fc", "fs"], name="mine", params={"amp": 0.0})
    loop = tc.closed_loop("ARSTC", "positioning", mine)
    loop.params = {"amp": 5.0}                     # a block of yours reads it: used
    tc.simulate(loop, T=0.1)
    loop.params = {"amp": 5.0, "oops": 1.0}
    with pytest.raises(ValueError, match=r"sets \['oops'\].*\(here: mine\)"):
        tc.simulate(loop, T=0.1)


def test_a_sample_period_longer_than_the_run_is_refused():
    loop = tc.sampled_loop("ARSTC", digital=tc.DigitalParams(rate=1e-3))
    with pytest.raises(ValueError, match=r"the sample time 1000 s \(rate 0\.001 Hz\) is longer "
                       r"than the run \(1 s\)"):
        tc.simulate_sampled(loop, T=1.0)
