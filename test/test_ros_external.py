"""External participants (doc/controllers.md): declared in the scenario, written by the user
with the helper (stock executor, on_tick), replacing a built-in or adding a new participant; the
numbers equal the built-in run's; a stamp off the tick grid is a named error."""

import os

import pytest
import yaml
from conftest import CONFIG, SCENARIOS

from tractor_sim_ros.cli import main
from tractor_sim_ros.cosim.errors import ConfigError
from tractor_sim_ros.tractor import load_scenario

pytestmark = pytest.mark.ros
from test_ros_lockstep import PY, SCENARIO, _compare, procs  # noqa: E402,F401  (procs: the shared fixture)

NODE = os.path.join(os.path.dirname(__file__), "ros_helper_node.py")


def _scenario(tmp_path, **variants):
    with open(os.path.join(SCENARIOS, "plough_1d.yaml")) as fh:
        raw = yaml.safe_load(fh)
    raw["parameters"] = os.path.join(CONFIG, "tractor_t7.yaml")
    raw["variants"].update(variants)
    path = tmp_path / "ext.yaml"
    path.write_text(yaml.safe_dump(raw))
    return str(path)


def test_an_external_participant_cannot_run_in_process(tmp_path):
    with pytest.raises(ConfigError, match=r"tcu: external participant\(s\), whose node is the user's"):
        from tractor_sim_ros.tractor import run_cosimulation

        run_cosimulation(load_scenario(_scenario(tmp_path, tcu="external")))
    with pytest.raises(ConfigError, match=r"a new external participant declares its ports"):
        load_scenario(_scenario(tmp_path, winch="external"))


def test_an_external_tcu_written_with_the_helper_gives_the_built_in_numbers(procs, tmp_path):
    # 2 s (200 ticks): the helper's node answers every tick from the first, and the time series are
    # compared tick by tick to the last bit (the pull starts at 10 s: a longer run adds ticks of the
    # same kind, not another phase)
    duration = "2"
    assert main(["run", SCENARIO, "--duration", duration, "--quiet", "--timeseries", str(tmp_path / "r.csv")]) == 0
    scenario = _scenario(tmp_path, tcu="external")
    node = procs.start([PY, NODE, "tcu", scenario])
    # the built-in nodes composed in one process (their layout is not the subject: the user's
    # node is its own process either way; launch's separate layout is tested in test_ros_lockstep)
    rc, _out, err = procs.launch_scenario(
        scenario, "--duration", duration, "--quiet", "--composed", "--timeseries", str(tmp_path / "l.csv"), timeout=180
    )
    assert rc == 0, err
    _compare((tmp_path / "l.csv").read_bytes(), (tmp_path / "r.csv").read_bytes())
    assert "done" in node.communicate(timeout=60)[1]


def test_a_new_external_participant_joins_and_is_logged(procs, tmp_path):
    scenario = _scenario(
        tmp_path, meter={"external": True, "inputs": ["pull_n", "vehicle_speed_m_s"], "outputs": ["drawbar_power_w"]}
    )
    procs.start([PY, NODE, "meter", scenario])
    # the cycle's pull ramps from 0 at 10 s to 32.3 kN at 20 s (config/plough_100_approx.csv, 0.38 x
    # 85 kN): at 10.5 s it is 1.6 kN at ~1.9 m/s, ~3 kW of drawbar power, three times the 1 kW below
    rc, _out, err = procs.launch_scenario(
        scenario, "--duration", "10.5", "--quiet", "--timeseries", str(tmp_path / "l.csv"), "--composed", timeout=180
    )
    assert rc == 0, err
    import numpy as np

    from tractor_sim_ros.cosim.io import read_timeseries_csv

    s = read_timeseries_csv(str(tmp_path / "l.csv"))
    assert np.array_equal(s["drawbar_power_w"][1:], s["pull_n"][:-1] * s["vehicle_speed_m_s"][:-1])
    assert s["drawbar_power_w"].max() > 1e3


