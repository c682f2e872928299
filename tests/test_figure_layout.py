"""The figures of the four commands and of plot_loop: no text on text, none on another panel.

Checked with matplotlib's own text bounding boxes, drawn at the files' size
(:mod:`figure_checks`). The reproduction's and the linear report's are checked
beside their fixtures (``reproduction/test_reproduction_figure_layout.py``,
``linear/test_linear_figure_layout.py``).
"""

import matplotlib
import pytest

import tceas_ctrl as tc
from figure_checks import overlapping_texts

matplotlib.use("Agg")


def _check(figures):
    for name, fig in figures.items():
        assert overlapping_texts(fig) == [], name


def test_plot_loop():
    resp = tc.simulate(tc.closed_loop("ARC", "positioning"), 1.0)    # errors in nrad
    _check({"plot_loop": tc.plot_loop(resp).figure})


def test_the_campaigns_figures(tmp_path):
    from tceas_ctrl.campaign import CampaignSpec, run_campaign
    from tceas_ctrl.campaign.summary import campaign_figures
    spec = CampaignSpec.from_dict({"draws": 6, "seed": 5, "T": 0.2,
                                   "controllers": ["ARSTC", "ARSC", "ARC"]})
    rows = run_campaign(spec, tmp_path, jobs=1, progress=False)["rows"]
    figures = campaign_figures(spec, rows)
    assert set(figures) == {"ecdf", "paired"}
    _check(figures)
    # ARSC lies under ARSTC: the legend says so
    labels = [t.get_text() for t in figures["ecdf"].axes[0].get_legend().get_texts()]
    assert any(label.startswith("ARSC (= ARSTC within") for label in labels)
    assert all(ax.get_title() for ax in figures["paired"].axes)


@pytest.mark.parametrize("name", ["error_vs_bits", "error_vs_rate", "stability_boundary",
                                  "time_history"])
def test_the_digital_studys_figures(digital_study_result, name):
    from tceas_ctrl.digital import figures
    _check({name: getattr(figures, name)(digital_study_result)})


@pytest.fixture(scope="module")
def digital_study_result(tmp_path_factory):
    from tceas_ctrl.digital import run_study
    return run_study(T_sweep=0.05, T_claims=0.1, progress=False, jobs=2, T_design=0.3)
