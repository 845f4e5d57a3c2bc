"""Isolation on every path (issue 30, item 5): with a run going on a ROS domain, a second run is
refused within 5 s with the one clear line "another run is on ROS domain N: ..." whatever starts
it - ``tractor-sim launch``, either shipped launch file, a user's launch file, a single
``tractor_sim_node`` started by hand (with the running run's parameters, so that only the domain
tells it apart) - and the running run stays bit-identical to the in-process run of the same
scenario (no node of the second run acted on its /clock or ticks: a node checks every tick
before it acts, nodes/participant.py).

N starts of each kind (3 here; ``TRACTOR_SIM_ISOLATION_STARTS=10`` for the table in
docs/how-to/ros.md), one after another, against one run paced slowly (RUNNING_RTF, its simulated
time long enough for START_ALLOWANCE_S of wall a start), unpaced once the last start has ended
(UNPACE). A launch file runs as in
test_ros_launch_files.py (test/launch_harness.py, every node as ``ros2 run`` starts it). A
start is refused when the first of its processes says the line (from then on it acts on
nothing, and it cannot start: its conductor waits for every one of its nodes), timed from its
command (a launch file: from the harness starting its nodes; a start that is one process: to
its end, an upper bound); a launch file's conductor, whose exit ends the launch, says it too;
the start has ended when its last process has (a launch: the others stopped as ``launch``
stops them, SIGINT first, 5 s grace)."""

import json
import os
import re
import signal
import subprocess
import sys
import time
import warnings

import pytest
import yaml
from conftest import SCENARIOS, installed_env

pytestmark = pytest.mark.ros

PY = sys.executable
HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
SCENARIO = os.path.join(SCENARIOS, "plough_1d.yaml")
SHIPPED = os.path.join(ROOT, "config", "ros", "tractor_nodes.yaml")
STARTS = int(os.environ.get("TRACTOR_SIM_ISOLATION_STARTS", "3"))
KINDS = ("tractor-sim launch", "tractor.launch.py", "tractor.launch.xml", "user launch file", "node by hand")
LIMIT_S = 5.0  # refused within
END_LIMIT_S = 10.0  # and every process of it gone within (a launch's conductor included)

#: a launch through the harness in a process of its own: the time from starting the nodes to the
#: end of the last one, the exit codes and every node's stderr
HARNESS = """
import json, sys, time
sys.path.insert(0, sys.argv[1])
import os, launch_harness as h
env = dict(os.environ)
d = h.describe(sys.argv[2], json.loads(sys.argv[3]), env, sys.argv[4])
t, t_unix = time.monotonic(), time.time()
o = h.run(d, env, sys.argv[4], timeout_s=60)
print(json.dumps({"wall_s": time.monotonic() - t, "t_unix": t_unix, "codes": o.codes, "stderr": o.stderr}))
"""
MARK = "another run is on ROS domain"
#: the running run's pace while the starts happen: a tick every H / rtf = 0.1 s (plough_1d's H
#: 0.01 s), a tenth of the CPU of real time, which on one core the starts get instead. What a
#: start sees does not change: each path refuses on the first tick it takes (nodes/participant.py:
#: a node waiting for its t0 bus, on /clock; the node by hand, whose digest matches the run's t0
#: bus, on the relayed bus once it has joined; a conductor during its solve, on /clock), which
#: comes at most 0.1 s after it has matched the run's publishers, where at rtf 1 it came within
#: 0.01 s; WIRING_WAIT_S (0.5 s) is counted from that tick, and DIGEST_GRACE_S (1.5 s, a node whose
#: t0 bus is of other parameters says the busy line only if a tick comes in that time) holds 15
#: tick periods. Much slower (rtf 0.01: a tick a second) and a start could see no tick within
#: DIGEST_GRACE_S, and its refusal would wait up to a second more.
RUNNING_RTF = 0.1
#: the wall time a start may take before the running run runs out of simulated time [s]: 40 s,
#: 4.3x the 8.6-9.3 s a start took on average on one core shared with two busy loops and another
#: suite's ROS tests (15 starts in 129-139 s, load 13-16), 6-8x the 5-6 s on two cores at load
#: 15. The run's simulated time is RUNNING_RTF x this x the starts (the unpace script counted as
#: one more: 64 s for 3 starts of each kind), and the run is unpaced once they have ended
#: (UNPACE), so a faster start costs no wall.
START_ALLOWANCE_S = 40.0
#: once every start has run, the running run needs no pacing any longer: `ros2 param set
#: /tractor/conductor rtf 1000` (nodes/conductor.py set_rtf; a 10 us budget a tick, faster than
#: any tick runs) ends the rest of its simulated time in a few seconds, where paced it would take
#: the allowance's unused wall. Pacing changes no number: its time series is still the
#: in-process run's. (Not rtf 0: a paced run set to 0 fails at its end, ZeroDivisionError in
#: the conductor's pacing figures, 2026-12-24.)
UNPACED_RTF = 1000.0
#: (The 30 s are upper bounds of event waits: each returns as soon as the service is there or
#: has answered. A request unanswered for ros_param_probe.RESEND_S is sent again: a response can be
#: lost for good in Fast DDS's request/reply discovery race, "failed to send response",
#: ros2/rclpy#1181, as the unpace's once was under taskset -c 0, /tmp/ci11/taskset1.log. No answer
#: in them is said in one line, exit 1, the run's state beside it.)
UNPACE = """
import sys, time
sys.path.insert(0, sys.argv[2])
import rclpy
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from ros_param_probe import call
rclpy.init()
node = rclpy.create_node("isolation_unpace")
service = "/tractor/conductor/set_parameters"
client = node.create_client(SetParameters, service)
if not client.wait_for_service(timeout_sec=30.0):
    sys.exit(f"unpace: no {service} service within 30 s")
value = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=float(sys.argv[1]))
request = SetParameters.Request(parameters=[Parameter(name="rtf", value=value)])
answer = call(node, client, request, time.monotonic() + 30.0)
if answer is None:
    sys.exit(f"unpace: no answer from {service} within 30 s of the first request")
result = answer.results[0]
print(result.successful, result.reason)
"""


