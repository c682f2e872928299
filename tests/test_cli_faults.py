"""The command line under bad values and interruptions: one-line errors, no orphans."""

import json
import os
import signal
import subprocess
import sys
import time

import pytest


def _cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "tceas_ctrl", *args], capture_output=True,
                          text=True, timeout=120, cwd=cwd)


@pytest.mark.parametrize("args, message", [
    (["reproduce", "--T", "200"], "--T 200.0 is not allowed: must be <= 100 s"),
    (["reproduce", "--T", "5.0005"], "whole multiple of the 1 ms output grid"),
    (["reproduce", "--T", "inf"], "--T: 'inf' is not allowed"),
    (["reproduce", "--T", "0.001"], r"--T 0.001 is not allowed: must be >= 0.1 s"),
    (["reproduce", "--T", "2", "--calibrated"], "--calibrated with --T 2 is not allowed"),
    (["linear-report", "--config", "missing.json"], "--config 'missing.json' is not allowed"),
    (["digital", "--rate", "1e-9"], "DigitalParams.rate = 1e-09 is not allowed"),
    (["campaign", "--draws", "1", "--T", "0.0105"], "T a whole multiple of dt"),
    (["digital", "--T", "0.001", "--rate", "10000"], "--T 0.001 is not allowed: must be >= 0.1"),
    (["linear-report", "--config", "cfg.toml"], "config 'cfg.toml' is not allowed: the config "
                                                "is a JSON file"),
    (["linear-report", "--config", "bad.json"], "config 'bad.json' is not valid JSON: "),
])
def test_bad_values_give_one_line_and_status_2(tmp_path, args, message):
    (tmp_path / "cfg.toml").write_text('controller = "ARSC"\n')
    (tmp_path / "bad.json").write_text('{"points": [[0.1, 0.6, 0, 0]')
    done = _cli(*args, "--out", str(tmp_path / "out"), cwd=tmp_path)
    assert done.returncode == 2, done.stderr
    assert "Traceback" not in done.stderr
    # argparse's own checks say "tceas-ctrl <command>: error:", ours "tceas-ctrl: error:"
    assert "error:" in done.stderr and message in done.stderr


def test_an_existing_file_as_out_is_refused(tmp_path):
    target = tmp_path / "file"
    target.write_text("x")
    done = _cli("reproduce", "--out", str(target))
    assert done.returncode == 2 and "it is an existing file" in done.stderr
    assert "Traceback" not in done.stderr


def test_debug_shows_the_traceback(tmp_path):
    done = _cli("--debug", "reproduce", "--T", "200", "--out", str(tmp_path / "o"))
    assert done.returncode != 0 and "Traceback" in done.stderr


