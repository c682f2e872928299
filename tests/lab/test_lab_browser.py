"""The lab in a real browser: Debian's chromium driven by Playwright.

Starts ``tceas-ctrl lab`` as a user does, loads the page, moves the gain
slider and the controller selector, and checks that the metrics text and the
plot data are those the Python API gives for the same setting; that an
unstable setting shows its cause; that two sessions are independent; and
that the browser console has no error. A screenshot is saved in the test's
output directory.

Needs the ``[lab]`` extra, Playwright for Python and a chromium
(``apt-get install -y chromium``; ``.ci/run`` installs both); skips, saying
which is missing, without them. Playwright's own browser download is not
used: the system chromium is launched through ``executable_path``.
"""

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("panel", reason="the lab needs the [lab] extra (Panel)")
sync_api = pytest.importorskip("playwright.sync_api",
                               reason="the browser tests need Playwright (pip install playwright)")

from tceas_ctrl.lab.page import format_metric  # noqa: E402
from tceas_ctrl.lab.runs import run_setting  # noqa: E402
from tceas_ctrl.lab.server import free_port  # noqa: E402
from tceas_ctrl.lab.settings import LabSettings  # noqa: E402

CHROMIUM = next((p for p in (os.environ.get("TCEAS_CTRL_CHROMIUM"), shutil.which("chromium"),
                             shutil.which("chromium-browser")) if p), None)
if CHROMIUM is None and os.environ.get("TCEAS_CTRL_REQUIRE_BROWSER"):
    raise RuntimeError("TCEAS_CTRL_REQUIRE_BROWSER is set (.ci/run) and no chromium is found: "
                       "apt-get install -y chromium")
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="no chromium on this machine "
                                "(apt-get install -y chromium; .ci/run installs it)")

