"""The teardown guards (tractor_sim_ros/nodes/teardown.py, used by the node executable's
``_close`` and by ``tractor-sim play``), with the middleware's hang made on purpose: a composed
run of every node whose first ``destroy_node`` blocks, once releasing the GIL (the Python
watchdog ends the process with the run's code) and once holding it (only faulthandler's C thread
can act: it writes every thread's stack and ends the process with exit 1); the same for a
playback; and the launcher's reading of a conductor or a recorder that hung so after a run that
ended well (it wrote its run's code first). The hang stands in for Fast DDS 2.14.5's, caught with
gdb on 2026-12-22 in a launch of nine processes."""

import json
import os
import re
import subprocess
import sys
import time

import launch_harness
import pytest
import yaml
from conftest import CONFIG, ROOT

from tractor_sim_ros.nodes.teardown import TEARDOWN_DUMP_S, TEARDOWN_HANG_MARK, TEARDOWN_LIMIT_S

pytestmark = pytest.mark.ros

ROLES = ["conductor", "engine", "tcu", "cvt", "body", "tyre_soil", "load"]

#: Run as ``python -c``: the first destroy_node of the process blocks, through a ctypes.PyDLL call
#: (which keeps the GIL) or time.sleep (which releases it), then the run's executable goes on as
#: installed. It blocks until SECONDS after the teardown armed its guards (the call to
#: faulthandler.dump_traceback_later, recorded here), so a hold meant to outlast TEARDOWN_DUMP_S
#: does by the same margin however long the acknowledgements before it took; the process writes
#: when its hold starts and how long it lasts.
HANG = """
import ctypes, faulthandler, sys, time
import rclpy.node
from tractor_sim_ros.nodes.executables import main
armed = []
later = faulthandler.dump_traceback_later
def dump_traceback_later(timeout, *args, **kwargs):
    armed.append(time.monotonic())
    return later(timeout, *args, **kwargs)
faulthandler.dump_traceback_later = dump_traceback_later
original = rclpy.node.Node.destroy_node
done = []
def destroy_node(self):
    if not done:
        done.append(1)
        now = time.monotonic() - armed[-1]
        left_us = max(0, round(({seconds} - now) * 1e6))
        print(f"holding from {{now:.3f}} s after the guards for {{left_us / 1e6:.3f}} s", file=sys.stderr, flush=True)
        if {holds_gil}:
            ctypes.PyDLL(None).usleep(left_us)  # one C call: the GIL held throughout
        else:
            time.sleep(left_us / 1e6)
    return original(self)
rclpy.node.Node.destroy_node = destroy_node
main(["tractor_sim_node"] + sys.argv[1:])
"""


def _run(tmp_path, holds_gil: bool, seconds: float) -> subprocess.CompletedProcess:
    with open(os.path.join(CONFIG, "ros", "tractor_nodes.yaml")) as fh:
        params = yaml.safe_load(fh)
    params["/**"]["ros__parameters"]["duration_s"] = 0.5
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump(params))
    env = dict(os.environ, PYTHONPATH=ROOT + os.pathsep + os.environ.get("PYTHONPATH", ""))
    code = HANG.format(holds_gil=holds_gil, seconds=seconds)
    return subprocess.run(
        [sys.executable, "-c", code, *ROLES, "--ros-args", "-r", "__ns:=/tractor", "--params-file", str(path)],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=180,
    )


def test_a_hang_that_releases_the_gil_ends_with_the_runs_code(tmp_path):
    """destroy_node blocks for 10 minutes: the watchdog exits after TEARDOWN_LIMIT_S with code 0."""
    p = _run(tmp_path, holds_gil=False, seconds=600)
    assert p.returncode == 0, p.stderr
    assert re.search(r"stopped after 50 ticks \(exit code 0\)", p.stderr), p.stderr
    assert f"the middleware's teardown took over {TEARDOWN_LIMIT_S:g} s; exiting with the run's code 0" in p.stderr, (
        p.stderr
    )
    assert TEARDOWN_HANG_MARK not in p.stderr


