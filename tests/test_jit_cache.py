"""The numba cache: its keys are a function of the generated code alone.

A second process (with another hash seed) must find every module the first
wrote and compile nothing; a changed kernel must change the key.
"""

import json
import os
import subprocess
import sys

import pytest

from tceas_ctrl import jit

pytestmark = pytest.mark.skipif(not jit.available(), reason="numba is not installed")

# the loop kinds of the reproduction (continuous loops with and without the road) and of
# the digital study (a sampled loop)
_RUN = """
import json, os
from numba.core import event
with event.install_recorder("numba:compile") as record:
    import tceas_ctrl as tc
    tc.simulate(tc.closed_loop("ARSTC", "servo", tc.blocks.road_disturbance()), T=0.02)
    tc.simulate(tc.closed_loop("ARSC", "positioning"), T=0.02)
    tc.simulate_sampled(tc.sampled_loop("ARC", digital=tc.DigitalParams(rate=10000)), T=0.01)
modules = sorted(f for f in os.listdir(tc.jit.cache_dir()) if f.endswith(".py"))
print(json.dumps({"compiles": sum(1 for _, e in record.buffer if e.is_start),
                  "modules": modules}))
"""


def _run(cache, seed):
    env = {**os.environ, "TCEAS_CTRL_CACHE_DIR": cache, "PYTHONHASHSEED": str(seed)}
    env.pop(jit.DISABLE_VARIABLE, None)
    done = subprocess.run([sys.executable, "-c", _RUN], env=env, capture_output=True,
                          text=True, timeout=600, check=False)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_a_second_process_with_another_hash_seed_compiles_nothing():
    # the session's cache (warm after the other numba tests, else filled by the first run):
    # keys that depended on the process would make the second run write and compile anew
    cache = os.path.dirname(jit.cache_dir())
    first = _run(cache, 1)
    second = _run(cache, 2)
    assert len(first["modules"]) >= 3
    assert second["modules"] == first["modules"]      # no module stored under a new name
    assert second["compiles"] == 0


def test_the_cache_key_follows_the_code_of_the_kernels():
    from tceas_ctrl.jit_loop import cache_key

    def kernel_a(t, x, u, k, xp):
        return (1.0,)

    def kernel_b(t, x, u, k, xp):
        return (2.0,)
    source = "def rhs(t, x, u, s, P):\n    return 0.0\n"
    assert cache_key(source, [kernel_a]) == cache_key(source, [kernel_a])
    assert cache_key(source, [kernel_a]) != cache_key(source, [kernel_b])
    assert cache_key(source, [kernel_a]) != cache_key(source + "\n", [kernel_a])
