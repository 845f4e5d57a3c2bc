"""`tractor-sim play`: a recorded bag comes back on its topics, byte for byte and in order, with
/clock (generated from the log time, or the bag's own), paced by --rate; bad bags and signals
end cleanly.

The subscribers live in this test process (own rclpy context); the player runs in a subprocess.
Every rclpy process inherits ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and this test process's
ROS_DOMAIN_ID (conftest).
"""

import argparse
import importlib.util
import os
import re
import signal
import subprocess
import sys
import time

import pytest
from conftest import ROOT

from tractor_sim_ros.wire.bag import CLOCK_TYPE, STATE_TYPE, TYPESTORE, BagWriter, state_message_bytes

pytestmark = pytest.mark.ros

PY = sys.executable
STATE_TOPIC = "/tractor/load/state"
N = 50
STEP_NS = 10_000_000


def _entry() -> list[str]:
    """`tractor-sim play` once the CLI has it, else the player module's own entry point."""
    from tractor_sim_ros import cli

    for action in cli.build_parser()._actions:
        if isinstance(action, argparse._SubParsersAction) and "play" in action.choices:
            return [PY, "-m", "tractor_sim_ros.cli", "play"]
    return [PY, "-m", "tractor_sim_ros.nodes.player"]


def _env() -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = ROOT + os.pathsep + env.get("PYTHONPATH", "")
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env["ROS_DOMAIN_ID"] = os.environ["ROS_DOMAIN_ID"]
    return env


def _clock_bytes(stamp_ns: int) -> bytes:
    msg_t, time_t = TYPESTORE.types[CLOCK_TYPE], TYPESTORE.types["builtin_interfaces/msg/Time"]
    sec, nanosec = divmod(stamp_ns, 1_000_000_000)
    return bytes(TYPESTORE.serialize_cdr(msg_t(clock=time_t(sec=sec, nanosec=nanosec)), CLOCK_TYPE))


def _make_bag(path, storage="mcap", clock_every=0, step_ns=STEP_NS, n=N):
    """n JointStates on /tractor/load/state every step_ns (name pull_n, value 1000 + 0.5 k); with
    clock_every > 0 the bag has its own /clock at every clock_every-th message."""
    w = BagWriter(str(path), storage)
    w.add_topic(STATE_TOPIC, STATE_TYPE)
    if clock_every:
        w.add_topic("/clock", CLOCK_TYPE)
    states, clocks = [], []
    for k in range(n):
        t = k * step_ns
        if clock_every and k % clock_every == 0:
            clocks.append(_clock_bytes(t))
            w.write("/clock", t, clocks[-1])
        states.append(state_message_bytes(t, ("pull_n",), [1000.0 + 0.5 * k]))
        w.write(STATE_TOPIC, t, states[-1])
    w.close()
    return states, clocks


class Listener:
    """Best-effort raw subscriptions to the state topic, /clock and any ``extra`` state topics, in
    this process."""

    def __init__(self, extra=()):
        import rclpy
        from rclpy.context import Context
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.node import Node
        from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
        from rclpy.signals import SignalHandlerOptions
        from rosgraph_msgs.msg import Clock
        from sensor_msgs.msg import JointState

        self.context = Context()
        rclpy.init(args=[], context=self.context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = Node("play_listener", context=self.context)
        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.BEST_EFFORT, history=HistoryPolicy.KEEP_LAST)
        self.got = {STATE_TOPIC: [], "/clock": [], **{t: [] for t in extra}}
        for topic, cls in ((STATE_TOPIC, JointState), ("/clock", Clock), *((t, JointState) for t in extra)):
            self.node.create_subscription(cls, topic, lambda data, t=topic: self._on(t, data), qos, raw=True)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)

    def _on(self, topic, data):
        self.got[topic].append(bytes(data))

    def play(self, bag, *options, timeout=120.0, expect=None):
        """Run the player on ``bag`` while spinning; returns (code, stdout, stderr)."""
        cmd = [*_entry(), str(bag), "--wait-for-subscribers", "1", "--wait-timeout", "60", *options]
        p = subprocess.Popen(
            cmd, cwd=ROOT, env=_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True
        )
        try:
            deadline = time.monotonic() + timeout
            ended = None
            while time.monotonic() < deadline:
                self.executor.spin_once(timeout_sec=0.02)
                if p.poll() is not None:
                    ended = ended or time.monotonic()
                    # what it published may still be on its way: until expected, or 5 s of silence
                    if (expect and expect(self.got)) or time.monotonic() - ended > 5.0:
                        break
            out, err = p.communicate(timeout=max(1.0, deadline - time.monotonic()))
            return p.returncode, out, err
        finally:
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait(timeout=5)

    def close(self):
        self.executor.shutdown()
        self.node.destroy_node()
        self.context.try_shutdown()


