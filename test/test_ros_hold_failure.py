"""A hold-mode controller that dies is said fully (issue 30, item 6). The timer-driven example
TCU (examples/timer_tcu.py) drives the plough cycle paced at RTF 1 with deadline policy hold; it
is SIGKILLed 4 s of wall time after t0. The run fails once it has been silent for the timeout,
and then:

* the one line names the participant, its last command's simulated time (its stamp, and when it
  reached the plant) - not the time the run stopped - and how long the plant ran on the held
  command after it (ticks and seconds) up to where it stopped;
* the failed run's JSON keeps the held and miss counts (``held``: commands, held ticks, the
  stretch held at the end, the last command's times) and the pacing figures;
* the console's real-time factor is the JSON's to four digits (it printed "1 x" for 1.267).

Expected values come from the set-up, not the code: at RTF 1 the plant's simulated time follows
the wall clock, so the last command is at about the wall time of the kill after t0 and the plant
runs about the timeout on it; the stretch held at the end is the stop time minus the time the
last command reached the plant, less the tick it arrived in and the tick it was applied at."""

import json
import os
import re
import signal
import subprocess
import sys
import threading
import time

import pytest
from conftest import CONFIG, PRIVATE_DOMAIN_CLAIM, ROOT, SCENARIOS

pytestmark = pytest.mark.ros

PY = sys.executable
EXTERNAL_TCU = os.path.join(SCENARIOS, "plough_external_tcu.yaml")
TIMER_TCU = os.path.join(ROOT, "examples", "timer_tcu.py")
STEP_S = 0.01  # the scenario's macro step H [s]
TIMEOUT_S = 2.0  # --timeout: a controller silent for longer ends the run
#: wall time after t0 at which the TCU is killed [s]. 4 s, not less: under `taskset -c 0 make
#: test` the paced plant lags its RTF of 1 in its first seconds, and at a kill 2 s after t0 it ran
#: 1.56-1.59 s of cycle in the 2 s timeout that followed (two suites of 2026-12-24), where the
#: test asserts the timeout's worth (its subject is the held stretch, not the load)
KILL_AFTER_S = 4.0
SILENT = re.compile(
    r"tcu sent no command for (?P<wall>[\d.]+) s of wall time \(timeout 2 s, deadline policy hold\): its last "
    r"command \(stamped t = (?P<stamp>[\d.]+) s, reached the plant at t = (?P<arrived>[\d.]+) s\); the plant "
    r"ran (?P<held_s>[\d.]+) s \((?P<held_ticks>\d+) ticks\) on its held command, to t = (?P<stop>[\d.]+) s"
)


def _env(**extra):
    env = dict(os.environ)
    env["PYTHONPATH"] = ROOT + os.pathsep + env.get("PYTHONPATH", "")
    env.update(extra)
    return env


def _start(cmd, **extra_env):
    return subprocess.Popen(
        cmd,
        cwd=ROOT,
        env=_env(**extra_env),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
    )


def _stop(p):
    if p.poll() is None:
        os.killpg(p.pid, signal.SIGINT)
        try:
            p.wait(timeout=10)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait(timeout=10)


@pytest.mark.paced  # the held stretch is the timeout's worth only where the plant keeps the wall clock
def test_a_killed_hold_mode_controller_is_named_with_its_last_command_and_the_held_stretch(tmp_path):
    tcu = _start([PY, TIMER_TCU, "--params", os.path.join(CONFIG, "tractor_t7.yaml")])
    res_path = tmp_path / "r.json"
    launch = _start(
        [PY, "-m", "tractor_sim_ros.cli", "launch", EXTERNAL_TCU, "--composed", "--rtf", "1"]
        + ["--deadline-policy", "hold", "--duration", "20", "--timeout", f"{TIMEOUT_S:g}", "--json", str(res_path)],
        **PRIVATE_DOMAIN_CLAIM,
    )
    err_lines, t0_wall = [], []

    def read_stderr():
        for line in launch.stderr:
            err_lines.append(line)
            if "first tick after" in line and not t0_wall:
                t0_wall.append(time.monotonic())

    reader = threading.Thread(target=read_stderr, daemon=True)
    reader.start()
    try:
        deadline = time.monotonic() + 120
        while not t0_wall and launch.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)
        assert t0_wall, "".join(err_lines)
        time.sleep(max(0.0, t0_wall[0] + KILL_AFTER_S - time.monotonic()))
        os.killpg(tcu.pid, signal.SIGKILL)
        killed_wall = time.monotonic() - t0_wall[0]
        launch.wait(timeout=120)  # its stderr is the reader's alone (communicate would take part of it)
        reader.join(timeout=10)
    finally:
        _stop(launch)
        _stop(tcu)
    err = "".join(err_lines)
    assert launch.returncode == 1, err
    lines = [ln for ln in err.splitlines() if "sent no command" in ln]
    assert lines, err
    m = SILENT.search(lines[-1])
    assert m, lines[-1]
    print(lines[-1])
    stamp, arrived, stop = float(m["stamp"]), float(m["arrived"]), float(m["stop"])
    held_s, held_ticks = float(m["held_s"]), int(m["held_ticks"])
    # the last command: about when it was killed (RTF 1: simulated time ~ wall time since t0), not the stop
    assert stamp <= killed_wall + 0.2 and stamp >= killed_wall - 1.0, (stamp, killed_wall)
    assert arrived >= stamp - STEP_S and arrived <= stamp + 0.5, (stamp, arrived)
    assert stop - stamp >= TIMEOUT_S - 0.1, (stop, stamp)
    # the plant ran about the timeout on its held command: stop - arrival, less the tick it arrived
    # in and the one it was applied at
    assert held_s == pytest.approx(held_ticks * STEP_S, abs=1e-9)
    assert stop - arrived - 2 * STEP_S - 1e-6 <= held_s <= stop - arrived + 1e-6, (stop, arrived, held_s)
    assert TIMEOUT_S - 0.1 <= held_s <= TIMEOUT_S + 0.5, held_s
    # the failed run's JSON: the held and miss counts and the same figures
    res = json.loads(res_path.read_text())
    assert res["status"] == "failed" and "tcu sent no command" in res["reason"]
    assert res["deadline_policy"] == "hold"
    held = res["held"]["tcu"]
    assert held["commands"] > 0 and held["held_ticks"] >= held_ticks
    assert held["ticks"] == res["ticks"] == round(stop / STEP_S)
    assert held["held_at_end_ticks"] == held_ticks and held["held_at_end_s"] == pytest.approx(held_s, abs=1e-9)
    assert held["last_command_t_s"] == pytest.approx(stamp, abs=1e-6)
    assert held["last_command_plant_t_s"] == pytest.approx(arrived, abs=1e-6)
    assert held["longest_hold_ticks"] >= held_ticks
    assert res["real_time_factor"] == pytest.approx(1.0, abs=0.05)
    assert "tick_lateness_max_s" in res and res["duration_s"] == pytest.approx(stop, abs=1e-9)


def test_the_console_real_time_factor_is_the_jsons():
    """The results table prints the JSON's real-time factor to four significant digits."""
    from tractor_sim_ros.cosim.metrics import format_table

    for rtf, shown in ((1.267, "1.267 x"), (0.99946, "0.9995 x"), (236.43, "236.4 x")):
        table = format_table({"duration_s": 10.0, "wall_s": 10.0 / rtf, "real_time_factor": rtf}, [])
        assert f"real-time factor  {shown}" in table, table
