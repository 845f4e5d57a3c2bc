"""Install the package into a temporary prefix the way colcon (ament_python) does, resolve the
executable the way `ros2 run tractor_sim_ros tractor_sim_node` does (ament index marker, then
lib/<package>/<exe>), and run a short lockstep with the installed executable only - the seven
nodes, each by its node name, and a recorder in a process of its own. `tractor-sim` is on the
prefix's bin/ (a sourced workspace has it on PATH), every scenario and the examples are in share/."""

import json
import os
import signal
import subprocess
import time

import launch_harness
import pytest
import yaml
from conftest import ROOT, installed_env

pytestmark = pytest.mark.ros

PACKAGE = "tractor_sim_ros"
EXECUTABLE = "tractor_sim_node"
ROLES = ("conductor", "recorder", "engine", "tcu", "cvt", "body", "tyre_soil", "load")


def ros2_run_resolve(package: str, executable: str, env: dict) -> str:
    """What `ros2 run` does: the first prefix of AMENT_PREFIX_PATH whose ament index lists the
    package, then <prefix>/lib/<package>/<executable>, which must be an executable file."""
    for prefix in env.get("AMENT_PREFIX_PATH", "").split(os.pathsep):
        marker = os.path.join(prefix, "share", "ament_index", "resource_index", "packages", package)
        if prefix and os.path.isfile(marker):
            path = os.path.join(prefix, "lib", package, executable)
            if os.path.isfile(path) and os.access(path, os.X_OK):
                return path
            raise LookupError(f"no executable {executable} in {os.path.join(prefix, 'lib', package)}")
    raise LookupError(f"package {package} not found")


def _env(prefix) -> dict:
    return installed_env(prefix)


@pytest.fixture(scope="module")
def prefix(installed_prefix):
    return installed_prefix


def test_the_one_executable_resolves_like_ros2_run_and_nothing_generic_is_installed(prefix):
    env = _env(prefix)
    assert os.path.isfile(os.path.join(prefix, "share", "ament_index", "resource_index", "packages", PACKAGE))
    assert os.path.isfile(os.path.join(prefix, "share", PACKAGE, "config", "ros", "tractor_nodes.yaml"))
    path = ros2_run_resolve(PACKAGE, EXECUTABLE, env)
    p = subprocess.run([path, "--help"], env=env, capture_output=True, text=True, timeout=60, cwd=prefix)
    assert p.returncode == 0 and "__node:=ROLE" in p.stdout and "--params-file" in p.stdout, p.stderr
    assert sorted(os.listdir(os.path.join(prefix, "lib", PACKAGE))) == ["tractor-sim", EXECUTABLE]
    assert sorted(os.listdir(os.path.join(prefix, "bin"))) == ["tractor-sim"]


def test_tractor_sim_works_from_the_workspace_path(prefix, tmp_path):
    """After sourcing, <prefix>/bin is on PATH: `tractor-sim run` with an installed scenario."""
    env = _env(prefix)
    scenario = os.path.join(prefix, "share", PACKAGE, "config", "scenarios", "plough_implement.yaml")
    p = subprocess.run(
        ["tractor-sim", "run", scenario, "--duration", "1", "--json", str(tmp_path / "r.json"), "--quiet"],
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
        cwd=tmp_path,
    )
    assert p.returncode == 0, p.stderr
    assert json.loads((tmp_path / "r.json").read_text())["scenario"] == "plough_implement"


def test_every_scenario_and_example_is_installed(prefix):
    share = os.path.join(prefix, "share", PACKAGE)
    for folder in ("config", "examples"):
        for base, dirs, files in os.walk(os.path.join(ROOT, folder)):
            dirs[:] = [d for d in dirs if d != "__pycache__"]
            for f in files:
                if not f.endswith(".pyc"):
                    rel = os.path.relpath(os.path.join(base, f), ROOT)
                    assert os.path.isfile(os.path.join(share, rel)), rel
    for launch in ("tractor.launch.py", "tractor.launch.xml"):
        assert os.path.isfile(os.path.join(share, "launch", launch))


def test_installed_executable_rejects_a_bad_parameter_file(prefix, tmp_path):
    env = _env(prefix)
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump({"/**": {"ros__parameters": {"scenario": "config/scenarios/missing.yaml"}}}))
    p = subprocess.run(
        [ros2_run_resolve(PACKAGE, EXECUTABLE, env), "--ros-args", "-r", "__node:=engine", "--params-file", str(bad)],
        env=env,
        capture_output=True,
        text=True,
        timeout=60,
        cwd=tmp_path,
    )
    assert p.returncode == 2 and "missing.yaml: file not found" in p.stderr, p.stderr


