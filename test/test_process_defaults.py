"""The programs' environment defaults (tractor_sim_ros/process_defaults.py): one OpenBLAS thread
in every tractor-sim program and the processes it starts, set before numpy loads; a user's own
value kept; the library layers leave the environment alone.

Each check runs in a fresh interpreter with the variable removed. The expected thread count is
not the code's: it is what numpy and scipy's OpenBLAS start when the user sets
``OPENBLAS_NUM_THREADS=1`` by hand (the control), and without it each of the two bundled
libraries starts a pool of its own (one thread per core but one), which the control shows where
the process may use more than one core."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from tractor_sim_ros import launcher

pytestmark = pytest.mark.check

NAME = "OPENBLAS_NUM_THREADS"
#: the programs' packages (cli: ``tractor-sim``; nodes.entry: ``tractor_sim_node``;
#: nodes.executables: the node host and a composed process, ``python -m``)
PROGRAMS = ("tractor_sim_ros.cli", "tractor_sim_ros.nodes.entry", "tractor_sim_ros.nodes.executables")
#: layers a user imports as a library
LIBRARY = (
    "tractor_sim_ros.tractor",
    "tractor_sim_ros.cosim",
    "tractor_sim_ros.models",
    "tractor_sim_ros.analysis.study",
    "tractor_sim_ros.analysis.calibrate",
)
#: after the imports: the variable, and the threads once both OpenBLAS libraries are loaded
PROBE = """
import importlib, json, os, sys
for name in sys.argv[1:]:
    importlib.import_module(name)
value = os.environ.get("OPENBLAS_NUM_THREADS")
import numpy, scipy.linalg  # numpy's OpenBLAS and scipy's
print(json.dumps({"value": value, "threads": len(os.listdir("/proc/self/task"))}))
"""


def _probe(modules, value=None):
    env = {k: v for k, v in os.environ.items() if k != NAME}
    if value is not None:
        env[NAME] = value
    p = subprocess.run([sys.executable, "-c", PROBE, *modules], env=env, capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def controls():
    """numpy and scipy alone: the user's ``OPENBLAS_NUM_THREADS=1`` by hand, and unset."""
    return {"one": _probe([], "1"), "unset": _probe([])}


@pytest.mark.parametrize("program", PROGRAMS)
def test_a_program_has_one_blas_thread_from_before_numpy_loads(program, controls):
    seen = _probe([program])
    assert seen["value"] == "1"
    # set before numpy loaded: its pools are those of the variable set by hand
    assert seen["threads"] == controls["one"]["threads"]
    if len(os.sched_getaffinity(0)) > 1:  # (on one core OpenBLAS starts no pool to save)
        assert controls["unset"]["threads"] > controls["one"]["threads"]


def test_a_users_own_value_is_kept():
    assert _probe(["tractor_sim_ros.cli"], "2")["value"] == "2"


def test_the_library_layers_leave_the_environment_alone():
    assert _probe(LIBRARY)["value"] is None


def test_every_node_the_launcher_starts_gets_the_default_or_the_users_value():
    assert launcher.child_environment({})[NAME] == "1"
    assert launcher.child_environment({NAME: "4"})[NAME] == "4"
    assert launcher.child_environment({}, network=True)[NAME] == "1"
