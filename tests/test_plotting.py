"""The one-call loop plot."""

import matplotlib
import pytest

matplotlib.use("Agg")

import control as ct  # noqa: E402
from matplotlib.figure import Figure  # noqa: E402

import tceas_ctrl as tc  # noqa: E402
from tceas_ctrl.plotting import error_unit  # noqa: E402


def test_plot_loop_on_both_simulators():
    for resp in (tc.simulate(tc.closed_loop("ARC"), T=0.05),
                 tc.simulate_sampled(tc.sampled_loop("ARC", gains=tc.ControllerGains().scaled(
                     0.1), digital=tc.DigitalParams(rate=5000)), T=0.05)):
        cplt = tc.plot_loop(resp, figure=Figure())
        assert isinstance(cplt, ct.ControlPlot) and cplt.axes.shape == (3, 2)
        assert cplt.axes[1, 0].get_ylabel().startswith("error (")


def test_error_units_follow_the_data():
    assert error_unit([2e-3])[1] == "mrad"
    assert error_unit([3e-7])[1] == "urad"
    assert error_unit([4e-10])[1] == "nrad"


def test_a_response_without_the_signals_is_refused():
    resp = tc.simulate(tc.closed_loop("ARC"), T=0.01)
    resp.output_labels = [name + "_x" for name in resp.output_labels]
    with pytest.raises(ValueError, match="resp lacks the output"):
        tc.plot_loop(resp, figure=Figure())
