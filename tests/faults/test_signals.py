"""Signals to the commands, then a rerun: nothing lost, nothing left running, nothing marked done.

Each command (``campaign``, ``reproduce``, ``digital``) is started as a user
starts one, in its own session as a terminal gives it. A signal goes to the main
process or to the whole group at a random moment: drawn on every test run,
between the moment the command has marked its directory incomplete (its
``MANIFEST.json`` exists) and the moment an uninterrupted run of the same
command ended. Then the command is run again. The invariants, after every fault:

* no process of the command outlives it (its session is empty);
* the directory is not marked complete unless it holds everything;
* SIGINT and SIGTERM end it with status 130 and a message of at most three
  lines, no traceback (or, if the signal came too late to matter, status 0);
* after the rerun, the data equal an uninterrupted run's: the campaign's rows
  as a set, the reproduction's tables and file list, the digital metrics.

The moments come from one seed per test session, printed in every failure.
``TCEAS_CTRL_FAULT_SEED=N`` replays a session's moments.

Before the manifest exists the command is still starting: a signal during its
imports is recorded and honoured after them (``parallel._in_foreign_code``,
tested in ``tests/test_cli_faults.py``); one before the command line is read ends in
Python's own ``KeyboardInterrupt``, and nothing is on disk yet. The user
guide says so.
"""

import csv
import json
import os
import random
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

SEED = int(os.environ.get("TCEAS_CTRL_FAULT_SEED") or random.SystemRandom().randrange(2**31))

SPEC = {"draws": 8, "seed": 3, "T": 0.3, "controllers": ["ARSTC", "ARSC"],
        "reference": "positioning",
        "uncertain": {"plant.mh": {"dist": "uniform", "low": -0.1, "high": 0.1},
                      "road.seed": {"dist": "integers", "low": 0, "high": 100}}}

# columns that measure the run rather than its result
_TIMINGS = {"wall_s"}


def _campaign(spec, out, executor):
    extra = {"jobs1": ["--jobs", "1"], "jobs2": ["--jobs", "2"],
             "dask": ["--scheduler", "local", "--jobs", "2"]}[executor]
    return ["campaign", str(spec), "--out", str(out), *extra]


def _reproduce(spec, out, executor):
    return ["reproduce", "--T", "0.5", "--out", str(out), "--jobs", executor[-1]]


def _digital(spec, out, executor):
    # one configuration on the paper's six runs: metrics.csv
    return ["digital", "--rate", "5000", "--gain-scale", "0.1", "--T", "0.5", "--out", str(out),
            "--jobs", executor[-1]]


def _csv_rows(path, tag=""):
    if not path.is_file():
        return set()
    with open(path, newline="") as handle:
        return {(tag, *((k, v) for k, v in sorted(row.items()) if k not in _TIMINGS))
                for row in csv.DictReader(handle)}


def _campaign_data(out):
    return _csv_rows(out / "runs.csv")


def _reproduce_data(out):
    data = {("files", tuple(_manifest(out).get("files", ())))}
    for path in sorted(out.glob("*.csv")):
        data |= _csv_rows(path, path.name)
    return data


def _digital_data(out):
    return _csv_rows(out / "metrics.csv")


COMMANDS = {"campaign": (_campaign, _campaign_data),
            "reproduce": (_reproduce, _reproduce_data),
            "digital": (_digital, _digital_data)}


def _argv(command, spec, out, executor):
    return [sys.executable, "-m", "tceas_ctrl", *COMMANDS[command][0](spec, out, executor),
            "--no-progress"]


def _manifest(out):
    path = out / "MANIFEST.json"
    return json.loads(path.read_text()) if path.is_file() else {}


def _session_empty(pgid, wait=15.0):
    deadline = time.monotonic() + wait
    while time.monotonic() < deadline:
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.1)
    return False


def _started(out, proc, timeout=120):
    """Wait until the command has written its manifest; the time it did, or None if it ended."""
    deadline = time.monotonic() + timeout
    while not (out / "MANIFEST.json").is_file():
        if proc.poll() is not None or time.monotonic() > deadline:
            return None
        time.sleep(0.02)
    return time.monotonic()


@pytest.fixture(scope="module")
def spec(tmp_path_factory):
    path = tmp_path_factory.mktemp("spec") / "spec.json"
    path.write_text(json.dumps(SPEC))
    return path


