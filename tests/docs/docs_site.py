"""The built docs site, for the checks that run after ``sphinx-build`` (helpers).

The build directory is ``$TCEAS_CTRL_DOCS_HTML`` or, by default,
``docs/_build/html``. The normal test run comes before the docs build, so
these tests skip (saying why) when the directory has no ``index.html``;
``.ci/run`` runs them again after the build with the variable set.
"""

import os
import pathlib
from html.parser import HTMLParser


REPO = pathlib.Path(__file__).resolve().parents[2]
DEFAULT_HTML = REPO / "docs" / "_build" / "html"


def html_dir():
    return pathlib.Path(os.environ.get("TCEAS_CTRL_DOCS_HTML", DEFAULT_HTML)).resolve()


class PageResources(HTMLParser):
    """The scripts, stylesheets and math elements of one HTML page."""

    def __init__(self):
        super().__init__()
        self.scripts = []
        self.stylesheets = []
        self.math_elements = 0
        self.inline_styles = []
        self._in_style = False

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "script" and attrs.get("src"):
            self.scripts.append(attrs["src"])
        if tag == "link" and attrs.get("href"):
            rel = (attrs.get("rel") or "").split()
            if {"stylesheet", "preload", "modulepreload"} & set(rel):
                self.stylesheets.append(attrs["href"])
        if tag in ("span", "div") and "math" in (attrs.get("class") or "").split():
            self.math_elements += 1
        self._in_style = tag == "style"

    def handle_endtag(self, tag):
        self._in_style = False

    def handle_data(self, data):
        if self._in_style:
            self.inline_styles.append(data)


def page_resources(path):
    parser = PageResources()
    parser.feed(path.read_text(encoding="utf-8"))
    return parser
