"""The digital study end to end on short horizons: its files and their agreement."""

import csv
import math

import pytest

from tceas_ctrl.digital import digital_study
from tceas_ctrl.digital.study import SWEEPS
from tceas_ctrl.outcomes import OUTCOMES, WITH_METRICS


@pytest.fixture(scope="module")
def study_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("digital")
    summary = digital_study(out, T_sweep=0.05, T_claims=0.1, progress=False, jobs=2,
                            T_design=0.5)
    return out, summary


def _rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def test_every_file_is_written(study_dir):
    out, summary = study_dir
    for name in ("stability.csv", "sweeps.csv", "tables_realistic.csv", "claims_realistic.csv",
                 "digital_report.md", "digital_error_vs_bits.png", "digital_error_vs_rate.svg",
                 "digital_stability_boundary.png", "digital_time_history.png"):
        assert (out / name).is_file(), name
        assert name in summary["files"]


def test_stability_table_and_report_agree(study_dir):
    out, summary = study_dir
    rows = _rows(out / "stability.csv")
    assert {(r["controller"], r["delay_samples"]) for r in rows} == {
        (c, d) for c in ("ARSTC", "ARSC", "ARC") for d in ("0", "1")}
    report = (out / "digital_report.md").read_text()
    for r in rows:
        linear, simulated = float(r["critical_rate_linear_hz"]), float(
            r["critical_rate_simulated_hz"])
        assert abs(simulated / linear - 1) < 0.05
        assert f"{linear:.4g}" in report


def test_sweeps_cover_the_plan(study_dir):
    out, _ = study_dir
    rows = _rows(out / "sweeps.csv")
    assert len(rows) == 3 * sum(len(v) for v in SWEEPS.values())
    for r in rows:
        assert r["status"] in OUTCOMES
        if r["status"] in WITH_METRICS:
            assert math.isfinite(float(r["Ae_h"])) and float(r["uh_cmd_max"]) > 0
        else:
            assert r["cause"] and r["Ae_h"] in ("", "nan")