@pytest.fixture
def listener():
    li = Listener()
    yield li
    li.close()


def _decode_state(data):
    from rclpy.serialization import deserialize_message
    from sensor_msgs.msg import JointState

    msg = deserialize_message(data, JointState)
    return msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec, list(msg.name), list(msg.position)


def _decode_clock(data):
    from rclpy.serialization import deserialize_message
    from rosgraph_msgs.msg import Clock

    msg = deserialize_message(data, Clock)
    return msg.clock.sec * 10**9 + msg.clock.nanosec


def _check_states(received, written):
    assert len(received) == len(written), (
        f"{len(received)} of {len(written)} state messages arrived: "
        f"{[_decode_state(d)[0] // STEP_NS for d in received]}"
    )
    decoded = [_decode_state(d) for d in received]
    assert decoded == [_decode_state(d) for d in written]  # all, in order, the same values
    assert [s for s, _, _ in decoded] == [k * STEP_NS for k in range(N)]
    assert all(names == ["pull_n"] for _, names, _ in decoded)
    assert [v for _, _, v in decoded] == [[1000.0 + 0.5 * k] for k in range(N)]
    assert all(r[: len(w)] == w for r, w in zip(received, written))  # the recorded bytes, not re-serialised


def _achieved_rate(out: str) -> float:
    m = re.search(r"achieved rate ([0-9.e+]+)", out)
    assert m, out
    return float(m.group(1))


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_play_as_fast_as_possible_with_generated_clock(tmp_path, listener, storage):
    states, _ = _make_bag(tmp_path / "bag", storage)

    def done(got):
        return len(got[STATE_TOPIC]) >= N and len(got["/clock"]) >= N

    code, out, err = listener.play(tmp_path / "bag", "--rate", "0", expect=done)
    assert code == 0, err
    assert "published 100 messages (50 recorded on 1 topic, 50 /clock generated)" in out
    assert "Traceback" not in err
    _check_states(listener.got[STATE_TOPIC], states)
    clocks = [_decode_clock(d) for d in listener.got["/clock"]]
    assert clocks == sorted(set(clocks)), "/clock must advance monotonically"
    assert clocks == [k * STEP_NS for k in range(N)]  # one tick per log time


def test_play_paced_with_recorded_clock(tmp_path, listener):
    states, recorded_clock = _make_bag(tmp_path / "bag", clock_every=2)  # the bag's own /clock: 25 messages

    def done(got):
        return len(got[STATE_TOPIC]) >= N and len(got["/clock"]) >= len(recorded_clock)

    code, out, err = listener.play(tmp_path / "bag", "--rate", "5", expect=done)
    assert code == 0, err
    assert "published 75 messages (75 recorded on 2 topics)" in out and "generated" not in out
    _check_states(listener.got[STATE_TOPIC], states)
    got_clock = listener.got["/clock"]
    assert [_decode_clock(d) for d in got_clock] == [2 * k * STEP_NS for k in range(len(recorded_clock))]
    assert all(r[: len(w)] == w for r, w in zip(got_clock, recorded_clock))
    # 0.49 s of recorded time at rate 5: ~0.098 s of wall time, never faster. Measured by the
    # player itself (wall time between its first and last publish): the arrival times here
    # depend on how promptly this process's executor is scheduled, not on the pacing. Slower
    # than asked is what a busy machine does to any pacer (2.44 once beside a full suite), so
    # only the bound the pacing guarantees is asserted, with the rate it was asked for.
    assert _achieved_rate(out) <= 5.05 and "(requested 5)" in out


OTHER_TOPIC = "/tractor/body/state"


def _make_two_topic_bag(path):
    """The load states of _make_bag, a body state at every log time and the bag's own /clock."""
    w = BagWriter(str(path))
    for topic, msgtype in ((STATE_TOPIC, STATE_TYPE), (OTHER_TOPIC, STATE_TYPE), ("/clock", CLOCK_TYPE)):
        w.add_topic(topic, msgtype)
    states = []
    for k in range(N):
        t = k * STEP_NS
        w.write("/clock", t, _clock_bytes(t))
        w.write(OTHER_TOPIC, t, state_message_bytes(t, ("vehicle_speed_m_s",), [2.0 + 0.01 * k]))
        states.append(state_message_bytes(t, ("pull_n",), [1000.0 + 0.5 * k]))
        w.write(STATE_TOPIC, t, states[-1])
    w.close()
    return states


