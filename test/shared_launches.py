"""Launched runs that serve the assertions of several ROS test modules (issue 31 item 5): a launch
costs its start-up (1-5 s of a loaded machine) on top of its paced wall time, and the ``ros``
xdist group, one test after another on one worker, is the suite's critical path.

:func:`paced_plough_run` is the one paced, composed plough_1d run that test_ros_qos (a default
QoS subscriber; parameter services and /rosout), test_ros_runs_apart (the wiring a client reads)
and test_ros_claims (the pacing figures of ``--rtf``) observe, each through a probe process of
its own started before the launch, as each test started its own before. :func:`composed_3d_run`
is the one composed, recorded 3-D run whose bag test_ros_tf reads and whose time series is the
reference of test_ros_launch_files' 3-D launch file. Each is made once in the session
(``conftest.paced_plough_run``, ``conftest.composed_3d_run``, under
``conftest.once_per_session``'s file lock)."""

import json
import os

from conftest import ROOT

ECHO = os.path.join(ROOT, "test", "ros_default_qos_echo.py")
PROBE = os.path.join(ROOT, "test", "ros_param_probe.py")
ECHO_TOPICS = ("/tractor/cvt/state", "/tractor/body/state", "/clock")
PROBED_NODE = "/tractor/engine"

#: the run: 16 s of the cycle paced at RTF 2 (8 s of wall) from the moment the parameter probe
#: has its answers, the length test_ros_qos' echo needs (it must match during the first half and
#: then see 90 % of the ticks). Until then it is paced at START_RTF: the probe lists and reads the
#: engine node's parameters while the run waits for it (an event, not a window of wall time: on
#: one slow core its answers once came after the 8 s of wall a run at RTF 2 lasts,
#: /tmp/ci11/taskset1.log), then sets the conductor's rtf to RTF (PROBE_ARGS); the conductor
#: records the change (results' rtf_changes: the tick and wall time it re-anchors at) and
#: test_ros_claims checks the pacing figures of the stretch at RTF. Answered before t0, the
#: whole run is at RTF and no change is recorded. START_RTF bounds the run if the probe never
#: answers (64 s of wall; the probe itself sets RTF after ANSWERS_S). The other observers need a
#: paced run of a few seconds of wall (the wiring probe reads the latched wiring), which this is.
DURATION_S = 16.0
RTF = 2.0
START_RTF = 0.25
TICK_S = 0.01  # plough_1d's tick (config/scenarios/plough_1d.yaml)
TICKS = round(DURATION_S / TICK_S)  # 1600
LAUNCH_ARGS = (
    "--duration",
    f"{DURATION_S:g}",
    "--rtf",
    f"{START_RTF:g}",
    "--views-rate",
    "0",
    "--quiet",
    "--composed",
)
PROBE_ARGS = (PROBED_NODE, "--then-rtf", f"{RTF:g}")

WIRING_PROBE = """
import rclpy, sys
from diagnostic_msgs.msg import DiagnosticStatus
from tractor_sim_ros import wire
rclpy.init()
n = rclpy.create_node('wiring_probe')
got = []
n.create_subscription(DiagnosticStatus, wire.WIRING_TOPIC, got.append, wire.qos(wire.LATCHED))
while not got:
    rclpy.spin_once(n, timeout_sec=0.1)
print(repr({v.key: v.value for v in got[0].values}), flush=True)
import os
os._exit(0)  # the answer is out: no rclpy teardown to hang in (ros_param_probe.py)
"""


