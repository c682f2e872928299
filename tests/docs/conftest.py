"""The `built_html` fixture: the built docs site, or a skip saying how to build it."""

import pytest
from docs_site import html_dir


@pytest.fixture(scope="session")
def built_html():
    """The built site's directory; skips when the docs have not been built."""
    root = html_dir()
    if not (root / "index.html").is_file():
        pytest.skip(f"no built docs at {root} (build them first: TCEAS_CTRL_FAST=1 "
                    "sphinx-build -W -b html docs docs/_build/html; set TCEAS_CTRL_DOCS_HTML "
                    "for another directory)")
    return root
