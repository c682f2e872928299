"""The lab's page without a browser: widgets bounded by the settings, plots from the runs."""

import numpy as np
import pytest

pn = pytest.importorskip("panel", reason="the lab's page needs the [lab] extra (Panel)")

from tceas_ctrl.lab.page import LabApp, format_metric  # noqa: E402
from tceas_ctrl.lab.headlines import headline  # noqa: E402
from tceas_ctrl.lab.linear_panel import linear_view  # noqa: E402
from tceas_ctrl.lab.runs import run_setting  # noqa: E402
from tceas_ctrl.lab.settings import BOUNDS, CHOICES, LabSettings  # noqa: E402
from tceas_ctrl.lab.widgets import ladder, settings_from  # noqa: E402


@pytest.fixture
def lab():
    app = LabApp(LabSettings(T=2.0), threaded=False)
    yield app
    app.close()


def test_every_widget_holds_only_values_the_settings_accept(lab):
    w = lab.widgets
    for name, bound in BOUNDS.items():
        widget = w[name]
        values = (list(widget.options.values()) if hasattr(widget, "options")
                  else [widget.start, widget.end])
        assert min(values) == pytest.approx(bound.low) and max(values) == pytest.approx(bound.high)
        for v in values:
            LabSettings(**{name: v})
    for name, choices in CHOICES.items():
        if name not in ("controller", "compare"):
            assert list(w[name].options) == list(choices)


def test_the_ladder_keeps_the_papers_value():
    assert 1.0 in ladder(0.1, 10.0) and 5000.0 in ladder(500.0, 50000.0, 5000.0)
    assert ladder(1000.0, 40000.0, 10000.0)[0] == 1000.0


def test_the_page_shows_the_run_of_its_setting(lab):
    lab.widgets["gain_scale"].value = 2.0
    lab.widgets["compare"].value = "ARC"
    s = settings_from(lab.widgets)
    assert s == LabSettings(T=2.0, gain_scale=2.0, compare="ARC")
    run, other = run_setting(s), run_setting(s, "ARC")
    np.testing.assert_allclose(lab.sources["errors"].data["z1h"], run.signals["z1h"], rtol=1e-12)
    np.testing.assert_allclose(lab.sources["difference"].data["z1a"],
                               run.signals["z1a"] - other.signals["z1a"], rtol=1e-9,
                               atol=1e-15)
    assert lab.headline_text == headline(run, other, linear_view(s))
    assert format_metric(run.metrics["h"]["Me"]) in lab.metrics.object
    assert lab.difference.visible


def test_an_unstable_setting_shows_its_cause_and_the_page_goes_on(lab):
    lab.widgets["implementation"].value = "digital"
    lab.widgets["rate"].value = 3000.0
    assert "below the critical rate (3000 Hz" in lab.headline_text
    assert lab.sources["errors"].data["t"] == []
    lab.widgets["rate"].value = 20000.0
    assert lab.headline_text.startswith("ARSTC: Me ")
    assert len(lab.sources["errors"].data["t"]) == 2001


def test_groups_follow_the_choices(lab):
    assert not lab.groups["digital"].visible and not lab.groups["road"].visible
    lab.widgets["disturbance"].value = "road"
    lab.widgets["implementation"].value = "digital"
    assert lab.groups["road"].visible and lab.groups["digital"].visible
    assert lab.widgets["voltage_limit"].disabled        # no limit until it is ticked
    lab.widgets["voltage_limit_none"].value = True
    assert not lab.widgets["voltage_limit"].disabled
    assert settings_from(lab.widgets).voltage_limit == BOUNDS["voltage_limit"].high


def test_two_sessions_share_nothing():
    a, b = LabApp(LabSettings(T=1.0), threaded=False), LabApp(LabSettings(T=1.0), threaded=False)
    a.widgets["gain_scale"].value = 3.0
    assert b.widgets["gain_scale"].value == 1.0
    assert a.sources["errors"] is not b.sources["errors"]
    assert not np.allclose(a.sources["errors"].data["z1h"], b.sources["errors"].data["z1h"])
    a.close(), b.close()


def test_threaded_workers_deliver_the_newest_setting():
    lab = LabApp(LabSettings(T=1.0), threaded=True)    # no server: delivered on the worker
    for scale in (0.5, 0.7, 1.5, 2.0):
        lab.widgets["gain_scale"].value = scale
    assert lab.wait(30)
    run = run_setting(LabSettings(T=1.0, gain_scale=2.0))
    np.testing.assert_allclose(lab.sources["errors"].data["z1h"], run.signals["z1h"])
    assert lab.runs.counts["delivered"] >= 1
    assert lab.runs.counts["submitted"] == 5
    lab.close()


def test_a_controller_of_yours_disables_the_papers_gains():
    lab = LabApp(LabSettings(T=1.0), controllers=["user_controllers:make_pd"], threaded=False)
    lab.widgets["controller"].value = "user_controllers:make_pd"
    assert lab.widgets["gain_scale"].disabled and lab.widgets["gamma_scale"].disabled
    assert lab.headline_text.startswith("user_controllers:make_pd: Me ")
    lab.close()
