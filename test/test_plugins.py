"""The kernel as a user meets it: a component written outside the package, in place of a
built-in or added, with its own parameter section, metrics and shaft load.

* The electric drive of ``examples/electric_drive`` (written from the plug-in guide only,
  docs/tutorials/02-your-own-component.md) in place of
  the diesel: ``run``, ``launch``, ``sweep --vary`` of its own key and ``report`` work; the
  results have no fuel keys and no error; its electric energy is in the audit, which closes.
* A plug-in's parameter section: its keys validated (an unknown key or a value out of range is
  named), overridable with ``--set``, sweepable, and listed (read-only) by ``ros2 param list``
  on its node.
* A component that raises names itself, its class and the simulated time on one line (exit 1)
  in every runner, and every tick before the failure is kept (CSV, JSON, bag).
"""

import json
import os

import numpy as np
import pytest
import yaml
from conftest import CONFIG, ROOT, SCENARIOS

from tractor_sim_ros.cli import main
from tractor_sim_ros.cosim.errors import ConfigError
from tractor_sim_ros.cosim.io import read_timeseries_csv
from tractor_sim_ros.tractor import load_scenario, run_cosimulation

ELECTRIC = os.path.join(ROOT, "examples", "electric_drive", "electric_tractor.yaml")
PLUGINS = os.path.join(ROOT, "test", "user_plugins")


@pytest.fixture(scope="module")
def electric():
    return run_cosimulation(load_scenario(ELECTRIC, duration_s=80.0))


def test_the_electric_drive_needs_no_diesel_section(tmp_path):
    """The parameter file without its `engine` section: the electric tractor loads, the diesel
    one names the missing section."""
    with open(os.path.join(CONFIG, "tractor_t7.yaml")) as fh:
        raw = yaml.safe_load(fh)
    del raw["engine"]
    raw["cycle"]["file"] = os.path.join(CONFIG, raw["cycle"]["file"])
    (tmp_path / "no_engine.yaml").write_text(yaml.safe_dump(raw))
    for src in (ELECTRIC, os.path.join(SCENARIOS, "plough_1d.yaml")):
        with open(src) as fh:
            sc = yaml.safe_load(fh)
        sc["parameters"] = str(tmp_path / "no_engine.yaml")
        (tmp_path / os.path.basename(src)).write_text(yaml.safe_dump(sc))
    for name in ("electric_motor.py", "motor_efficiency.csv"):
        (tmp_path / name).write_text(open(os.path.join(os.path.dirname(ELECTRIC), name)).read())
    sc = load_scenario(str(tmp_path / "electric_tractor.yaml"))
    assert "engine" not in sc.params
    with pytest.raises(ConfigError, match=r"engine: missing parameter key"):
        load_scenario(str(tmp_path / "plough_1d.yaml"))


def test_the_electric_run_has_no_fuel_and_its_audit_closes(electric):
    r = electric.results
    assert r["status"] == "ok"
    assert not [k for k in r if "fuel" in k] and not [k for k in r["signal_means"] if "fuel" in k]
    assert r["energy_electric_j"] > r["energy_motor_shaft_j"] > 0.0
    assert r["electric_energy_kwh"] == pytest.approx(r["energy_electric_j"] / 3.6e6, rel=1e-12)
    print(f"\n  electric drive: residual {r['energy_balance_residual']:.1e}, motor {r['motor_mean_efficiency']:.3f}")
    assert abs(r["energy_balance_residual"]) < 1e-4  # measured -9e-6 on the full cycle
    assert 0.90 < r["motor_mean_efficiency"] < 0.97  # the map: 88 % at a tenth of the torque, 96 % rated
    # the motor keeps its envelope min(T_peak, P_max / w) at every tick, and runs on its droop:
    # not above the request + droop (2000 rpm), full torque only where the TCU pulls it down
    s = electric.series
    w, torque = s["engine_speed_rad_s"], s["motor_torque_nm"]
    assert torque.max() <= 1000.0
    # power at the speed it was commanded at (the torque of t + h from the speed of t): within the
    # first-order lag's overshoot of the envelope's 167 kW (measured 1.0035)
    assert np.max(torque[1:] * w[:-1]) <= 1.01 * 167e3
    assert w.max() < 2000.0 * 2 * np.pi / 60


