"""A campaign's state files truncated, garbled, emptied or written by two commands at once.

Invariants: a rerun resumes to the rows of an uninterrupted run (as a set), or is
refused with a message that names the file; a refused command changes nothing on
disk; a second writer is refused while the first holds the directory.
"""

import csv
import json
import os
import shutil
import subprocess
import sys
import time

import pytest

from tceas_ctrl.campaign import CampaignSpec, run_campaign
from tceas_ctrl.campaign.spec import SpecError

SPEC = {"draws": 5, "seed": 3, "T": 0.2, "controllers": ["ARSTC", "ARSC"],
        "reference": "positioning",
        "uncertain": {"plant.mh": {"dist": "uniform", "low": -0.1, "high": 0.1}}}


def _rows(out):
    with open(out / "runs.csv", newline="") as handle:
        return {tuple((k, v) for k, v in sorted(row.items()) if k != "wall_s")
                for row in csv.DictReader(handle)}


def _snapshot(out):
    return {p.name: p.read_bytes() for p in sorted(out.iterdir()) if p.is_file()
            and p.name != ".lock"}


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("reference") / "c"
    run_campaign(CampaignSpec.from_dict(SPEC), out, jobs=1, progress=False)
    return out


def _copy(reference, tmp_path):
    out = tmp_path / "c"
    shutil.copytree(reference, out)
    return out


def _cut(data):
    return data[:len(data) - 37]


@pytest.mark.parametrize("damage", [
    lambda d: _cut(d),                                           # a row cut by a kill
    lambda d: b"",                                               # empty
    lambda d: d.splitlines(keepends=True)[0],                    # the header alone
    lambda d: d.replace(b"ARSC", b"ARSX", 1),                    # a row of no controller
    lambda d: d[:300] + b"\x00garbage, not, a, row\n" + d[300:],  # a garbled line
], ids=["cut", "empty", "header-only", "unknown-controller", "garbled-line"])
def test_a_damaged_runs_file_resumes_to_the_same_rows(reference, tmp_path, damage):
    out = _copy(reference, tmp_path)
    path = out / "runs.csv"
    path.write_bytes(damage(path.read_bytes()))
    run_campaign(CampaignSpec.from_dict(SPEC), out, jobs=1, progress=False)
    assert _rows(out) == _rows(reference)
    assert json.loads((out / "MANIFEST.json").read_text())["complete"] is True


@pytest.mark.parametrize("damage, message", [
    (lambda out: (out / "runs.csv").write_bytes(b"draw,controller\n\xff\xfe\x00\x01\n"),
     r"runs\.csv is not text \(byte 0xff at offset 16\): it is damaged"),
    (lambda out: os.remove(out / "spec.json"),
     r"holds a runs\.csv without its spec\.json"),
    (lambda out: (out / "spec.json").write_text(json.dumps({**SPEC, "seed": 4})),
     r"holds a campaign of another spec"),
], ids=["binary", "no-spec", "other-spec"])
def test_a_refused_campaign_changes_nothing(reference, tmp_path, damage, message):
    out = _copy(reference, tmp_path)
    damage(out)
    before = _snapshot(out)
    with pytest.raises(SpecError, match=message):
        run_campaign(CampaignSpec.from_dict(SPEC), out, jobs=1, progress=False)
    assert _snapshot(out) == before


def test_a_second_writer_is_refused_while_the_first_runs(tmp_path):
    import signal
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({**SPEC, "draws": 500, "T": 1.0}))      # minutes: stopped below
    out = tmp_path / "c"
    command = [sys.executable, "-m", "tceas_ctrl", "campaign", str(spec), "--out", str(out),
               "--no-progress", "--jobs", "1"]
    first = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        deadline = time.monotonic() + 120
        while not (out / "runs.csv").exists() and time.monotonic() < deadline:
            time.sleep(0.05)
        before = _snapshot(out)
        second = subprocess.run(command, capture_output=True, text=True, timeout=120)
        assert first.poll() is None, "the first campaign ended before the second started"
        assert second.returncode == 2
        assert "is being written by another command" in second.stderr, second.stderr
        assert len(second.stderr.strip().splitlines()) == 1
        after = _snapshot(out)
        assert after["MANIFEST.json"] == before["MANIFEST.json"]    # the refusal wrote nothing
    finally:
        first.send_signal(signal.SIGTERM)
        first.communicate(timeout=120)
    assert first.returncode == 130


