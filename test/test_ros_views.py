"""The standard views (nodes.views) in a recorded run: /tractor/odom, /tractor/joint_states (the
URDF's joint names), /tractor/wrench/* (in the wheel, axle and hitch frames) and /diagnostics carry
the run's own numbers (checked against the bag's state topics at the same stamps), with REP
103/105 frames, at the rate asked for (test_ros_tf.py: the TF tree they refer to)."""

import math

import numpy as np
import pytest

pytestmark = pytest.mark.ros

from test_ros_lockstep import SCENARIOS, procs  # noqa: E402,F401  (procs: the fixture)

from tractor_sim_ros.wire.bag import TYPESTORE, read_series  # noqa: E402


def _views(bag):
    from pathlib import Path

    from rosbags.rosbag2 import Reader

    out = {}
    with Reader(Path(bag)) as reader:
        conns = [c for c in reader.connections if not c.topic.endswith("/state") and c.topic != "/clock"]
        for conn, stamp, data in reader.messages(connections=conns):
            out.setdefault(conn.topic, []).append((stamp, TYPESTORE.deserialize_cdr(data, conn.msgtype)))
    return out


# (views rate [Hz], ticks between views at H = 10 ms): floor(1 / (rate H)), by hand: 1 / (100 Hz
# 0.01 s) = 1; 1 / (20 Hz 0.01 s) = 5
#: the run's length [s]: every check below is per message (each view against the bag's states at
#: its stamp) or on the last one, and the rear tyres pull from the first tick on (the tractor
#: accelerates), so 2 s (200 ticks: 200 and 40 views) shows what 5 s did
VIEWS_RUN_S = 2
VIEWS_TICKS = round(VIEWS_RUN_S / 0.01)  # ticks of the run at H = 10 ms


@pytest.mark.parametrize(("rate", "every"), [(100, 1), (20, 5)])
def test_views_carry_the_runs_numbers(procs, tmp_path, rate, every):
    bag = tmp_path / "run"
    rc, _out, err = procs.launch(
        "--duration", str(VIEWS_RUN_S), "--views-rate", str(rate), "--bag", str(bag), "--quiet", "--composed"
    )
    assert rc == 0, err
    series, _ = read_series(str(bag))
    views = _views(str(bag))
    assert set(views) >= {
        "/tractor/odom",
        "/tractor/joint_states",
        "/diagnostics",
        "/tractor/wrench/front",
        "/tractor/wrench/rear",
        "/tractor/wrench/drawbar",
    }
    index = {int(round(t * 1e9)): i for i, t in enumerate(series["t_s"])}
    odom = views["/tractor/odom"]
    assert len(odom) >= VIEWS_TICKS // every - 2
    assert all(int(round(s / 1e7)) % every == 0 for s, _ in odom)
    for stamp, msg in odom:
        i = index[stamp]
        assert msg.header.frame_id == "odom" and msg.child_frame_id == "base_link"
        assert msg.pose.pose.position.x == series["position_m"][i]
        assert msg.twist.twist.linear.x == series["vehicle_speed_m_s"][i]
    for stamp, msg in views["/tractor/joint_states"]:
        i = index[stamp]
        j = {name: n for n, name in enumerate(msg.name)}  # the URDF's joint names
        assert msg.velocity[j["engine_shaft"]] == series["engine_speed_rad_s"][i]
        assert msg.effort[j["engine_shaft"]] == series["engine_torque_nm"][i]
        assert msg.velocity[j["wheel_fl_spin"]] == series["wheel_speed_front_rad_s"][i]
        assert msg.velocity[j["cvt_output_shaft"]] == series["output_shaft_speed_rad_s"][i]
        assert math.isnan(msg.velocity[j["chassis_pitch"]])  # a joint the bus has no rate of
    radius = 0.0
    for stamp, msg in views["/tractor/wrench/rear"]:
        i = index[stamp]
        # the 1-D body's rear axle frame is parallel to odom: the tyres' forces, and their moment
        # about the axle centre (the contact one rolling radius below it)
        assert msg.header.frame_id == "rear_axle"
        assert msg.wrench.force.x == series["fx_rear_n"][i] and msg.wrench.force.z == series["fz_rear_n"][i]
        if series["fx_rear_n"][i]:
            radius = -msg.wrench.torque.y / series["fx_rear_n"][i]
    assert radius == pytest.approx(0.8, rel=0.2)
    for stamp, msg in views["/tractor/wrench/drawbar"]:
        assert msg.header.frame_id == "hitch" and msg.wrench.force.x == -series["pull_n"][index[stamp]]
    names = {s.name for s in views["/diagnostics"][-1][1].status}
    assert names == {"tractor: engine", "tractor: transmission", "tractor: tyres", "tractor: lockstep"}