@pytest.mark.parametrize("only", [True, False], ids=["topics-load-only", "all-topics-control"])
def test_play_topics_publishes_only_the_chosen_topic(tmp_path, only):
    """`--topics /tractor/load/state`: that topic (and /clock, always) comes back, the body state
    recorded next to it does not; the control run without --topics shows that it would arrive."""
    states = _make_two_topic_bag(tmp_path / "bag")
    li = Listener(extra=(OTHER_TOPIC,))
    try:

        def done(got):
            return len(got[STATE_TOPIC]) >= N and len(got["/clock"]) >= N and (only or len(got[OTHER_TOPIC]) >= N)

        options = ["--topics", STATE_TOPIC] if only else []
        code, out, err = li.play(tmp_path / "bag", "--rate", "5", *options, expect=done)
        assert code == 0, err
        if only:
            assert "published 100 messages (100 recorded on 2 topics)" in out, out
        else:
            assert "published 150 messages (150 recorded on 3 topics)" in out, out
        _check_states(li.got[STATE_TOPIC], states)
        assert [_decode_clock(d) for d in li.got["/clock"]] == [k * STEP_NS for k in range(N)]
        if only:
            assert li.got[OTHER_TOPIC] == []
        else:
            assert [_decode_state(d)[1] for d in li.got[OTHER_TOPIC]] == [["vehicle_speed_m_s"]] * N
    finally:
        li.close()


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_signal_stops_cleanly(tmp_path, listener, sig, code):
    _make_bag(tmp_path / "bag", step_ns=1_000_000_000, n=20)  # 19 s of recorded time at rate 1
    p = subprocess.Popen(
        [*_entry(), str(tmp_path / "bag"), "--rate", "1", "--wait-for-subscribers", "1", "--wait-timeout", "60"],
        cwd=ROOT,
        env=_env(),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 60.0  # the event: playback has begun (first message here)
        while time.monotonic() < deadline and not listener.got[STATE_TOPIC] and p.poll() is None:
            listener.executor.spin_once(timeout_sec=0.05)
        assert listener.got[STATE_TOPIC], "playback never began"
        assert p.poll() is None
        p.send_signal(sig)
        out, err = p.communicate(timeout=30)
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait(timeout=5)
    assert p.returncode == code, err
    assert f"stopped by {signal.Signals(sig).name}" in err and "Traceback" not in err
    assert "published" in out


def _bad_bags(tmp_path):
    (tmp_path / "notbag").mkdir()
    (tmp_path / "notbag" / "data.txt").write_text("hello\n")
    _make_bag(tmp_path / "good")
    os.makedirs(tmp_path / "damaged")
    for name in os.listdir(tmp_path / "good"):
        data = (tmp_path / "good" / name).read_bytes()
        (tmp_path / "damaged" / name).write_bytes(data[: len(data) // 2] if name.endswith(".mcap") else data)
    os.makedirs(tmp_path / "badyaml")
    (tmp_path / "badyaml" / "metadata.yaml").write_text("rosbag2_bagfile_information: [\n")
    w = BagWriter(str(tmp_path / "othertype"))
    w.add_topic("/tf", "tf2_msgs/msg/TFMessage")  # a type whose Python package is not installed here
    w.close()
    cases = {
        "not a bag": ([tmp_path / "notbag"], "not a rosbag2 bag"),
        "file, not a directory": ([tmp_path / "notbag" / "data.txt"], "not a rosbag2 bag"),
        "missing": ([tmp_path / "nothing"], "not a rosbag2 bag"),
        "damaged": ([tmp_path / "damaged"], "cannot open bag"),
        "bad metadata": ([tmp_path / "badyaml"], "cannot open bag"),
        "unknown topic": ([tmp_path / "good", "--topics", "/nope"], "/nope is not in the bag"),
        "negative rate": ([tmp_path / "good", "--rate", "-1"], "--rate"),
        "nan rate": ([tmp_path / "good", "--rate", "nan"], "--rate"),
    }
    if importlib.util.find_spec("tf2_msgs") is None:
        cases["type not installed"] = ([tmp_path / "othertype"], "tf2_msgs/msg/TFMessage is not available")
    return cases


def test_bad_input_one_line_exit_2(tmp_path):
    from concurrent.futures import ThreadPoolExecutor

    cases = _bad_bags(tmp_path)

    def refuse(args):
        return subprocess.run(
            [*_entry(), *map(str, args)], cwd=ROOT, env=_env(), capture_output=True, text=True, timeout=30
        )

    # the cases are independent processes (each its own bad bag, no ROS graph: refused before any
    # node): started together, their start-ups overlap instead of adding up; each checked below
    with ThreadPoolExecutor(max_workers=len(cases)) as pool:
        refused = dict(zip(cases, pool.map(refuse, [args for args, _words in cases.values()])))
    for case, (_args, words) in cases.items():
        p = refused[case]
        assert p.returncode == 2, (case, p.stderr)
        lines = p.stderr.strip().splitlines()
        assert len(lines) == 1 and "Traceback" not in p.stderr, (case, p.stderr)
        assert lines[0].startswith("tractor-sim: error: ") and words in lines[0], (case, lines[0])
