"""A transmission control unit (TCU) of your own, written only against the lockstep contract
(doc/controllers.md): plain rclpy, standard messages, no import of tractor_sim_ros.

    python examples/fuel_optimal_tcu.py --params config/tractor_t7.yaml [--strategy fuel|constant]

with a scenario that declares the TCU as external and gives it the engine torque as an input:

    tcu: {external: true, inputs: [engine_speed_rad_s, engine_torque_nm],
          outputs: [range_index, pump_setting, engine_speed_request_rad_s, ratio_factor]}

(`config/scenarios/plough_external_tcu.yaml`). Like any TCU it carries the transmission's
kinematic map: it reads the tractor's parameter file (the input-coupled power split: N(u) is
affine in u per range, laid out so every shift is synchronous — README, "Transmission layout")
and holds the target ground speed by the ratio, with the droop limiter, range selection with
hysteresis and dwell, and a rate-limited pump setting.

Strategies for the engine speed request:
* ``constant`` — the request of the parameter file (what the built-in TCU does): the run equals
  the built-in's, number for number (test/test_ros_external_tcu_example.py);
* ``fuel`` (default) — the speed at which the engine delivers the demanded power (T_e ω_e,
  filtered) with the least fuel, from the engine's fuel map, inside [speed_floor, rated].
"""

from __future__ import annotations

import argparse
import csv
import faulthandler
import math
import os
import sys

import numpy as np
import rclpy
import yaml
from diagnostic_msgs.msg import DiagnosticStatus
from rclpy.clock import Clock as RosClock
from rclpy.clock import ClockType
from rclpy.duration import Duration
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

NS = 1_000_000_000
PROTOCOL = "3"  # the lockstep protocol this node speaks (doc/controllers.md)
RPM = 2.0 * math.pi / 60.0  # rad/s per rpm (the package's unit conversion, same order)
KMH = 1.0 / 3.6
CC = 1e-6 / (2.0 * math.pi)  # m^3/rad per cc/rev


class Kinematics:
    """Range layout and inverse kinematics of the input-coupled power-split CVT (README)."""

    def __init__(self, p: dict):
        tr, eng, rear = p["transmission"], p["engine"], p["tyres"]["rear"]
        self.k1 = tr["planetary_stage1_ring_sun_ratio"]
        self.s = (
            tr["kinematic_displacement_limit"]
            * ((tr["pump_max_displacement_cc"] * CC) / (tr["motor_displacement_cc"] * CC))
            * tr["pump_gear_ratio"]
            * tr["motor_to_sun_ratio"]
        )
        self.i_m = self.s / self.k1
        to_ratio = tr["final_drive_ratio_rear"] / (rear["rolling_radius_m"] * (eng["rated_speed_rpm"] * RPM))
        n1, n2, n3, n4 = [v * KMH * to_ratio for v in tr["forward_range_end_speeds_kmh"]]
        a_p, b_p = 1.0 / (1.0 + self.k1), self.k1 / (1.0 + self.k1)
        self.ranges = {1: (a_p, b_p, self._n(a_p, b_p, 1.0) / n1, +1)}  # (a, b, gear, sweep)
        for index, start, end, sweep in ((2, n1, n2, -1), (3, n2, n3, +1), (4, n3, n4, -1)):
            at_plus, at_minus = (end, start) if sweep > 0 else (start, end)
            k = ((at_plus / at_minus) * (1.0 + self.k1) + self.k1 - 1.0) / 2.0
            a, b = (k - self.k1) / (k * (1.0 + self.k1)), self.k1 * (1.0 + k) / (k * (1.0 + self.k1))
            self.ranges[index] = (a, b, self._n(a, b, -1.0) / at_minus, sweep)

    def _n(self, a, b, u):
        return a * self.s * u + b * self.i_m

    def ratio(self, index, u):
        a, b, gear, _ = self.ranges[index]
        return self._n(a, b, u) / gear

    def setting(self, index, ratio):
        a, b, gear, _ = self.ranges[index]
        return (ratio * gear - b * self.i_m) / (a * self.s)

    def bounds(self, index):
        u0, u1 = (-1.0, 1.0) if self.ranges[index][3] > 0 else (1.0, -1.0)
        return u0, u1, self.ratio(index, u0), self.ratio(index, u1)


