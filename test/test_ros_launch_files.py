"""The shipped launch files, run the way ``ros2 launch`` runs them (test/launch_harness.py: every
node started as ``ros2 run`` would, from a colcon-style install), for each argument combination:
a bag, ``without:=tcu`` with the user's node in its place, the 3-D scenario, the implement
scenario with physics from a params file of one's own. Each gives the time series of
``tractor-sim launch`` with the same options, to the last bit; the bag of the launch path is
complete for ``tractor-sim report``. Where the real ``launch`` package is importable, the same
runs go through it."""

import json
import os
import signal
import subprocess
import sys

import launch_harness
import pytest
import shared_launches
import yaml
from conftest import SCENARIOS, installed_env

pytestmark = pytest.mark.ros

PACKAGE = "tractor_sim_ros"
PY = sys.executable


def _launch_file(prefix, name):
    return os.path.join(prefix, "share", PACKAGE, "launch", name)


def _ros2_launch(prefix, tmp_path, launch_file, arguments, extra=()):
    """``ros2 launch tractor_sim_ros <launch_file> k:=v ...``; the exit codes."""
    env = installed_env(prefix)
    path = _launch_file(prefix, launch_file)
    if launch_harness.real_launch_available():
        return {"launch": launch_harness.run_with_launch(path, arguments, env)}
    description = launch_harness.describe(path, arguments, env, str(tmp_path))
    outcome = launch_harness.run(description, env, str(tmp_path), extra=extra)
    # every node exited 0, or only the documented teardown hang (warned): else each other one is
    # named with its code and whole log
    launch_harness.assert_every_node_ended_well(outcome.codes, outcome.stderr)
    for pid in outcome.pids:  # nothing outlives the launch
        assert not os.path.exists(f"/proc/{pid}") or open(f"/proc/{pid}/stat").read().split()[2] == "Z"
    return outcome.codes


#: (prefix, scenario, options) -> the reference's time series (CSV bytes), made once in the module
_REFERENCES: dict = {}


def _tractor_sim_launch(prefix, tmp_path, scenario, *options):
    """The reference: ``tractor-sim launch`` with the same options, its nodes composed (the
    layouts give the same numbers to the last bit: test_ros_lockstep.py). Launched once per
    scenario and options in the module: two tests compare against the 3 s plough_1d run."""
    key = (str(prefix), scenario, options)
    if key not in _REFERENCES:
        _REFERENCES[key] = _launch_reference(prefix, tmp_path, scenario, *options)
    return _REFERENCES[key]


def _launch_reference(prefix, tmp_path, scenario, *options):
    env = installed_env(prefix)
    csv = tmp_path / "reference.csv"
    p = subprocess.run(
        ["tractor-sim", "launch", scenario, "--composed", "--quiet", "--timeseries", str(csv), *options],
        env=env,
        capture_output=True,
        text=True,
        timeout=240,
        cwd=tmp_path,
    )
    assert p.returncode == 0, p.stderr
    return csv.read_bytes()


def _user_node(prefix, role, params_file, **params):
    """A node of the user's in place of a built-in (here the built-in's own code, run by hand)."""
    exe = os.path.join(prefix, "lib", PACKAGE, "tractor_sim_node")
    cmd = [exe, "--ros-args", "-r", f"__node:={role}", "-r", "__ns:=/tractor", "--params-file", params_file]
    for key, value in params.items():
        cmd += ["-p", f"{key}:={value}"]
    return launch_harness.Process(role, cmd)


def test_xml_with_a_bag_equals_tractor_sim_launch_and_the_bag_reports_complete(installed_prefix, tmp_path):
    bag, csv, res = tmp_path / "bag", tmp_path / "launch.csv", tmp_path / "launch.json"
    _ros2_launch(
        installed_prefix,
        tmp_path,
        "tractor.launch.xml",
        {"bag": str(bag), "duration": "3", "timeseries": str(csv), "json": str(res)},
    )
    ref = _tractor_sim_launch(installed_prefix, tmp_path, os.path.join(SCENARIOS, "plough_1d.yaml"), "--duration", "3")
    assert csv.read_bytes() == ref
    from tractor_sim_ros.cli import main

    assert main(["report", str(bag), "--json", str(tmp_path / "rep.json")]) == 0
    rep, live = json.loads((tmp_path / "rep.json").read_text()), json.loads(res.read_text())
    assert rep["complete"] is True and rep["duration_s"] == 3.0 and live["mode"] == "ros-launch"
    for key in ("fuel_l_per_h", "driveline_efficiency", "distance_m", "slip_rear_mean"):
        assert rep[key] == pytest.approx(live[key], rel=1e-12), key


def test_xml_without_tcu_takes_the_users_node(installed_prefix, tmp_path):
    csv = tmp_path / "launch.csv"
    shipped = os.path.join(installed_prefix, "share", PACKAGE, "config", "ros", "tractor_nodes.yaml")
    tcu = _user_node(installed_prefix, "tcu", shipped, duration_s="3.0")
    _ros2_launch(
        installed_prefix,
        tmp_path,
        "tractor.launch.xml",
        {"without": "tcu", "duration": "3", "timeseries": str(csv)},
        extra=[tcu],
    )
    ref = _tractor_sim_launch(installed_prefix, tmp_path, os.path.join(SCENARIOS, "plough_1d.yaml"), "--duration", "3")
    assert csv.read_bytes() == ref


