"""Physics parameters as nested ROS parameters: `--ros-args -p vehicle.front_ballast_kg:=1500` and
the same keys nested in a --params-file reach the node's scenario, validated as `--set` is; and
they answer `ros2 param get` (declared on the node)."""

import os

import numpy as np
import pytest
from conftest import SCENARIOS

pytestmark = pytest.mark.ros


def _config(args):
    import rclpy

    from tractor_sim_ros.nodes.config import make_node, read_config

    ctx = rclpy.context.Context()
    rclpy.init(args=["x", "--ros-args", *args], context=ctx)
    try:
        node = make_node("engine", context=ctx)
        try:
            return read_config(node), node.get_parameter("vehicle.front_ballast_kg").value if node.has_parameter(
                "vehicle.front_ballast_kg"
            ) else None
        finally:
            node.destroy_node()
    finally:
        rclpy.shutdown(context=ctx)


def test_a_nested_parameter_on_the_command_line():
    scenario = os.path.join(SCENARIOS, "plough_1d.yaml")
    cfg, value = _config(["-p", f"scenario:={scenario}", "-p", "vehicle.front_ballast_kg:=1500.0"])
    assert value == 1500.0
    assert cfg.scenario.params["vehicle"]["front_ballast_kg"] == 1500.0
    assert cfg.scenario.overrides["vehicle.front_ballast_kg"] == 1500.0


def test_nested_keys_in_a_params_file(tmp_path):
    scenario = os.path.join(SCENARIOS, "plough_1d.yaml")
    f = tmp_path / "p.yaml"
    f.write_text(
        f"/**:\n  ros__parameters:\n    scenario: {scenario}\n    vehicle:\n      front_ballast_kg: 2000.0\n"
        "    cycle:\n      peak_pull_kn: 70.0\n"
    )
    cfg, value = _config(["--params-file", str(f)])
    assert value == 2000.0
    assert cfg.scenario.params["vehicle"]["front_ballast_kg"] == 2000.0
    assert cfg.scenario.params["cycle"]["peak_pull_n"] == 70e3


@pytest.mark.parametrize(
    "arg, message",
    [
        ("vehicle.front_balast_kg:=1500.0", "did you mean vehicle.front_ballast_kg"),
        ("vehicle.front_ballast_kg:=-3.0", "out of range"),
        ("frontballast:=3.0", "unknown parameter"),
    ],
)
def test_bad_nested_parameters_are_named(arg, message):
    from tractor_sim_ros.cosim.errors import ConfigError

    scenario = os.path.join(SCENARIOS, "plough_1d.yaml")
    with pytest.raises(ConfigError) as err:
        _config(["-p", f"scenario:={scenario}", "-p", arg])
    assert message in str(err.value)


# ----------------------------------------------------------------------------- during a run
def _rtf(ticks, t_from, t_to):
    """Simulated over wall time of the /clock ticks from t_from to t_to [s]: the least-squares
    slope of the simulated time against the wall time they were received at. (Two ticks' times
    alone measure the subscriber's delays too: one tick taken late on a busy machine, 0.4 s at
    the start of the window, had read a paced RTF of 1 as 1.15.)"""
    window = [(w, t) for w, t in ticks if t_from <= t <= t_to]
    assert window and window[-1][1] - window[0][1] > 1.0, window[:1] + window[-1:]  # long enough to measure
    wall, sim = np.array(window).T
    return float(np.polyfit(wall - wall[0], sim, 1)[0])