def test_the_electric_drive_in_sweep_report_and_with_its_own_key(tmp_path, capsys):
    """`sweep --vary` of the plug-in's own key (two powers), each run's bag through `report`."""
    assert (
        main(
            [
                "sweep",
                ELECTRIC,
                "--vary",
                "electric_drive.max_power_kw=120,167",
                "--duration",
                "30",
                "--jobs",
                "1",
                "--json",
                str(tmp_path / "rows.json"),
                "--bags",
                str(tmp_path / "bags"),
            ]
        )
        == 0
    )
    table = capsys.readouterr().out
    assert "electric energy [kWh]" in table and "fuel" not in table
    rows = json.loads((tmp_path / "rows.json").read_text())
    assert [r["status"] for r in rows] == ["ok", "ok"] and [r["electric_drive.max_power_kw"] for r in rows] == [
        120,
        167,
    ]
    assert all("fuel_l_per_h" not in r and r["electric_energy_kwh"] > 0.1 for r in rows)
    assert main(["report", rows[1]["bag"], "--json", str(tmp_path / "rep.json")]) == 0
    rep = json.loads((tmp_path / "rep.json").read_text())
    assert rep["electric_energy_kwh"] == pytest.approx(rows[1]["electric_energy_kwh"], rel=1e-9)
    assert "energy_electric_j" in rep and not [k for k in rep if "fuel" in k]


@pytest.mark.parametrize(
    "key, value, message",
    [
        ("electric_drive.max_powr_kw", 150, r"no such parameter key \(did you mean electric_drive\.max_power_kw\?\)"),
        ("electric_drive.max_power_kw", -5, r"electric_drive\.max_power_kw: value -5 out of range"),
    ],
)
@pytest.mark.check
def test_a_plugin_section_is_validated(key, value, message):
    with pytest.raises(ConfigError, match=message):
        load_scenario(ELECTRIC, {key: value})


@pytest.mark.check
def test_a_plugin_key_overrides_and_defaults():
    sc = load_scenario(ELECTRIC, {"electric_drive.max_power_kw": 150})
    p = sc.params_for("engine")["electric_drive"]
    assert p["max_power_w"] == 150e3 and p["peak_torque_nm"] == 1000.0  # given / the section's default
    assert sc.raw_parameters_of("engine")["electric_drive.max_power_kw"] == 150


# ----------------------------------------------------------------------------- a failing component
FAILING = '''
from tractor_sim_ros.cosim import Component, Port


class Breaks(Component):
    """Reads the pull, publishes a number; its step raises at t = 0.5 s (or its start does)."""

    inputs = ("pull_n",)
    ports = (Port("broken_x"),)

    def __init__(self, params, bus0):
        pass

    def initial_outputs(self, bus):
        if {where!r} == "t0":
            raise KeyError("no_such_signal")
        return {{"broken_x": 1.0}}

    def step(self, t, h, bus):
        if t >= 0.5 - 1e-9:
            return {{"broken_x": 1.0 / 0.0}}
        return {{"broken_x": 1.0}}
'''


def _failing_scenario(tmp_path, where="step"):
    with open(os.path.join(SCENARIOS, "plough_1d.yaml")) as fh:
        raw = yaml.safe_load(fh)
    raw.update(name="breaks", parameters=os.path.join(CONFIG, "tractor_t7.yaml"))
    raw["variants"]["meter"] = f"breaks_{where}:Breaks"  # a module per case: imports are cached
    (tmp_path / f"breaks_{where}.py").write_text(FAILING.format(where=where))
    path = tmp_path / "breaks.yaml"
    path.write_text(yaml.safe_dump(raw))
    return str(path)