def test_a_stamp_off_the_tick_grid_is_named(procs, tmp_path):
    scenario = _scenario(tmp_path, tcu="external")
    procs.start([PY, NODE, "offgrid", scenario])
    rc, _out, err = procs.launch_scenario(scenario, "--duration", "5", "--timeout", "5", "--composed", timeout=180)
    assert rc == 1, err
    assert "tcu published a state stamped 0.010000001 s, off the tick grid of H = 0.01 s" in err, err


def test_a_nan_from_an_external_node_is_named_at_its_step(procs, tmp_path):
    """The conductor checks an external node's states (the built-in participants check their own
    outputs): a NaN speed request from t = 1.00 s is the external TCU's, not the engine's
    overspeed one step later."""
    scenario = _scenario(tmp_path, tcu="external")
    procs.start([PY, NODE, "nan", scenario])
    rc, _out, err = procs.launch_scenario(scenario, "--duration", "2", "--timeout", "5", "--composed", timeout=180)
    assert rc == 1, err
    assert (
        "tcu (external) failed at t = 1.00 s: its state returned engine_speed_request_rad_s = nan [rad/s] "
        "(not a finite number)"
    ) in err, err
    assert "overspeed" not in err, err


def test_a_late_controller_is_named_with_its_lateness(procs, tmp_path):
    """Paced at the wall clock, a TCU that answers every 50th tick 80 ms late is named in the
    run's summary; the run goes on (pacing catches up) and reports the tick lateness."""
    import json

    scenario = _scenario(tmp_path, tcu="external")
    procs.start([PY, NODE, "slow", scenario])
    rc, out, err = procs.launch_scenario(
        scenario, "--duration", "3", "--rtf", "1", "--composed", "--json", str(tmp_path / "l.json"), timeout=180
    )
    assert rc == 0, err
    res = json.loads((tmp_path / "l.json").read_text())
    late = res["late_participants"]
    # it sleeps 80 ms on every 50th tick (49, 99, ... of 300): each of those 6 ticks it answers
    # later than the 10 ms budget, at least the injected delay after /clock t_k went out
    assert late["tcu"]["late_ticks"] >= 6 and late["tcu"]["worst_s"] >= 0.08
    # its worst response is at least the injected delay; the others' are not compared with it:
    # a busy machine delays the conductor too, and then every participant's response looks late
    # (measured once under load: all at 0.131 s, the slow TCU at 0.117 s)
    assert res["response_time_worst_s"]["tcu"] >= 0.08
    assert res["tick_lateness_max_s"] >= 0.08 - 0.01  # the tick went out that late (less one budget)
    assert 0.0 <= res["tick_lateness_mean_s"] <= res["tick_lateness_p99_s"] <= res["tick_lateness_max_s"]
    assert "late: tcu" in out


def test_the_hitch_controller_as_an_external_node_gives_the_same_numbers(procs, tmp_path):
    """The user's own hitch controller node (here: the built-in's algorithm behind the helper)
    in place of the built-in: the ploughing run with draft control is the same, number for number."""
    implement = os.path.join(SCENARIOS, "plough_implement.yaml")
    # 6 s: the hitch lowers (rate-limited) to its deepest, 0.33 m at ~4.5 s, while the controller's
    # command peaks at ~3 s and then raises the plough under draft control (0.31 m at 6 s): lowering
    # and draft control both in the compared series
    duration = "6"
    assert main(["run", implement, "--duration", duration, "--quiet", "--timeseries", str(tmp_path / "r.csv")]) == 0
    with open(implement) as fh:
        raw = yaml.safe_load(fh)
    raw["parameters"] = os.path.join(CONFIG, "tractor_t7.yaml")
    raw["variants"]["hitch_controller"] = "external"
    scenario = tmp_path / "ext_hitch.yaml"
    scenario.write_text(yaml.safe_dump(raw))
    procs.start([PY, NODE, "hitch", str(scenario)])
    rc, _out, err = procs.launch_scenario(
        str(scenario),
        "--duration",
        duration,
        "--quiet",
        "--composed",
        "--timeseries",
        str(tmp_path / "l.csv"),
        timeout=180,
    )
    assert rc == 0, err
    _compare((tmp_path / "l.csv").read_bytes(), (tmp_path / "r.csv").read_bytes())