def test_a_hang_that_holds_the_gil_writes_every_threads_stack_and_ends_the_process(tmp_path):
    """destroy_node holds the GIL for a minute, as Fast DDS's set_listener spins in the real hang:
    faulthandler's C thread, which needs no GIL, writes every thread's stack TEARDOWN_DUMP_S after
    the guards (naming destroy_node, after the finished run's line: what the launch-file tests
    accept) and ends the process with exit 1, long before the hold would have ended."""
    hold_s = 60.0
    t0 = time.monotonic()
    p = _run(tmp_path, holds_gil=True, seconds=hold_s)
    wall_s = time.monotonic() - t0
    held = re.search(r"holding from ([0-9.]+) s after the guards for ([0-9.]+) s", p.stderr)
    assert held and float(held.group(1)) < TEARDOWN_DUMP_S, p.stderr  # the hold began before the dump was due
    assert p.returncode == 1, p.stderr
    assert wall_s < hold_s, wall_s  # ended by the guard, not by the hold's end
    assert TEARDOWN_HANG_MARK in p.stderr and "in destroy_node" in p.stderr, p.stderr
    assert launch_harness.finished_then_hung_in_the_middleware(p.stderr), p.stderr


#: A sitecustomize (on the launched processes' PYTHONPATH) that makes the process whose first
#: argument is TEST_HANG_ROLE (a node's first role, or ``play``) hang for TEST_HANG_HOLD_S right
#: after its teardown guards are armed (the faulthandler's), or in its first ``destroy_node``
#: (TEST_HANG_AT=destroy_node: where Fast DDS's hangs, guards or not), holding the GIL as Fast
#: DDS's does (or releasing it: TEST_HANG_RELEASES_GIL).
HANG_AFTER_THE_RUN = """
import ctypes, faulthandler, os, sys, time
def hang():
    hold_s = float(os.environ["TEST_HANG_HOLD_S"])
    if os.environ.get("TEST_HANG_RELEASES_GIL"):
        time.sleep(hold_s)  # the GIL released
    else:
        ctypes.PyDLL(None).usleep(int(hold_s * 1e6))  # the GIL held
role = os.environ.get("TEST_HANG_ROLE")
if os.environ.get("TEST_HANG_HOLD_S") and os.environ.get("TEST_HANG_AT") == "destroy_node":
    if sys.argv[1:2] == [role]:  # (a process started with its role: the first destroy_node hangs)
        import rclpy.node
        destroy = rclpy.node.Node.destroy_node
        done = []
        def destroy_node(self):
            if not done:
                done.append(1)
                hang()
            return destroy(self)
        rclpy.node.Node.destroy_node = destroy_node
elif os.environ.get("TEST_HANG_HOLD_S"):
    later = faulthandler.dump_traceback_later
    def dump_traceback_later(timeout, *args, **kwargs):
        later(timeout, *args, **kwargs)
        # the roles as the node's process has them by now (a node forked by the node host too)
        if sys.argv[1:2] == [role]:
            hang()
    faulthandler.dump_traceback_later = dump_traceback_later
"""


#: The launcher's warning for a process hung in the teardown after a run that ended well.
HUNG_AFTER_ITS_RUN = r"{role} \(pid \d+\) ended its run with exit code 0, then hung in the middleware's teardown"


def _with_a_hang(tmp_path, role: str, command: list[str], releases_gil: bool = False, at: str = "guards"):
    """``tractor-sim COMMAND`` with the process whose first argument is ``role`` hanging for 60 s
    once its teardown guards are armed: (the finished process, its wall time [s])."""
    hook = tmp_path / "hook"
    hook.mkdir()
    (hook / "sitecustomize.py").write_text(HANG_AFTER_THE_RUN)
    env = dict(
        os.environ,
        PYTHONPATH=os.pathsep.join([str(hook), ROOT, os.environ.get("PYTHONPATH", "")]),
        TEST_HANG_ROLE=role,
        TEST_HANG_HOLD_S="60",
        ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
    )
    if releases_gil:
        env["TEST_HANG_RELEASES_GIL"] = "1"
    env["TEST_HANG_AT"] = at
    t0 = time.monotonic()
    p = subprocess.run(
        [sys.executable, "-m", "tractor_sim_ros.cli", *command],
        cwd=ROOT,
        env=env,
        capture_output=True,
        text=True,
        timeout=180,
    )
    return p, time.monotonic() - t0


def _launch_with_a_hang(tmp_path, role: str, *args: str) -> tuple[subprocess.CompletedProcess, float]:
    scenario = os.path.join(CONFIG, "scenarios", "plough_1d.yaml")
    launch = ["launch", scenario, "--duration", "0.5", "--quiet", "--json", str(tmp_path / "run.json"), *args]
    return _with_a_hang(tmp_path, role, launch)