LINE = "meter (breaks_step:Breaks) failed at t = 0.50 s: ZeroDivisionError: float division by zero"


@pytest.mark.check
def test_a_failing_component_names_itself_in_run_and_keeps_every_tick(tmp_path, capsys):
    scenario = _failing_scenario(tmp_path)
    code = main(
        [
            "run",
            scenario,
            "--duration",
            "2",
            "--quiet",
            "--json",
            str(tmp_path / "r.json"),
            "--timeseries",
            str(tmp_path / "r.csv"),
            "--bag",
            str(tmp_path / "bag"),
        ]
    )
    err = capsys.readouterr().err.strip()
    assert code == 1 and err == f"tractor-sim: error: the run failed: {LINE}"
    r = json.loads((tmp_path / "r.json").read_text())
    assert r["status"] == "failed" and r["reason"] == LINE and r["duration_s"] == pytest.approx(0.5)
    s = read_timeseries_csv(str(tmp_path / "r.csv"))
    assert len(s["t_s"]) == 51 and s["t_s"][-1] == pytest.approx(0.5)  # t0 .. 0.50 s: every completed tick
    assert main(["report", str(tmp_path / "bag"), "--json", str(tmp_path / "rep.json")]) == 0
    rep = json.loads((tmp_path / "rep.json").read_text())
    assert rep["duration_s"] == pytest.approx(0.5) and rep["complete"] is False and rep["status"] == "failed"


def test_a_component_whose_start_raises_is_named(tmp_path, capsys):
    code = main(["run", _failing_scenario(tmp_path, "t0"), "--duration", "1", "--quiet"])
    err = capsys.readouterr().err.strip()
    assert code == 1 and err == (
        "tractor-sim: error: the run failed: meter (breaks_t0:Breaks) failed at t0 "
        "(initial_outputs): KeyError: 'no_such_signal'"
    )


@pytest.mark.parametrize("layout", ["separate", "composed"])
@pytest.mark.ros
def test_a_failing_component_names_itself_in_launch(tmp_path, layout):
    from test_ros_lockstep import PY, Procs

    procs = Procs()
    try:
        args = [
            PY,
            "-m",
            "tractor_sim_ros.cli",
            "launch",
            _failing_scenario(tmp_path),
            "--duration",
            "2",
            "--quiet",
            "--json",
            str(tmp_path / "l.json"),
            "--bag",
            str(tmp_path / "bag"),
        ]
        p = procs.start(args + (["--composed"] if layout == "composed" else []))
        _out, err = p.communicate(timeout=180)
    finally:
        procs.close()
    assert p.returncode == 1, err
    last = err.strip().splitlines()[-1]
    assert last == f"tractor-sim: error: the run failed: {LINE}", err
    r = json.loads((tmp_path / "l.json").read_text())
    assert r["status"] == "failed" and r["reason"].endswith(LINE)
    assert main(["report", str(tmp_path / "bag"), "--json", str(tmp_path / "rep.json")]) == 0
    rep = json.loads((tmp_path / "rep.json").read_text())
    assert rep["duration_s"] == pytest.approx(0.5) and rep["complete"] is False


# ----------------------------------------------------------------------------- through the ROS nodes
def _launch(args, timeout=240, env_extra=None):
    from test_ros_lockstep import PY, Procs, _env

    procs = Procs()
    try:
        p = procs.start([PY, "-m", "tractor_sim_ros.cli", "launch", *args], env=_env(**(env_extra or {})))
        out, err = p.communicate(timeout=timeout)
    finally:
        procs.close()
    return p.returncode, out, err


