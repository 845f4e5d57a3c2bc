"""`ros2 param list/get` and /rosout as a ROS 2 user sees them, during a run:

    python ros_param_probe.py /tractor/engine [NAME,NAME,...] [--then-unpace]

Prints one JSON line: the parameter names the node lists, the values of the named parameters
(default `scenario` and `timeout_s`) with whether each is read-only, and the /rosout messages of
the run's nodes, once the run's status says done. ``--then-unpace``: once it has its answers it
sets the conductor's ``rtf`` to 0 (`ros2 param set /tractor/conductor rtf 0`), so a paced run
that only had to last while the probe asked ends then, not at its paced wall time (``unpaced``
in the JSON: whether the conductor took it)."""

import json
import sys
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticStatus
from rcl_interfaces.msg import Log, Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import DescribeParameters, GetParameters, ListParameters, SetParameters
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy


def call(node, client, request, deadline):
    future = client.call_async(request)
    while not future.done() and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    return future.result()


def main() -> int:
    args = [a for a in sys.argv[1:] if a != "--then-unpace"]
    unpace = "--then-unpace" in sys.argv[1:]
    target = args[0]
    wanted = args[1].split(",") if len(args) > 1 else ["scenario", "timeout_s"]
    rclpy.init()
    node = Node("param_probe")
    logs, done = [], []
    # /rosout keeps its recent history (transient local): a reader that matches late gets it too
    rosout_qos = QoSProfile(
        depth=1000, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
    )
    node.create_subscription(Log, "/rosout", lambda m: logs.append([m.name, m.level, m.msg]), rosout_qos)
    node.create_subscription(
        DiagnosticStatus,
        "/tractor/lockstep/status",
        lambda m: done.append(1) if any(kv.value == "done" for kv in m.values) else None,
        10,
    )
    lister = node.create_client(ListParameters, f"{target}/list_parameters")
    getter = node.create_client(GetParameters, f"{target}/get_parameters")
    describer = node.create_client(DescribeParameters, f"{target}/describe_parameters")
    print("ready", flush=True)
    deadline = time.monotonic() + 120.0
    out = {}
    while not (lister.service_is_ready() and getter.service_is_ready()) and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    names = call(node, lister, ListParameters.Request(), deadline)
    out["names"] = sorted(names.result.names) if names else None
    got = call(node, getter, GetParameters.Request(names=wanted), deadline)
    out["values"] = [v.string_value or v.double_value or v.integer_value for v in got.values] if got else None
    described = call(node, describer, DescribeParameters.Request(names=wanted), deadline)
    out["read_only"] = [d.read_only for d in described.descriptors] if described else None
    if unpace:  # the answers are in: the rest of the run need not keep real time
        setter = node.create_client(SetParameters, "/tractor/conductor/set_parameters")
        while not setter.service_is_ready() and not done and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
        rtf0 = Parameter(name="rtf", value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=0.0))
        set_result = call(node, setter, SetParameters.Request(parameters=[rtf0]), deadline) if not done else None
        out["unpaced"] = bool(set_result and set_result.results[0].successful)
    while not done and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    # the nodes log their stop after `done`: wait for the target's (an event, not a count of spins)
    name = target.strip("/").replace("/", ".")
    until = time.monotonic() + 20.0
    while time.monotonic() < until and not any(n == name and m.startswith("stopped after") for n, _l, m in logs):
        rclpy.spin_once(node, timeout_sec=0.05)
    out["logs"] = logs
    print(json.dumps(out), flush=True)
    node.destroy_node()
    rclpy.shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
