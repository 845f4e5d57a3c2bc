"""`ros2 param set` as a ROS 2 user does it, during a paced run:

    python ros_param_setter.py AT_S NEW_RTF

Waits until simulated time AT_S (from /clock), then asks /tractor/conductor to set `scenario`
(read once: refused), `rtf` to -1 (refused: out of range) and `rtf` to NEW_RTF, and
/tractor/engine to set `engine.rated_speed_rpm` (read once: refused); records every /clock tick
with its wall time, and the simulated time at which it asks for the new rtf. Prints one JSON
line once the run's status says done."""

import json
import sys
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticStatus
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock

from tractor_sim_ros.nodes.teardown import guarded_teardown


def _value(v):
    if isinstance(v, str):
        return ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=v)
    return ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=float(v))


def main() -> int:
    at_s, new_rtf = float(sys.argv[1]), float(sys.argv[2])
    rclpy.init()
    node = Node("param_setter")
    ticks, done = [], []
    node.create_subscription(
        Clock,
        "/clock",
        lambda m: ticks.append((time.monotonic(), m.clock.sec + m.clock.nanosec * 1e-9)),
        QoSProfile(depth=100, reliability=ReliabilityPolicy.BEST_EFFORT),
    )
    node.create_subscription(
        DiagnosticStatus,
        "/tractor/lockstep/status",
        lambda m: done.append(1) if any(kv.value == "done" for kv in m.values) else None,
        10,
    )
    conductor = node.create_client(SetParameters, "/tractor/conductor/set_parameters")
    engine = node.create_client(SetParameters, "/tractor/engine/set_parameters")
    print("ready", flush=True)
    deadline = time.monotonic() + 120.0
    while not (ticks and ticks[-1][1] >= at_s) and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.01)

    def call(client, name, value):
        future = client.call_async(SetParameters.Request(parameters=[Parameter(name=name, value=_value(value))]))
        while not future.done() and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.005)
        r = future.result().results[0]
        return {"successful": r.successful, "reason": r.reason}

    out = {
        "scenario": call(conductor, "scenario", "other.yaml"),
        "rtf_bad": call(conductor, "rtf", -1.0),
        "ballast": call(engine, "engine.rated_speed_rpm", 2000.0),
    }
    out["changed_at_wall"] = time.monotonic()
    # the run's simulated time when the rtf request goes out (the newest /clock tick taken): the
    # three requests before it take their round trips after AT_S (0.24 s on one busy core)
    rclpy.spin_once(node, timeout_sec=0.0)
    out["rtf_asked_t_s"] = ticks[-1][1]
    out["rtf"] = call(conductor, "rtf", new_rtf)
    while not done and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.01)
    out["ticks"] = ticks
    print(json.dumps(out), flush=True)
    # its answer is out: Fast DDS 2.14.5 can hang deleting the participant (docs/how-to/ros.md,
    # "Ending your node"), and the test waits for this process's end
    with guarded_teardown("ros_param_setter", 0):
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
