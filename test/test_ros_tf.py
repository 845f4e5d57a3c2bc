"""The robot model and TF of a run, from its bag alone: the URDF on /robot_description parses and
is `tractor-sim urdf`'s; every frame of the URDF is on /tf (moving joints, at every views tick)
or /tf_static (fixed ones); /tractor/joint_states carries the URDF's joint names; the transforms
compose to the recorded chassis pose to 1e-9; the wrenches are stamped in the wheel and hitch
frames and turn back into the ground forces the tyres recorded; the cabin IMU and the markers
are there. The same robot topics from a recorder of its own and from an in-process `run --bag`."""

import math
import os
import subprocess
import xml.etree.ElementTree as ET
from collections import defaultdict

import numpy as np
import pytest
from conftest import ROOT, SCENARIOS

from tractor_sim_ros.tractor.urdf import compose, quaternion_multiply, rotate
from tractor_sim_ros.wire.bag import TYPESTORE

pytestmark = pytest.mark.ros
import shared_launches  # noqa: E402
from test_ros_lockstep import PY, _env  # noqa: E402

SCENARIO_3D = os.path.join(SCENARIOS, "plough_3d.yaml")
DURATION = "1.5"


def _messages(bag):
    from rosbags.rosbag2 import Reader

    out = defaultdict(list)
    with Reader(bag) as reader:
        for conn, t_ns, data in reader.messages():
            out[conn.topic].append((t_ns, TYPESTORE.deserialize_cdr(data, conn.msgtype), bytes(data)))
    return out


def _launch(tmp_path, name, *extra):
    """The 3-D run through the nodes, composed (the views come from the conductor or the
    recorder, whatever the nodes' layout), recorded."""
    bag = tmp_path / name
    p = subprocess.run(
        [
            PY,
            "-m",
            "tractor_sim_ros.cli",
            "launch",
            SCENARIO_3D,
            "--composed",
            "--duration",
            DURATION,
            "--quiet",
            "--bag",
            str(bag),
            *extra,
        ],
        cwd=ROOT,
        env=_env(),
        capture_output=True,
        text=True,
        timeout=180,
    )
    assert p.returncode == 0, p.stderr
    return str(bag)


@pytest.fixture(scope="module")
def bag3d(composed_3d_run):
    """The session's composed, recorded 3-D run (shared_launches.composed_3d_run: _launch's run,
    SCENARIO_3D for DURATION, writing its time series as well for test_ros_launch_files)."""
    assert (shared_launches.SCENARIO_3D, f"{shared_launches.DURATION_3D_S:g}") == (SCENARIO_3D, DURATION)
    assert composed_3d_run["rc"] == 0, composed_3d_run["err"]
    return composed_3d_run["bag"]


@pytest.fixture(scope="module")
def msgs(bag3d):
    return _messages(bag3d)


def _urdf(msgs):
    return ET.fromstring(msgs["/robot_description"][0][1].data)


def test_robot_description_is_the_urdf_of_the_scenario(msgs):
    p = subprocess.run(
        [PY, "-m", "tractor_sim_ros.cli", "urdf", SCENARIO_3D], cwd=ROOT, capture_output=True, text=True, timeout=60
    )
    assert p.returncode == 0, p.stderr
    assert msgs["/robot_description"][0][1].data == p.stdout
    robot = _urdf(msgs)
    assert robot.tag == "robot" and len(robot.findall("link")) == len(robot.findall("joint")) + 1


def test_every_urdf_frame_is_on_tf_at_every_views_tick(msgs):
    robot = _urdf(msgs)
    links = {link.get("name") for link in robot.findall("link")}
    fixed = {j.find("child").get("link") for j in robot.findall("joint") if j.get("type") == "fixed"}
    static = {tr.child_frame_id for _t, m, _d in msgs["/tf_static"] for tr in m.transforms}
    assert static == fixed == {"hitch", "rear_axle"}
    ticks = round(float(DURATION) / 0.01)
    # the default views rate, 30 Hz of simulated time, on whole ticks: floor(1 / (30 Hz 0.01 s)) = 3
    views = list(range(0, ticks + 1, 3))
    assert [t for t, _m, _d in msgs["/tf"]] == [k * 10_000_000 for k in views]
    for _t, m, _d in msgs["/tf"]:
        children = {tr.child_frame_id for tr in m.transforms}
        assert children | fixed == links - {"base_footprint"} | {"base_footprint"}
        assert {tr.header.stamp.sec * 10**9 + tr.header.stamp.nanosec for tr in m.transforms} == {_t}


def test_joint_states_carry_the_urdf_joint_names(msgs):
    robot = _urdf(msgs)
    moving = {j.get("name") for j in robot.findall("joint") if j.get("type") != "fixed"}
    for _t, m, _d in msgs["/tractor/joint_states"]:
        assert set(m.name) == moving and len(m.position) == len(m.velocity) == len(m.effort) == len(m.name)


def _tree(m):
    return [
        (
            tr.header.frame_id,
            tr.child_frame_id,
            (tr.transform.translation.x, tr.transform.translation.y, tr.transform.translation.z),
            (tr.transform.rotation.w, tr.transform.rotation.x, tr.transform.rotation.y, tr.transform.rotation.z),
        )
        for tr in m.transforms
    ]


def _zyx(roll, pitch, yaw):
    def about(axis, a):
        s = math.sin(a / 2)
        return (math.cos(a / 2), axis[0] * s, axis[1] * s, axis[2] * s)

    return quaternion_multiply(
        quaternion_multiply(about((0, 0, 1), yaw), about((0, 1, 0), pitch)), about((1, 0, 0), roll)
    )


