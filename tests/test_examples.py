"""Every example runs headless with a short horizon (TCEAS_CTRL_FAST=1)."""

import os
import pathlib
import subprocess
import sys

import pytest

EXAMPLES = sorted((pathlib.Path(__file__).parent.parent / "examples").glob("[0-9]*.py"))
SOLUTIONS = sorted((pathlib.Path(__file__).parent.parent / "examples" / "solutions")
                   .glob("solutions_*.py"))


def test_there_are_twelve_examples():
    assert len(EXAMPLES) == 12


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_runs_and_writes_its_figures_without_a_display(path, tmp_path):
    # headless (Agg) and without TCEAS_CTRL_FIGURES: the figures go to ./figures
    env = {k: v for k, v in os.environ.items() if k != "TCEAS_CTRL_FIGURES"}
    env.update(MPLBACKEND="Agg", TCEAS_CTRL_FAST="1")
    done = subprocess.run([sys.executable, str(path)], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    written = sorted((tmp_path / "figures").glob(f"{path.stem}_*.png"))
    assert written, f"{path.name} drew no figure"
    assert f"wrote {len(written)} figure(s) to figures" in done.stdout


def test_figures_go_where_asked(tmp_path):
    path = next(p for p in EXAMPLES if p.stem == "01_quickstart")
    env = {**os.environ, "MPLBACKEND": "Agg", "TCEAS_CTRL_FAST": "1",
           "TCEAS_CTRL_FIGURES": str(tmp_path / "here")}
    done = subprocess.run([sys.executable, str(path)], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    assert list((tmp_path / "here").glob("01_quickstart_*.png"))
    assert not (tmp_path / "figures").exists()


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


TEACHING = [p for p in EXAMPLES if int(p.stem[:2]) <= 8]


@pytest.mark.parametrize("path", TEACHING, ids=[p.stem for p in TEACHING])
def test_teaching_example_ends_with_exercises(path):
    text = path.read_text()
    assert "# %% [markdown]\n# Exercises\n# ---------\n" in text
    exercises = text.split("# Exercises\n# ---------\n")[1]
    numbered = [line for line in exercises.splitlines() if line[:5] in ("# 1. ", "# 2. ", "# 3. ")]
    assert len(numbered) >= 2, "2 or 3 numbered 'try this' exercises"


def test_block_diagram_example_prints_the_same_at_every_run(tmp_path):
    """The connection table and the wires do not follow Python's set order (hash seed)."""
    path = next(p for p in EXAMPLES if p.stem == "02_block_diagram")
    outputs = []
    for seed in ("1", "2"):
        env = {**os.environ, "MPLBACKEND": "Agg", "TCEAS_CTRL_FAST": "1", "PYTHONHASHSEED": seed}
        done = subprocess.run([sys.executable, str(path)], cwd=tmp_path, env=env,
                              capture_output=True, text=True, timeout=600)
        assert done.returncode == 0, done.stderr[-3000:]
        outputs.append(done.stdout)
    assert outputs[0] == outputs[1]
    # the plant feeds the adaptive law: that wire is drawn and tabulated
    assert "plant        -> adaptation   qh wh wa" in outputs[0]
    assert "| qh | plant | adaptation, controller, (loop output) |" in outputs[0]


def _exercises(path):
    """The numbers of the exercises at the end of an example."""
    text = path.read_text().split("# Exercises\n# ---------\n")[-1]
    return [int(line[2]) for line in text.splitlines() if line[:5] in ("# 1. ", "# 2. ", "# 3. ")]


def test_every_exercise_of_examples_01_to_10_has_a_solution():
    solved = {p.stem.split("_")[1] for p in SOLUTIONS}
    assert solved == {f"{n:02d}" for n in range(1, 11)}
    for path in SOLUTIONS:
        example = next(p for p in EXAMPLES if p.stem == path.stem[len("solutions_"):])
        text = path.read_text()
        for n in _exercises(example):
            assert f"# Exercise {n}\n# ----------\n" in text, (path.name, n)


@pytest.mark.parametrize("path", SOLUTIONS, ids=[p.stem for p in SOLUTIONS])
def test_solution_runs(path, tmp_path):
    env = {**os.environ, "MPLBACKEND": "Agg", "TCEAS_CTRL_FAST": "1"}
    done = subprocess.run([sys.executable, str(path)], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