def test_a_launch_whose_conductor_hangs_in_the_teardown_after_its_run_is_complete(tmp_path):
    """The conductor's process (composed: every node in it) ends its run with code 0, then hangs
    in the middleware's teardown holding the GIL: faulthandler ends it with exit 1. It wrote its
    run's code before the teardown, so ``tractor-sim launch`` says what happened in one warning
    and exits 0 with the run's results (status ok), as for any other node's teardown hang."""
    p, wall_s = _launch_with_a_hang(tmp_path, "conductor", "--composed")
    assert TEARDOWN_HANG_MARK in p.stderr and "in _close" in p.stderr, p.stderr  # it did hang, in the teardown
    assert wall_s < 60.0, wall_s  # ended by the guard
    assert p.returncode == 0, p.stderr
    assert re.search(HUNG_AFTER_ITS_RUN.format(role="composed"), p.stderr), p.stderr
    results = json.loads((tmp_path / "run.json").read_text())
    assert results["status"] == "ok" and results["ticks"] == 50, results


def test_a_launch_whose_recorder_hangs_in_the_teardown_after_closing_its_bag_is_complete(tmp_path):
    """A recorder of its own process (``--recorder-process``) closes its bag when the conductor's
    done reaches it, ends its run with code 0, then hangs in the teardown holding the GIL (seen
    once in CI, in test_ros_lockstep_losses): the launcher, finding it still running (or ended by
    faulthandler, exit 1) after the run, reads its code and says so in one warning; the launch
    exits 0 and the bag holds every tick of the run (read back from the bag alone)."""
    bag = tmp_path / "bag"
    p, wall_s = _launch_with_a_hang(tmp_path, "recorder", "--recorder-process", "--bag", str(bag))
    assert wall_s < 60.0, wall_s
    assert p.returncode == 0, p.stderr
    assert re.search(HUNG_AFTER_ITS_RUN.format(role="recorder"), p.stderr), p.stderr
    assert "its bag is closed and complete" in p.stderr, p.stderr
    results = json.loads((tmp_path / "run.json").read_text())
    assert results["status"] == "ok" and results["ticks"] == 50, results
    from tractor_sim_ros.wire import bag as bagio

    assert (bag / "metadata.yaml").is_file()  # closed, not recovered
    series = bagio.read_series(str(bag))[0]
    assert len(series["t_s"]) == 51 and series["t_s"][-1] == pytest.approx(0.5), series["t_s"]  # t0 .. 0.50 s


@pytest.mark.parametrize("releases_gil", [False, True], ids=["holds-the-gil", "releases-the-gil"])
def test_a_playback_whose_teardown_hangs_ends_all_the_same(tmp_path, releases_gil):
    """``tractor-sim play`` has played its bag (its summary printed), then its ``destroy_node``
    hangs for a minute: without the guards (nodes.teardown) the process spins for ever at
    100 % of a core in the real hang. Holding the GIL: every thread's stack after TEARDOWN_DUMP_S,
    exit 1; releasing it: the watchdog's line after TEARDOWN_LIMIT_S and the playback's code, 0.
    Both long before the hold would end."""
    from tractor_sim_ros.cli import main

    bag = tmp_path / "bag"
    scenario = os.path.join(CONFIG, "scenarios", "plough_1d.yaml")
    assert main(["run", scenario, "--duration", "0.2", "-q", "--bag", str(bag)]) == 0
    play = ["play", str(bag), "--rate", "0", "--topics", "/tractor/engine/state"]  # (no tf2_msgs on PyPI)
    p, wall_s = _with_a_hang(tmp_path, "play", play, releases_gil=releases_gil, at="destroy_node")
    assert wall_s < 60.0, wall_s
    # the summary, before the teardown
    assert re.search(r"tractor-sim play: .*: published [1-9]\d* messages", p.stdout), p.stdout + p.stderr
    if releases_gil:
        assert p.returncode == 0, p.stderr
        assert f"tractor-sim play: the middleware's teardown took over {TEARDOWN_LIMIT_S:g} s" in p.stderr, p.stderr
        assert TEARDOWN_HANG_MARK not in p.stderr
    else:
        assert p.returncode == 1, p.stderr
        assert TEARDOWN_HANG_MARK in p.stderr and "in _play" in p.stderr, p.stderr
