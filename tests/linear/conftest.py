"""Fixtures of the linear tests: one small linear report, written once for the session."""

import pytest

from tceas_ctrl.linear.report import linear_report
from tceas_ctrl.linear.report_numbers import LinearReportConfig

#: A small report's config: two points (at rest, moving) and a 2 x 2 margin map.
SMALL_CONFIG = dict(points=[(0.1, 0.6, 0.0, 0.0), (0.3, 0.6, 0.2, 0.2)], qh_grid=[0.0, 0.4],
                    speeds=[0.0, 0.1])


@pytest.fixture(scope="session")
def small_config():
    """The small report's config as a dict (a fresh copy)."""
    return {k: list(v) for k, v in SMALL_CONFIG.items()}


@pytest.fixture(scope="session")
def report_summary(tmp_path_factory):
    """``(out, summary)`` of :func:`linear_report` with the small config."""
    out = tmp_path_factory.mktemp("linear")
    return out, linear_report(out, LinearReportConfig(**SMALL_CONFIG))


@pytest.fixture(scope="session")
def report_dir(report_summary):
    return report_summary[0]
