"""Campaigns: the spec's checks, reproducible paired draws, resume, failures, executors."""

import csv
import json

import pytest

from tceas_ctrl.campaign import (CampaignSpec, SpecError, draw_values, load_spec, read_runs,
                                 run_campaign)

SMALL = {"draws": 3, "seed": 5, "controllers": ["ARSTC", "ARC"], "reference": "positioning",
         "T": 0.2, "uncertain": {
             "plant.mh": {"dist": "uniform", "low": -0.1, "high": 0.1},
             "model.ma": {"dist": "normal", "std": 0.05},
             "friction.a.fc1": {"dist": "uniform", "low": -0.3, "high": 0.3},
             "road.class": {"dist": "choice", "values": ["D", "E"]},
             "road.seed": {"dist": "integers", "low": 0, "high": 100}}}


def _table(out):
    """runs.csv without the wall times (the only column that may differ between runs)."""
    with open(out / "runs.csv", newline="") as f:
        return [{k: v for k, v in row.items() if k != "wall_s"} for row in csv.DictReader(f)]


@pytest.fixture(scope="module")
def one_job(tmp_path_factory):
    out = tmp_path_factory.mktemp("one_job")
    run_campaign(CampaignSpec.from_dict(SMALL), out, jobs=1, progress=False)
    return out


def test_draws_are_reproducible_and_independent_of_their_number():
    spec = CampaignSpec.from_dict(SMALL)
    more = CampaignSpec.from_dict({**SMALL, "draws": 6})
    assert draw_values(spec) == draw_values(more)[:3]
    assert draw_values(spec)[0] != draw_values(spec)[1]


def test_every_controller_runs_on_the_same_draw(one_job):
    rows = _table(one_job)
    assert [(r["draw"], r["controller"]) for r in rows] == [
        (str(d), c) for d in range(3) for c in ("ARSTC", "ARC")]
    for d in range(3):
        a, b = (r for r in rows if r["draw"] == str(d))
        assert all(a[q] == b[q] for q in ("plant.mh", "model.ma", "road.class", "road.seed"))
        assert a["status"] == b["status"] == "ok"
    assert (one_job / "summary.md").is_file() and (one_job / "ecdf.png").is_file()


def test_two_jobs_give_the_same_table(one_job, tmp_path):
    run_campaign(CampaignSpec.from_dict(SMALL), tmp_path, jobs=2, progress=False)
    assert _table(tmp_path) == _table(one_job)


def test_resume_after_an_interruption(one_job, tmp_path):
    spec = CampaignSpec.from_dict(SMALL)
    run_campaign(spec, tmp_path, jobs=1, progress=False)
    lines = (tmp_path / "runs.csv").read_text().splitlines(True)
    # an interruption: two rows lost, the last one cut in the middle
    (tmp_path / "runs.csv").write_text("".join(lines[:-3]) + lines[-3][:20])
    summary = run_campaign(spec, tmp_path, jobs=2, progress=False)
    assert summary["ran"] == 3
    assert _table(tmp_path) == _table(one_job)
    assert run_campaign(spec, tmp_path, progress=False)["ran"] == 0     # nothing left


def test_a_failing_draw_is_recorded_with_its_cause(tmp_path):
    spec = CampaignSpec.from_dict({**SMALL, "draws": 1, "controllers": ["ARC"],
                                   "uncertain": {"plant.mh": {"dist": "fixed", "value": -2.0}}})
    run_campaign(spec, tmp_path, jobs=1, progress=False)
    row = read_runs(tmp_path / "runs.csv", spec)[(0, "ARC")]
    assert row["status"] == "failed" and "PlantParams.mh" in row["cause"]
    assert "1 failed" in (tmp_path / "summary.md").read_text()


def test_another_spec_in_the_same_directory_is_refused(one_job):
    with pytest.raises(SpecError, match="holds a campaign of another spec"):
        run_campaign(CampaignSpec.from_dict({**SMALL, "seed": 6}), one_job, progress=False)