def _env(prefix=None):
    env = installed_env(prefix) if prefix is not None else dict(os.environ)
    if prefix is None:
        env["PYTHONPATH"] = ROOT + os.pathsep + env.get("PYTHONPATH", "")
    return env


def _run(cmd, env, cwd):
    """A start that is one process: (exit code, its output, refused after, its conductor's
    refusal after, ended after) [s]."""
    t = time.monotonic()
    p = subprocess.run(cmd, env=env, cwd=cwd, capture_output=True, text=True, timeout=120)
    wall = time.monotonic() - t
    return p.returncode, p.stderr + p.stdout, wall, wall, wall


def _harness(prefix, launch_file, arguments, work):
    """A launch: the times of the first node's and the conductor's refusal lines (their ROS log
    stamps) from the nodes' start."""
    p = subprocess.run(
        [PY, "-c", HARNESS, HERE, launch_file, json.dumps(arguments), str(work)],
        env=_env(prefix),
        cwd=work,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout.strip().splitlines()[-1])
    first_s = conductor_s = float("inf")
    for text in out["stderr"].values():
        for line in text.splitlines():
            m = re.match(r"\[ERROR\] \[(\d+\.\d+)\] \[tractor\.(\w+)\]: (.*)", line)
            if m and MARK in m.group(3):
                t = float(m.group(1)) - out["t_unix"]
                first_s = min(first_s, t)
                if m.group(2) == "conductor":
                    conductor_s = min(conductor_s, t)
    code = max(abs(c) for c in out["codes"].values())
    return code, "\n".join(out["stderr"].values()), first_s, conductor_s, out["wall_s"]


def _hung_in_teardown(text: str) -> bool:
    """A node that said the refusal line and then hung deleting its DDS participant (the upstream
    hang nodes/executables.py's _close names with faulthandler's stack, also seen after finished
    runs: test_ros_launch_files.py)."""
    from tractor_sim_ros.nodes.teardown import TEARDOWN_HANG_MARK

    refused = text.find(MARK)
    return refused >= 0 and TEARDOWN_HANG_MARK in text[refused:] and "in destroy_node" in text


def _start(kind, i, prefix, tmp_path, duration_s):
    work = tmp_path / f"{kind.replace(' ', '_')}_{i}"
    work.mkdir()
    share = os.path.join(prefix, "share", "tractor_sim_ros", "launch")
    if kind == "tractor-sim launch":
        cmd = [PY, "-m", "tractor_sim_ros.cli", "launch", SCENARIO, "--composed", "--duration", "3", "--quiet"]
        return _run(cmd + ["--json", str(work / "b.json")], _env(), work)
    if kind in ("tractor.launch.py", "tractor.launch.xml"):
        return _harness(prefix, os.path.join(share, kind), {"duration": "3", "json": str(work / "b.json")}, work)
    if kind == "user launch file":
        mine = work / "mine.yaml"
        mine.write_text(yaml.safe_dump({"/**": {"ros__parameters": {"scenario": SCENARIO}}}))
        launch_file = os.path.join(HERE, "user_launch", "my_tractor.launch.py")
        return _harness(prefix, launch_file, {"mine": str(mine), "json": str(work / "b.json")}, work)
    # one node by hand, with the running run's parameters (its t0 bus's digest matches)
    cmd = [PY, "-m", "tractor_sim_ros.nodes.executables", "--ros-args", "-r", "__node:=engine"]
    cmd += ["--params-file", SHIPPED, "-p", f"scenario:={SCENARIO}", "-p", f"duration_s:={duration_s}"]
    return _run(cmd, _env(), work)


