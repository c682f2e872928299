"""``tceas-ctrl lab``'s options, and the package's names."""

import importlib
import importlib.util
import socket
import sys

import pytest

import tceas_ctrl.lab
from tceas_ctrl.cli import main


def test_the_packages_names_are_the_functions():
    # no module is named as a function of the package (its import would rebind the name)
    for name in [*tceas_ctrl.lab.__all__, "app", "serve", "LabApp"]:
        assert importlib.util.find_spec(f"tceas_ctrl.lab.{name}") is None, name
    assert callable(tceas_ctrl.lab.headline) and callable(tceas_ctrl.lab.linear_view)
    assert tceas_ctrl.lab.headline.__module__ == "tceas_ctrl.lab.headlines"


def test_a_star_import_needs_no_panel():
    names = {}
    exec("from tceas_ctrl.lab import *", names)
    assert callable(names["run_setting"]) and "app" not in names


def test_app_is_the_function_or_says_what_to_install():
    try:
        import panel  # noqa: F401
    except ImportError:
        with pytest.raises(ImportError, match=r'pip install "tceas-ctrl\[lab\]"'):
            tceas_ctrl.lab.app
    else:
        importlib.import_module("tceas_ctrl.lab.page")     # the module of the same name
        assert callable(tceas_ctrl.lab.app) and tceas_ctrl.lab.app.__name__ == "app"


@pytest.mark.parametrize("argv, message", [
    (["--port", "0"], "argument --port: '0' is not allowed: must be a TCP port, 1 to 65535"),
    (["--port", "http"], "argument --port: invalid integer value: 'http'"),
    (["--controller", "ARSTC"], "--controller 'ARSTC' is not allowed: must be MODULE:FUNCTION"),
    (["--controller", "no_such_module_here:make"], "module 'no_such_module_here' cannot be"),
])
def test_bad_options_get_one_line(argv, message, capsys, monkeypatch):
    if "no_such" in argv[-1]:
        pytest.importorskip("panel", reason="the module is checked once Panel is found")
    with pytest.raises(SystemExit) if argv[0] == "--port" else _returns(2):
        code = main(["lab", "--no-browser", *argv])
        assert code == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err


class _returns:
    def __init__(self, code):
        self.code = code

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


def test_without_panel_it_says_what_to_install(monkeypatch, capsys):
    find_spec = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",            # Panel is not installed
                        lambda name, *a: None if name == "panel" else find_spec(name, *a))
    assert main(["lab", "--no-browser"]) == 2
    assert 'the lab needs Panel: pip install "tceas-ctrl[lab]"' in capsys.readouterr().err


def test_a_port_in_use_is_refused_with_its_number(capsys):
    pytest.importorskip("panel", reason="the lab needs the [lab] extra (Panel)")
    with socket.socket() as busy:
        busy.bind(("127.0.0.1", 0))
        busy.listen()
        port = busy.getsockname()[1]
        assert main(["lab", "--no-browser", "--port", str(port)]) == 2
    err = capsys.readouterr().err
    assert f"port {port}" in err and "Traceback" not in err


def test_ctrl_c_stops_the_server_cleanly(tmp_path):
    pytest.importorskip("panel", reason="the lab needs the [lab] extra (Panel)")
    import signal
    import subprocess
    proc = subprocess.Popen([sys.executable, "-m", "tceas_ctrl", "lab", "--no-browser"],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    for line in proc.stdout:
        if "serving" in line:
            break
    assert "serving http://127.0.0.1:" in line
    proc.send_signal(signal.SIGINT)
    out, _ = proc.communicate(timeout=30)
    assert proc.returncode == 0 and "tceas-ctrl lab: stopped" in out
    assert "Traceback" not in out, out
