"""A run under way does not fail because a stranger appeared on its ROS domain (issue 30 item 5):
a node of a run that began later, which discovery showed nothing of this run (the isolation
failure of docs/how-to/ros.md's isolation section), sends /clock ticks ahead of this run's step.
The running run says so once ("a stranger appeared on ROS domain N") and goes on, its numbers
those of ``tractor-sim run`` to the bit (it acted on none of the stranger's ticks); before
this test's fix its participants took the tick for a refusal of their own run, and the run ended
with exit 1.

The stranger here is a bare /clock publisher (rosgraph_msgs/Clock, t = 500 s, far ahead of any
tick the 6 s run reaches), standing in for the later run's conductor."""

import json
import subprocess

import pytest
from test_ros_lockstep import PY, SCENARIO, _env, procs  # noqa: F401  (procs: the fixture)

from tractor_sim_ros.cli import main
from tractor_sim_ros.wire.bag import read_series

pytestmark = pytest.mark.ros

STRANGER = """
import time
import rclpy
from rosgraph_msgs.msg import Clock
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
    assert main(["run", SCENARIO, "--duration", "6", "--quiet", "--timeseries", str(ref)]) == 0
    running = procs.start(
        [PY, "-m", "tractor_sim_ros.cli", "launch", SCENARIO, "--composed", "--rtf", "1", "--duration", "6"]
        + ["--json", str(tmp_path / "a.json"), "--timeseries", str(tmp_path / "a.csv")]
        + bag,
        env=_env(ROS_LOG_DIR=str(tmp_path / "log")),  # the nodes' log files (their console is off)
    )
    head = []
    for line in running.stderr:  # until its first tick: the stranger comes during the run
        head.append(line)
        if "first tick" in line:
            break
    stranger = subprocess.Popen([PY, "-c", STRANGER], env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    procs.procs.append(stranger)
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
        assert {len(v) for v in series.values()} == {round(6.0 / 0.01) + 1}  # t = 0, H, ..., 6 s
    logs = "".join(f.read_text(errors="replace") for f in (tmp_path / "log").rglob("*.log"))
    assert logs.count("a stranger appeared on ROS domain") >= 1, logs[-3000:]
