"""Real-time runs with ordinary controller nodes (deadline policy ``hold``): the timer-driven
example TCU (examples/timer_tcu.py: subscribes to states, publishes at 50 Hz on the simulated
clock, no tick protocol) drives the plough cycle at RTF 1.00 with its commands applied; a
controller that sleeps 50 ms per command runs the plant at RTF 1.00 in ``hold`` (its misses
counted and reported by name) and stalls it in ``strict`` (reported as lateness)."""

import json
import os
import re

import numpy as np
import pytest
from conftest import CONFIG, ROOT, SCENARIOS

from tractor_sim_ros.wire.bag import TYPESTORE

pytestmark = pytest.mark.ros
from test_ros_external import NODE, _scenario  # noqa: E402
from test_ros_lockstep import PY, procs  # noqa: E402,F401

EXTERNAL_TCU = os.path.join(SCENARIOS, "plough_external_tcu.yaml")
TIMER_TCU = os.path.join(ROOT, "examples", "timer_tcu.py")
STEP_S = 0.01  # the scenario's macro step [s]
TCU_PERIOD_S = 1.0 / 50  # the timer TCU's default rate: 50 Hz


def _bag_topic(bag, topic):
    from rosbags.rosbag2 import Reader

    with Reader(bag) as reader:
        conns = [c for c in reader.connections if c.topic == topic]
        return [(t, TYPESTORE.deserialize_cdr(d, c.msgtype)) for c, t, d in reader.messages(connections=conns)]


def assert_paced(res: dict, duration_s: float) -> None:
    """A run paced at --rtf 1: never ahead of the wall clock, and behind it only as far as the run
    itself reports its ticks went out late (a busy machine: one core shared by the plant, the
    controller and another test measured RTF 0.958), so the test holds on any machine."""
    rtf = res["real_time_factor"]
    assert rtf <= 1.01, rtf
    assert res["tick_lateness_max_s"] >= duration_s * (1.0 / rtf - 1.0) - 0.05, (rtf, res["tick_lateness_max_s"])