def _states_at(msgs, t_ns):
    bus = {}
    for topic, items in msgs.items():
        if topic.endswith("/state"):
            for t, m, _d in items:
                if t == t_ns:
                    bus.update(zip(m.name, m.position.tolist()))
    return bus


def _poses(msgs, m):
    static = _tree(msgs["/tf_static"][0][1])
    tree = _tree(m)
    order = [tree[0]] + [tr for tr in tree[1:] + static]  # parents first: odom -> base_footprint leads
    done, pending = ["odom"], list(order)
    ordered = []
    while pending:  # topological: a transform once its parent is known
        tr = next(tr for tr in pending if tr[0] in done)
        pending.remove(tr)
        ordered.append(tr)
        done.append(tr[1])
    return compose(ordered)


def test_transforms_agree_with_the_recorded_pose(msgs):
    worst = 0.0
    for t_ns, m, _d in msgs["/tf"]:
        bus = _states_at(msgs, t_ns)
        poses = _poses(msgs, m)
        p, q = poses["base_link"]
        ref_p = (bus["chassis_x_m"], bus["chassis_y_m"], bus["chassis_z_m"])
        ref_q = _zyx(bus["roll_rad"], bus["pitch_rad"], bus["yaw_rad"])
        sign = 1.0 if q[0] * ref_q[0] >= 0 else -1.0
        worst = max(worst, max(abs(a - b) for a, b in zip(p, ref_p)), max(abs(a - sign * b) for a, b in zip(q, ref_q)))
        odom = next(o for t, o, _ in msgs["/tractor/odom"] if t == t_ns)
        op = odom.pose.pose.position
        assert max(abs(a - b) for a, b in zip(p, (op.x, op.y, op.z))) <= 1e-9
    assert worst <= 1e-9, worst


def test_wrenches_in_the_wheel_and_hitch_frames_turn_back_into_the_tyre_forces(msgs):
    for wheel in ("fl", "fr", "rl", "rr"):
        for t_ns, w, _d in msgs[f"/tractor/wrench/{wheel}"]:
            assert w.header.frame_id == f"wheel_{wheel}"
            tf = next(m for t, m, _ in msgs["/tf"] if t == t_ns)
            poses = _poses(msgs, tf)
            f = rotate(poses[f"wheel_{wheel}"][1], (w.wrench.force.x, w.wrench.force.y, w.wrench.force.z))
            bus = _states_at(msgs, t_ns)
            assert f[2] == pytest.approx(bus[f"fz_{wheel}_n"], abs=1e-6)  # vertical: the normal load
            horizontal = math.hypot(f[0], f[1])
            assert horizontal == pytest.approx(math.hypot(bus[f"fx_{wheel}_n"], bus[f"fy_{wheel}_n"]), abs=1e-6)
    assert all(w.header.frame_id == "hitch" for _t, w, _d in msgs["/tractor/wrench/drawbar"])


def test_cabin_imu_and_markers(msgs):
    robot = _urdf(msgs)
    visuals = sum(len(link.findall("visual")) for link in robot.findall("link"))
    for (t_ns, imu, _d), (_t2, markers, _d2), (_t3, tf, _d3) in zip(
        msgs["/tractor/cabin/imu"], msgs["/tractor/markers"], msgs["/tf"]
    ):
        assert imu.header.frame_id == "cabin" and imu.angular_velocity_covariance[0] == -1.0
        q = _poses(msgs, tf)["cabin"][1]
        oq = imu.orientation
        assert max(abs(a - b) for a, b in zip(q, (oq.w, oq.x, oq.y, oq.z))) <= 1e-12
        bus = _states_at(msgs, t_ns)
        assert imu.linear_acceleration.y == bus["cabin_accel_y_m_s2"]
        assert 5.0 < imu.linear_acceleration.z < 15.0  # specific force: gravity included
        assert len(markers.markers) == visuals and {mk.header.frame_id for mk in markers.markers} == {"odom"}


def test_a_recorder_of_its_own_and_an_in_process_bag_hold_the_same_robot_topics(msgs, tmp_path):
    # the in-process run (no ROS: it joins no domain) beside the launch, not after it
    inproc_run = subprocess.Popen(
        [
            PY,
            "-m",
            "tractor_sim_ros.cli",
            "run",
            SCENARIO_3D,
            "--duration",
            DURATION,
            "--quiet",
            "--bag",
            str(tmp_path / "inproc"),
        ],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        own = _messages(_launch(tmp_path, "own", "--recorder-process"))
        _out, err = inproc_run.communicate(timeout=180)
    finally:
        if inproc_run.poll() is None:
            inproc_run.kill()
            inproc_run.communicate()
    assert inproc_run.returncode == 0, err
    inproc = _messages(str(tmp_path / "inproc"))
    for topic in ("/robot_description", "/tf_static", "/tf", "/tractor/cabin/imu", "/tractor/markers"):
        ref = [(t, d) for t, _m, d in msgs[topic]]
        assert [(t, d) for t, _m, d in own[topic]] == ref, topic
        assert [(t, d) for t, _m, d in inproc[topic]] == ref, topic
    # the conductor's views reach a recorder in another process at every views tick (the conductor
    # builds a view only for a topic with a subscription: the recorder's counts)
    for topic in ("/tractor/odom", "/tractor/joint_states", "/tractor/wrench/fl", "/diagnostics"):
        assert [t for t, _m, _d in own[topic]] == [t for t, _m, _d in msgs[topic]], topic
    assert np.isfinite([v for _t, m, _d in msgs["/tractor/joint_states"] for v in m.position]).all()
