"""A user's own TCU node for the lockstep tests, written with plain rclpy (messages, executor).

    python ros_external_tcu.py good SCENARIO DURATION   # steps the built-in TCU model, acknowledges
    python ros_external_tcu.py silent SCENARIO DURATION # matches and says "ready", never acknowledges

It speaks the topics of the built-in tcu: subscribes /clock and /tractor/cvt/state, publishes
/tractor/tcu/state (sensor_msgs/JointState) and /tractor/lockstep/ack/tcu (rosgraph_msgs/Clock).
"""

import sys
import time

import rclpy
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from tractor_sim_ros.cosim.start import start
from tractor_sim_ros.nodes.teardown import guarded_teardown
from tractor_sim_ros.tractor import load_scenario

NS = 1_000_000_000


def main() -> int:
    mode, scenario_path, duration = sys.argv[1], sys.argv[2], float(sys.argv[3])
    scenario = load_scenario(scenario_path, None, duration)
    subsystems, bus = start(scenario)
    tcu = next(s for s in subsystems if s.name == "tcu")
    h = scenario.step_s
    h_ns = int(round(h * NS))
    rclpy.init()
    node = Node("my_tcu")
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    state_pub = node.create_publisher(JointState, "/tractor/tcu/state", qos)
    ack_pub = node.create_publisher(Clock, "/tractor/lockstep/ack/tcu", qos)
    inputs: dict[int, JointState] = {}
    clock = {"k": -1}
    done = {"k": 0}

    def step_ready():
        while clock["k"] >= done["k"]:
            k = done["k"]
            if k > 0:
                msg = inputs.pop(k, None)
                if msg is None:
                    return
                bus.update(zip(msg.name, msg.position))
            out = tcu.step(k * h, h, bus)
            bus.update(out)
            ns = (k + 1) * h_ns
            st = JointState()
            st.header.stamp.sec, st.header.stamp.nanosec = divmod(ns, NS)
            st.name = list(tcu.outputs)
            st.position = [float(out[n]) for n in tcu.outputs]
            state_pub.publish(st)
            sent.append(st)
            ack = Clock()
            ack.clock.sec, ack.clock.nanosec = divmod(ns, NS)
            ack_pub.publish(ack)
            done["k"] = k + 1

    sent = []

    def on_clock(msg):
        k = (msg.clock.sec * NS + msg.clock.nanosec) // h_ns
        if k == clock["k"] and mode == "good":  # a repeated tick: re-send (doc/controllers.md)
            for m in sent[-2:]:
                state_pub.publish(m)
        clock["k"] = max(clock["k"], k)
        if mode == "good":
            step_ready()

    def on_cvt(msg):
        inputs[(msg.header.stamp.sec * NS + msg.header.stamp.nanosec) // h_ns] = msg
        if mode == "good":
            step_ready()

    # the lockstep streams are best effort (sensor-data convention): subscribe accordingly
    stream_qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
    clock_sub = node.create_subscription(Clock, "/clock", on_clock, stream_qos)
    cvt_sub = node.create_subscription(JointState, "/tractor/cvt/state", on_cvt, stream_qos)
    # ready once our own subscriptions see their publishers: the conductor checks from the ROS
    # graph that everyone who reads our state is there (doc/controllers.md), no counting here
    deadline = time.monotonic() + 30.0
    while time.monotonic() < deadline and not (
        clock_sub.get_publisher_count() >= 1
        and cvt_sub.get_publisher_count() >= 1
        and ack_pub.get_subscription_count() >= 1
    ):
        rclpy.spin_once(node, timeout_sec=0.01)
    ack_pub.publish(Clock())  # t0: ready
    end = time.monotonic() + 60.0
    try:
        while time.monotonic() < end and done["k"] < int(round(duration / h)):
            rclpy.spin_once(node, timeout_sec=0.05)
    except (KeyboardInterrupt, Exception):  # SIGINT: rclpy shuts the context down
        pass
    else:
        time.sleep(0.5)
    # Fast DDS 2.14.5 can hang deleting the participant (docs/how-to/ros.md, "Ending your node"),
    # and the tests wait for this process's end
    with guarded_teardown("ros_external_tcu", 0):
        try:
            node.destroy_node()
        except Exception:
            pass
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