@pytest.mark.parametrize("data, match", [
    ({"draws": 0}, r"draws = 0 is not allowed: must be >= 1"),
    ({"draws": 2.5}, r"draws = 2.5 is not allowed: must be a whole number"),
    ({"controllers": ["ARSTC", "PID"]}, r"controllers = \['ARSTC', 'PID'\] is not allowed"),
    ({"draws": 100_000_000}, r"draws = 100000000 gives 300000000 runs, above the 1000000"),
    ({"uncertain": {"plant.mh": {"dist": "choice", "values": ["0.1", "0.2"]}}},
     r"uncertain\.plant\.mh: must draw finite numbers"),
    ({"uncertain": {"road.seed": {"dist": "uniform", "low": 0, "high": 9}}},
     r"uncertain\.road\.seed: must draw integers"),
    ({"uncertain": {"road.seed": {"dist": "fixed", "value": 2.5}}},
     r"uncertain\.road\.seed: must draw integers"),
    ({"uncertain": {"road.seed": {"dist": "choice", "values": [1.0, 2.0]}}},
     r"uncertain\.road\.seed: must draw integers"),
    ({"uncertain": {"road.speed": {"dist": "fixed", "value": True}}},
     r"uncertain\.road\.speed: must draw finite numbers"),
    ({"T": 0.001, "dt": 0.001}, r"T = 0\.001 is not allowed: must be >= 0\.1 s"),
    ({"digital": {"rate": 5000}}, r"digital = \{'rate': 5000\} is given but implementation = "
                                  r"'continuous'"),
    ({"gain_scale": "design"}, r"gain_scale = 'design' is not allowed with implementation = "
                               r"'continuous'"),
    ({"controllers": ["no_such_module:make"]},
     r"controller = 'no_such_module:make': module 'no_such_module' cannot be imported"),
    ({"controllers": ["user_controllers:make_nothing"]},
     r"module 'user_controllers' has no function 'make_nothing'"),
    ({"color": 1}, r"unknown key\(s\) \['color'\]"),
    ({"uncertain": {"plant.mass": {"dist": "fixed", "value": 0.1}}},
     r"uncertain.plant.mass is not a known quantity"),
    ({"uncertain": {"plant.mh": {"dist": "beta"}}}, r"uncertain.plant.mh.dist = 'beta'"),
    ({"uncertain": {"plant.mh": {"dist": "uniform", "low": 0.2, "high": 0.1}}},
     r"high = 0.1 is not allowed: must be >= low"),
    ({"uncertain": {"road.class": {"dist": "choice", "values": ["Z"]}}},
     r"uncertain.road.class: must be a choice"),
    ({"digital": {"rate": -1}}, r"digital: DigitalParams.rate = -1"),
    ({"T": 0.25, "dt": 0.1}, r"T a whole multiple of dt"),
    ({"T": 1e5}, r"T = 100000.0, dt = 0.001 give 100000001 grid points per run, above the "
                 r"2000001 allowed"),
    ({"T": 300.0, "dt": 1.0, "implementation": "digital"},
     r"T = 300.0 at 10000 Hz gives 3000000 samples per run, above the 2000001 allowed"),
])
def test_spec_errors_name_the_field(data, match):
    with pytest.raises(SpecError, match=match):
        CampaignSpec.from_dict(data)


def test_spec_files(tmp_path):
    (tmp_path / "c.json").write_text(json.dumps(SMALL))
    (tmp_path / "c.toml").write_text('draws = 3\nseed = 5\n[uncertain."plant.mh"]\n'
                                     'dist = "uniform"\nlow = -0.1\nhigh = 0.1\n')
    assert load_spec(tmp_path / "c.json") == CampaignSpec.from_dict(SMALL)
    assert load_spec(tmp_path / "c.toml").uncertain["plant.mh"].args == (-0.1, 0.1)
    assert load_spec(tmp_path / "c.json", draws=7).draws == 7
    with pytest.raises(SpecError, match="does not exist"):
        load_spec(tmp_path / "missing.json")
    (tmp_path / "bad.json").write_text("{draws: ")
    with pytest.raises(SpecError, match=r"spec file '.*bad\.json' is not valid JSON: "):
        load_spec(tmp_path / "bad.json")
    (tmp_path / "bad.toml").write_text('draws = {"a": 1}\n')      # JSON in a .toml file
    with pytest.raises(SpecError, match=r"spec file '.*bad\.toml' is not valid TOML: "):
        load_spec(tmp_path / "bad.toml")
    (tmp_path / "spec.yaml").write_text("draws: 3\n")
    with pytest.raises(SpecError, match=r"spec\.yaml' is not allowed: must end in \.json or "):
        load_spec(tmp_path / "spec.yaml")
    with pytest.raises(SpecError, match=r"is a directory"):
        load_spec(tmp_path)
    (tmp_path / "binary.json").write_bytes(b"\xff\xfe\x00garbage")
    with pytest.raises(SpecError, match=r"binary\.json' is not valid JSON"):
        load_spec(tmp_path / "binary.json")


