"""The reproduction: CLI smoke test, determinism, the analytic loop, the claims."""

import subprocess
import sys

import numpy as np
import pytest

from tceas_ctrl.model.mechanics import matrices
from tceas_ctrl.reproduction import analytic_loop, check_claims, reproduce, study_specs
from tceas_ctrl.reproduction.figures import figure, figure_runs
from tceas_ctrl.reproduction.paper import FIGURES
from tceas_ctrl.reproduction.analysis import _compare, _order, _prediction, _verdict


@pytest.fixture(scope="module")
def short_run_pool(tmp_path_factory):
    """The same study on two workers: figures drawn in the pool."""
    out = tmp_path_factory.mktemp("short_pool")
    return out, reproduce(out, T=0.3, jobs=2, progress=False)


def test_cli_smoke(tmp_path):
    out = tmp_path / "cli"
    done = subprocess.run([sys.executable, "-m", "tceas_ctrl", "reproduce", "--out", str(out),
                           "--T", "0.2", "--jobs", "2"], capture_output=True, text=True,
                          timeout=600)
    assert done.returncode == 0, done.stderr
    assert "12/12 runs" in done.stderr                       # the progress bar
    assert "Table 1." in done.stdout
    for n in range(4, 16):
        for stem in (f"figure_{n:02d}", f"figure_{n:02d}_ideal"):
            assert (out / f"{stem}.png").stat().st_size > 10_000
            assert (out / f"{stem}.svg").exists()
    for n in range(1, 5):
        assert (out / f"table_{n}.csv").read_text().startswith("Indexes (mrad),Me,Ae,Se")
    assert "ends by 3 s" in done.stderr                     # the short-horizon warning
    report = (out / "report.md").read_text()
    assert "**Short horizon.**" in report
    for section in ("## Tables 1-4", "## The paper's claims", "## Why our errors",
                    "## What was reproduced"):
        assert section in report


def test_cli_rejects_bad_arguments(tmp_path):
    done = subprocess.run([sys.executable, "-m", "tceas_ctrl", "reproduce", "--out",
                           str(tmp_path), "--T", "-1"], capture_output=True, text=True)
    assert done.returncode != 0 and "'-1' is not allowed: must be a finite number > 0" in done.stderr


def test_same_seed_gives_identical_tables(short_run, short_run_pool):
    out, _ = short_run
    again, _ = short_run_pool                                 # other process layout too
    for n in range(1, 5):
        assert (again / f"table_{n}.csv").read_text() == (out / f"table_{n}.csv").read_text()


def test_figures_drawn_in_the_pool_are_the_same_files(short_run, short_run_pool):
    (out, one), (pooled, two) = short_run, short_run_pool
    assert two["files"] == one["files"]                       # same names, same order
    figures = sorted(p.name for p in out.glob("figure_*"))
    assert figures == sorted(p.name for p in pooled.glob("figure_*"))
    assert len(figures) == 2 * 2 * len(FIGURES)                # road and ideal, PNG and SVG
    for name in figures:                                      # PNG pixels and SVG text
        assert (pooled / name).read_bytes() == (out / name).read_bytes(), name


def test_pooled_report_equals_the_in_process_one(short_run, short_run_pool):
    # the pool computes the critical sample rates in a worker; in-process the report does
    def body(out):
        return [line for line in (out / "report.md").read_text().splitlines()
                if not line.startswith(("Command:", "tceas-ctrl "))]
    assert body(short_run_pool[0]) == body(short_run[0])


def test_results_come_in_a_fixed_order(short_run, short_run_pool):
    specs = study_specs(T=0.3)
    specs.sort(key=lambda s: s.scenario != "road")
    order = [s.key for s in specs]
    assert list(short_run[1]["results"]) == order
    assert list(short_run_pool[1]["results"]) == order


def test_timings_are_reported(short_run, short_run_pool):
    for _, summary in (short_run, short_run_pool):
        t = summary["timings"]
        assert set(t) == {"runs", "figures_summed", "figures_cpu", "figures_after_runs", "report",
                          "wall"}
        assert all(v >= 0 for v in t.values())
        assert t["wall"] == pytest.approx(summary["wall"])
        assert t["runs"] + t["figures_after_runs"] + t["report"] <= t["wall"]
    one = short_run[1]["timings"]
    assert one["figures_after_runs"] == pytest.approx(one["figures_summed"], rel=0.05)


def test_each_figure_needs_exactly_its_runs(short_run):
    results = short_run[1]["results"]
    for number in FIGURES:
        keys = figure_runs(number)
        figure(number, {k: results[k] for k in keys})         # enough to draw it
        for left_out in keys:                                  # and nothing is spare
            with pytest.raises(KeyError):
                figure(number, {k: results[k] for k in keys if k != left_out})
    with pytest.raises(ValueError, match="figures are 4-15"):
        figure_runs(3)


def test_prediction_uses_the_same_inertia_as_matrices(short_run):
    results = short_run[1]["results"]
    for row in _prediction(results, "road"):
        reference, axis, predicted, mean_M = row.reference, row.axis, row.predicted_Me, row.mean_M
        run = results[("road", reference, "ARSTC")]
        i = "ha".index(axis)
        M = np.array([matrices([qh, qa], [0.0, 0.0])[0][i, i]
                      for qh, qa in zip(run.signal("qh"), run.signal("qa"))])
        d = run.signal(f"d{axis}")
        f = run.signal("fc" if axis == "h" else "fs")
        loop = analytic_loop()[axis]
        assert mean_M == float(np.mean(M))                         # bit for bit
        assert predicted == 1e3 * np.max(np.abs((f - d) / M)) / (loop["k1"] * loop["kz"])


def test_report_names_the_summed_wall_time(short_run):
    report = (short_run[0] / "report.md").read_text()
    summed = sum(r.wall_time for r in short_run[1]["results"].values())
    assert (f"Each run's own wall time, from building its loop to the end of its simulation "
            f"in its worker, added over the 12 runs: {summed:.1f} s") in report
    assert "elapsed (wall clock)" in report and "CPU" not in report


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
    assert _verdict([(1.0, 2.0), (1.0, 1.005)]) == "tie" and _verdict([(1, 2), (2, 1)]) == "no"
    assert _verdict([(1.0, 2.0), (3.0, 4.0)]) == "yes"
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


def test_reproduce_runs_your_controller_beside_the_papers(tmp_path):
    # "user_controllers" is in the tests' directory, on sys.path (as the CLI puts the
    # current directory)
    user = "user_controllers:make_pd"
    summary = reproduce(tmp_path, T=0.2, jobs=1, progress=False, controllers=[user])
    keys = list(summary["results"])
    assert ("road", "servo", user) in keys and ("ideal", "positioning", user) in keys
    table = (tmp_path / "table_1.md").read_text()
    assert f"| {user} |" in table and "| ARSTC |" in table
    report = (tmp_path / "report.md").read_text()
    assert "## Your controllers beside ARSTC" in report and f"**{user}**: Me below" in report
    with open(tmp_path / "comparison.csv") as f:
        rows = [line for line in f if user in line]
    assert len(rows) == 4 * 3                     # four tables, three metrics, no paper value
    with pytest.raises(ValueError, match=r"controllers: 'ARC' is not allowed"):
        reproduce(tmp_path / "again", T=0.2, jobs=1, progress=False, controllers=["ARC"])


def test_figures_of_every_controller_draw_yours():
    user = "user_controllers:make_pd"
    assert figure_runs(6, "road", (user,))[-1] == ("road", "positioning", user)
    assert figure_runs(4, "road", (user,)) == (("road", "positioning", "ARSTC"),)
