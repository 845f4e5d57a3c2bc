"""The compiled code's cache (tractor_sim_ros/models/jit.py) serves every copy of the same
sources: a second copy of the package in another directory (a colcon install beside the source
tree, the test session's installed prefix) loads the machine code the first compiled, where
numba alone keys the cache on the source file's directory and compiled it again."""

import json
import os
import shutil
import subprocess
import sys

from conftest import ROOT

#: in a fresh process: one compiled function called once, numba's own figures of its cache
#: (Dispatcher.stats: the directory, hits and misses per signature)
PROBE = """
import json
from tractor_sim_ros.models import jit, kernels_1d
assert kernels_1d.smooth_sign(0.5) == __import__("math").tanh(0.5)
stats = kernels_1d.smooth_sign.stats
print(json.dumps({"path": stats.cache_path, "hits": sum(stats.cache_hits.values()),
                  "misses": sum(stats.cache_misses.values()), "module": kernels_1d.__file__,
                  "dir": jit.cache_dir()}))
"""


def _copy(dest):
    shutil.copytree(
        os.path.join(ROOT, "tractor_sim_ros"),
        os.path.join(dest, "tractor_sim_ros"),
        ignore=shutil.ignore_patterns("__pycache__"),
    )
    return str(dest)


def _probe(copy, cache):
    env = dict(os.environ, PYTHONPATH=copy, NUMBA_CACHE_DIR=str(cache))
    env.pop("NUMBA_CACHE_LOCATOR_CLASSES", None)
    env.pop("NUMBA_DISABLE_JIT", None)
    p = subprocess.run([sys.executable, "-c", PROBE], env=env, capture_output=True, text=True, timeout=120, cwd=copy)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout.strip().splitlines()[-1])


def test_a_second_copy_of_the_package_loads_the_first_ones_machine_code(tmp_path):
    cache = tmp_path / "cache"
    first = _probe(_copy(tmp_path / "a"), cache)
    second = _probe(_copy(tmp_path / "b"), cache)
    # each process ran its own copy of the sources, with one cache directory of the same digest
    assert first["module"].startswith(str(tmp_path / "a")) and second["module"].startswith(str(tmp_path / "b"))
    assert first["dir"] == second["dir"] and first["dir"].startswith(str(cache))
    assert first["path"] == second["path"] == os.path.join(first["dir"], "models")
    # the first compiled (an empty cache: one miss), the second loaded it (one hit, nothing compiled)
    assert (first["misses"], first["hits"]) == (1, 0)
    assert (second["misses"], second["hits"]) == (0, 1)


def test_changed_sources_are_compiled_afresh(tmp_path):
    """A copy whose compiled sources differ (here one comment more in kernels_1d.py) gets a
    cache directory of its own digest and compiles: never another version's machine code."""
    cache = tmp_path / "cache"
    first = _probe(_copy(tmp_path / "a"), cache)
    changed = _copy(tmp_path / "b")
    with open(os.path.join(changed, "tractor_sim_ros", "models", "kernels_1d.py"), "a") as fh:
        fh.write("\n# another version\n")
    second = _probe(changed, cache)
    assert second["dir"] != first["dir"]
    assert (second["misses"], second["hits"]) == (1, 0)
