"""The import budget of start-up (issue 31, item 4): what a process loads before it can work.

Each check runs in a fresh interpreter and reads its ``sys.modules``: the CLI and the node
modules load no plotting (matplotlib), no 3-D engine (mujoco), no compiler (numba, llvmlite),
no solver (scipy) and no bag library (rosbags: a recorder's); a 1-D lockstep node loads only
what its own component needs (the engine its fuel map's spline, scipy.interpolate) and never
the compiled fast path (``cosim.fast``, ``models.kernels_1d``), which only the in-process
runner steps. No timing: which modules, not
how long (a test of seconds would flap on a loaded machine; ``bench/bench_startup.py`` times it).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCENARIO = os.path.join(ROOT, "config", "scenarios", "plough_1d.yaml")

#: never loaded by a node or the CLI before it works: plotting, the 3-D engine, the compiler
NEVER = ("matplotlib", "mujoco", "numba", "llvmlite")
#: the compiled 1-D fast path: the in-process runner's, never a lockstep node's
COMPILED = ("tractor_sim_ros.cosim.fast", "tractor_sim_ros.models.kernels_1d", "tractor_sim_ros.tractor.kernels")

_PROBE = """
import json, sys
{body}
print(json.dumps(sorted(sys.modules)))
"""


def loaded(body: str) -> set[str]:
    """The modules a fresh interpreter holds after running ``body``."""
    env = dict(os.environ, PYTHONPATH=ROOT + os.pathsep + os.environ.get("PYTHONPATH", ""))
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    out = subprocess.run(
        [sys.executable, "-c", _PROBE.format(body=body)],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    )
    return set(json.loads(out.stdout.strip().splitlines()[-1]))


def heavy(mods: set[str], roots: tuple[str, ...]) -> list[str]:
    """The modules of ``mods`` that are, or are inside, one of ``roots``."""
    return sorted(m for m in mods if any(m == r or m.startswith(r + ".") for r in roots))


def test_the_cli_loads_no_solver_plotting_3d_engine_compiler_or_ros():
    mods = loaded("import tractor_sim_ros.cli")
    assert heavy(mods, NEVER + ("scipy", "rclpy") + COMPILED) == []


def test_the_node_executables_entry_point_loads_only_the_standard_library_and_the_census():
    """``tractor_sim_node`` (nodes.entry) reads the claims of its domain before any import of the
    start-up: of this package only the package, ``nodes``, ``nodes.census`` and the programs'
    environment defaults (``process_defaults``, the standard library's ``os`` alone); no numpy,
    no rclpy."""
    mods = loaded("import tractor_sim_ros.nodes.entry")
    ours = sorted(m for m in mods if m == "tractor_sim_ros" or m.startswith("tractor_sim_ros."))
    assert ours == [
        "tractor_sim_ros",
        "tractor_sim_ros.nodes",
        "tractor_sim_ros.nodes.census",
        "tractor_sim_ros.nodes.entry",
        "tractor_sim_ros.process_defaults",
    ]
    assert heavy(mods, ("numpy", "rclpy", "yaml", "scipy") + NEVER) == []


@pytest.mark.parametrize(
    "modules",
    [
        "tractor_sim_ros.nodes.executables",
        "tractor_sim_ros.nodes.executables, tractor_sim_ros.nodes.participant, tractor_sim_ros.nodes.conductor",
        "tractor_sim_ros.nodes.views",
        "tractor_sim_ros.tractor",
        "tractor_sim_ros.launcher",
    ],
)
def test_a_node_module_loads_no_solver_plotting_3d_engine_compiler_or_bag_library(modules):
    mods = loaded(f"import {modules}")
    # rosbags: only a recorder's (nodes.recorder, the views' taps into a recorder in the process)
    assert heavy(mods, NEVER + ("scipy", "rosbags") + COMPILED) == []


@pytest.fixture(scope="module")
def bus0(tmp_path_factory) -> str:
    """The t0 bus of the 1-D plough (what the conductor sends), as a JSON file."""
    path = tmp_path_factory.mktemp("bus") / "bus0.json"
    mods = loaded(
        "from tractor_sim_ros.tractor import load_scenario\n"
        "from tractor_sim_ros.cosim.start import start\n"
        f"sc = load_scenario({SCENARIO!r}, {{}}, 0.1)\n"
        "_, bus = start(sc)\n"
        f"json.dump({{k: float(v) for k, v in bus.items()}}, open({str(path)!r}, 'w'))"
    )
    # the conductor's steady start: the engine's model and the solver, nothing compiled or 3-D
    assert heavy(mods, NEVER + COMPILED) == []
    return str(path)


@pytest.mark.parametrize("role", ["engine", "tcu", "cvt", "body", "tyre_soil", "load"])
def test_a_1d_lockstep_node_builds_its_component_loading_only_what_it_uses(bus0, role):
    mods = loaded(
        "import tractor_sim_ros.nodes.executables, tractor_sim_ros.nodes.participant\n"
        "from tractor_sim_ros.tractor import load_scenario\n"
        "from tractor_sim_ros.cosim.start import build_component\n"
        f"sc = load_scenario({SCENARIO!r}, {{}}, 0.1)\n"
        f"bus = json.load(open({bus0!r}))\n"
        f"c = build_component(sc, sc.graph.entry({role!r}), bus)\n"
        "c.initial_outputs(bus)"
    )
    assert heavy(mods, NEVER + COMPILED) == []
    if role == "engine":  # its fuel map is a scipy spline (models.engine.FuelMap)
        assert "scipy.interpolate" in mods
    else:
        assert heavy(mods, ("scipy",)) == []


def test_the_views_serialise_without_the_bag_reader_and_writer(bus0):
    """Every conductor builds the robot views (the URDF, /tf as CDR): rosbags' type store, not
    its bag reader and writer with their storage plug-ins (a recorder's)."""
    mods = loaded(
        "import tractor_sim_ros.nodes.views\n"
        "from tractor_sim_ros.tractor import load_scenario\n"
        "from tractor_sim_ros.wire.robot import run_robot_views\n"
        f"sc = load_scenario({SCENARIO!r}, {{}}, 0.1)\n"
        f"bus = json.load(open({bus0!r}))\n"
        "views = run_robot_views(sc, 10)\n"
        "assert views.latched(bus) and views.at(0, 0, bus)"
    )
    assert "rosbags.typesys" in mods
    # (scipy.optimize it may load: tractor.urdf solves the CVT's rated torque for the joint limits)
    assert heavy(mods, NEVER + ("rosbags.rosbag2",) + COMPILED) == []


def test_a_node_can_build_its_engine_model_before_the_t0_bus(bus0):
    """cosim.start.prepare_component, before the bus: the engine's fuel map (its scipy spline)
    is built then, and the component built from the bus afterwards builds no second map."""
    mods = loaded(
        "from tractor_sim_ros.tractor import load_scenario\n"
        "from tractor_sim_ros.tractor import engine\n"
        "from tractor_sim_ros.cosim.start import build_component, prepare_component\n"
        f"sc = load_scenario({SCENARIO!r}, {{}}, 0.1)\n"
        "entry = sc.graph.entry('engine')\n"
        "prepare_component(sc, entry)\n"
        "assert 'scipy.interpolate' in sys.modules  # loaded before the bus\n"
        "built = []\n"
        "original = engine._build_fuel_map\n"
        "engine._build_fuel_map = lambda p: built.append(1) or original(p)\n"
        f"c = build_component(sc, entry, json.load(open({bus0!r})))\n"
        "assert built == [], built  # the prepared map\n"
        "assert c.engine.fuel_map is engine.build_fuel_map(sc.params_for('engine'))"
    )
    assert heavy(mods, NEVER + COMPILED) == []


def test_a_run_builds_the_engines_fuel_map_once(monkeypatch):
    """The steady start (its prime mover) and the engine component read the same sections: one
    map per run, not one each (counted in this process, the cache emptied first)."""
    from tractor_sim_ros.cosim.start import start
    from tractor_sim_ros.tractor import engine, load_scenario

    built = []
    original = engine._build_fuel_map
    monkeypatch.setattr(engine, "_FUEL_MAPS", {})
    monkeypatch.setattr(engine, "_build_fuel_map", lambda p: built.append(1) or original(p))
    scenario = load_scenario(SCENARIO, {}, 0.1)
    start(scenario)
    assert len(built) == 1
    start(scenario)  # a second run in the process (a sweep's): the same map
    assert len(built) == 1
    start(load_scenario(SCENARIO, {"engine.fuel_map_scale": 1.1}, 0.1))  # other inputs: a map of their own
    assert len(built) == 2
