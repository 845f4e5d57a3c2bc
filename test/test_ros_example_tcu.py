"""The stand-alone example TCU (examples/fuel_optimal_tcu.py: plain rclpy, standard messages, no
import of tractor_sim_ros): configured like the built-in strategy it gives the built-in's time
histories exactly; its fuel-optimal strategy runs the cycle and uses less fuel."""

import json
import os

import numpy as np
import pytest
from conftest import CONFIG, ROOT, SCENARIOS

from tractor_sim_ros.cli import main
from tractor_sim_ros.cosim.io import read_timeseries_csv

pytestmark = pytest.mark.ros
from test_ros_lockstep import PY, procs  # noqa: E402,F401  (procs: the shared fixture)

EXAMPLE = os.path.join(ROOT, "examples", "fuel_optimal_tcu.py")
SCENARIO = os.path.join(SCENARIOS, "plough_external_tcu.yaml")
PARAMS = os.path.join(CONFIG, "tractor_t7.yaml")


def test_the_example_imports_nothing_of_the_package():
    text = open(EXAMPLE).read()
    assert "tractor_sim_ros" not in text.split('"""', 2)[2]  # the code, past the docstring


def test_the_best_speed_is_the_first_least_fuel_of_the_41_speeds():
    """FuelMap.best_speed (every speed at once) against its definition, one FuelMap.at per speed in
    turn, written out here: the same speed, to the bit, over the cycle's powers and past the map's
    top torque (no speed within: the highest)."""
    import importlib.util
    import math

    import yaml

    spec = importlib.util.spec_from_file_location("fuel_optimal_tcu", EXAMPLE)
    example = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(example)
    with open(PARAMS) as fh:
        fuel_map = example.FuelMap(os.path.join(CONFIG, yaml.safe_load(fh)["engine"]["fuel_map_file"]))
    rpm = example.RPM
    for lo, hi in ((1210.0 * rpm, 1800.0 * rpm), (900.0 * rpm, 2200.0 * rpm)):
        for power_w in np.linspace(1e3, 400e3, 400):
            best, best_fuel = hi, math.inf
            for w in np.linspace(lo, hi, 41):
                torque = power_w / w
                if torque > 0.95 * float(np.interp(w, fuel_map.speeds, fuel_map.top)):
                    continue
                fuel = fuel_map.at(w, torque)
                if fuel < best_fuel:
                    best, best_fuel = float(w), fuel
            assert fuel_map.best_speed(power_w, lo, hi) == best, (power_w, lo, hi)
    assert fuel_map.best_speed(1e7, 1210.0 * rpm, 1800.0 * rpm) == 1800.0 * rpm  # beyond the top torque


def _launch(procs, tmp_path, strategy, duration):
    procs.start([PY, EXAMPLE, "--params", PARAMS, "--strategy", strategy])
    rc, _out, err = procs.launch_scenario(
        SCENARIO,
        "--duration",
        duration,
        "--quiet",
        "--composed",
        "--timeseries",
        str(tmp_path / f"{strategy}.csv"),
        "--json",
        str(tmp_path / f"{strategy}.json"),
        timeout=300,
    )
    assert rc == 0, err
    return read_timeseries_csv(str(tmp_path / f"{strategy}.csv")), json.loads(
        (tmp_path / f"{strategy}.json").read_text()
    )


def test_configured_as_the_built_in_it_gives_the_built_in_histories_exactly(procs, tmp_path):
    assert (
        main(
            [
                "run",
                os.path.join(SCENARIOS, "plough_1d.yaml"),
                "--duration",
                "15",
                "--quiet",
                "--timeseries",
                str(tmp_path / "builtin.csv"),
            ]
        )
        == 0
    )
    ref = read_timeseries_csv(str(tmp_path / "builtin.csv"))
    got, _ = _launch(procs, tmp_path, "constant", "15")
    common = [c for c in ref if c in got]
    assert len(common) > 40
    differ = [c for c in common if not np.array_equal(ref[c], got[c], equal_nan=True)]
    assert not differ, differ


def test_the_fuel_optimal_strategy_saves_fuel(procs, tmp_path):
    """Against the built-in TCU's run (which the "constant" strategy equals to the last bit, the
    test above), in process."""
    assert (
        main(
            [
                "run",
                os.path.join(SCENARIOS, "plough_1d.yaml"),
                "--duration",
                "15",
                "--quiet",
                "--timeseries",
                str(tmp_path / "builtin.csv"),
                "--json",
                str(tmp_path / "builtin.json"),
            ]
        )
        == 0
    )
    const = read_timeseries_csv(str(tmp_path / "builtin.csv"))
    rc = json.loads((tmp_path / "builtin.json").read_text())
    fuel, rf = _launch(procs, tmp_path, "fuel", "15")
    assert rf["fuel_l_per_h"] < rc["fuel_l_per_h"]
    assert np.min(fuel["engine_speed_request_rad_s"]) < np.min(const["engine_speed_request_rad_s"])
    assert rf["distance_m"] == pytest.approx(rc["distance_m"], rel=0.05)  # the same work done