@pytest.mark.parametrize("command", [
    ["reproduce", "--T", "0.1"],
    ["digital", "--rate", "5000", "--gain-scale", "0.1", "--T", "0.1"],
    ["linear-report"],
    ["requirements", "--target-me", "1"],
    ["codegen", "--no-verify"],
    ["campaign", "--draws", "1", "--T", "0.1"],
], ids=lambda c: c[0])
def test_every_command_refuses_a_directory_another_writes(tmp_path, command):
    import fcntl
    if command[0] == "codegen":
        pytest.importorskip("casadi", reason="codegen needs CasADi (the [fast] extra)")
    out = tmp_path / "out"
    out.mkdir()
    (out / "MANIFEST.json").write_text(json.dumps({"complete": False,
                                                   "command": f"tceas-ctrl {command[0]}"}))
    with open(out / ".lock", "a+") as held:           # another process writes it
        fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)
        held.write("tceas-ctrl reproduce --out out, pid 4242")
        held.flush()
        before = _snapshot(out)
        quiet = [] if command[0] == "codegen" else ["--no-progress"]
        done = subprocess.run([sys.executable, "-m", "tceas_ctrl", *command, "--out", str(out),
                               *quiet], capture_output=True, text=True, timeout=120)
        assert done.returncode == 2, done.stderr
        assert done.stderr.strip().splitlines()[-1:] == [
            f"tceas-ctrl: error: out = {str(out)!r} is being written by another command "
            "(tceas-ctrl reproduce --out out, pid 4242): wait for it to end, or use another "
            "directory"]
        assert _snapshot(out) == before                # the refusal wrote nothing


def test_a_command_that_fails_releases_its_directory(tmp_path, monkeypatch):
    import fcntl

    from tceas_ctrl.reproduction import reproduce, runner

    def broken(*args, **kwargs):
        raise RuntimeError("a run that breaks")
    monkeypatch.setattr(runner, "_run_all", broken)
    with pytest.raises(RuntimeError, match="a run that breaks"):
        reproduce(tmp_path, T=0.1, jobs=1, progress=False)
    with open(tmp_path / ".lock", "a+") as handle:      # another process can take it now
        fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)


# refused after the command has begun (past its argument checks), before it writes a file
REFUSED_LATE = [
    ["campaign", "--draws", "2", "--T", "0.1", "--scheduler", "tcp://127.0.0.1:9"],
    ["digital", "--T", "0.3", "--rate", "1e9", "--controller", "ARSTC"],
    ["codegen", "--rate", "0.001"],
    ["requirements", "--target-me", "0.5", "--rates", "0.001"],
]


@pytest.mark.parametrize("fresh", [False, True], ids=["complete-directory", "no-directory"])
@pytest.mark.parametrize("command", REFUSED_LATE, ids=lambda c: c[0])
def test_a_refused_command_leaves_the_directory_as_it_was(tmp_path, command, fresh):
    out = tmp_path / "out"
    if not fresh:
        out.mkdir()
        (out / "result.csv").write_text("a,b\n1,2\n")
        (out / "MANIFEST.json").write_text(json.dumps(
            {"complete": True, "command": f"tceas-ctrl {command[0]} --out out",
             "files": ["result.csv"]}))
        before = _snapshot(out)
    quiet = [] if command[0] == "codegen" else ["--no-progress"]
    done = subprocess.run([sys.executable, "-m", "tceas_ctrl", *command, "--out", str(out),
                           *quiet], capture_output=True, text=True, timeout=120)
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr
    assert len(done.stderr.strip().splitlines()) == 1, done.stderr
    if fresh:
        assert not out.exists(), sorted(p.name for p in out.iterdir())
    else:
        assert _snapshot(out) == before             # still complete, byte for byte


