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
    # MathJax 3.2.2 (tex-chtml and its woff fonts) copied into _static/mathjax, so that
    # the equations render with no network; Sphinx's default loads it from a CDN.
    "sphinx-mathjax-offline",
    "sphinx.ext.viewcode",
    "numpydoc",
    "sphinx_gallery.gen_gallery",
]
templates_path = []
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store", "sg_execution_times.rst",
                    "auto_examples/sg_execution_times.rst", "auto_examples/*.ipynb",
                    "auto_examples/*.py", "auto_examples/*.zip", "auto_examples/*.json",
                    "auto_examples/*.md5"]
default_role = "literal"          # `x` is code, in docstrings and examples alike
# pydata-sphinx-theme rather than alabaster: it is the theme of NumPy, SciPy, Matplotlib
# and pandas, whose readers know its layout; it has a contents sidebar per page (the long
# theory and guide pages need one) and room for wide tables; and it bundles its fonts,
# icons and scripts, so it works offline (tests/docs finds no remote script or stylesheet).
html_theme = "pydata_sphinx_theme"
html_static_path = ["_static"]
html_title = f"tceas-ctrl {release}"
html_theme_options = {
    "navbar_align": "left",
    "show_toc_level": 2,
    "navigation_with_keys": False,
    "footer_start": ["copyright"],
    "footer_end": ["sphinx-version"],
}
# The single pages need no section navigation; the API and the gallery keep it.
html_sidebars = {page: [] for page in ("index", "getting_started", "theory", "parameters",
                                       "user_guide", "results")}
html_css_files = ["tceas.css"]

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
    # The execution-time pages load DataTables and jQuery from CDNs: not written.
    "write_computation_times": False,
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


def _parameter_tables():
    """Write the parameter tables from tceas_ctrl.params (docs/parameters.rst includes it)."""
    from parameter_tables import parameters_rst

    out = HERE / "_generated"
    out.mkdir(exist_ok=True)
    (out / "parameters.rst").write_text(parameters_rst())


sys.path.insert(0, str(HERE))
_reproduction()
_parameter_tables()
(HERE / "_generated" / "contracts.rst").write_text(__import__("contract_tables").contracts_rst())
__import__("engine_walkthrough").write_walkthrough(HERE / "_generated")