def test_a_dask_local_cluster_gives_the_same_table(one_job, tmp_path):
    pytest.importorskip("dask.distributed", reason="Dask is the [dask] extra: "
                        "pip install '.[test,dask]'")
    run_campaign(CampaignSpec.from_dict(SMALL), tmp_path, jobs=2, scheduler="local",
                 progress=False)
    assert _table(tmp_path) == _table(one_job)


def test_an_unreachable_scheduler_is_refused_soon_and_changes_nothing(tmp_path):
    pytest.importorskip("dask.distributed", reason="Dask is the [dask] extra: "
                        "pip install '.[test,dask]'")
    out = tmp_path / "c"
    with pytest.raises(SpecError, match=r"--scheduler 'tcp://127\.0\.0\.1:9' cannot be "
                       r"reached within 5 s"):
        run_campaign(CampaignSpec.from_dict(SMALL), out, scheduler="tcp://127.0.0.1:9",
                     progress=False)
    rows = out / "runs.csv"
    assert not rows.exists() or rows.read_text().count("\n") <= 1     # at most its header


def test_the_cli_runs_and_reports_spec_errors(tmp_path, capsys):
    from tceas_ctrl.cli import main
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps(SMALL))
    assert main(["campaign", str(spec), "--out", str(tmp_path / "c"), "--draws", "1",
                 "--no-progress"]) == 0
    assert "ran 2 runs" in capsys.readouterr().out
    spec.write_text(json.dumps({**SMALL, "draws": -1}))
    assert main(["campaign", str(spec), "--out", str(tmp_path / "d"), "--no-progress"]) == 2
    assert "tceas-ctrl: error: draws = -1" in capsys.readouterr().err


def test_a_campaign_runs_your_controller_beside_the_papers(tmp_path):
    # the tests' directory is on sys.path: "user_controllers:..." is found as a reader's
    # module would be; the computed torque takes each draw's model error
    user = "user_controllers:make_computed_torque"
    spec = CampaignSpec.from_dict({**SMALL, "draws": 2, "controllers": ["ARSTC", user]})
    run_campaign(spec, tmp_path, jobs=1, progress=False)
    rows = _table(tmp_path)
    assert [(r["draw"], r["controller"]) for r in rows] == [
        (str(d), c) for d in range(2) for c in ("ARSTC", user)]
    assert all(r["status"] == "ok" for r in rows), [r["cause"] for r in rows]
    summary = (tmp_path / "summary.md").read_text()
    assert user in summary
    # the draw's model reached the controller: two draws, two models, two results
    mine = [r for r in rows if r["controller"] == user]
    assert mine[0]["model.ma"] != mine[1]["model.ma"] and mine[0]["Me_a"] != mine[1]["Me_a"]


def _tree(path):
    """Every file of `path` with its bytes."""
    return {p.relative_to(path): p.read_bytes() for p in sorted(path.rglob("*")) if p.is_file()}


def test_a_refused_campaign_changes_nothing_on_disk(one_job, tmp_path):
    import shutil
    copy = tmp_path / "copy"
    shutil.copytree(one_job, copy)
    before = _tree(copy)
    with pytest.raises(SpecError, match="holds a campaign of another spec"):
        run_campaign(CampaignSpec.from_dict({**SMALL, "seed": 6}), copy, jobs=1,
                     progress=False)
    assert _tree(copy) == before
    # without its spec.json the rows' spec is unknown: refused, not adopted
    (copy / "spec.json").unlink()
    before = _tree(copy)
    with pytest.raises(SpecError, match="holds a runs.csv without its spec.json"):
        run_campaign(CampaignSpec.from_dict(SMALL), copy, jobs=1, progress=False)
    assert _tree(copy) == before


def test_another_commands_directory_is_refused(tmp_path):
    from tceas_ctrl.outputs import finish, prepare
    prepare(tmp_path, "tceas-ctrl reproduce")
    finish(tmp_path, [])
    before = _tree(tmp_path)
    with pytest.raises(SpecError, match=r"holds the output of another command "
                                        r"\('tceas-ctrl reproduce'\)"):
        run_campaign(CampaignSpec.from_dict(SMALL), tmp_path, jobs=1, progress=False)
    assert _tree(tmp_path) == before


