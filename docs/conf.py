"""Sphinx configuration of the tceas-ctrl documentation.

Build (offline, warnings as errors):  sphinx-build -W -b html docs docs/_build/html
Set TCEAS_CTRL_FAST=1 for short example and reproduction runs (as CI does).
"""

import os
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import tceas_ctrl  # noqa: E402

HERE = Path(__file__).parent
project = "tceas-ctrl"
author = "tceas-ctrl developers"
copyright = "2026, tceas-ctrl developers"
release = version = tceas_ctrl.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "numpydoc",
    "sphinx_gallery.gen_gallery",
]
templates_path = []
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store", "auto_examples/*.ipynb",
                    "auto_examples/*.py", "auto_examples/*.zip", "auto_examples/*.json",
                    "auto_examples/*.md5"]
default_role = "literal"          # `x` is code, in docstrings and examples alike
html_theme = "alabaster"
html_static_path = ["_static"]
html_theme_options = {"description": "Two-axis electromechanical actuation, ARSTC, "
                                     "python-control", "fixed_sidebar": True}

autosummary_generate = True
autosummary_imported_members = False
autodoc_default_options = {"members": True, "inherited-members": False}
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

FAST = bool(os.environ.get("TCEAS_CTRL_FAST"))

sphinx_gallery_conf = {
    "examples_dirs": "../examples",
    "gallery_dirs": "auto_examples",
    "filename_pattern": r"/\d\d_",
    "within_subsection_order": "FileNameSortKey",
    "download_all_examples": False,
    "remove_config_comments": True,
    "matplotlib_animations": False,
    "image_scrapers": ("matplotlib",),
    "abort_on_example_error": True,
    "reset_modules": ("matplotlib",),
}


def _reproduction():
    """Run the reproduction for the results page (short runs with TCEAS_CTRL_FAST)."""
    from tceas_ctrl.reproduction import reproduce

    out = HERE / "_generated" / "reproduction"
    marker = out / ("fast.done" if FAST else "full.done")
    if not marker.exists():
        for stale in out.glob("*.done"):
            stale.unlink()
        reproduce(out, T=1.0 if FAST else 10.0, progress=False,
                  command="tceas-ctrl reproduce (docs build)")
        marker.write_text("")
    (HERE / "_generated" / "horizon.rst").write_text(
        f".. |horizon| replace:: {'1 s (a short docs build)' if FAST else '10 s'}\n")


_reproduction()
sys.path.insert(0, str(HERE))
