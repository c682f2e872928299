"""The linear report's figures: no text on text, none on another panel (:mod:`figure_checks`)."""

import matplotlib

from figure_checks import overlapping_texts

matplotlib.use("Agg")


def _check(figures):
    for name, fig in figures.items():
        assert overlapping_texts(fig) == [], name


def test_the_linear_reports_figures(report_summary):
    from tceas_ctrl.linear.plots import (bode_figure, friction_slope_figure, margin_map_figure,
                                         nyquist_figure, plant_bode_figure,
                                         singular_values_figure)
    a = report_summary[1]["analysis"]
    f = a.figures
    _check({"bode": bode_figure(f["loops"]), "nyquist": nyquist_figure(f["loops"]),
            "singular values": singular_values_figure(f["mimo"]),
            "plant bode": plant_bode_figure(f["plants"]),
            "friction": friction_slope_figure(*f["friction"]),
            "margin map": margin_map_figure(a.margin_map, resolution=a.phase_resolution)})
