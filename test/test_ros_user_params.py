"""User parameters win (issue 30, item 3): a ROS user's parameters outrank the shipped ones in the
order docs/how-to/ros.md gives - the code's defaults < the package's params file < a user's
params file < parameters set inline in a launch file < ``-p`` on the command line - block by
block: a later file's ``/**`` block outranks an earlier file's ``/tractor/conductor`` block
(rcl alone puts every node's own block above every wildcard one, ``-p`` included: a conductor
``results_json`` set inline was silently dropped).

The launch files run as in test_ros_launch_files.py (test/launch_harness.py: every node started
as ``ros2 run`` would, from a colcon-style install), each launch in a process of its own so that
its temporary files can be counted once it has ended."""

import json
import os
import subprocess
import sys

import launch_harness
import pytest
import yaml
from conftest import SCENARIOS, installed_env

pytestmark = pytest.mark.ros

PACKAGE = "tractor_sim_ros"
HERE = os.path.dirname(os.path.abspath(__file__))
SHIPPED = os.path.join(os.path.dirname(HERE), "config", "ros", "tractor_nodes.yaml")


def _params_file(path, blocks):
    path.write_text(yaml.safe_dump({b: {"ros__parameters": v} for b, v in blocks.items()}))
    return str(path)


def _conductor_config(args):
    """The conductor's run parameters as it reads them from the command line ``args``."""
    import rclpy

    from tractor_sim_ros.nodes.config import make_node, read_config

    argv = ["tractor_sim_node", "--ros-args", *args]
    ctx = rclpy.context.Context()
    rclpy.init(args=argv, context=ctx)
    try:
        node = make_node("conductor", context=ctx)
        try:
            cfg = read_config(node, argv=argv)
            return cfg, node.get_parameter("results_json").value
        finally:
            node.destroy_node()
    finally:
        rclpy.shutdown(context=ctx)


def test_each_layer_outranks_the_ones_below_block_by_block(tmp_path):
    scenario = os.path.join(SCENARIOS, "plough_1d.yaml")
    # the user's file: a /tractor/conductor block (outranks the shipped one of the same name)
    user = _params_file(
        tmp_path / "user.yaml",
        {"/**": {"scenario": scenario}, "/tractor/conductor": {"results_json": "user.json", "mode": "user"}},
    )
    # inline parameters as launch writes them for a node without a fully specified name: /**
    inline = _params_file(tmp_path / "inline.yaml", {"/**": {"results_json": "inline.json", "timeout_s": 7.0}})
    shipped_only, _ = _conductor_config(["--params-file", SHIPPED, "-p", f"scenario:={scenario}"])
    assert shipped_only.results_json == "" and shipped_only.mode == "ros"  # the shipped file's values
    cfg, _ = _conductor_config(["--params-file", SHIPPED, "--params-file", user])
    assert (cfg.results_json, cfg.mode) == ("user.json", "user")  # user file > package file
    cfg, declared = _conductor_config(["--params-file", SHIPPED, "--params-file", user, "--params-file", inline])
    # inline (/**, later) > the user's /tractor/conductor block (earlier); what it did not set stays the user's
    assert (cfg.results_json, cfg.mode, cfg.timeout_s) == ("inline.json", "user", 7.0)
    assert declared == "inline.json"  # `ros2 param get` answers the value the run uses
    # the command line outranks every file, before or after them on it
    for where in ("before", "after"):
        p = ["-p", "results_json:=cli.json"]
        files = ["--params-file", SHIPPED, "--params-file", user, "--params-file", inline]
        cfg, _ = _conductor_config(p + files if where == "before" else files + p)
        assert cfg.results_json == "cli.json", where
    # a later file's own block still outranks an earlier file's /**
    own = _params_file(tmp_path / "own.yaml", {"/tractor/conductor": {"timeout_s": 9.0}})
    cfg, _ = _conductor_config(
        ["--params-file", SHIPPED, "--params-file", inline, "--params-file", own, "-p", f"scenario:={scenario}"]
    )
    assert cfg.timeout_s == 9.0
    # a block of another node is not read
    other = _params_file(
        tmp_path / "other.yaml", {"/t2/conductor": {"timeout_s": 3.0}, "/tractor/engine": {"timeout_s": 4.0}}
    )
    cfg, _ = _conductor_config(["--params-file", SHIPPED, "--params-file", other, "-p", f"scenario:={scenario}"])
    assert cfg.timeout_s == 5.0


