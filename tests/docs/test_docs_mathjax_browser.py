"""In a headless browser with no network, the equations of the built pages typeset.

Needs Debian's chromium (``apt-get install chromium``); CI does not have it,
so the test skips there. The browser gets an unreachable proxy, so a page
could only typeset with the MathJax bundled in the site.
"""

import re
import shutil
import subprocess

import pytest
from docs_site import page_resources

PAGES = ["theory.html", "parameters.html"]


def browser():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    pytest.skip("no chromium on this machine (apt-get install chromium): the static "
                "check in test_docs_offline.py still runs")


def rendered_dom(exe, page):
    done = subprocess.run(
        [exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
         "--proxy-server=http://127.0.0.1:9", "--proxy-bypass-list=<-loopback>",
         "--virtual-time-budget=20000", "--dump-dom", page.as_uri()],
        capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr[-2000:]
    return done.stdout


@pytest.mark.parametrize("name", PAGES)
def test_math_typesets_offline(built_html, name):
    exe = browser()
    page = built_html / name
    expected = page_resources(page).math_elements
    assert expected > 0, f"{name} has no math to typeset"
    dom = rendered_dom(exe, page)
    containers = len(re.findall(r"<mjx-container\b", dom))
    errors = re.findall(r"<mjx-merror\b[^>]*>.{0,200}", dom, re.DOTALL)
    assert containers >= expected, (f"{name}: {containers} typeset formulas for "
                                    f"{expected} math elements")
    assert not errors, f"{name}: MathJax reports TeX errors: {errors[:3]}"
