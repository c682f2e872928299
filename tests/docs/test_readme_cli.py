"""The README's "Command line" section lists every option that ``--help`` prints."""

import os
import re
import subprocess
import sys

import pytest
from docs_site import REPO

COMMANDS = ["reproduce", "linear-report", "digital", "campaign", "requirements"]


def readme_section(command):
    text = (REPO / "README.md").read_text()
    section = text.split("\n## Command line\n", 1)[1].split("\n## ", 1)[0]
    return section.split(f"`tceas-ctrl {command}`:", 1)[1].split("`tceas-ctrl ", 1)[0]


@pytest.mark.parametrize("command", COMMANDS)
def test_readme_lists_every_option(command):
    done = subprocess.run([sys.executable, "-m", "tceas_ctrl", command, "--help"],
                          capture_output=True, text=True, env={**os.environ, "COLUMNS": "100"},
                          timeout=120)
    assert done.returncode == 0, done.stderr
    options = set(re.findall(r"^\s{2}(--[A-Za-z][A-Za-z0-9-]*)", done.stdout, re.MULTILINE))
    options.discard("--help")
    assert options, "no option found in the --help text"
    listed = set(re.findall(r"^\| `(--[A-Za-z][A-Za-z0-9-]*)", readme_section(command),
                            re.MULTILINE))
    assert options == listed, (f"options of {command} missing from the README: "
                               f"{sorted(options - listed)}; listed but gone: "
                               f"{sorted(listed - options)}")
