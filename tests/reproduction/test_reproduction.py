"""The reproduction: CLI smoke test, determinism, the analytic loop, the claims."""

import subprocess
import sys

import pytest

from tceas_ctrl.reproduction import analytic_loop, check_claims, reproduce
from tceas_ctrl.reproduction.report import _compare, _order, _verdict


@pytest.fixture(scope="module")
def short_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("short")
    return out, reproduce(out, T=0.3, jobs=1, progress=False)


def test_cli_smoke(tmp_path):
    out = tmp_path / "cli"
    done = subprocess.run([sys.executable, "-m", "tceas_ctrl", "reproduce", "--out", str(out),
                           "--T", "0.2", "--jobs", "2"], capture_output=True, text=True,
                          timeout=600)
    assert done.returncode == 0, done.stderr
    assert "12/12 runs" in done.stderr                       # the progress bar
    assert "Table 1." in done.stdout
    for n in range(4, 16):
        assert (out / f"figure_{n:02d}.png").stat().st_size > 10_000
        assert (out / f"figure_{n:02d}.svg").exists()
    for n in range(1, 5):
        assert (out / f"table_{n}.csv").read_text().startswith("Indexes (mrad),Me,Ae,Se")
    report = (out / "report.md").read_text()
    for section in ("## Tables 1-4", "## The paper's claims", "## Why our errors",
                    "## What was reproduced"):
        assert section in report


def test_cli_rejects_bad_arguments(tmp_path):
    done = subprocess.run([sys.executable, "-m", "tceas_ctrl", "reproduce", "--out",
                           str(tmp_path), "--T", "-1"], capture_output=True, text=True)
    assert done.returncode != 0 and "'-1' is not allowed: must be > 0" in done.stderr


def test_same_seed_gives_identical_tables(short_run, tmp_path):
    out, _ = short_run
    again = tmp_path / "again"
    reproduce(again, T=0.3, jobs=2, progress=False)          # other process layout too
    for n in range(1, 5):
        assert (again / f"table_{n}.csv").read_text() == (out / f"table_{n}.csv").read_text()


def test_another_seed_gives_other_tables(short_run, tmp_path):
    out, _ = short_run
    other = tmp_path / "other"
    reproduce(other, T=0.3, seed=1, jobs=1, progress=False)
    assert (other / "table_1.csv").read_text() != (out / "table_1.csv").read_text()


def test_analytic_loop_matches_the_spec():
    loop = analytic_loop()
    assert loop["h"]["crossover"] == pytest.approx(7350, rel=0.01)
    assert loop["a"]["crossover"] == pytest.approx(12350, rel=0.01)
    assert loop["h"]["phase_margin"] == pytest.approx(78, abs=1)
    assert loop["h"]["delay_margin"] == pytest.approx(186e-6, rel=0.01)
    assert loop["a"]["delay_margin"] == pytest.approx(111e-6, rel=0.01)


def test_ties_and_orders():
    assert _compare(1.0, 1.005) == 0 and _compare(1.0, 1.2) == -1 and _compare(2, 1) == 1
    assert _verdict([True, None]) == "tie" and _verdict([True, False]) == "no"
    assert _order({"A": 1.0, "B": 1.001, "C": 2.0}) == "A = B < C"


def test_claims_on_the_short_run(short_run):
    _, summary = short_run
    claims = check_claims(summary["results"])
    assert len(claims) == 28 and {c["ours"] for c in claims} <= {"yes", "no", "tie"}
    by_name = {c["claim"]: c for c in claims}
    # with the paper's Gamma ARSTC cannot differ from ARSC within a run
    assert by_name["Table 1: friction compensation lowers Me, Ae and Se (ARSTC < ARSC)"][
        "ours"] == "tie"
    assert by_name["Table 1: ARC has the largest Me and Ae"]["ours"] == "yes"


def test_calibrated_scenario_is_labelled(tmp_path):
    summary = reproduce(tmp_path, T=0.2, jobs=2, calibrated=True, progress=False)
    report = (tmp_path / "report.md").read_text()
    assert "## Calibrated scenario (one documented scale)" in report
    cal = summary["results"][("calibrated", "positioning", "ARSTC")].metrics["h"]["Me"]
    assert cal == pytest.approx(0.4892, rel=0.02)    # the one fitted number
