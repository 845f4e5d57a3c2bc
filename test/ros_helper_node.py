"""A user's participant written with the helper (tractor_sim_ros.nodes.client), for the tests.

python ros_helper_node.py tcu SCENARIO      # the built-in TCU strategy, as an external node
python ros_helper_node.py meter SCENARIO    # a new participant: drawbar power = pull x speed
python ros_helper_node.py offgrid SCENARIO  # the TCU, but its stamps are 1 ns off the grid
python ros_helper_node.py slow SCENARIO     # the TCU, answering every 50th tick 80 ms late
python ros_helper_node.py hitch SCENARIO    # the built-in hitch controller, as an external node
python ros_helper_node.py sleepy SCENARIO   # the TCU, sleeping 50 ms before every command
python ros_helper_node.py nodiag SCENARIO   # the TCU without its diagnostics (clutch_a, clutch_b)
python ros_helper_node.py nan SCENARIO      # the TCU, its speed request NaN from t = 1 s on
"""

import sys
import time

import rclpy
from rclpy.node import Node

from tractor_sim_ros.nodes.client import NS, LockstepClient
from tractor_sim_ros.nodes.teardown import guarded_teardown


def main() -> int:
    mode, scenario_path = sys.argv[1], sys.argv[2]
    rclpy.init()
    node = Node(f"my_{mode}")
    state = {}
    if mode == "hitch":
        from tractor_sim_ros.tractor import load_scenario
        from tractor_sim_ros.tractor.implement import HitchControllerComponent

        params = load_scenario(scenario_path).params_for("hitch_controller")

        def on_tick(t, inputs):
            if "ctl" not in state:
                state["ctl"] = HitchControllerComponent(params, client.bus)
            return state["ctl"].step(t, client.step_ns / NS, inputs)

        client = LockstepClient(node, "hitch_controller", on_tick)
    elif mode == "meter":

        def on_tick(t, inputs):
            return {"drawbar_power_w": inputs["pull_n"] * inputs["vehicle_speed_m_s"]}

        client = LockstepClient(node, "meter", on_tick)
    else:
        from tractor_sim_ros.tractor import load_scenario  # the built-in strategy, only for the test
        from tractor_sim_ros.tractor.tcu import TcuComponent

        params = load_scenario(scenario_path).params_for("tcu")

        def on_tick(t, inputs):
            if "tcu" not in state:
                state["tcu"] = TcuComponent(params, client.bus)
            if mode == "slow" and round(t / (client.step_ns / NS)) % 50 == 49:
                time.sleep(0.08)
            if mode == "sleepy":
                time.sleep(0.05)
            out = state["tcu"].step(t, client.step_ns / NS, inputs)
            if mode == "nodiag":
                out = {k: v for k, v in out.items() if k not in ("clutch_a", "clutch_b")}
            if mode == "nan" and t >= 1.0 - 1e-9:
                out = dict(out, engine_speed_request_rad_s=float("nan"))
            return out

        client = LockstepClient(node, "tcu", on_tick)
        if mode == "offgrid":
            publish = client.state_pub.publish

            def off_grid(msg):
                msg.header.stamp.nanosec += 1
                publish(msg)

            client.state_pub.publish = off_grid
    try:
        error = client.spin()
        client.close()
    except Exception:  # SIGINT: rclpy shuts the context down
        error = ""
    print(error or "done", file=sys.stderr, flush=True)
    # as a user's node should end (docs/how-to/ros.md): Fast DDS 2.14.5 can hang deleting the
    # participant; under the guards the process ends all the same (nodes.teardown)
    with guarded_teardown(f"ros_helper_node {mode}", 0):
        try:
            node.destroy_node()
        except Exception:
            pass
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
