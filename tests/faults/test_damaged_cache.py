"""A damaged machine-code cache is discarded with a warning naming it, and rebuilt.

Garbage in a generated module, in numba's index (.nbi) or data (.nbc) files, or in
a traced Jacobian: the next run warns, rebuilds what was damaged, and gives the
numbers of an undamaged run. Needs numba (the [fast] extra).
"""

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("numba", reason="the machine-code cache is numba's: pip install '.[fast]'")
if os.environ.get("TCEAS_CTRL_DISABLE_NUMBA"):
    pytest.skip("numba is disabled (TCEAS_CTRL_DISABLE_NUMBA)", allow_module_level=True)

RUN = """
import json, sys, tceas_ctrl as tc
resp = tc.simulate(tc.closed_loop("ARSTC", "positioning"), T=0.3)
print(json.dumps({"engine": resp.solver["engine"], "metrics": tc.tracking_metrics(resp).to_dict()}))
"""


def _run(cache):
    env = {**os.environ, "TCEAS_CTRL_CACHE_DIR": str(cache), "PYTHONWARNINGS": "default"}
    done = subprocess.run([sys.executable, "-c", RUN], env=env, capture_output=True, text=True,
                          timeout=600)
    assert done.returncode == 0, done.stderr[-3000:]
    return json.loads(done.stdout.strip().splitlines()[-1]), done.stderr


@pytest.fixture(scope="module")
def warm(tmp_path_factory):
    cache = tmp_path_factory.mktemp("cache")
    result, _ = _run(cache)
    assert result["engine"] == "numba"
    return cache, result


def _damage(cache, pattern, data):
    files = sorted(Path(cache).rglob(pattern))
    assert files, pattern
    if pattern.startswith("*.nb"):
        # numba's files of one function (the smallest): the rebuild compiles it alone
        files = [min(files, key=lambda p: p.stat().st_size)]
    for path in files:
        path.write_bytes(data)
    return files


@pytest.mark.parametrize("pattern, data", [
    ("tceas_loop_*.py", b"garbage ((\n"),
    ("*.nbi", os.urandom(64)),
    ("*.nbc", b""),
    ("tceas_jacobian_*.json", b"{not json"),
], ids=["module", "index", "empty-data", "jacobian"])
def test_a_damaged_entry_is_rebuilt_with_a_warning(warm, pattern, data, tmp_path):
    cache, reference = warm
    copy = tmp_path / "cache"
    shutil.copytree(cache, copy)
    _damage(copy, pattern, data)
    result, stderr = _run(copy)
    assert result == reference
    assert f"the machine-code cache in {copy}" in stderr and "damaged entry" in stderr
    assert "Traceback" not in stderr
    if pattern.endswith(".py"):
        again, stderr = _run(copy)                 # rebuilt: no warning the second time
        assert again == reference and "damaged" not in stderr


@pytest.mark.parametrize("jobs, implementation", [("2", "digital")])
def test_sigterm_while_numba_compiles_is_no_failed_run(tmp_path, jobs, implementation):
    import signal
    import time
    env = {**os.environ, "TCEAS_CTRL_CACHE_DIR": str(tmp_path / "cache")}
    spec = tmp_path / "spec.json"
    spec.write_text(json.dumps({"draws": 2, "T": 0.2, "implementation": implementation,
                                "controllers": ["ARSTC", "ARSC", "ARC"]}))
    command = [sys.executable, "-m", "tceas_ctrl", "campaign", str(spec), "--out",
               str(tmp_path / "c"), "--jobs", jobs, "--no-progress"]
    proc = subprocess.Popen(command, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True)
    time.sleep(3.0)                      # the first run compiles its loop (about 20 s cold)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode in (0, 130), err
    if proc.returncode == 130:
        assert "Traceback" not in err and len(err.strip().splitlines()) <= 2, err
    rows = (tmp_path / "c" / "runs.csv").read_text().splitlines()[1:]
    assert not [r for r in rows if ",failed," in r or ",unstable," in r], rows
    again = subprocess.run(command, env=env, capture_output=True, text=True, timeout=600)
    assert again.returncode == 0, again.stderr
    assert len((tmp_path / "c" / "runs.csv").read_text().splitlines()) == 1 + 2 * 3