@pytest.mark.paced  # assert_paced: the plant keeps the wall clock
def test_the_timer_driven_tcu_drives_the_plough_cycle_in_real_time(procs, tmp_path):
    duration = 5.0  # the pull starts at 10 s: the TCU's speed control from the start (the full cycle: bench_hold.py)
    tcu = procs.start([PY, TIMER_TCU, "--params", os.path.join(CONFIG, "tractor_t7.yaml")])
    bag = str(tmp_path / "bag")
    rc, out, err = procs.launch_scenario(
        EXTERNAL_TCU,
        "--composed",
        "--rtf",
        "1",
        "--deadline-policy",
        "hold",
        "--duration",
        str(duration),
        "--json",
        str(tmp_path / "r.json"),
        "--bag",
        bag,
        timeout=180,
    )
    assert rc == 0, err
    res = json.loads((tmp_path / "r.json").read_text())
    assert_paced(res, duration)
    held = res["held"]["tcu"]
    ticks = round(duration / STEP_S)
    assert held["ticks"] == ticks
    assert "held: tcu" in out
    _out, tcu_err = tcu.communicate(timeout=30)
    assert tcu.returncode == 0 and "commands" in tcu_err, tcu_err
    # Counted against the TCU's own clock, not a fixed count: its start-up (DDS discovery, its
    # first engine state) takes what the machine gives it, so its commands are counted from its
    # first one on. A command is stamped with the node's simulated time when sent; from the first,
    # t_1, to the end of the run its 50 Hz timer has (T - t_1) / period periods, each a command.
    commands = sorted((t, tuple(m.position)) for t, m in _bag_topic(bag, "/tractor/tcu/state"))
    applied = _bag_topic(bag, "/tractor/lockstep/held/tcu")
    assert len(applied) == ticks + 1 and commands, (len(applied), len(commands))
    stamps = np.array([t for t, _c in commands]) * 1e-9  # [s]
    periods = (duration - stamps[0]) / TCU_PERIOD_S
    assert periods >= 50, f"the TCU's first command came at t = {stamps[0]:.2f} s: too late to count a second"
    # every command it sent reached the conductor (its count) and the bag (the conductor's tap)
    print(
        f"TCU: first command at t = {stamps[0]:.2f} s, {len(commands)} commands in {periods:.1f} periods "
        f"of its timer; held {held['held_ticks']} of {ticks} ticks"
    )
    assert held["commands"] == len(commands) <= int(re.search(r"(\d+) commands", tcu_err).group(1))
    assert len(commands) >= 0.9 * periods, (len(commands), periods)  # a missed period is a missing command
    assert np.median(np.diff(stamps)) == pytest.approx(TCU_PERIOD_S, abs=0.5 * STEP_S)
    # 50 Hz commands into a 100 Hz plant: every other tick of its window runs on a held command
    # (the ticks before its first command all hold the t0 command)
    t_applied = np.array([t for t, _m in applied]) * 1e-9
    before = int(np.sum(t_applied[1:] <= stamps[0] + 1e-9))
    window = ticks - before
    assert 0.4 * window < held["held_ticks"] - before < 0.6 * window, (held["held_ticks"], before, window)
    # its commands applied: what the plant ran on at each tick of its window is one of its
    # commands, in order (it reaches the conductor within a tick at RTF 1: the command held over
    # t_k is the newest one sent by t_k, or the one before it when the newest was still on its way)
    stamps_ns = np.array([t for t, _c in commands])
    matched = inside = 0
    for t_k, m in applied:
        if t_k * 1e-9 <= stamps[0] + 1e-9:
            continue
        inside += 1
        n = int(np.searchsorted(stamps_ns, t_k, side="right"))
        recent = {c for _t, c in commands[max(n - 2, 0) : n]}
        matched += tuple(m.position) in recent
    assert matched >= 0.97 * inside, (matched, inside)
    from tractor_sim_ros.cli import main

    assert main(["report", bag, "--json", str(tmp_path / "rep.json")]) == 0
    rep = json.loads((tmp_path / "rep.json").read_text())
    assert rep["complete"] is True and rep["distance_m"] == pytest.approx(res["distance_m"], rel=1e-12)
    # it controls as the built-in does (the same law, sampled at 50 Hz instead of 100 Hz)
    assert (
        main(
            [
                "run",
                os.path.join(SCENARIOS, "plough_1d.yaml"),
                "--duration",
                str(duration),
                "--quiet",
                "--json",
                str(tmp_path / "builtin.json"),
            ]
        )
        == 0
    )
    builtin = json.loads((tmp_path / "builtin.json").read_text())
    print(
        f"distance {res['distance_m']:.3f} m (built-in {builtin['distance_m']:.3f} m), fuel "
        f"{res['fuel_l_per_h']:.3f} L/h (built-in {builtin['fuel_l_per_h']:.3f})"
    )
    assert res["distance_m"] == pytest.approx(builtin["distance_m"], rel=0.01)
    assert res["fuel_l_per_h"] == pytest.approx(builtin["fuel_l_per_h"], rel=0.01)


@pytest.mark.paced  # hold: assert_paced
@pytest.mark.parametrize("policy", ["hold", "strict"])
def test_a_controller_sleeping_50_ms_per_command(procs, tmp_path, policy):
    scenario = _scenario(tmp_path, tcu="external")
    procs.start([PY, NODE, "sleepy", scenario])
    # hold: 2 s paced (200 ticks, ~40 of its commands) show the share of held ticks and the pacing;
    # strict: the plant waits 50 ms per tick, so 0.4 s of simulated time (40 ticks, every one waited
    # for) take ~2 s and show its RTF ~0.2 and its lateness
    duration = "2" if policy == "hold" else "0.4"
    rc, out, err = procs.launch_scenario(
        scenario,
        "--composed",
        "--rtf",
        "1",
        "--deadline-policy",
        policy,
        "--duration",
        duration,
        "--json",
        str(tmp_path / "r.json"),
        "--timeout",
        "10",
        timeout=180,
    )
    assert rc == 0, err
    res = json.loads((tmp_path / "r.json").read_text())
    if policy == "hold":
        assert_paced(res, float(duration))
        held = res["held"]["tcu"]
        assert held["held_ticks"] > 0.7 * held["ticks"] and "held: tcu" in out  # ~1 command per 5 ticks
    else:
        assert res["real_time_factor"] < 0.4  # the plant waits for it
        assert res["late_participants"]["tcu"]["worst_s"] >= 0.05 and "late: tcu" in out
