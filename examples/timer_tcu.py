"""An ordinary timer-driven TCU node: it subscribes to the engine's and the driveline's states
(engine torque and speed), publishes its command at
its own rate (50 Hz by default) on the simulated clock (``use_sim_time``), and knows nothing of
the lockstep's tick protocol. Plain rclpy and standard messages; no import of tractor_sim_ros.

    tractor-sim launch config/scenarios/plough_external_tcu.yaml --rtf 1 --deadline-policy hold &
    python examples/timer_tcu.py --params config/tractor_t7.yaml

With the deadline policy ``hold`` the plant keeps real time and the conductor takes this node's
newest command at every tick's deadline, holding the last one when none has arrived (each such
tick is counted, per participant, in the results' ``held``). The control law is the example
TCU's (examples/fuel_optimal_tcu.py: cruise control on the CVT ratio with the droop limiter,
range selection, pump rate limit), sampled at this node's rate instead of the plant's step.
Exits when the run's status says ``done`` (or ``error``).
"""

from __future__ import annotations

import argparse
import faulthandler
import os
import sys

import rclpy
import yaml
from diagnostic_msgs.msg import DiagnosticStatus
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from fuel_optimal_tcu import FuelMap, Kinematics, Tcu  # noqa: E402  (the example TCU's control law)

OUTPUTS = ("range_index", "pump_setting", "engine_speed_request_rad_s", "ratio_factor")


class TimerTcu(Node):
    """The TCU as a node of its own: state in, command out, on a timer (module doc)."""

    def __init__(self, tcu: Tcu, rate_hz: float):
        super().__init__("timer_tcu", parameter_overrides=[Parameter("use_sim_time", value=True)])
        self.tcu = tcu
        self.engine = None  # (speed [rad/s], torque [N m]), the newest
        self.last_s = None  # simulated time of the last command [s]
        self.period_s = 1.0 / rate_hz
        self.done = False
        self.error = ""
        reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        # the engine torque comes from the engine, its speed from the driveline (which owns the crankshaft)
        self.signals: dict[str, float] = {}
        for topic in ("/tractor/engine/state", "/tractor/cvt/state"):
            self.create_subscription(JointState, topic, self.on_state, reliable)
        self.create_subscription(DiagnosticStatus, "/tractor/lockstep/status", self.on_status, reliable)
        self.command_pub = self.create_publisher(JointState, "/tractor/tcu/state", reliable)
        self.timer = self.create_timer(self.period_s, self.on_timer)  # on the simulated clock
        self.commands = 0

    def on_state(self, msg: JointState) -> None:
        self.signals.update(zip(msg.name, msg.position))
        if "engine_speed_rad_s" in self.signals and "engine_torque_nm" in self.signals:
            if self.engine is None:
                self.tcu.start(self.signals["engine_speed_rad_s"])
            self.engine = (self.signals["engine_speed_rad_s"], self.signals["engine_torque_nm"])

    def on_timer(self) -> None:
        if self.engine is None:
            return  # nothing to control yet: the plant holds its t0 command
        now = self.get_clock().now()
        t = now.nanoseconds * 1e-9
        h = self.period_s if self.last_s is None else max(t - self.last_s, 0.0)
        self.last_s = t
        out = self.tcu.update(h, *self.engine)
        msg = JointState()
        msg.header.stamp = now.to_msg()
        msg.name = list(OUTPUTS)
        msg.position = [float(out[n]) for n in OUTPUTS]
        self.command_pub.publish(msg)
        self.commands += 1

    def on_status(self, msg: DiagnosticStatus) -> None:
        kv = {v.key: v.value for v in msg.values}
        if kv.get("event") in ("done", "error"):
            self.done = True
            self.error = msg.message if kv.get("event") == "error" else ""


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", required=True, help="the tractor's parameter file (YAML)")
    ap.add_argument("--rate", type=float, default=50.0, metavar="HZ", help="command rate [Hz] (default 50)")
    ap.add_argument(
        "--strategy",
        choices=("fuel", "constant"),
        default="constant",
        help="engine speed request: the parameter file's (constant, default) or fuel-optimal",
    )
    args = ap.parse_args(argv)
    with open(args.params, encoding="utf-8") as fh:
        p = yaml.safe_load(fh)
    fuel_map = (
        FuelMap(os.path.join(os.path.dirname(os.path.abspath(args.params)), p["engine"]["fuel_map_file"]))
        if args.strategy == "fuel"
        else None
    )
    rclpy.init()
    node = TimerTcu(Tcu(p, Kinematics(p), fuel_map), args.rate)
    try:
        while rclpy.ok() and not node.done:
            rclpy.spin_once(node, timeout_sec=0.1)
        node.command_pub.wait_for_all_acked(Duration(seconds=1.0))  # a clean exit
    except KeyboardInterrupt:
        pass
    print(
        f"timer_tcu: {node.commands} commands" + (f"; the run failed: {node.error}" if node.error else ""),
        file=sys.stderr,
    )
    # Fast DDS 2.14.5 (the PyPI rmw) can hang deleting the participant, holding the GIL: then
    # faulthandler's own thread writes every thread's stack and ends the process (exit 1) rather
    # than let it spin for ever (docs/how-to/ros.md, "Ending your node")
    faulthandler.dump_traceback_later(6.0, exit=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 1 if node.error else 0


if __name__ == "__main__":
    sys.exit(main())