def paced_plough_run(tmp_dir) -> dict:
    """``tractor-sim launch plough_1d.yaml LAUNCH_ARGS --json`` with three observers started
    before it: the default-QoS echo (ECHO on ECHO_TOPICS), the parameter probe (PROBE on
    PROBED_NODE, which sets the run's rtf to RTF once answered) and the wiring probe. Returns
    plain data (pickled for the session's other workers): the launch's exit code and stderr, its
    JSON results (None if it wrote none), and each observer's first line and output. Nothing is
    asserted here: each test asserts its own."""
    from test_ros_lockstep import PY, Procs

    res_path = os.path.join(str(tmp_dir), "r.json")
    procs = Procs()
    try:
        echo = procs.start([PY, ECHO, *ECHO_TOPICS])
        probe = procs.start([PY, PROBE, *PROBE_ARGS])
        wiring = procs.start([PY, "-c", WIRING_PROBE])
        echo_ready = echo.stdout.readline().strip()
        probe_ready = probe.stdout.readline().strip()
        rc, _out, err = procs.launch(*LAUNCH_ARGS, "--json", res_path, timeout=120)
        echo_out, echo_err = echo.communicate(timeout=120)
        probe_out, probe_err = probe.communicate(timeout=120)
        wiring_out, _ = wiring.communicate(timeout=30)
    finally:
        procs.close()
    results = json.loads(open(res_path).read()) if os.path.exists(res_path) else None
    return {
        "rc": rc,
        "err": err,
        "results": results,
        "echo_ready": echo_ready,
        "echo_out": echo_out,
        "echo_err": echo_err,
        "probe_ready": probe_ready,
        "probe_out": probe_out,
        "probe_err": probe_err,
        "wiring_out": wiring_out,
    }


#: the 3-D run: plough_3d for 1.5 s through the nodes, composed, recorded (test_ros_tf: the robot
#: model and TF from its bag, DURATION there) with its time series (test_ros_launch_files: the
#: reference tractor.launch.py's 3-D run must equal to the last bit)
SCENARIO_3D = os.path.join(ROOT, "config", "scenarios", "plough_3d.yaml")
DURATION_3D_S = 1.5


def composed_3d_run(tmp_dir) -> dict:
    """``tractor-sim launch plough_3d.yaml --composed --duration 1.5 --quiet --bag BAG
    --timeseries CSV`` from the source tree: its exit code and stderr, the bag's path and the
    time series' bytes (None if it wrote none). The bag is recorded beside the run and changes no
    number of it (test_ros_tf: a recorder of its own and an in-process bag hold the same bytes)."""
    import subprocess

    from test_ros_lockstep import PY, _env

    bag = os.path.join(str(tmp_dir), "bag")
    csv = os.path.join(str(tmp_dir), "reference.csv")
    p = subprocess.run(
        [PY, "-m", "tractor_sim_ros.cli", "launch", SCENARIO_3D, "--composed", "--duration", f"{DURATION_3D_S:g}"]
        + ["--quiet", "--bag", bag, "--timeseries", csv],
        cwd=ROOT,
        env=_env(),
        capture_output=True,
        text=True,
        timeout=180,
    )
    timeseries = open(csv, "rb").read() if os.path.exists(csv) else None
    return {"rc": p.returncode, "err": p.stderr, "bag": bag, "timeseries": timeseries}


def views_every_4_ticks_bag_run(tmp_dir) -> dict:
    """``tractor-sim launch plough_1d.yaml --composed --duration 1 --views 4 --json LIVE --bag``
    (no PATH: into bags/<scenario>-<timestamp>/ under its working directory ``tmp_dir``/work):
    test_ros_views' deprecated ``--views N`` (its warning, every 4th tick of the views, every tick
    of the state topics) and test_ros_claims' default bag location (the bag where it said, complete
    for ``tractor-sim report``), neither of which depends on the other's option. Its exit code,
    stderr, working directory and the path of its JSON results."""
    import subprocess

    from test_ros_lockstep import PY, SCENARIO, Procs, _env, _pids

    work = os.path.join(str(tmp_dir), "work")
    os.makedirs(work)
    live = os.path.join(str(tmp_dir), "live.json")
    procs = Procs()
    try:
        p = subprocess.Popen(
            [PY, "-m", "tractor_sim_ros.cli", "launch", SCENARIO, "--composed", "--duration", "1", "--views", "4"]
            + ["--json", live, "--bag"],
            cwd=work,
            env=_env(),
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            start_new_session=True,
        )
        procs.procs.append(p)
        _out, err = p.communicate(timeout=120)
        procs.node_pids += _pids(err)
    finally:
        procs.close()
    return {"rc": p.returncode, "err": err, "cwd": work, "json": live}