def _launch(prefix, tmp_path, launch_file, arguments, timeout_s=240):
    """``ros2 launch`` of ``launch_file`` in a process of its own, its temp directory a fresh
    one; the nodes' exit codes and what the temp directory holds once the launch has ended."""
    env = installed_env(prefix)
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    env["TMPDIR"] = str(tmp)
    code = (
        "import json, sys; sys.path.insert(0, sys.argv[1]); import launch_harness as h; "
        "args = json.loads(sys.argv[3]); import os; env = dict(os.environ); "
        "d = h.describe(sys.argv[2], args, env, sys.argv[4]); o = h.run(d, env, sys.argv[4]); "
        "print(json.dumps({'codes': o.codes, 'stderr': o.stderr}))"
    )
    work = tmp_path / "work"
    work.mkdir(exist_ok=True)
    p = subprocess.run(
        [sys.executable, "-c", code, HERE, launch_file, json.dumps(arguments), str(work)],
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout_s,
        cwd=str(work),
    )
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout.strip().splitlines()[-1])
    print(f"{os.path.basename(launch_file)}: exit codes {out['codes']}")  # (-rA shows them for a passed test)
    return out["codes"], out["stderr"], sorted(os.listdir(tmp))


def test_a_user_launch_file_inline_conductor_parameter_takes_effect(installed_prefix, tmp_path):
    mine = _params_file(
        tmp_path / "mine.yaml",
        {
            "/**": {"scenario": "config/scenarios/plough_1d.yaml"},
            "/tractor/conductor": {
                "results_json": str(tmp_path / "from_mine.json"),
                "timeseries_csv": str(tmp_path / "mine.csv"),
            },
        },
    )
    res = tmp_path / "inline.json"
    codes, stderr, left = _launch(
        installed_prefix,
        tmp_path,
        os.path.join(HERE, "user_launch", "my_tractor.launch.py"),
        {"mine": mine, "json": str(res)},
    )
    launch_harness.assert_every_node_ended_well(codes, stderr)  # or only the documented teardown hang
    assert res.exists() and not (tmp_path / "from_mine.json").exists()  # inline > the user's file
    results = json.loads(res.read_text())
    assert results["mode"] == "my-launch" and results["status"] == "ok"  # inline > the shipped "ros"
    assert results["duration_s"] == 2.0
    assert (tmp_path / "mine.csv").exists()  # the user's file > the shipped timeseries_csv ""


def test_the_shipped_launch_file_takes_the_users_params_file_below_its_arguments(installed_prefix, tmp_path):
    """tractor.launch.py with ``params_file:=``: the user's file outranks the launch's own
    defaults (duration, the conductor's outputs), an argument given outranks the file; no
    ``tractor_run_*`` file stays in the temp directory."""
    mine = _params_file(
        tmp_path / "mine.yaml",
        {
            "/**": {"duration_s": 2.0},
            "/tractor/conductor": {
                "results_json": str(tmp_path / "from_mine.json"),
                "timeseries_csv": str(tmp_path / "mine.csv"),
            },
        },
    )
    res = tmp_path / "arg.json"
    share = os.path.join(installed_prefix, "share", PACKAGE, "launch", "tractor.launch.py")
    codes, stderr, left = _launch(installed_prefix, tmp_path, share, {"params_file": mine, "json": str(res)})
    launch_harness.assert_every_node_ended_well(codes, stderr)  # or only the documented teardown hang
    assert res.exists() and not (tmp_path / "from_mine.json").exists()  # json:= > the user's file
    results = json.loads(res.read_text())
    assert results["duration_s"] == 2.0 and results["mode"] == "ros-launch"  # the user's file > the launch's 0
    assert (tmp_path / "mine.csv").exists()
    assert not [n for n in left if n.startswith("tractor_run_")], left