def test_one_writer_at_a_time(tmp_path):
    import fcntl
    spec = CampaignSpec.from_dict({**SMALL, "draws": 1})
    tmp_path.mkdir(exist_ok=True)
    with open(tmp_path / ".lock", "a+") as held:        # another campaign holds it
        fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)
        before = _tree(tmp_path)
        with pytest.raises(SpecError, match="is being written by another command"):
            run_campaign(spec, tmp_path, jobs=1, progress=False)
        assert _tree(tmp_path) == before              # its manifest untouched too
    run_campaign(spec, tmp_path, jobs=1, progress=False)        # released: it runs


def test_runs_csv_always_has_its_header(tmp_path, monkeypatch):
    # an interruption before the first row leaves a file that the next run resumes
    import tceas_ctrl.campaign.runner as runner

    def interrupted(*args, **kwargs):
        raise KeyboardInterrupt
    monkeypatch.setattr(runner, "execute_task", interrupted)       # during the first run
    spec = CampaignSpec.from_dict({**SMALL, "draws": 1})
    with pytest.raises(KeyboardInterrupt):
        run_campaign(spec, tmp_path, jobs=1, progress=False)
    assert (tmp_path / "runs.csv").read_text().startswith("draw,controller,")
    monkeypatch.undo()
    summary = run_campaign(spec, tmp_path, jobs=1, progress=False)
    assert summary["ran"] == 2 and len(summary["rows"]) == 2


def test_the_workers_are_at_most_the_cores(tmp_path, monkeypatch):
    import tceas_ctrl.campaign.runner as runner
    seen = []
    real = runner.executor
    monkeypatch.setattr(runner, "executor", lambda jobs, scheduler: seen.append(jobs) or
                        real(jobs, scheduler))
    run_campaign(CampaignSpec.from_dict({**SMALL, "draws": 1}), tmp_path, jobs=1000,
                 progress=False)
    assert seen == [min(2, runner.available_cores())]


def test_a_line_cut_inside_its_last_fields_runs_again(one_job, tmp_path):
    import shutil
    copy = tmp_path / "copy"
    shutil.copytree(one_job, copy)
    text = (copy / "runs.csv").read_text().rstrip("\n")
    # cut the last row after its status' first letters: the row is run again, not kept
    last = text.rsplit("\n", 1)[1]
    cut = last[:last.rindex(",ok") + 2]
    (copy / "runs.csv").write_text(text.rsplit("\n", 1)[0] + "\n" + cut)
    summary = run_campaign(CampaignSpec.from_dict(SMALL), copy, jobs=1, progress=False)
    assert summary["ran"] == 1 and _table(copy) == _table(one_job)


@pytest.mark.parametrize("data, message", [
    ({"uncertain": {"plant.mh": {"dist": "fixed", "value": float("nan")}}},
     r"uncertain\.plant\.mh: must draw finite numbers"),
    ({"uncertain": {"plant.mh": {"dist": "choice", "values": [1.0, float("inf")]}}},
     r"uncertain\.plant\.mh: must draw finite numbers"),
    ({"uncertain": {"road.seed": {"dist": "fixed", "value": -3}}},
     r"uncertain\.road\.seed: must draw values >= 0"),
    ({"uncertain": {"road.seed": {"dist": "integers", "low": -5, "high": 3}}},
     r"uncertain\.road\.seed: must draw values >= 0"),
    ({"implementation": "digital", "digital": {"rate": 0.001}, "T": 0.1},
     r"digital\.rate = 0\.001 Hz is not allowed with T = 0\.1: its sample time 1000 s is "
     r"longer than the run"),
], ids=["fixed-nan", "choice-inf", "negative-seed", "negative-seed-range", "slow-rate"])
def test_values_every_run_would_refuse_are_refused_in_the_spec(data, message):
    with pytest.raises(SpecError, match=message):
        CampaignSpec.from_dict(data)


def test_an_option_does_not_hide_a_bad_value_of_the_spec():
    with pytest.raises(SpecError, match=r"T = nan"):
        CampaignSpec.from_dict({"T": float("nan")}, T=0.3)
    assert CampaignSpec.from_dict({"T": 1.0}, T=0.3).T == 0.3