def test_3d_views_per_wheel_with_the_chassis_pose(procs, tmp_path):
    import os

    bag = tmp_path / "run3d"
    # 11 s: the cycle's pull is zero up to t = 10 s (config/plough_100_approx.csv: 0 at 0 and 10 s,
    # 0.38 at 20 s), so the last assertion needs views past 10 s: at 10 Hz, 10.1 .. 11.0 s carry a
    # pull (323 N at 10.1 s, its downward part 160 N: `tractor-sim run plough_3d`); the others are
    # per message and hold at any time
    rc, _out, err = procs.launch_scenario(
        os.path.join(SCENARIOS, "plough_3d.yaml"),
        "--duration",
        "11",
        "--composed",
        "--views-rate",
        "10",
        "--bag",
        str(bag),
        "--quiet",
    )
    assert rc == 0, err
    series, _ = read_series(str(bag))
    views = _views(str(bag))
    assert {f"/tractor/wrench/{w}" for w in ("fl", "fr", "rl", "rr")} <= set(views)
    index = {int(round(t * 1e9)): i for i, t in enumerate(series["t_s"])}
    for stamp, msg in views["/tractor/odom"]:
        i = index[stamp]
        q = msg.pose.pose.orientation
        assert math.isclose(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z, 1.0, rel_tol=1e-12)
        pitch = math.asin(2 * (q.w * q.y - q.z * q.x))
        assert pitch == pytest.approx(series["pitch_rad"][i], abs=1e-12)
        assert msg.pose.pose.position.z == series["chassis_z_m"][i]
    for stamp, msg in views["/tractor/wrench/fl"]:  # in the (spinning) wheel frame: the same force
        i = index[stamp]
        f = msg.wrench.force
        assert msg.header.frame_id == "wheel_fl"
        assert math.sqrt(f.x**2 + f.y**2 + f.z**2) == pytest.approx(
            math.sqrt(series["fx_fl_n"][i] ** 2 + series["fy_fl_n"][i] ** 2 + series["fz_fl_n"][i] ** 2), rel=1e-12
        )
    assert np.all(np.isfinite([m.wrench.force.z for _, m in views["/tractor/wrench/drawbar"]]))
    # the pull angle: the drawbar pulls the tractor down as well as back
    assert min(m.wrench.force.z for _, m in views["/tractor/wrench/drawbar"]) < 0.0


def test_the_deprecated_views_option_still_sets_the_ticks(views_every_4_ticks_bag_run):
    """``--views N`` (every N ticks, deprecated since 0.3.0) keeps working for one minor version,
    with its DeprecationWarning: the views every 4th tick, the bag's state topics every tick. The
    session's ``launch --duration 1 --views 4 --bag --composed`` (shared_launches; its bag in the
    default place, which test_ros_claims checks)."""
    import os

    run = views_every_4_ticks_bag_run
    rc, err = run["rc"], run["err"]
    assert rc == 0, err
    (made,) = os.listdir(os.path.join(run["cwd"], "bags"))
    bag = os.path.join(run["cwd"], "bags", made)
    assert "DeprecationWarning" in err and "--views-rate" in err and "0.5.0" in err
    series, _ = read_series(str(bag))
    assert len(series["t_s"]) == 101  # every tick of the state topics
    stamps = [s for s, _ in _views(str(bag))["/tractor/odom"]]
    assert stamps == [k * 10_000_000 for k in range(0, 101, 4)]