#: each layout once: the electric drive in separate processes, the PTO implement composed (the
#: power harrow ran in both until 2026-12-21; the separate layout is the same code for any plug-in)
@pytest.mark.parametrize(
    "scenario, layout", [(ELECTRIC, "separate"), (os.path.join(SCENARIOS, "power_harrow.yaml"), "composed")]
)
@pytest.mark.ros
def test_added_and_replaced_components_through_launch_equal_run(tmp_path, scenario, layout):
    from test_ros_lockstep import _compare

    assert main(["run", scenario, "--duration", "12", "--quiet", "--timeseries", str(tmp_path / "r.csv")]) == 0
    rc, _out, err = _launch(
        [
            scenario,
            "--duration",
            "12",
            "--quiet",
            "--timeseries",
            str(tmp_path / "l.csv"),
            "--json",
            str(tmp_path / "l.json"),
        ]
        + (["--composed"] if layout == "composed" else [])
    )
    assert rc == 0, err
    _compare((tmp_path / "l.csv").read_bytes(), (tmp_path / "r.csv").read_bytes())
    r = json.loads((tmp_path / "l.json").read_text())
    if scenario == ELECTRIC:
        assert not [k for k in r if "fuel" in k] and r["electric_energy_kwh"] > 0.0


@pytest.mark.ros
def test_the_public_rclpy_path_gives_the_same_numbers(tmp_path):
    """TRACTOR_SIM_RCL=public: no private rclpy interface (an executor, publisher.publish, the
    TimeSource), the same bytes as the fast path and as `run`."""
    from test_ros_lockstep import _compare

    scenario = os.path.join(SCENARIOS, "plough_1d.yaml")
    # 2 s (200 ticks): every tick goes through the same calls of the path under test, so the bytes
    # of 200 ticks show what 400 did, and the public path is the slow one (4 s of the cycle,
    # composed: 3.9 s of wall from t0 to its exit, the fast path 1.3 s, at load 5 on 2 cores)
    duration = "2"
    assert main(["run", scenario, "--duration", duration, "--quiet", "--timeseries", str(tmp_path / "r.csv")]) == 0
    for mode in ("public", "fast"):
        rc, _out, err = _launch(
            [scenario, "--duration", duration, "--quiet", "--composed", "--timeseries", str(tmp_path / f"{mode}.csv")],
            env_extra={"TRACTOR_SIM_RCL": mode},
        )
        assert rc == 0, err
        _compare((tmp_path / f"{mode}.csv").read_bytes(), (tmp_path / "r.csv").read_bytes())


@pytest.mark.ros
def test_a_plugin_section_is_listed_as_read_only_ros_parameters_of_its_node():
    from test_ros_lockstep import PY, Procs

    probe_path = os.path.join(ROOT, "test", "ros_param_probe.py")
    procs = Procs()
    try:
        # the paced run only has to last while the probe asks: once it has its answers it sets
        # the conductor's rtf to 0 (--then-unpace) and the rest of the 6 s runs unpaced; under load
        # the probe still has the 6 s of wall it had
        probe = procs.start(
            [PY, probe_path, "/tractor/engine", "electric_drive.max_power_kw,scenario", "--then-unpace"]
        )
        assert probe.stdout.readline().strip() == "ready"
        rc, _out, err = procs.launch_scenario(
            ELECTRIC,
            "--composed",
            "--duration",
            "6",
            "--rtf",
            "1",
            "--quiet",
            "--set",
            "electric_drive.max_power_kw=150",
        )
        assert rc == 0, err
        out, perr = probe.communicate(timeout=120)
    finally:
        procs.close()
    res = json.loads(out.strip().splitlines()[-1])
    keys = {n for n in res["names"] if n.startswith("electric_drive.")}
    assert keys == {
        f"electric_drive.{k}"
        for k in (
            "peak_torque_nm",
            "max_power_kw",
            "max_speed_rpm",
            "speed_droop_rpm",
            "torque_time_constant_s",
            "rotor_inertia_kgm2",
            "efficiency_map_file",
        )
    }, res["names"]
    # the plug-in's physics and the scenario are both read once at start: both are declared
    # read-only (`ros2 param set` is refused rather than reporting a change that never happens)
    assert res["values"][0] == 150.0 and res["read_only"] == [True, True]
