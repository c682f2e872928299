"""The lab's response times: from a slider change to updated plots, the linear panel, the start.

Run: ``python benchmarks/bench_lab.py [--repeat N]``. Needs the ``[lab]`` and
``[browser]`` extras and a chromium (``apt-get install -y chromium``) for the
browser figures; the model's figures need neither.

Targets (issue 22), on this 2-core machine with numba, cache warm:

* slider -> updated plots: <= 0.5 s for a 3 s continuous run, <= 1.5 s for a
  10 s road run and for a 10 s digital run at 10 kHz;
* the linear panel: <= 0.3 s;
* app start to first page: <= 5 s.

"Slider -> plots" is measured in the browser: a key press on the gain
slider, until the errors' plot holds the new run's data (the run, the
transfer and the page's update; Bokeh draws the canvas on its next frame).
The model's own share (:func:`~tceas_ctrl.lab.runs.run_setting`, then
:func:`~tceas_ctrl.lab.linear_panel.linear_view`) is printed beside it.
"""

import os
import shutil
import statistics
import subprocess
import sys
import time

from tceas_ctrl.lab.linear_panel import linear_view
from tceas_ctrl.lab.runs import run_setting
from tceas_ctrl.lab.settings import LabSettings

CASES = {
    "3 s continuous": LabSettings(T=3.0),
    "10 s road": LabSettings(T=10.0, disturbance="road"),
    "10 s digital, 10 kHz": LabSettings(T=10.0, implementation="digital"),
}
TARGETS = {"3 s continuous": 0.5, "10 s road": 1.5, "10 s digital, 10 kHz": 1.5}
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def _option(name, default, kind):
    return kind(sys.argv[sys.argv.index(name) + 1]) if name in sys.argv else default


def _best_median(values):
    return f"best {min(values):.3f} s, median {statistics.median(values):.3f} s"


def model_times(repeat):
    print("The model (no page): settings -> run, and the linear panel")
    for label, s in CASES.items():
        run_setting(s)                               # compiled and cached once
        runs = []
        for k in range(repeat):
            t = time.perf_counter()
            run_setting(s.replace(gain_scale=1.0 + 0.01 * (k + 1)))
            runs.append(time.perf_counter() - t)
        print(f"  run, {label}: {_best_median(runs)}")
    s = LabSettings()
    linear_view(s)
    warm, cold = [], []
    for k in range(repeat):
        t = time.perf_counter()
        linear_view(s.replace(T=5.0 + 0.1 * k))          # a new point, its critical rate kept
        warm.append(time.perf_counter() - t)
        t = time.perf_counter()
        linear_view(s.replace(gain_scale=1.0 + 0.01 * (k + 1)))   # new gains: a new bisection
        cold.append(time.perf_counter() - t)
    print(f"  linear panel, a new operating point: {_best_median(warm)} (target <= 0.3 s)")
    print(f"  linear panel, new gains (critical rate bisected again): {_best_median(cold)}")


def _serve(settings, port):
    code = ("import sys; from tceas_ctrl.lab import serve, LabSettings; "
            f"serve(port={port}, open_browser=False, settings=LabSettings(**{settings.to_dict()!r}),"
            " ready=lambda url: print('serving', url, flush=True))")
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    for line in proc.stdout:
        if line.startswith("serving"):
            return proc
    raise RuntimeError("the lab did not start")


def _wait_changed(page, last):
    page.wait_for_function(
        """(last) => { const s = Bokeh.documents[0].get_model_by_name('tceas-errors');
                       const z = s.data.z1h; return z.length > 0 && z[z.length - 1] !== last; }""",
        arg=last, timeout=60000, polling="raf")


def _last(page):
    return page.evaluate("() => { const z = Bokeh.documents[0].get_model_by_name("
                         "'tceas-errors').data.z1h; return z[z.length - 1]; }")


def browser_times(repeat):
    from playwright.sync_api import sync_playwright

    from tceas_ctrl.lab.server import free_port
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if chromium is None:
        print("no chromium: the browser figures are not measured")
        return
    print("In the browser (Debian chromium, headless, driven by Playwright)")
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium, args=ARGS)
        for label, s in CASES.items():
            port = free_port()
            start = time.perf_counter()
            proc = _serve(s, port)
            page = browser.new_page(viewport={"width": 1400, "height": 1000})
            page.goto(f"http://127.0.0.1:{port}/")
            page.wait_for_selector(".tceas-w-gain_scale .noUi-handle", timeout=60000)
            first_page = time.perf_counter() - start
            page.wait_for_function("() => { const d = window.Bokeh && Bokeh.documents[0];"
                                   " const s = d && d.get_model_by_name('tceas-errors');"
                                   " return s && s.data.z1h && s.data.z1h.length > 0; }",
                                   timeout=60000, polling="raf")
            first_data = time.perf_counter() - start
            handle = page.locator(".tceas-w-gain_scale .noUi-handle").first
            times = []
            for k in range(repeat):
                last = _last(page)
                handle.focus()
                t = time.perf_counter()
                page.keyboard.press("ArrowRight" if k % 2 == 0 else "ArrowLeft")
                _wait_changed(page, last)
                times.append(time.perf_counter() - t)
            ok = "within" if min(times) <= TARGETS[label] else "OVER"
            print(f"  slider -> plots, {label}: {_best_median(times)} "
                  f"({ok} the target of {TARGETS[label]} s)")
            print(f"  app start to first page ({label}): {first_page:.2f} s (target <= 5 s); "
                  f"with the first run's plots: {first_data:.2f} s")
            page.close()
            proc.terminate()
            proc.wait(30)
        browser.close()


def main():
    repeat = _option("--repeat", 5, int)
    print(f"bench_lab: {os.cpu_count()} cores, Python {sys.version.split()[0]}")
    model_times(repeat)
    browser_times(repeat)


if __name__ == "__main__":
    main()