def test_installed_nodes_run_a_lockstep(prefix, tmp_path):
    """`ros2 run tractor_sim_ros tractor_sim_node --ros-args -r __node:=<role> --params-file` for the
    conductor, the six components and a recorder of its own (subscribing to every topic), with
    the shipped parameter file's blocks and the scenario from the share dir: the recorder's bag
    holds the whole run, and `tractor-sim report` gets the conductor's results from it."""
    env = _env(prefix)
    with open(os.path.join(prefix, "share", PACKAGE, "config", "ros", "tractor_nodes.yaml")) as fh:
        data = yaml.safe_load(fh)
    bag = tmp_path / "bag"
    data["/**"]["ros__parameters"].update({"duration_s": 2.0})
    data["/tractor/conductor"]["ros__parameters"].update(
        {"results_json": str(tmp_path / "r.json"), "bag_path": str(bag), "recorder_host": "own"}
    )
    data["/tractor/recorder"]["ros__parameters"].update({"bag_path": str(bag)})
    params = tmp_path / "params.yaml"
    params.write_text(yaml.safe_dump(data))
    exe = ros2_run_resolve(PACKAGE, EXECUTABLE, env)
    # each node's output to a file (a pipe nobody reads can fill and stall a node)
    logs = [open(tmp_path / f"{role}.log", "w+") for role in ROLES]
    procs = [
        subprocess.Popen(
            [exe, "--ros-args", "-r", f"__node:={role}", "--params-file", str(params)],
            env=env,
            cwd=tmp_path,
            stdout=log,
            stderr=subprocess.STDOUT,
            text=True,
            start_new_session=True,
        )
        for role, log in zip(ROLES, logs)
    ]
    deadline = time.monotonic() + 90.0
    while time.monotonic() < deadline and any(p.poll() is None for p in procs):
        time.sleep(0.1)
    stuck = [role for role, p in zip(ROLES, procs) if p.poll() is None]
    for p in procs:
        if p.poll() is None:
            p.send_signal(signal.SIGINT)
            try:
                p.wait(timeout=5)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()
    output = {}
    for role, log in zip(ROLES, logs):
        log.seek(0)
        output[role] = log.read()
        log.close()
    assert not stuck, (stuck, {role: output[role][-2000:] for role in stuck})
    # exit 0 each, or only the documented teardown hang (as every launch-file test)
    launch_harness.assert_every_node_ended_well(dict(zip(ROLES, (p.returncode for p in procs))), output)
    res = json.loads((tmp_path / "r.json").read_text())
    assert res["ticks"] == 200 and res["scenario"] == "plough_1d"
    from tractor_sim_ros.cli import main

    assert main(["report", str(bag), "--json", str(tmp_path / "rep.json")]) == 0
    rep = json.loads((tmp_path / "rep.json").read_text())
    assert rep["complete"] is True and rep["duration_s"] == 2.0
    for key in ("fuel_l_per_h", "driveline_efficiency", "distance_m", "slip_front_mean", "slip_rear_mean"):
        assert rep[key] == pytest.approx(res[key], rel=1e-9), key


def test_installed_recorder_alone_without_bag_path_is_a_clear_error(prefix, tmp_path):
    """`ros2 run tractor_sim_ros tractor_sim_node --ros-args -r __node:=recorder` with the shipped
    parameter file (no bag_path) and no conductor: it must name the missing parameter (exit 2)
    before waiting for anybody."""
    env = _env(prefix)
    params = os.path.join(prefix, "share", PACKAGE, "config", "ros", "tractor_nodes.yaml")
    p = subprocess.run(
        [ros2_run_resolve(PACKAGE, EXECUTABLE, env), "--ros-args", "-r", "__node:=recorder", "--params-file", params],
        env=env,
        capture_output=True,
        text=True,
        timeout=90,
        cwd=tmp_path,
    )
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert p.returncode == 2, p.stderr
    assert len(lines) == 1 and "bag_path" in lines[0] and "Traceback" not in p.stderr, p.stderr


def test_a_node_without_a_role_is_told_how_to_name_it(prefix, tmp_path):
    env = _env(prefix)
    p = subprocess.run(
        [ros2_run_resolve(PACKAGE, EXECUTABLE, env)], env=env, capture_output=True, text=True, timeout=60, cwd=tmp_path
    )
    assert p.returncode == 2 and "no role given" in p.stderr and "-r __node:=ROLE" in p.stderr, p.stderr