class FuelMap:
    """Fuel flow [kg/h] on (speed, torque / top torque), bilinear, from the engine's CSV."""

    def __init__(self, path: str):
        with open(path, encoding="utf-8") as fh:
            rows = [r for r in csv.reader(line for line in fh if not line.startswith("#"))][1:]
        data = np.array([[float(x) for x in r] for r in rows if r])
        self.speeds = np.unique(data[:, 0]) * RPM
        per = [data[data[:, 0] * RPM == s] for s in self.speeds]
        self.top = np.array([r[-1, 1] for r in per])
        self.fractions = per[0][:, 1] / per[0][-1, 1]
        self.fuel = np.array([r[:, 2] for r in per])

    def at(self, w: float, torque: float) -> float:
        f = min(max(torque / float(np.interp(w, self.speeds, self.top)), 0.0), 1.0)
        column = [float(np.interp(f, self.fractions, row)) for row in self.fuel]
        return float(np.interp(w, self.speeds, column))

    def best_speed(self, power_w: float, lo: float, hi: float) -> float:
        """The speed in [lo, hi] that delivers ``power_w`` with the least fuel (within the map's top
        torque): the first least of :meth:`at` over 41 speeds, all speeds at once (the same numbers
        as one :meth:`at` per speed, a tenth of the calls: a TCU computes it every tick)."""
        w = np.linspace(lo, hi, 41)
        torque = power_w / w
        top = np.interp(w, self.speeds, self.top)
        within = ~(torque > 0.95 * top)
        if not within.any():
            return hi
        w, torque, top = w[within], torque[within], top[within]
        f = np.minimum(np.maximum(torque / top, 0.0), 1.0)
        columns = np.array([np.interp(f, self.fractions, row) for row in self.fuel])  # (speeds, w)
        fuel = np.array([np.interp(w[j], self.speeds, columns[:, j]) for j in range(len(w))])
        return float(w[int(np.argmin(fuel))])


