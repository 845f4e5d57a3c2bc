"""A run under way does not fail because a stranger appeared on its ROS domain (issue 30 item 5):
a node of a run that began later, which discovery showed nothing of this run (the isolation
failure of docs/how-to/ros.md's isolation section), sends /clock ticks ahead of this run's step.
The running run says so once ("a stranger appeared on ROS domain N") and goes on, its numbers
those of ``tractor-sim run`` to the bit (it acted on none of the stranger's ticks); before
this test's fix its participants took the tick for a refusal of their own run, and the run ended
with exit 1.

The stranger here is a bare /clock publisher (rosgraph_msgs/Clock, t = 500 s, far ahead of any
tick the run reaches), standing in for the later run's conductor."""

import json
import subprocess

import pytest
from test_ros_lockstep import PY, SCENARIO, _env, procs  # noqa: F401  (procs: the fixture)

from tractor_sim_ros.cli import main
from tractor_sim_ros.wire.bag import read_series

pytestmark = pytest.mark.ros

#: the run: plough_1d paced at real time for DURATION_S. What is asserted (the run ends well, its
#: numbers are those of ``tractor-sim run``, the bag holds every tick, the stranger is named) needs
#: only the stranger's ticks to reach the running run: its process has imported rclpy before the
#: run's first tick (it is started beside the launch and waits on its stdin) and joins the domain
#: when that tick comes, a fraction of a second of the 3 s (6 s before, the stranger's Python
#: start-up, about 1 s of a loaded machine, inside the run)
DURATION_S = 3.0

STRANGER = """
import sys
import time
import rclpy
from rosgraph_msgs.msg import Clock
sys.stdin.readline()  # the running run's first tick: the stranger joins the domain only then
rclpy.init()
node = rclpy.create_node("stranger_clock")
pub = node.create_publisher(Clock, "/clock", 10)
end = time.monotonic() + 30.0  # (stopped by the test once the run has ended)
while time.monotonic() < end:
    msg = Clock()
    msg.clock.sec = 500
    pub.publish(msg)
    time.sleep(0.05)
node.destroy_node()
rclpy.try_shutdown()
"""


@pytest.mark.parametrize("recorder", [False, True], ids=["composed", "recorder-process"])
def test_a_running_run_goes_on_when_a_strangers_ticks_come(procs, tmp_path, recorder):
    """With --recorder-process the recorder of its own (an observer) also takes the stranger's
    ticks: it stores none of them and the run's bag holds every tick of the run."""
    ref = tmp_path / "ref.csv"
    bag = ["--bag", str(tmp_path / "bag"), "--recorder-process"] if recorder else []
    duration = f"{DURATION_S:g}"
    assert main(["run", SCENARIO, "--duration", duration, "--quiet", "--timeseries", str(ref)]) == 0
    # the stranger's process imports beside the launch's start-up; it joins the domain at the first tick
    stranger = subprocess.Popen(
        [PY, "-c", STRANGER],
        env=_env(),
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    procs.procs.append(stranger)
    running = procs.start(
        [PY, "-m", "tractor_sim_ros.cli", "launch", SCENARIO, "--composed", "--rtf", "1", "--duration", duration]
        + ["--json", str(tmp_path / "a.json"), "--timeseries", str(tmp_path / "a.csv")]
        + bag,
        env=_env(ROS_LOG_DIR=str(tmp_path / "log")),  # the nodes' log files (their console is off)
    )
    head = []
    for line in running.stderr:  # until its first tick: the stranger comes during the run
        head.append(line)
        if "first tick" in line:
            break
    stranger.stdin.write("go\n")
    stranger.stdin.flush()
    _out, rest = running.communicate(timeout=60)
    err = "".join(head) + rest
    stranger.terminate()
    stranger.communicate(timeout=30)
    assert running.returncode == 0, err
    results = json.loads((tmp_path / "a.json").read_text())
    assert results["status"] == "ok", results
    assert (tmp_path / "a.csv").read_bytes() == ref.read_bytes()  # acted on none of the stranger's ticks
    if recorder:  # every tick of the run, complete (read_series raises on a missing one), none more
        series, _meta = read_series(str(tmp_path / "bag"))
        assert {len(v) for v in series.values()} == {round(DURATION_S / 0.01) + 1}  # t = 0, H, ..., DURATION_S
    logs = "".join(f.read_text(errors="replace") for f in (tmp_path / "log").rglob("*.log"))
    assert logs.count("a stranger appeared on ROS domain") >= 1, logs[-3000:]
