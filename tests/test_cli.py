"""The command line and the package's lazy top level: what they import, what they expose."""

import json
import subprocess
import sys

import pytest

import tceas_ctrl as tc

HEAVY = ("control", "scipy", "numpy", "matplotlib")


def _python(code):
    """Run `code` in a fresh interpreter; return its stdout."""
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_importing_the_cli_imports_nothing_heavy():
    loaded = json.loads(_python(
        "import json, sys; import tceas_ctrl.cli; "
        f"print(json.dumps([m for m in {HEAVY!r} if m in sys.modules]))"))
    assert loaded == []


def test_help_imports_nothing_heavy():
    loaded = json.loads(_python(
        "import contextlib, io, json, sys; from tceas_ctrl.cli import main\n"
        "with contextlib.redirect_stdout(io.StringIO()) as text:\n"
        "    try:\n"
        "        main(['--help'])\n"
        "    except SystemExit as exc:\n"
        "        assert exc.code == 0, exc.code\n"
        "assert 'reproduce' in text.getvalue()\n"
        f"print(json.dumps([m for m in {HEAVY!r} if m in sys.modules]))"))
    assert loaded == []


@pytest.mark.parametrize("command", [["-m", "tceas_ctrl", "--help"],
                                     ["-m", "tceas_ctrl", "reproduce", "--help"],
                                     ["-m", "tceas_ctrl", "digital", "--help"]])