def test_every_kind_of_start_on_a_busy_domain_is_refused_within_5_s(installed_prefix, tmp_path):
    domain = os.environ["ROS_DOMAIN_ID"]
    duration_s = round(RUNNING_RTF * START_ALLOWANCE_S * (STARTS * len(KINDS) + 1))
    ref = tmp_path / "ref.csv"
    from tractor_sim_ros.cli import main

    assert main(["run", SCENARIO, "--duration", str(duration_s), "--quiet", "--timeseries", str(ref)]) == 0
    a_csv, a_json = tmp_path / "a.csv", tmp_path / "a.json"
    running = subprocess.Popen(
        [PY, "-m", "tractor_sim_ros.cli", "launch", SCENARIO, "--composed", "--rtf", str(RUNNING_RTF)]
        + ["--duration", str(duration_s), "--timeseries", str(a_csv), "--json", str(a_json)],
        env=_env(),
        cwd=tmp_path,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    rows, late = [], []
    starts_wall_s = None
    try:
        for line in running.stderr:  # until its first tick
            if "first tick" in line:
                break
        t_starts = time.monotonic()
        for kind in KINDS:
            for i in range(STARTS):
                rc, text, refused_s, conductor_s, ended_s = _start(
                    kind, i, installed_prefix, tmp_path, float(duration_s)
                )
                refused = f"{MARK} {domain}" in text
                rows.append((kind, i, rc, refused, refused_s, conductor_s, ended_s))
                assert running.poll() is None, (
                    f"the running run ended during the starts (paced for {duration_s / RUNNING_RTF:.0f} s of wall: "
                    f"{START_ALLOWANCE_S:g} s a start)"
                )
                assert rc != 0 and refused, f"{kind} #{i}: exit {rc}\n{text}"
                # the times are checked once every start has run (the table holds them all)
                if refused_s > LIMIT_S:
                    late.append(f"{kind} #{i}: refused after {refused_s:.2f} s\n{text}")
                if conductor_s > END_LIMIT_S:
                    late.append(f"{kind} #{i}: its conductor said it after {conductor_s:.2f} s\n{text}")
                if ended_s > END_LIMIT_S and _hung_in_teardown(text):
                    warnings.warn(
                        f"{kind} #{i}: refused after {refused_s:.2f} s, then a node's DDS participant deletion "
                        f"hung (Fast DDS 2.14, the stack in its log) and it was SIGKILLed: ended after {ended_s:.2f} s",
                        stacklevel=1,
                    )
                elif ended_s > END_LIMIT_S:
                    late.append(f"{kind} #{i}: ended after {ended_s:.2f} s\n{text}")
        starts_wall_s = time.monotonic() - t_starts
        unpace = subprocess.run(
            [PY, "-c", UNPACE, str(UNPACED_RTF), HERE], env=_env(), capture_output=True, text=True, timeout=120
        )
        state = "still running" if running.poll() is None else f"ended, exit {running.returncode}"
        assert unpace.returncode == 0 and unpace.stdout.split() == ["True"], (
            f"{unpace.stdout}{unpace.stderr}(the running run: {state})"
        )
        _out, err = running.communicate(timeout=duration_s + 120)
    finally:
        if running.poll() is None:
            os.killpg(running.pid, signal.SIGINT)
            running.wait(timeout=30)
        print(f"\nload average (1 min) at the end: {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
        if starts_wall_s is not None:
            paced_s = duration_s / RUNNING_RTF
            print(f"{len(rows)} starts in {starts_wall_s:.1f} s of wall (the run paced for {paced_s:.0f} s)")
        print("| start | refused with the line | exit | refused after [s] | its conductor [s] | ended after [s] |")
        print("|---|---|---|---|---|---|")
        for kind, i, rc, refused, refused_s, conductor_s, ended_s in rows:
            print(
                f"| {kind} #{i + 1} | {'yes' if refused else 'NO'} | {rc} | {refused_s:.2f} | {conductor_s:.2f} "
                f"| {ended_s:.2f} |"
            )
    assert not late, "\n".join(late)
    assert running.returncode == 0, err
    run_a = json.loads(a_json.read_text())
    assert run_a["status"] == "ok"
    assert [change["rtf"] for change in run_a["rtf_changes"]] == [UNPACED_RTF]  # paced until the last start
    assert a_csv.read_bytes() == ref.read_bytes()  # the running run: its own numbers, to the bit
