"""Signals to a campaign, then a rerun: nothing lost, nothing left running, nothing marked done.

A campaign is started as a user starts one (its own session, as a terminal
gives it), a signal is sent at a moment drawn for each case (after 1 to 6 rows,
then up to 0.3 s), and the command is run again. The invariants, after every fault:

* no process of the command outlives it (its session is empty);
* the directory is not marked complete unless it is complete;
* after the rerun, the rows equal an uninterrupted run's, as a set.
"""

import csv
import json
import os
import random
import signal
import subprocess
import sys
import time

import pytest

SPEC = {"draws": 8, "seed": 3, "T": 0.3, "controllers": ["ARSTC", "ARSC"],
        "reference": "positioning",
        "uncertain": {"plant.mh": {"dist": "uniform", "low": -0.1, "high": 0.1},
                      "road.seed": {"dist": "integers", "low": 0, "high": 100}}}


def _command(spec, out, executor):
    extra = {"jobs1": ["--jobs", "1"], "jobs2": ["--jobs", "2"],
             "dask": ["--scheduler", "local", "--jobs", "2"]}[executor]
    return [sys.executable, "-m", "tceas_ctrl", "campaign", str(spec), "--out", str(out),
            "--no-progress", *extra]


def _rows(out):
    path = out / "runs.csv"
    if not path.exists():
        return set()
    with open(path, newline="") as handle:
        return {tuple((k, v) for k, v in sorted(row.items()) if k != "wall_s")
                for row in csv.DictReader(handle)}


def _session_empty(pgid, wait=15.0):
    deadline = time.monotonic() + wait
    while time.monotonic() < deadline:
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.1)
    return False


@pytest.fixture(scope="module")
def spec(tmp_path_factory):
    path = tmp_path_factory.mktemp("spec") / "spec.json"
    path.write_text(json.dumps(SPEC))
    return path


@pytest.fixture(scope="module")
def reference(spec, tmp_path_factory):
    out = tmp_path_factory.mktemp("reference") / "c"
    done = subprocess.run(_command(spec, out, "jobs2"), capture_output=True, text=True,
                          timeout=600)
    assert done.returncode == 0, done.stderr
    rows = _rows(out)
    assert len(rows) == 2 * SPEC["draws"]
    return rows


@pytest.mark.parametrize("executor, signum, group", [
    ("jobs1", signal.SIGINT, True),
    ("jobs2", signal.SIGINT, True),
    ("dask", signal.SIGINT, True),
    ("jobs1", signal.SIGTERM, False),
    ("jobs2", signal.SIGKILL, False),
    ("jobs2", signal.SIGHUP, False),
], ids=["int-jobs1", "int-jobs2", "int-dask", "term-jobs1", "kill-jobs2", "hup-jobs2"])
def test_a_signal_then_a_rerun(spec, reference, executor, signum, group, tmp_path):
    if executor == "dask":
        pytest.importorskip("dask.distributed", reason="Dask is the [dask] extra")
    out = tmp_path / "c"
    proc = subprocess.Popen(_command(spec, out, executor), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    # a moment drawn for this case: after 1 to 6 rows, and up to 0.3 s more
    moment = random.Random(f"{executor}-{signum}-{group}")
    rows, extra = moment.randint(1, 6), moment.uniform(0.0, 0.3)
    deadline = time.monotonic() + 120
    while len(_rows(out)) < rows and proc.poll() is None and time.monotonic() < deadline:
        time.sleep(0.05)
    time.sleep(extra)
    if group:
        os.killpg(proc.pid, signum)            # a terminal's Ctrl-C reaches the whole group
    else:
        proc.send_signal(signum)               # kill PID: the main process alone
    _, err = proc.communicate(timeout=120)
    assert _session_empty(proc.pid), "a process of the command outlived it"
    manifest = json.loads((out / "MANIFEST.json").read_text())
    if len(_rows(out)) < len(reference):
        assert manifest["complete"] is False
    if signum in (signal.SIGINT, signal.SIGTERM) and proc.returncode != 0:
        assert proc.returncode == 130
        assert "Traceback" not in err and len(err.strip().splitlines()) <= 3, err
    again = subprocess.run(_command(spec, out, executor), capture_output=True, text=True,
                           timeout=600)
    assert again.returncode == 0, again.stderr
    assert _rows(out) == reference
    assert json.loads((out / "MANIFEST.json").read_text())["complete"] is True
