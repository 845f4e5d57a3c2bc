"""`ros2 param list/get` and /rosout as a ROS 2 user sees them, during a run:

    python ros_param_probe.py /tractor/engine [NAME,NAME,...] [--then-unpace | --then-rtf X]

Prints one JSON line: the parameter names the node lists, the values of the named parameters
(default `scenario` and `timeout_s`) with whether each is read-only, and the /rosout messages of
the run's nodes, once the run's status says done. ``--then-rtf X``: once it has its answers (or
has waited ANSWERS_S for them in vain) it sets the conductor's ``rtf`` to X (`ros2 param set
/tractor/conductor rtf X`), so a run paced slowly while the probe asks goes on at X from then on
(``rtf_set`` in the JSON: whether the conductor took it); ``--then-unpace`` is ``--then-rtf 0``:
a paced run that only had to last while the probe asked ends then, not at its paced wall time.

A request unanswered for RESEND_S is sent again (list, get, describe and set rtf may be asked
twice): a server that takes a request before its response writer has matched this client's
reader drops the response ("failed to send response ... client will not receive response", the
two-topic service discovery race of Fast DDS: ros2/rclpy#1181, ros2/rmw_fastrtps#842, ros2/rclc#390),
and the client would wait for it forever (a one-core suite, /tmp/ci11/taskset1.log)."""

import json
import os
import sys
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticStatus
from rcl_interfaces.msg import Log, Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import DescribeParameters, GetParameters, ListParameters, SetParameters
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

#: [s] how long a request may go unanswered before it is sent again (the race above loses a
#: response for good; a server serving between ticks answers within a few of them)
RESEND_S = 2.0
#: [s] how long the probe waits for its answers before it gives up and (``--then-rtf``) sets the
#: rtf anyway, so that the run it held ends and its other observers get their output
ANSWERS_S = 60.0


SENT = []  # every request sent (its service's name): how many were sent again, in the JSON


def call(node, client, request, deadline, stop=lambda: False):
    """The response to ``request``, sent again every RESEND_S without one; None at ``deadline``
    [s, monotonic] or once ``stop()``. Any of the copies' responses is the answer."""
    futures = []
    while time.monotonic() < deadline and not stop():
        futures.append(client.call_async(request))
        SENT.append(client.srv_name)
        resend = time.monotonic() + RESEND_S
        while time.monotonic() < min(resend, deadline) and not stop():
            rclpy.spin_once(node, timeout_sec=0.05)
            for future in futures:
                if future.done():
                    return future.result()
    return None


def main() -> int:
    args, then_rtf = [], None
    argv = iter(sys.argv[1:])
    for a in argv:
        if a == "--then-unpace":
            then_rtf = 0.0
        elif a == "--then-rtf":
            then_rtf = float(next(argv))
        else:
            args.append(a)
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
    started = time.monotonic()
    deadline = started + 120.0
    answers_by = started + ANSWERS_S
    out = {}
    while not (lister.service_is_ready() and getter.service_is_ready()) and time.monotonic() < answers_by:
        rclpy.spin_once(node, timeout_sec=0.05)
    names = call(node, lister, ListParameters.Request(), answers_by)
    out["names"] = sorted(names.result.names) if names else None
    got = call(node, getter, GetParameters.Request(names=wanted), answers_by)
    out["values"] = [v.string_value or v.double_value or v.integer_value for v in got.values] if got else None
    described = call(node, describer, DescribeParameters.Request(names=wanted), answers_by)
    out["read_only"] = [d.read_only for d in described.descriptors] if described else None
    out["answered_after_s"] = time.monotonic() - started  # from "ready" (diagnostics, not asserted)
    if then_rtf is not None:  # the answers are in (or never came): the rest of the run at then_rtf
        setter = node.create_client(SetParameters, "/tractor/conductor/set_parameters")
        while not setter.service_is_ready() and not done and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
        value = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=then_rtf)
        request = SetParameters.Request(parameters=[Parameter(name="rtf", value=value)])
        set_result = call(node, setter, request, deadline, stop=lambda: bool(done))
        out["rtf_set"] = bool(set_result and set_result.results[0].successful)
    while not done and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    # the nodes log their stop after `done`: wait for the target's (an event, not a count of spins)
    name = target.strip("/").replace("/", ".")
    until = time.monotonic() + 20.0
    while time.monotonic() < until and not any(n == name and m.startswith("stopped after") for n, _l, m in logs):
        rclpy.spin_once(node, timeout_sec=0.05)
    out["sent_again"] = len(SENT) - len(set(SENT))  # requests sent more than once (diagnostics)
    out["logs"] = logs
    print(json.dumps(out), flush=True)
    # what the test needs is out (as ros_default_qos_echo.py): an rclpy teardown that hangs after
    # it (once in a .ci/run of 2026-12-24: the answers printed, the probe alive 120 s later; Fast
    # DDS 2.14's destroy_participant can hang holding the GIL, nodes/executables.py) must not hold
    # the test for its timeout
    os._exit(0)


if __name__ == "__main__":
    sys.exit(main())