def test_py_with_the_3d_scenario(installed_prefix, tmp_path, composed_3d_run):
    """The reference: the session's composed 3-D launch (shared_launches.composed_3d_run, which
    test_ros_tf's bag is of): `tractor-sim launch plough_3d.yaml --composed --duration 1.5` from
    the source tree (the installed package is its copy), recording a bag beside, which changes no
    number of the run."""
    csv = tmp_path / "launch.csv"
    _ros2_launch(
        installed_prefix,
        tmp_path,
        "tractor.launch.py",
        {"scenario": "config/scenarios/plough_3d.yaml", "duration": "1.5", "timeseries": str(csv)},
    )
    assert shared_launches.SCENARIO_3D == os.path.join(SCENARIOS, "plough_3d.yaml")
    assert shared_launches.DURATION_3D_S == 1.5
    assert composed_3d_run["rc"] == 0, composed_3d_run["err"]
    ref = composed_3d_run["timeseries"]
    assert csv.read_bytes() == ref


def test_xml_with_the_implement_and_physics_from_a_params_file(installed_prefix, tmp_path):
    """The hitch and the implement are nodes too; nested physics keys in a params file of one's own."""
    csv = tmp_path / "launch.csv"
    mine = tmp_path / "mine.yaml"
    mine.write_text(yaml.safe_dump({"/**": {"ros__parameters": {"vehicle": {"front_ballast_kg": 900.0}}}}))
    description = launch_harness.describe(
        _launch_file(installed_prefix, "tractor.launch.xml"),
        {"scenario": "config/scenarios/plough_implement.yaml"},
        installed_env(installed_prefix),
        str(tmp_path),
    )
    from tractor_sim_ros.tractor import load_scenario

    subsystems = load_scenario(os.path.join(SCENARIOS, "plough_implement.yaml")).subsystems
    assert sorted(p.name for p in description.processes) == sorted(("conductor",) + subsystems)
    assert "hitch" in subsystems
    _ros2_launch(
        installed_prefix,
        tmp_path,
        "tractor.launch.xml",
        {
            "scenario": "config/scenarios/plough_implement.yaml",
            "duration": "3",
            "timeseries": str(csv),
            "params_file": str(mine),
        },
    )
    ref = _tractor_sim_launch(
        installed_prefix,
        tmp_path,
        os.path.join(SCENARIOS, "plough_implement.yaml"),
        "--duration",
        "3",
        "--set",
        "vehicle.front_ballast_kg=900.0",
    )
    assert csv.read_bytes() == ref


def test_the_harness_refuses_what_it_does_not_know(installed_prefix, tmp_path):
    with pytest.raises(ValueError, match="unknown launch arguments"):
        launch_harness.describe(
            _launch_file(installed_prefix, "tractor.launch.xml"),
            {"bagg": "x"},
            installed_env(installed_prefix),
            str(tmp_path),
        )


def test_only_a_finished_node_hung_in_its_participants_deletion_may_be_sigkilled():
    """The one exception _ros2_launch makes, on logs shaped as the node writes them."""
    from tractor_sim_ros.nodes.teardown import TEARDOWN_HANG_MARK

    stopped = "[INFO] [1.0] [tractor.body]: stopped after 300 ticks (exit code 0)\n"
    stack = (
        f"{TEARDOWN_HANG_MARK}\nThread 0x7f (most recent call first):\n"
        '  File "rclpy/node.py", line 1965 in destroy_node\n  File "executables.py", line 188 in _close\n'
    )
    assert launch_harness.finished_then_hung_in_the_middleware(stopped + stack)
    assert not launch_harness.finished_then_hung_in_the_middleware(stopped)  # killed without the stack
    assert not launch_harness.finished_then_hung_in_the_middleware(stack + stopped)  # the stack before the end
    assert not launch_harness.finished_then_hung_in_the_middleware(
        stopped.replace("code 0", "code 1") + stack
    )  # a failed run
    assert not launch_harness.finished_then_hung_in_the_middleware(
        stopped + stack.replace("destroy_node", "step")
    )  # hung elsewhere


def test_a_node_that_ended_otherwise_is_named_with_its_code_and_whole_log():
    """launch_harness.assert_every_node_ended_well, the check of every launch-file test: 0s pass,
    the one exception passes with a warning, and anything else fails naming the node, its code and
    its whole log (past the 240 characters pytest keeps of a dict's repr)."""
    from tractor_sim_ros.nodes.teardown import TEARDOWN_HANG_MARK

    stopped = "[INFO] [1.0] [tractor.body]: stopped after 300 ticks (exit code 0)\n"
    stack = f'{TEARDOWN_HANG_MARK}\n  File "rclpy/node.py", line 1965 in destroy_node\n'
    ok = {"conductor": 0, "engine": 0}
    assert launch_harness.assert_every_node_ended_well(ok, {"conductor": "", "engine": ""}) == set()
    with pytest.warns(UserWarning, match="body: finished its run, then its DDS participant's deletion hung"):
        hung = launch_harness.assert_every_node_ended_well({**ok, "body": -signal.SIGKILL}, {"body": stopped + stack})
    assert hung == {"body"}
    # the node's own end of that hang: faulthandler's exit 1 once the stack is written
    with pytest.warns(UserWarning, match="body: finished its run, then its DDS participant's deletion hung"):
        hung = launch_harness.assert_every_node_ended_well({**ok, "body": 1}, {"body": stopped + stack})
    assert hung == {"body"}
    long_log = "x" * 1000 + " the end of the engine's log"
    with pytest.raises(AssertionError) as failed:
        launch_harness.assert_every_node_ended_well(
            {"conductor": 0, "engine": 1, "body": -signal.SIGKILL}, {"engine": long_log, "body": stopped}
        )
    text = str(failed.value)
    # both named (the SIGKILLed body has no teardown stack: not the exception), with each whole log
    assert "engine (exit 1)" in text and "body (exit -9)" in text and "conductor (exit" not in text
    assert long_log in text and stopped in text