def _children_of(pid):
    """PIDs whose parent is `pid` (read from /proc)."""
    found = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as f:
                    if int(f.read().rsplit(")", 1)[1].split()[1]) == pid:
                        found.append(int(entry))
            except OSError:
                continue
    return found


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="needs /proc to list child processes")
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_an_interrupted_reproduction_stops_and_is_marked_incomplete(tmp_path, sig):
    out = tmp_path / "out"
    # as from a terminal: a background job of a shell (a CI script run with `&`) starts with
    # SIGINT ignored, which Python then keeps, so Ctrl-C would not reach it at all
    proc = subprocess.Popen([sys.executable, "-m", "tceas_ctrl", "reproduce", "--out", str(out),
                             "--T", "10", "--jobs", "2", "--no-progress"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 60
    while not _children_of(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.1)
    workers = _children_of(proc.pid)
    assert workers, "the reproduction started no worker"
    time.sleep(1.0)
    proc.send_signal(sig)
    start = time.monotonic()
    _, err = proc.communicate(timeout=30)
    took = time.monotonic() - start
    assert took < 5.0, f"stopping took {took:.1f} s; stderr: {err[-2000:]}"
    assert proc.returncode == 130, err
    assert "interrupted" in err and "Traceback" not in err
    time.sleep(0.5)
    alive = [w for w in workers if os.path.exists(f"/proc/{w}")
             and open(f"/proc/{w}/stat").read().rsplit(")", 1)[1].split()[0] != "Z"]
    assert alive == []
    manifest = json.loads((out / "MANIFEST.json").read_text())
    assert manifest["complete"] is False


def test_a_finished_directory_is_marked_complete(tmp_path):
    from tceas_ctrl.cli import main
    out = tmp_path / "digital"
    assert main(["digital", "--out", str(out), "--rate", "5000", "--gain-scale", "0.1",
                 "--controller", "ARC", "--reference", "positioning", "--T", "0.1",
                 "--no-progress"]) == 0
    manifest = json.loads((out / "MANIFEST.json").read_text())
    assert manifest["complete"] is True and manifest["files"] == ["metrics.csv"]


def test_pool_workers_keep_one_blas_thread():
    """Workers fill the cores; a BLAS pool per worker made road runs 2.7 times slower."""
    from tceas_ctrl.parallel import run_many, worker_pool
    with worker_pool(2) as pool:
        counts = run_many(_blas_threads, [0, 1], pool, 2)
    assert counts == [1, 1]


def _blas_threads(_):
    from threadpoolctl import threadpool_info
    return max(info["num_threads"] for info in threadpool_info() if info["user_api"] == "blas")


def test_the_interruption_message_is_on_its_own_line_and_says_what_is_on_disk(tmp_path,
                                                                              monkeypatch,
                                                                              capsys):
    from tceas_ctrl import cli

    def interrupted(args, command):
        raise KeyboardInterrupt
    monkeypatch.setitem(cli._COMMANDS, "linear-report", (cli._linear_parser, interrupted))
    assert cli.main(["linear-report", "--out", str(tmp_path / "never")]) == 130
    err = capsys.readouterr().err
    assert err.startswith("\ntceas-ctrl: interrupted (Ctrl-C); the workers are stopped; "
                          "no output directory was written")
    assert "()" not in err
    (tmp_path / "there").mkdir()
    assert cli.main(["linear-report", "--out", str(tmp_path / "there")]) == 130
    assert "nothing was marked in " in capsys.readouterr().err      # stopped before prepare
    (tmp_path / "there" / "MANIFEST.json").write_text('{"complete": false}')
    assert cli.main(["linear-report", "--out", str(tmp_path / "there")]) == 130
    assert "there is marked incomplete in its MANIFEST.json" in capsys.readouterr().err
    (tmp_path / "there" / "MANIFEST.json").write_text('{"complete": true}')
    assert cli.main(["linear-report", "--out", str(tmp_path / "there")]) == 130
    assert "there is as it was: complete, from an earlier run" in capsys.readouterr().err


def _alive(pid):
    """Whether `pid` runs (a zombie is not running)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGHUP], ids=["SIGKILL", "SIGHUP"])
def test_the_workers_die_with_the_command_however_it_dies(tmp_path, sig):
    proc = subprocess.Popen([sys.executable, "-m", "tceas_ctrl", "campaign", "--out",
                             str(tmp_path / "out"), "--draws", "40", "--T", "2", "--jobs", "2",
                             "--no-progress"], stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    workers, deadline = [], time.monotonic() + 60
    while len(workers) < 2 and time.monotonic() < deadline:
        time.sleep(0.2)
        workers = [p for p in _children_of(proc.pid) if _alive(p)]
    assert len(workers) >= 2, "the campaign started no workers"
    proc.send_signal(sig)            # the command alone, not its group
    proc.wait(timeout=30)
    deadline = time.monotonic() + 10
    while any(_alive(p) for p in workers) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not [p for p in workers if _alive(p)], "workers outlived the command"


@pytest.mark.skipif(not os.path.isdir("/proc"), reason="needs /proc")
def test_sigterm_with_one_job_stops_the_campaign_and_is_no_runs_failure(tmp_path):
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "tceas_ctrl", "campaign", "--out", str(out),
                             "--draws", "20", "--T", "2", "--jobs", "1", "--no-progress"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 90
    runs = out / "runs.csv"
    while time.monotonic() < deadline and not (
            runs.is_file() and runs.read_text().count("\n") >= 2):
        time.sleep(0.1)                     # the header and a first row: it is running
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130, err
    assert "Interrupted" not in runs.read_text()       # not recorded as a run's failure
    assert json.loads((out / "MANIFEST.json").read_text())["complete"] is False


@pytest.mark.filterwarnings("ignore::pytest.PytestUnraisableExceptionWarning")
def test_a_signal_swallowed_by_a_finalizer_still_stops_the_command():
    import gc
    import weakref

    from tceas_ctrl.parallel import Interrupted, check_interrupted, terminate_as_interrupt

    class Thing:
        pass
    with terminate_as_interrupt():
        thing = Thing()
        # the handler's exception is raised inside the finalizer, where Python drops it
        weakref.finalize(thing, os.kill, os.getpid(), signal.SIGTERM)
        del thing
        gc.collect()
        time.sleep(0.05)
        with pytest.raises(Interrupted, match="terminated"):
            check_interrupted()          # the waiting loops ask, and stop all the same
    check_interrupted()                  # outside the block: nothing pending


def test_a_foreign_block_with_too_few_outputs_is_named_with_the_time():
    import control as ct
    import numpy as np

    import tceas_ctrl as tc
    from tceas_ctrl.errors import SimulationError
    bad = ct.nlsys(None, lambda t, x, u, p: np.zeros(3) if t > 0.01 else np.zeros(4),
                   inputs=0, outputs=["dh", "da", "fc", "fs"], name="mydist")
    with pytest.raises(SimulationError, match=r"block 'mydist': its output function returned 3 "
                       r"values at t = 0\.01\d* s, for 4 outputs \(dh, da, fc, fs\)"):
        tc.simulate(tc.closed_loop("ARSTC", "positioning", bad), T=0.2)


def test_a_signal_during_an_import_is_recorded_and_honoured_after_it(tmp_path, monkeypatch):
    import importlib

    from tceas_ctrl.parallel import Interrupted, check_interrupted, terminate_as_interrupt
    # a module whose import is hit by SIGTERM, as a C extension's initialization was
    (tmp_path / "slow_to_import.py").write_text(
        "import os, signal, time\n"
        "os.kill(os.getpid(), signal.SIGTERM)\n"
        "time.sleep(0.05)\n"
        "IMPORTED = True\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    with terminate_as_interrupt():
        module = importlib.import_module("slow_to_import")      # not cut short
        assert module.IMPORTED
        with pytest.raises(Interrupted, match="terminated"):
            check_interrupted()


def test_a_stop_asked_for_and_dropped_keeps_the_directory_incomplete(tmp_path):
    from tceas_ctrl import outputs
    from tceas_ctrl.parallel import _REQUESTED, Interrupted, terminate_as_interrupt
    with terminate_as_interrupt():
        out = outputs.prepare(tmp_path / "out", "tceas-ctrl reproduce")
        _REQUESTED.append(signal.SIGTERM)     # a signal whose exception a callback dropped
        with pytest.raises(Interrupted):
            outputs.finish(out, [])
    assert json.loads((out / "MANIFEST.json").read_text())["complete"] is False
    outputs._release(out)


def test_a_signal_inside_a_finalizer_is_recorded_not_raised_there():
    import gc

    from tceas_ctrl.parallel import Interrupted, check_interrupted, terminate_as_interrupt

    class Thing:
        def __del__(self):
            os.kill(os.getpid(), signal.SIGTERM)   # as llvmlite's finalizers meet it
            time.sleep(0.02)
    with terminate_as_interrupt():
        thing = Thing()
        del thing
        gc.collect()
        with pytest.raises(Interrupted, match="terminated"):
            check_interrupted()            # honoured at the next check, with no traceback