# as root in a container, with the machine's network closed (no background connections)
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]
TESTS = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def server():
    port = free_port()
    env = {**os.environ, "PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen(
        [sys.executable, "-m", "tceas_ctrl", "lab", "--no-browser", "--port", str(port),
         "--controller", "user_controllers:make_pd"],
        cwd=TESTS, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    line = ""
    for line in proc.stdout:                       # the URL, once it listens
        if "serving" in line:
            break
    else:
        pytest.fail(f"tceas-ctrl lab did not start: {line}")
    assert re.search(rf"serving http://127\.0\.0\.1:{port}/ \(Ctrl-C stops it\)", line)
    yield f"http://127.0.0.1:{port}/"
    proc.terminate()
    out, _ = proc.communicate(timeout=30)
    assert proc.returncode == 0, out               # SIGTERM stops it cleanly
    assert "Traceback" not in out, out


@pytest.fixture(scope="module")
def browser():
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        yield b
        b.close()


def _open(browser, url):
    page = browser.new_page(viewport={"width": 1400, "height": 1000})
    page.messages = []
    page.on("console", lambda m: page.messages.append((m.type, m.text)))
    page.on("pageerror", lambda e: page.messages.append(("pageerror", str(e))))
    page.goto(url)
    _wait_data(page, 6001)
    return page


def _source(page, name, column):
    return np.array(page.evaluate(
        "([name, column]) => Array.from(Bokeh.documents[0].get_model_by_name(name).data[column])",
        [name, column]), dtype=float)


def _wait_data(page, size=None, differs_from=None):
    """Until the errors' plot has `size` points, or data other than `differs_from`."""
    page.wait_for_function(
        """([size, first]) => {
            const d = window.Bokeh && Bokeh.documents[0];
            const s = d && d.get_model_by_name('tceas-errors');
            if (!s || !s.data.z1h) return false;
            const z = s.data.z1h;
            if (size !== null && z.length !== size) return false;
            return first === null || (z.length > 0 && z[z.length - 1] !== first);
        }""", arg=[size, differs_from], timeout=30000, polling=100)


def _headline(page):
    return page.locator(".tceas-headline").first.inner_text()


def _metric_cells(page):
    return page.locator(".tceas-metrics-table tr").nth(1).locator("td").all_inner_texts()


def _expected_cells(run):
    return [run.controller, run.status] + [format_metric(run.metrics[a][m]) for a in "ha"
                                           for m in ("Me", "Ae", "Se")]


def test_the_page_moves_with_its_widgets(server, browser, tmp_path):
    page = _open(browser, server)
    first = LabSettings()
    assert _metric_cells(page) == _expected_cells(run_setting(first))
    np.testing.assert_allclose(_source(page, "tceas-errors", "z1h"),
                               run_setting(first).signals["z1h"], rtol=1e-12, atol=0)
    assert _headline(page).startswith("ARSTC: Me ")

    # the gain slider, one step up the ladder (1 -> 1.5), as a keyboard user moves it
    last = float(_source(page, "tceas-errors", "z1h")[-1])
    page.locator(".tceas-w-gain_scale .noUi-handle").first.focus()
    page.keyboard.press("ArrowRight")
    _wait_data(page, differs_from=last)
    run = run_setting(first.replace(gain_scale=1.5))
    np.testing.assert_allclose(_source(page, "tceas-errors", "z1h"), run.signals["z1h"],
                               rtol=1e-12, atol=0)
    page.wait_for_selector(f"text={format_metric(run.metrics['h']['Me'])}", timeout=10000)
    assert _metric_cells(page) == _expected_cells(run)

    # the controller selector
    page.locator(".tceas-w-controller select").first.select_option("ARSC")
    page.wait_for_selector(".tceas-metrics-table td.tceas-0 >> text=ARSC", timeout=30000)
    arsc = run_setting(first.replace(gain_scale=1.5, controller="ARSC"))
    assert _metric_cells(page) == _expected_cells(arsc)
    assert _headline(page).startswith("ARSC: Me ")
    assert "user_controllers:make_pd" in page.locator(
        ".tceas-w-controller select").first.inner_text()
    page.screenshot(path=str(tmp_path / "lab.png"), full_page=True)
    assert (tmp_path / "lab.png").stat().st_size > 10000
    errors = [m for m in page.messages if m[0] in ("error", "pageerror")]
    assert errors == []
    page.close()


def test_an_unstable_setting_shows_its_cause_and_the_page_goes_on(server, browser, tmp_path):
    page = _open(browser, server)
    page.locator(".tceas-w-implementation button", has_text="digital").first.click()
    page.wait_for_selector(".tceas-w-rate .noUi-handle", state="visible")
    page.locator(".tceas-w-rate .noUi-handle").first.focus()
    page.keyboard.press("Home")                        # the lowest rate: 1000 Hz
    page.wait_for_selector(".tceas-headline >> text=/below the critical rate \\(1000 Hz/",
                           timeout=30000)
    assert "unstable" in _headline(page)
    page.screenshot(path=str(tmp_path / "lab_unstable.png"), full_page=True)
    page.keyboard.press("End")                         # 40 kHz: stable again
    page.wait_for_selector(".tceas-headline >> text=/above the critical rate/", timeout=30000)
    assert [m for m in page.messages if m[0] in ("error", "pageerror")] == []
    page.close()


def test_two_sessions_share_no_state(server, browser):
    one, two = _open(browser, server), _open(browser, server)
    last = float(_source(one, "tceas-errors", "z1h")[-1])
    one.locator(".tceas-w-gain_scale .noUi-handle").first.focus()
    one.keyboard.press("ArrowLeft")                    # 1 -> 0.7 in the first session only
    _wait_data(one, differs_from=last)
    two.wait_for_timeout(500)
    np.testing.assert_allclose(_source(two, "tceas-errors", "z1h"),
                               run_setting(LabSettings()).signals["z1h"], rtol=1e-12, atol=0)
    np.testing.assert_allclose(_source(one, "tceas-errors", "z1h"),
                               run_setting(LabSettings(gain_scale=0.7)).signals["z1h"],
                               rtol=1e-12, atol=0)
    one.close(), two.close()