@pytest.fixture(scope="module")
def references(spec, tmp_path_factory):
    """Each command run once without a fault: its data and how long it worked, per executor."""
    found = {}

    def reference(command, executor):
        key = (command, "jobs2" if executor == "dask" else executor)
        if key not in found:
            out = tmp_path_factory.mktemp("reference") / command
            proc = subprocess.Popen(_argv(command, spec, out, key[1]), stdout=subprocess.PIPE,
                                    stderr=subprocess.PIPE, text=True)
            began = _started(out, proc)
            _, err = proc.communicate(timeout=600)
            assert proc.returncode == 0 and began is not None, err
            assert _manifest(out)["complete"] is True
            found[key] = COMMANDS[command][1](out), time.monotonic() - began
        return found[key]
    return reference


CASES = [
    # command, executor, signal, to the group (a terminal's Ctrl-C) or the main process alone
    ("campaign", "jobs1", signal.SIGINT, True),
    ("campaign", "jobs2", signal.SIGINT, True),
    ("campaign", "dask", signal.SIGINT, True),
    ("campaign", "jobs1", signal.SIGTERM, False),
    ("campaign", "dask", signal.SIGTERM, True),
    ("campaign", "jobs2", signal.SIGKILL, False),
    ("campaign", "dask", signal.SIGKILL, False),     # its workers notice within seconds
    ("campaign", "jobs2", signal.SIGHUP, False),
    ("reproduce", "jobs2", signal.SIGINT, True),
    ("reproduce", "jobs1", signal.SIGTERM, False),
    ("reproduce", "jobs2", signal.SIGKILL, False),
    ("reproduce", "jobs2", signal.SIGHUP, True),
    ("digital", "jobs1", signal.SIGINT, True),
    ("digital", "jobs2", signal.SIGTERM, False),
    ("digital", "jobs2", signal.SIGKILL, False),
    ("digital", "jobs1", signal.SIGHUP, False),
]


def _case_id(case):
    command, executor, signum, group = case
    return f"{command}-{signal.Signals(signum).name[3:].lower()}-{executor}" + (
        "-group" if group else "")


@pytest.mark.parametrize("command, executor, signum, group", CASES,
                         ids=[_case_id(case) for case in CASES])
def test_a_signal_then_a_rerun(spec, references, command, executor, signum, group, tmp_path):
    if executor == "dask":
        pytest.importorskip("dask.distributed", reason="Dask is the [dask] extra")
    reference, span = references(command, executor)
    case = _case_id((command, executor, signum, group))
    after = random.Random(f"{SEED}-{case}").uniform(0.0, span)
    replay = f"[{case}: {after:.2f} s after the manifest; TCEAS_CTRL_FAULT_SEED={SEED} replays]"
    out = tmp_path / "out"
    proc = subprocess.Popen(_argv(command, spec, out, executor), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    began = _started(out, proc)
    assert began is not None, f"the command ended before its manifest {replay}"
    time.sleep(max(0.0, began + after - time.monotonic()))
    try:
        if group:
            os.killpg(proc.pid, signum)        # a terminal's Ctrl-C reaches the whole group
        else:
            proc.send_signal(signum)           # kill PID: the main process alone
    except ProcessLookupError:
        pass                                   # it had ended: the checks below still hold
    _, err = proc.communicate(timeout=120)
    assert _session_empty(proc.pid), f"a process of the command outlived it {replay}"
    data = COMMANDS[command][1](Path(out))
    if _manifest(out).get("complete"):
        # the signal came after the work: the data are whole, and a stop it could still
        # catch says the work was done (status 0); SIGKILL and SIGHUP end it anyhow
        assert data == reference, f"marked complete early {replay}"
        assert proc.returncode == 0 or signum in (signal.SIGKILL, signal.SIGHUP), (
            f"status {proc.returncode} with the directory complete {replay}: {err}")
    if signum in (signal.SIGINT, signal.SIGTERM):
        assert proc.returncode in (0, 130), f"status {proc.returncode} {replay}: {err}"
        assert "Traceback" not in err and len(err.strip().splitlines()) <= 3, f"{replay}: {err}"
    again = subprocess.run(_argv(command, spec, out, executor), capture_output=True,
                           text=True, timeout=600)
    assert again.returncode == 0, f"{replay}: {again.stderr}"
    assert COMMANDS[command][1](out) == reference, f"the rerun's data differ {replay}"
    assert _manifest(out)["complete"] is True, replay
