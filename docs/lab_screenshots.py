"""Take the docs' and README's screenshots of the lab from the running app.

Run from the repository's root: ``python docs/lab_screenshots.py``. Starts
``tceas-ctrl lab``, drives it in Debian's chromium with Playwright (the
``[lab,browser]`` extras) and writes ``docs/_static/lab_*.png``:

* ``lab_tie.png``: ARSTC against ARSC at the paper's Gamma (they coincide);
* ``lab_friction.png``: the same with the estimate started at the paper's friction;
* ``lab_digital.png``: the digital controller below its critical rate (unstable).
"""

import shutil
import subprocess
import sys
from pathlib import Path

from playwright.sync_api import sync_playwright

from tceas_ctrl.lab.server import free_port

OUT = Path(__file__).resolve().parent / "_static"
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def _wait_headline(page, text):
    try:
        page.wait_for_selector(f".tceas-headline >> text=/{text}/", timeout=60000)
    except Exception:
        page.screenshot(path="/tmp/lab_debug.png")
        raise RuntimeError("the headline says: "
                           + page.locator(".tceas-headline").first.inner_text()) from None
    page.wait_for_timeout(800)            # Bokeh draws the canvases on its next frames


def main():
    port = free_port()
    proc = subprocess.Popen([sys.executable, "-m", "tceas_ctrl", "lab", "--no-browser",
                             "--port", str(port)], stdout=subprocess.PIPE, text=True)
    for line in proc.stdout:
        if "serving" in line:
            break
    try:
        with sync_playwright() as p:
            browser = p.chromium.launch(executable_path=shutil.which("chromium"), args=ARGS)
            page = browser.new_page(viewport={"width": 1500, "height": 1150})
            page.goto(f"http://127.0.0.1:{port}/")
            page.locator(".tceas-w-compare select").first.select_option("ARSC")
            _wait_headline(page, "coincide")
            page.screenshot(path=str(OUT / "lab_tie.png"))
            handle = page.locator(".tceas-w-estimate_share .noUi-handle").first
            handle.focus()
            for _ in range(20):                        # 0 -> 1 in steps of 0.05
                page.keyboard.press("ArrowRight")
            _wait_headline(page, "times lower")
            page.screenshot(path=str(OUT / "lab_friction.png"))
            page.locator(".tceas-w-compare select").first.select_option("none")
            page.locator(".tceas-w-implementation button", has_text="digital").first.click()
            page.wait_for_selector(".tceas-w-rate .noUi-handle", state="visible")
            page.locator(".tceas-w-rate .noUi-handle").first.focus()
            page.keyboard.press("Home")
            _wait_headline(page, "below the critical rate")
            page.screenshot(path=str(OUT / "lab_digital.png"))
            browser.close()
    finally:
        proc.terminate()
        proc.wait(30)
    for name in ("lab_tie", "lab_friction", "lab_digital"):
        print(OUT / f"{name}.png")


if __name__ == "__main__":
    main()