def test_a_directory_another_command_wrote_is_refused_and_left(tmp_path):
    out = tmp_path / "out"
    out.mkdir()
    (out / "MANIFEST.json").write_text(json.dumps(
        {"complete": True, "command": "tceas-ctrl campaign spec.json --out out",
         "files": []}))
    before = _snapshot(out)
    done = subprocess.run([sys.executable, "-m", "tceas_ctrl", "reproduce", "--T", "0.1",
                           "--out", str(out), "--no-progress"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2
    assert done.stderr.strip().endswith("holds the output of another command (tceas-ctrl "
                                        "campaign): use another directory"), done.stderr
    assert _snapshot(out) == before


@pytest.mark.parametrize("content", ["", '{"complete": fal', "[1, 2]"],
                         ids=["empty", "cut", "not-an-object"])
def test_a_damaged_manifest_does_not_stop_a_campaign_resuming(tmp_path, reference, content):
    out = _copy(reference, tmp_path)
    lines = (out / "runs.csv").read_text().splitlines(keepends=True)
    (out / "runs.csv").write_text("".join(lines[:3]))          # two rows kept of ten
    (out / "MANIFEST.json").write_text(content)
    run_campaign(CampaignSpec.from_dict(SPEC), out, jobs=1, progress=False)
    assert _rows(out) == _rows(reference)
    assert json.loads((out / "MANIFEST.json").read_text())["complete"] is True


def test_a_runs_csv_that_is_a_directory_is_refused_by_name(tmp_path):
    out = tmp_path / "c"
    (out / "runs.csv").mkdir(parents=True)
    before = sorted(p.name for p in out.iterdir())
    with pytest.raises(SpecError, match=r"runs\.csv is not a file"):
        run_campaign(CampaignSpec.from_dict(SPEC), out, jobs=1, progress=False)
    assert sorted(p.name for p in out.iterdir()) == before


@pytest.mark.parametrize("manifest", ["", None], ids=["damaged-manifest", "no-manifest"])
def test_a_campaign_directory_without_a_sound_manifest_is_no_other_commands(
        tmp_path, reference, manifest):
    out = _copy(reference, tmp_path)
    if manifest is None:
        (out / "MANIFEST.json").unlink()
    else:
        (out / "MANIFEST.json").write_text(manifest)
    before = _snapshot(out)
    done = subprocess.run([sys.executable, "-m", "tceas_ctrl", "reproduce", "--T", "0.1",
                           "--out", str(out), "--no-progress"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 2
    assert "holds the output of another command (tceas-ctrl campaign)" in done.stderr
    assert _snapshot(out) == before


def test_a_damaged_manifest_beside_unknown_files_is_refused(tmp_path):
    from tceas_ctrl.outputs import prepare
    out = tmp_path / "out"
    out.mkdir()
    (out / "MANIFEST.json").write_text('{"complete": tr')
    (out / "theirs.csv").write_text("a\n")
    with pytest.raises(ValueError, match=r"MANIFEST\.json is not valid JSON .*, so which "
                                         r"command wrote its files cannot be told"):
        prepare(out, "tceas-ctrl reproduce")


def test_codegen_without_casadi_is_refused_in_one_line(tmp_path, monkeypatch, capsys):
    from tceas_ctrl import cli, symbolic
    monkeypatch.setattr(symbolic, "available", lambda: False)
    assert cli.main(["codegen", "--out", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err
    assert err.strip() == ("tceas-ctrl: error: codegen needs CasADi, which traces the "
                           "controller's kernels into the C code: pip install "
                           "'tceas-ctrl[fast]'")
    assert not (tmp_path / "out").exists()
