"""QoS a ROS 2 user can rely on: a default subscriber (rclpy's `10`: reliable) receives the
documented state topics and /clock during a run, and the standard `qos_overrides` parameters
change what a state publisher offers."""

import json

import pytest

pytestmark = pytest.mark.ros

import shared_launches  # noqa: E402


def test_a_default_qos_subscriber_receives_the_state_topics(paced_plough_run):
    run = paced_plough_run  # the echo on ECHO_TOPICS, started before the launch (shared_launches)
    assert run["echo_ready"] == "ready"
    # paced (8 s of wall time for 1600 ticks at rtf 2, slower until the parameter probe has its
    # answers: shared_launches). The echo is no participant, so nothing waits for
    # its discovery of each publisher, and it misses the ticks before it has matched them (how
    # long that takes depends on the machine's load: 0.4 s of wall on a quiet machine, 2 s with
    # a second suite on the other core). So what is checked is what this echo did from its own
    # first sample on: it matched during the first half of the run; from then on it received
    # (nearly) every tick — reliable with rclpy's KEEP_LAST 10 means delivery as long as the
    # reader keeps up, and a reader more than 10 samples behind loses the oldest, so 90 % of the
    # ticks since its first; the last tick arrives. Duplicates (the protocol's loss recovery
    # re-sends states) are not counted twice.
    assert shared_launches.LAUNCH_ARGS == (
        "--duration", "16", "--rtf", "0.25", "--views-rate", "0", "--quiet", "--composed"
    ) and shared_launches.PROBE_ARGS == ("/tractor/engine", "--then-rtf", "2")  # fmt: skip
    assert run["rc"] == 0, run["err"]
    res = json.loads(run["echo_out"].strip().splitlines()[-1])
    tick_ns = 10_000_000
    for topic in ("/tractor/cvt/state", "/tractor/body/state", "/clock"):
        first, last = res["first_ns"][topic], res["last_ns"][topic]
        since_first = (last - first) // tick_ns + 1
        assert first <= 8_000_000_000, (topic, first)
        assert last >= 15_990_000_000, (topic, last)
        assert res["seen"][topic] >= res["unique"][topic] >= 0.9 * since_first, (
            topic,
            res["unique"],
            since_first,
            res["missing_ns"][topic],
        )
    assert "engine_speed_rad_s" in res["names"]["/tractor/cvt/state"]


def test_qos_overrides_change_what_a_state_publisher_offers():
    import rclpy
    from rclpy.node import Node
    from rclpy.parameter import Parameter
    from rclpy.qos import ReliabilityPolicy

    from tractor_sim_ros.nodes import codecs

    ctx = rclpy.context.Context()
    rclpy.init(context=ctx)
    try:
        node = Node(
            "qos_probe",
            context=ctx,
            parameter_overrides=[
                Parameter("qos_overrides./tractor/probe/state.publisher.reliability", value="best_effort"),
                Parameter("qos_overrides./tractor/probe/state.publisher.depth", value=3),
            ],
        )
        plain = codecs.stream_publisher(node, codecs.STATE_TYPE, "/tractor/plain/state")
        probe = codecs.stream_publisher(node, codecs.STATE_TYPE, "/tractor/probe/state")
        assert plain.qos_profile.reliability == ReliabilityPolicy.RELIABLE and plain.qos_profile.depth == 10
        assert probe.qos_profile.reliability == ReliabilityPolicy.BEST_EFFORT and probe.qos_profile.depth == 3
        node.destroy_node()
    finally:
        rclpy.shutdown(context=ctx)


def test_nodes_answer_parameter_services_and_log_to_rosout(paced_plough_run):
    """`ros2 param list/get /tractor/engine` during a run, and the nodes' start and stop messages
    on /rosout (the nodes serve their services from the lockstep's wait set: no executor). The
    probe on PROBED_NODE, started before the session's paced run (shared_launches), a node per
    role: the run is paced slowly until the probe has its answers, then the probe sets its rtf to
    2 (no window of wall time in which to list and read: on one slow core the answers once came
    after the 8 s of wall a run at rtf 2 lasts)."""
    run = paced_plough_run
    assert run["probe_ready"] == "ready"
    assert run["rc"] == 0, run["err"]
    res = json.loads(run["probe_out"].strip().splitlines()[-1])
    assert res["names"] and {"scenario", "timeout_s", "participants", "use_sim_time"} <= set(res["names"]), res
    assert res["values"][0].endswith("plough_1d.yaml") and res["values"][1] == 5.0
    assert res["rtf_set"] is True, res  # the conductor took the probe's `ros2 param set ... rtf 2`
    by_node = {}
    for name, _level, msg in res["logs"]:
        by_node.setdefault(name, []).append(msg)
    assert any(m.startswith("ready: engine") for m in by_node.get("tractor.engine", [])), by_node
    # the last line a node logs is sent as it exits, and DDS drops what a destroyed writer has not
    # delivered yet: seen lost once in ~10 runs for one node. So the stop message of some node,
    # with the run's tick count (16 s / 10 ms = 1600, shared_launches.TICKS), not of each
    assert shared_launches.TICKS == 1600
    assert any(m.startswith("stopped after 1600 ticks") for msgs in by_node.values() for m in msgs), by_node