def test_help_runs(command):
    done = subprocess.run([sys.executable, *command], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("usage: tceas-ctrl")


def test_the_lazy_package_exposes_every_name_in_a_fresh_interpreter():
    found = json.loads(_python(
        "import json, tceas_ctrl as tc\n"
        "print(json.dumps({n: type(getattr(tc, n)).__name__ for n in tc.__all__}))"))
    assert sorted(found) == sorted(tc.__all__)
    assert {found[n] for n in ("blocks", "laws", "model", "signals")} == {"module"}


def test_the_lazy_names_are_the_submodules_objects():
    from tceas_ctrl import metrics, params, simulation, wiring
    assert tc.closed_loop is wiring.closed_loop and tc.LOOP_OUTPUTS is wiring.LOOP_OUTPUTS
    assert tc.simulate is simulation.simulate and tc.DEFAULT_SOLVER is simulation.DEFAULT_SOLVER
    assert tc.PlantParams is params.PlantParams and tc.THETA_NAMES is params.THETA_NAMES
    assert tc.tracking_metrics is metrics.tracking_metrics
    assert tc.metrics is metrics and tc.params is params       # submodules as attributes
    assert isinstance(tc.__version__, str) and tc.__version__


def test_dir_and_star_import_and_unknown_names():
    assert set(tc.__all__) | {"metrics", "params", "simulation", "wiring",
                              "__version__"} <= set(dir(tc))
    namespace = {}
    exec("from tceas_ctrl import *", namespace)
    assert set(tc.__all__) <= set(namespace)
    with pytest.raises(AttributeError, match="has no attribute 'no_such_name'"):
        tc.no_such_name
    with pytest.raises(ImportError):
        exec("from tceas_ctrl import no_such_name", {})


def test_digital_one_configuration_writes_metrics(tmp_path, capsys):
    from tceas_ctrl.cli import main
    code = main(["digital", "--out", str(tmp_path), "--rate", "5000", "--encoder-bits", "18",
                 "--velocity", "observer", "--gain-scale", "0.1", "--controller", "ARC",
                 "--reference", "servo", "--voltage-limit", "300", "900", "--delay-samples",
                 "1", "--T", "0.2", "--no-progress", "--no-road"])
    assert code == 0
    import csv
    with open(tmp_path / "metrics.csv", newline="") as f:
        reader = csv.DictReader(f)
        rows = list(reader)
    assert reader.fieldnames == ["controller", "reference", "axis", "Me", "Ae", "Se", "umax",
                                 "saturated_fraction", "status", "peak_command", "cause"]
    # 5 kHz with a sample of delay and an observer at these gains: the azimuth's voltage
    # bangs between its +-900 V limits (its command reaches tens of kV): not ok
    assert [(r["controller"], r["reference"], r["axis"], r["status"]) for r in rows] == [
        ("ARC", "servo", "h", "limit-cycle"), ("ARC", "servo", "a", "limit-cycle")]
    assert float(rows[1]["peak_command"]) > 10 * 900.0
    assert float(rows[0]["umax"]) <= 300.0 and float(rows[1]["umax"]) <= 900.0
    assert "metrics.csv" in capsys.readouterr().out


def test_digital_unstable_configuration_is_reported_not_raised(tmp_path, capsys):
    from tceas_ctrl.cli import main
    code = main(["digital", "--out", str(tmp_path), "--rate", "1000", "--controller",
                 "ARSTC", "--reference", "positioning", "--T", "0.5", "--no-progress"])
    assert code == 0
    err = capsys.readouterr().err
    assert "ARSTC positioning: unstable: sampled simulation" in err
    assert ",unstable," in (tmp_path / "metrics.csv").read_text()


@pytest.mark.parametrize("args, message", [
    (["--rate", "0"], "argument --rate: '0' is not allowed: must be a finite number > 0"),
    (["--rate", "inf"], "argument --rate: 'inf' is not allowed"),
    (["--rate", "5000", "--T", "0.1005"], "--T 0.1005 is not allowed: must be a whole "
                                          "multiple of the 1 ms output grid"),
    (["--rate", "5", "--T", "0.1"], "--T 0.1 is not allowed: shorter than one sample"),
    (["--rate", "5000", "--T", "0.01"], "--T 0.01 is not allowed: must be >= 0.1 s"),
    (["--encoder-bits", "0"], "argument --encoder-bits: '0' is not allowed: must be >= 1"),
    (["--delay-samples", "-1"], "argument --delay-samples: '-1' is not allowed: must be >= 0"),
    (["--voltage-limit", "0", "10"], "argument --voltage-limit: '0' is not allowed"),
    (["--encoder-bits", "40"], "DigitalParams.encoder_bits = 40 is not allowed"),
])
def test_digital_bad_values_exit_2(tmp_path, capsys, args, message):
    from tceas_ctrl.cli import main
    try:
        code = main(["digital", "--out", str(tmp_path), *args, "--no-progress"])
    except SystemExit as exc:
        code = exc.code
    assert code == 2
    assert message in capsys.readouterr().err


def test_your_controller_is_found_in_the_directory_the_command_runs_in(tmp_path):
    # as the tceas-ctrl script runs: its own directory first on sys.path, not the cwd
    (tmp_path / "bin").mkdir()
    (tmp_path / "bin" / "tceas_script.py").write_text(
        "import sys\nfrom tceas_ctrl.cli import main\nsys.exit(main(sys.argv[1:]))\n")
    work = tmp_path / "work"
    work.mkdir()
    (work / "mine.py").write_text(
        "from tceas_ctrl.blocks import REFERENCE_SIGNALS, user_block\n"
        "def pd(t, x, u, p, xp):\n"
        "    return (8e4 * (u[0] - u[6]) + 2.6e3 * (u[2] - u[8]) + 42.9,\n"
        "            2.5e6 * (u[1] - u[7]) + 8.3e4 * (u[3] - u[9]))\n"
        "def make(digital):\n"
        "    return user_block(output=pd, inputs=REFERENCE_SIGNALS + ('qh_meas', 'qa_meas',\n"
        "                      'wh_est', 'wa_est'), outputs=('uh_cmd', 'ua_cmd'),\n"
        "                      role='controller', name='mine', dt=digital.Ts)\n")
    done = subprocess.run([sys.executable, str(tmp_path / "bin" / "tceas_script.py"), "digital",
                           "--out", str(tmp_path / "out"), "--T", "0.1", "--no-road",
                           "--controller", "mine:make", "--reference", "positioning",
                           "--no-progress"], cwd=work, capture_output=True, text=True,
                          timeout=300)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "out" / "metrics.csv").read_text().count("mine:make,positioning") == 2
    missing = subprocess.run([sys.executable, str(tmp_path / "bin" / "tceas_script.py"),
                              "digital", "--out", str(tmp_path / "out2"), "--T", "0.1",
                              "--controller", "nowhere:make", "--no-progress"], cwd=work,
                             capture_output=True, text=True, timeout=300)
    assert missing.returncode == 2
    assert "module 'nowhere' cannot be imported" in missing.stderr
    assert len(missing.stderr.strip().splitlines()) == 1


def test_the_printed_file_count_is_what_the_directory_holds(tmp_path, capsys):
    from tceas_ctrl.cli import main
    config = tmp_path / "config.json"
    config.write_text(json.dumps({"points": [[0.1, 0.6, 0.0, 0.0]], "qh_grid": [0.1],
                                  "speeds": [0.0]}))
    out = tmp_path / "out"
    assert main(["linear-report", "--out", str(out), "--config", str(config),
                 "--no-progress"]) == 0
    printed = capsys.readouterr().out
    count = int(printed.split("wrote ")[1].split(" files")[0])
    assert "files and MANIFEST.json" in printed
    # and the hidden lock file every writing command holds (tceas_ctrl.outputs.LOCK)
    assert count + 1 == len([p for p in out.iterdir() if p.name != ".lock"])
    assert (out / ".lock").is_file()


def test_a_value_that_is_not_a_number_is_named_plainly(capsys):
    from tceas_ctrl.cli import main
    with pytest.raises(SystemExit):
        main(["campaign", "--out", "x", "--draws", "abc"])
    err = capsys.readouterr().err
    assert "argument --draws: invalid integer value: 'abc'" in err and "_positive" not in err