class Tcu:
    """Ground-speed cruise control on the ratio (the strategy of docs/explanation/model.md §2), any speed request."""

    def __init__(self, p: dict, kin: Kinematics, fuel_map: FuelMap | None):
        tcu, cyc = p["tcu"], p["cycle"]
        self.kin = kin
        self.target = cyc["target_ground_speed_kmh"] * KMH
        # an optional speed profile v*(t) (cycle.target_speed_schedule), linear between points, held outside
        sched = cyc.get("target_speed_schedule") or {}
        self.schedule = (
            (np.asarray(sched["time_s"], float), np.asarray(sched["speed_kmh"], float) * KMH)
            if sched.get("time_s")
            else None
        )
        self.t = 0.0  # the time of the next sample [s]
        self.request = cyc["engine_speed_request_rpm"] * RPM
        self.to_ratio = p["transmission"]["final_drive_ratio_rear"] / p["tyres"]["rear"]["rolling_radius_m"]
        self.w_lim = tcu["engine_droop_limit_rpm"] * RPM
        self.gain, self.k_min = tcu["droop_gain_per_s"], tcu["min_ratio_factor"]
        self.rate, self.hyst, self.dwell = tcu["pump_rate_limit_per_s"], tcu["shift_hysteresis"], tcu["shift_dwell_s"]
        self.fuel_map = fuel_map
        self.power = None
        self.range, self.u, self.k, self.in_range = 1, -1.0, 1.0, 0.0

    def _setting(self, index, ratio):
        return min(max(self.kin.setting(index, ratio), -1.0), 1.0)

    def _target_now(self):
        if self.schedule is not None:
            self.target = float(np.interp(self.t, self.schedule[0], self.schedule[1]))

    def start(self, w):
        self._target_now()
        ratio = self.target * self.to_ratio / max(w, 1.0)
        self.range = next((i for i in (1, 2, 3, 4) if abs(ratio) <= abs(self.kin.bounds(i)[3])), 4)
        self.u = self._setting(self.range, ratio)

    def update(self, h, w, torque):
        self._target_now()
        self.t += h
        if self.fuel_map is not None:  # the fuel-optimal request, from the filtered demanded power
            p = torque * w
            self.power = p if self.power is None else self.power + (p - self.power) * h / 2.0
            self.request = self.fuel_map.best_speed(max(self.power, 1e3), self.w_lim + 10.0 * RPM, 1800.0 * RPM)
        k = self.k + h * self.gain * (w - self.w_lim) / self.w_lim
        self.k = min(max(k, self.k_min), 1.0)
        ratio = self.target * self.to_ratio / max(w, 1.0) * self.k
        self.in_range += h
        pos = self.range - 1
        u_start, u_end, n_start, n_end = self.kin.bounds(self.range)
        if self.in_range >= self.dwell:
            if pos + 1 < 4 and self.u == u_end and ratio > abs(n_end) * (1.0 + self.hyst):
                self.range, self.in_range = self.range + 1, 0.0
            elif pos > 0 and self.u == u_start and ratio < abs(n_start) * (1.0 - self.hyst):
                self.range, self.in_range = self.range - 1, 0.0
        target = self._setting(self.range, ratio)
        step = self.rate * h
        self.u += min(max(target - self.u, -step), step)
        return {
            "range_index": float(self.range),
            "pump_setting": self.u,
            "engine_speed_request_rad_s": self.request,
            "ratio_factor": self.k,
        }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--params", required=True, help="the tractor's parameter file (YAML)")
    ap.add_argument("--strategy", choices=("fuel", "constant"), default="fuel")
    ap.add_argument("--run-id", default="", help="join only the run with this id (default: the first conductor seen)")
    args = ap.parse_args(argv)
    with open(args.params, encoding="utf-8") as fh:
        p = yaml.safe_load(fh)
    fuel_map = FuelMap(os.path.join(os.path.dirname(os.path.abspath(args.params)), p["engine"]["fuel_map_file"]))
    tcu = Tcu(p, Kinematics(p), fuel_map if args.strategy == "fuel" else None)

    rclpy.init()
    node = Node("fuel_optimal_tcu")
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
    stream = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT, history=HistoryPolicy.KEEP_LAST)
    reliable = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    run = {
        "step_ns": 0,
        "bus": None,
        "k": 0,
        "clock_k": -1,
        "inbox": {},
        "sent": [],
        "done": False,
        "ready": False,
        "run_id": args.run_id,
        "error": "",
    }
    # states: reliable (a best-effort subscriber matches it too); subscriptions: best effort
    state_pub = node.create_publisher(JointState, "/tractor/tcu/state", reliable)
    ack_pub = node.create_publisher(Clock, "/tractor/lockstep/ack/tcu", reliable)
    outputs, inputs = [], []

    def index(stamp):
        ns = stamp.sec * NS + stamp.nanosec
        return ns // run["step_ns"] if ns % run["step_ns"] == 0 else -1

    def advance():
        while run["ready"] and run["clock_k"] >= run["k"]:
            k = run["k"]
            if k > 0:
                got = run["inbox"].get(k, {})
                if any(n not in got for n in inputs):
                    return
                run["bus"].update(run["inbox"].pop(k))
            bus = run["bus"]
            out = tcu.update(run["step_ns"] / NS, bus["engine_speed_rad_s"], bus["engine_torque_nm"])
            msg = JointState()
            msg.header.stamp.sec, msg.header.stamp.nanosec = divmod((k + 1) * run["step_ns"], NS)
            msg.name, msg.position = list(outputs), [float(out[n]) for n in outputs]
            state_pub.publish(msg)
            run["sent"] = (run["sent"] + [msg])[-2:]
            run["k"] = k + 1

    def on_clock(msg):
        k = index(msg.clock)
        if k > run["clock_k"]:
            run["clock_k"] = k
            advance()
        elif k == run["clock_k"]:  # a repeated tick: re-send (doc/controllers.md)
            for m in run["sent"]:
                state_pub.publish(m)

    def on_input(msg):
        k = index(msg.header.stamp)
        if k >= run["k"]:
            run["inbox"].setdefault(k, {}).update(zip(msg.name, msg.position))
            advance()

    def on_wiring(msg):
        if run["step_ns"]:
            return
        kv = {v.key: v.value for v in msg.values}
        if run["run_id"] and kv.get("run_id") != run["run_id"]:
            return  # another run's conductor
        if kv.get("protocol") != PROTOCOL:
            run["error"] = f"the conductor speaks lockstep protocol {kv.get('protocol')}, this TCU {PROTOCOL}"
            run["done"] = True
            return
        run["run_id"] = kv.get("run_id", "")
        run["step_ns"] = int(round(float(kv["step_s"]) * NS))
        outputs.extend(kv["tcu.outputs"].split(","))
        inputs.extend(kv["tcu.inputs"].split(","))
        for key, value in kv.items():
            if key.endswith(".outputs") and key != "tcu.outputs" and set(value.split(",")) & set(inputs):
                node.create_subscription(JointState, f"/tractor/{key[:-8]}/state", on_input, stream)
        node.create_subscription(Clock, "/clock", on_clock, stream)
        ready()

    def on_initial(msg):
        meta = dict(i.split("=", 1) for i in msg.header.frame_id.split(";") if "=" in i)
        if run["run_id"] and meta.get("run_id", run["run_id"]) != run["run_id"]:
            return  # another run's t0 bus
        if run["bus"] is None:
            run["bus"] = dict(zip(msg.name, msg.position))
            tcu.start(run["bus"]["engine_speed_rad_s"])
            ready()

    def ready():
        # t0: ready, once the conductor reads the ack topic, and again every 0.5 s until the first
        # tick (a lost ack costs nothing; the conductor takes it as often as it comes)
        if run["clock_k"] >= 0 or run["done"]:
            ack_timer.cancel()
        elif run["step_ns"] and run["bus"] is not None and ack_pub.get_subscription_count() > 0:
            run["ready"] = True
            ack_pub.publish(Clock())

    def on_status(msg):
        kv = {v.key: v.value for v in msg.values}
        if run["run_id"] and kv.get("run_id", run["run_id"]) != run["run_id"]:
            return
        if kv.get("event") in ("done", "error"):  # `done` is the run's last message
            run["done"] = True
            if kv.get("event") == "error":
                run["error"] = msg.message

    # the ack timer on the wall clock: simulated time stands still before t0
    ack_timer = node.create_timer(0.5, ready, clock=RosClock(clock_type=ClockType.STEADY_TIME))

    node.create_subscription(DiagnosticStatus, "/tractor/lockstep/wiring", on_wiring, latched)
    node.create_subscription(JointState, "/tractor/lockstep/initial", on_initial, latched)
    node.create_subscription(DiagnosticStatus, "/tractor/lockstep/status", on_status, reliable)
    try:
        while rclpy.ok() and not run["done"]:
            rclpy.spin_once(node, timeout_sec=0.1)
        # a clean exit: the last states reach their readers before the node goes
        state_pub.wait_for_all_acked(Duration(seconds=1.0))
    except (KeyboardInterrupt, Exception):
        pass
    if run["error"]:
        print(f"fuel_optimal_tcu: the run failed: {run['error']}", file=sys.stderr, flush=True)
    # Fast DDS 2.14.5 (the PyPI rmw) can hang deleting the participant, holding the GIL: then
    # faulthandler's own thread writes every thread's stack and ends the process (exit 1) rather
    # than let it spin for ever (docs/how-to/ros.md, "Ending your node")
    faulthandler.dump_traceback_later(6.0, exit=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 1 if run["error"] else 0


if __name__ == "__main__":
    sys.exit(main())