def _paced_run_with_a_live_rtf(tmp_path, at_s: float, rtf: float, duration_s: float):
    """A composed plough_1d run paced at RTF 1 for ``duration_s`` [s] of simulated time, while
    test/ros_param_setter.py sets ``rtf`` at simulated ``at_s`` [s] (and tries the read-only
    parameters); the run must succeed. Returns (its wall time [s], the setter's JSON, the run's
    results)."""
    import json
    import subprocess
    import sys
    import time

    from conftest import ROOT

    py = sys.executable
    setter = subprocess.Popen(
        [py, os.path.join(ROOT, "test", "ros_param_setter.py"), f"{at_s:g}", f"{rtf:g}"],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    assert setter.stdout.readline().strip() == "ready"
    started = time.monotonic()
    p = subprocess.run(
        [py, "-m", "tractor_sim_ros.cli", "launch", os.path.join(SCENARIOS, "plough_1d.yaml"), "--composed"]
        + ["--duration", f"{duration_s:g}", "--rtf", "1", "--quiet", "--json", str(tmp_path / "r.json")],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
    )
    wall_s = time.monotonic() - started
    assert p.returncode == 0, p.stderr
    out = json.loads(setter.communicate(timeout=60)[0].strip().splitlines()[-1])
    return wall_s, out, json.loads((tmp_path / "r.json").read_text())


def test_ros2_param_set_refuses_read_once_parameters_and_rtf_changes_live(tmp_path):
    """While a run paces at RTF 1: `scenario` and a physics key are refused (read-only, read
    once), rtf = -1 is refused with the range, rtf = 3 takes effect at once (measured on /clock)."""
    _, out, res = _paced_run_with_a_live_rtf(tmp_path, at_s=4.0, rtf=3.0, duration_s=8)
    assert out["scenario"] == {"successful": False, "reason": "Trying to set a read-only parameter: scenario."}
    assert out["ballast"]["successful"] is False and "read-only" in out["ballast"]["reason"]
    assert out["rtf_bad"] == {"successful": False, "reason": "rtf: expected a number >= 0, got -1.0"}
    assert out["rtf"]["successful"] is True
    before, after = _rtf(out["ticks"], 0.5, 3.9), _rtf(out["ticks"], 5.0, 7.9)
    assert before == pytest.approx(1.0, abs=0.03), (before, after)
    # rtf 3 takes effect at once: never faster than asked and faster than before; short of 3 only
    # when the machine cannot keep up (one core shared with another test: 2.22), and then by no
    # more than the lateness the run reports explains. The conductor sends no tick early and
    # catches up when late (t_k due at its anchor + (k - k0) H / rtf), so each tick's wall time is
    # its due time plus e_k in [0, L + D] (L: the run's tick_lateness_max_s; D: the probe's own
    # delay in taking a tick). Over a window T of wall the least-squares slope is rtf (1 -
    # cov(w, e) / var(w)); with e in [0, M] the covariance is largest for e = M past the window's
    # middle, M T / 8 against var(w) = T^2 / 12, so the slope is at least rtf (1 - 1.5 (L + D) / T).
    # D = 0.03 s: a quiet machine's probe reads 3.0 within 0.15 with no lateness (bound 2.86); a
    # run 0.061 s late read 2.827 (bound 2.58).
    assert 1.5 < after <= 3.15, (before, after)
    late_s, probe_delay_s = res["tick_lateness_max_s"], 0.03
    window_wall_s = (7.9 - 5.0) / 3.0
    least = 3.0 * (1.0 - 1.5 * (late_s + probe_delay_s) / window_wall_s)
    assert after >= least, (after, least, late_s)
    # taken at once: within 0.2 s of simulated time (20 ticks) of the request, which goes out
    # after the setter's three refused requests (their round trips: 0.24 s on one busy core)
    asked = out["rtf_asked_t_s"]
    assert [c["rtf"] for c in res["rtf_changes"]] == [3.0] and 4.0 <= asked, (asked, res["rtf_changes"])
    assert asked <= res["rtf_changes"][0]["t_s"] <= asked + 0.2, (asked, res["rtf_changes"])
    print(f"measured RTF before {before:.3f}, after {after:.3f}, least {least:.3f}, late {late_s:.3f}")


def test_rtf_set_to_0_live_runs_the_rest_unpaced_and_the_run_ends_well(tmp_path):
    """rtf 0 (as fast as it can) set during a paced run: the rest runs unpaced, the run ends with
    status done and its pacing figures (a paced run set to 0 once ended in a ZeroDivisionError
    in the conductor's end-of-run figures); the change is logged with its time."""
    wall_s, out, res = _paced_run_with_a_live_rtf(tmp_path, at_s=1.0, rtf=0.0, duration_s=60)
    assert out["rtf"]["successful"] is True
    assert res["status"] == "ok" and res["ticks"] == 6000
    asked = out["rtf_asked_t_s"]  # (as above: within 0.2 s of the request)
    assert [c["rtf"] for c in res["rtf_changes"]] == [0.0] and 1.0 <= asked, (asked, res["rtf_changes"])
    assert asked <= res["rtf_changes"][0]["t_s"] <= asked + 0.2, (asked, res["rtf_changes"])
    assert res["pacing_error_end_s"] == 0.0 and res["pacing_error_max_s"] >= 0.0
    assert wall_s < 50.0  # 59 s of the 60 unpaced: far from the 60 s of wall a paced run takes


def test_rtf_set_during_start_up_is_checked_and_paces_the_run_from_t0():
    """`ros2 param set /tractor/conductor rtf X` while the run starts: rclpy answers the parameter
    services whenever the node is spun, and start-up spins the conductor's node (the domain probe
    while the start is solved) before the conductor exists. Such a set was answered successful and
    ignored (the run kept its --rtf; -1 was taken too); now -1 is refused with the range as during
    the run, and 2 is the pace from t0 (no change during the run). The node made and configured as
    a node process makes it (executables._configure), the set as the parameter service makes it
    (Node.set_parameters), the conductor built from the start and attached as the process does."""
    import rclpy
    from rclpy.parameter import Parameter

    from tractor_sim_ros.cosim.start import start
    from tractor_sim_ros.nodes import executables
    from tractor_sim_ros.nodes.conductor import Conductor
    from tractor_sim_ros.nodes.loop import WaitLoop

    scenario = os.path.join(SCENARIOS, "plough_1d.yaml")
    argv = ["tractor_sim_node", "--ros-args", "-p", f"scenario:={scenario}", "-p", "rtf:=0.25"]
    rclpy.init(args=argv)  # the default context, as a node process (executables.run_nodes)
    nodes = []
    try:
        loop = WaitLoop(rclpy.get_default_context())
        [cfg] = executables._configure(["conductor"], loop, "--ros-args", nodes, argv)
        node = nodes[0]
        assert cfg.rtf == 0.25
        # during start-up, before the conductor exists
        [bad] = node.set_parameters([Parameter("rtf", value=-1.0)])
        assert (bad.successful, bad.reason) == (False, "rtf: expected a number >= 0, got -1.0")
        [good] = node.set_parameters([Parameter("rtf", value=2.0)])
        assert good.successful
        _components, bus0 = start(cfg.scenario)
        conductor = Conductor(node, loop, cfg, bus0)
        executables.attach_parameters(conductor)
        step_s = cfg.scenario.step_s  # 10 ms
        assert conductor.rtf == 2.0 and conductor.budget_s == pytest.approx(step_s / 2.0, rel=1e-12)
        assert conductor.book.rtf_changes == []  # before t0: not a change during the run
        # and from then on the conductor's own callback: -1 still refused, 3 taken at once
        [bad] = node.set_parameters([Parameter("rtf", value=-1.0)])
        assert not bad.successful and conductor.rtf == 2.0
        [live] = node.set_parameters([Parameter("rtf", value=3.0)])
        assert live.successful and conductor.rtf == 3.0
    finally:
        for n in nodes:
            n.destroy_node()
        rclpy.shutdown()
