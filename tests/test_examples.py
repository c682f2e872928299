"""Every example runs headless with a short horizon (TCEAS_CTRL_FAST=1)."""

import os
import pathlib
import subprocess
import sys

import pytest

EXAMPLES = sorted((pathlib.Path(__file__).parent.parent / "examples").glob("[0-9]*.py"))


def test_there_are_ten_examples():
    assert len(EXAMPLES) == 10


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_runs(path, tmp_path):
    env = {**os.environ, "MPLBACKEND": "Agg", "TCEAS_CTRL_FAST": "1"}
    done = subprocess.run([sys.executable, str(path)], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_is_a_percent_script_with_a_title(path):
    text = path.read_text()
    assert text.startswith('"""\n'), "sphinx-gallery needs a docstring header"
    title, underline = text.splitlines()[1:3]
    assert set(underline) == {"="} and len(underline) >= len(title)
    assert "# %% [markdown]" in text and "\n# %%\n" in text


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_opens_as_a_notebook(path):
    jupytext = pytest.importorskip("jupytext", reason="jupytext comes with the docs extra: "
                                   "pip install '.[docs]'")
    notebook = jupytext.read(path)
    kinds = [cell.cell_type for cell in notebook.cells]
    assert kinds.count("markdown") >= 2 and kinds.count("code") >= 2
