"""Layering of the physics package: ``tractor_sim_ros.models`` is pure physics.

Every module under ``tractor_sim_ros/models`` is parsed with ``ast`` (not imported) and must

* import nothing from ROS (``rclpy``, any ``*_msgs`` package, ``rosbags``) and nothing from
  ``tractor_sim_ros.core`` or ``tractor_sim_ros.nodes`` (absolute or relative imports);
* use no wall clock (``time.time``, ``time.perf_counter``, ``time.monotonic`` and their
  ``_ns`` forms, ``time.process_time``, ``datetime.now``/``utcnow``/``today``, ``date.today``),
  also through aliases (``import time as t``) or ``from time import perf_counter``.

The checker itself is tested on small synthetic sources so that a pass is not vacuous.
"""

import ast
import os

import pytest

MODELS_DIR = os.path.join(os.path.dirname(__file__), "..", "tractor_sim_ros", "models")
PACKAGE = "tractor_sim_ros.models"

TIME_CLOCKS = {"time", "time_ns", "perf_counter", "perf_counter_ns", "monotonic", "monotonic_ns",
               "process_time", "process_time_ns", "clock_gettime", "clock_gettime_ns"}
DATETIME_CLOCKS = {"now", "utcnow", "today"}


def model_files():
    files = sorted(os.path.join(MODELS_DIR, f) for f in os.listdir(MODELS_DIR) if f.endswith(".py"))
    return files


def resolve(module, level, package=PACKAGE):
    """Absolute name of an import ``from <level dots><module> import ...`` inside ``package``."""
    if level == 0:
        return module or ""
    parts = package.split(".")
    base = parts[: len(parts) - (level - 1)]
    return ".".join(base + ([module] if module else []))


def forbidden_module(name):
    top = name.split(".")[0]
    if top in ("rclpy", "rosbags", "rosbags2") or top.endswith("_msgs") or top.startswith("rosbag"):
        return True
    return any(name == p or name.startswith(p + ".")
               for p in ("tractor_sim_ros.core", "tractor_sim_ros.nodes"))


def violations(source, package=PACKAGE):
    """List of (line, message) for forbidden imports and wall-clock use in ``source``."""
    tree = ast.parse(source)
    out = []
    time_aliases, datetime_mod_aliases, datetime_cls_aliases = set(), set(), set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if forbidden_module(alias.name):
                    out.append((node.lineno, f"import {alias.name}"))
                bound = alias.asname or alias.name.split(".")[0]
                if alias.name == "time":
                    time_aliases.add(bound)
                if alias.name == "datetime":
                    datetime_mod_aliases.add(bound)
        elif isinstance(node, ast.ImportFrom):
            base = resolve(node.module, node.level, package)
            if forbidden_module(base):
                out.append((node.lineno, f"from {base} import ..."))
            for alias in node.names:
                full = f"{base}.{alias.name}" if base else alias.name
                if forbidden_module(full):
                    out.append((node.lineno, f"from {base} import {alias.name}"))
                if base == "time" and alias.name in TIME_CLOCKS:
                    out.append((node.lineno, f"wall clock: from time import {alias.name}"))
                if base == "datetime" and alias.name in ("datetime", "date"):
                    datetime_cls_aliases.add(alias.asname or alias.name)
    for node in ast.walk(tree):
        if not isinstance(node, ast.Attribute):
            continue
        value = node.value
        if isinstance(value, ast.Name):
            if value.id in time_aliases and node.attr in TIME_CLOCKS:
                out.append((node.lineno, f"wall clock: {value.id}.{node.attr}"))
            if value.id in datetime_cls_aliases and node.attr in DATETIME_CLOCKS:
                out.append((node.lineno, f"wall clock: {value.id}.{node.attr}"))
        elif (isinstance(value, ast.Attribute) and isinstance(value.value, ast.Name)
              and value.value.id in datetime_mod_aliases and value.attr in ("datetime", "date")
              and node.attr in DATETIME_CLOCKS):
            out.append((node.lineno, f"wall clock: {value.value.id}.{value.attr}.{node.attr}"))
    return out


def test_models_package_has_modules():
    names = {os.path.basename(f) for f in model_files()}
    for expected in ("engine.py", "transmission.py", "cvt_controller.py", "tyre.py", "body.py", "load.py",
                     "driveline.py"):
        assert expected in names


@pytest.mark.parametrize("path", model_files(), ids=os.path.basename)
def test_model_module_is_pure_physics(path):
    with open(path, encoding="utf-8") as fh:
        source = fh.read()
    found = violations(source)
    assert not found, f"{os.path.basename(path)}: " + "; ".join(f"line {ln}: {msg}" for ln, msg in found)


# ----------------------------------------------------------------------------- the checker itself
@pytest.mark.parametrize("source", [
    "import rclpy",
    "from rclpy.node import Node",
    "import std_msgs.msg",
    "from geometry_msgs.msg import Twist",
    "from tractor_sim_interfaces_msgs.msg import X",
    "import rosbags",
    "from rosbags.rosbag2 import Writer",
    "from tractor_sim_ros.core import params",
    "import tractor_sim_ros.nodes.engine_node",
    "from ..core.params import load_parameters",
    "from ..nodes import tcu",
    "from .. import core",
    "import time\nt = time.time()",
    "import time\nt = time.perf_counter()",
    "import time as clock\nt = clock.monotonic()",
    "from time import perf_counter",
    "import datetime\nd = datetime.datetime.now()",
    "from datetime import datetime\nd = datetime.now()",
    "from datetime import datetime as dt\nd = dt.utcnow()",
])
def test_checker_catches(source):
    assert violations(source)


@pytest.mark.parametrize("source", [
    "import math\nimport numpy as np",
    "from .transmission import PowerSplitCVT",
    "from . import tyre",
    "from dataclasses import dataclass",
    "def f(time):\n    return time.total",
    "import time\nx = time.sleep",
])
def test_checker_allows(source):
    assert not violations(source)
