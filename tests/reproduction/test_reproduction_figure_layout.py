"""The reproduction's figures 4-15: no text on text, none on another panel (:mod:`figure_checks`)."""

import matplotlib

from figure_checks import overlapping_texts

matplotlib.use("Agg")


def _check(figures):
    for name, fig in figures.items():
        assert overlapping_texts(fig) == [], name


def test_the_reproductions_figures(short_run):
    from tceas_ctrl.reproduction.figures import figure
    _, summary = short_run
    _check({f"figure {n}": figure(n, summary["results"]) for n in range(4, 16)})
