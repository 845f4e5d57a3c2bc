"""The plant-agnostic scenario entry (tractor_sim_ros.plants) and the launcher's run request
(nodes.launch_plan.RunRequest): what the ROS host loads, without importing a plant itself."""

import os

import pytest

from tractor_sim_ros.cosim.errors import ConfigError

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
SCENARIO = os.path.join(ROOT, "config", "scenarios", "plough_1d.yaml")


def _scenario_file(tmp_path, extra: str) -> str:
    """plough_1d.yaml with ``extra`` lines, next to a copy, its parameter file named absolutely."""
    with open(SCENARIO, encoding="utf-8") as fh:
        text = fh.read().replace("../tractor_t7.yaml", os.path.join(ROOT, "config", "tractor_t7.yaml"))
    path = tmp_path / "s.yaml"
    path.write_text(text + extra, encoding="utf-8")
    return str(path)


def test_a_plant_by_name_or_by_module_attribute_is_the_tractor():
    from tractor_sim_ros.plants import plant_named
    from tractor_sim_ros.tractor.plant import TRACTOR

    assert plant_named("tractor") is TRACTOR
    assert plant_named("tractor_sim_ros.tractor.plant:TRACTOR") is TRACTOR


@pytest.mark.parametrize(
    "spec, words",
    [
        ("harvester", "unknown plant 'harvester'; valid: tractor or module:ATTRIBUTE"),
        ("no_such_module_xyz:PLANT", "cannot load plant 'no_such_module_xyz:PLANT'"),
        ("tractor_sim_ros.tractor.plant:FAMILIES", "is not a cosim.registry.Plant (a tuple)"),
    ],
)
def test_a_plant_that_is_not_one_is_named_in_one_line(spec, words):
    from tractor_sim_ros.plants import plant_named

    with pytest.raises(ConfigError) as err:
        plant_named(spec, "s.yaml")
    assert words in str(err.value) and err.value.key == "plant" and "\n" not in str(err.value)


def test_a_scenario_without_a_plant_key_is_the_tractors_and_loads_as_tractor_load_scenario_does(tmp_path):
    from tractor_sim_ros import plants, tractor
    from tractor_sim_ros.nodes.config import params_digest

    named = _scenario_file(tmp_path, "plant: tractor\n")
    a = plants.load_scenario(SCENARIO, {"vehicle.front_ballast_kg": 1500.0}, 0.2)
    b = tractor.load_scenario(SCENARIO, {"vehicle.front_ballast_kg": 1500.0}, 0.2)
    c = plants.load_scenario(named, {"vehicle.front_ballast_kg": 1500.0}, 0.2)
    assert a.plant is b.plant is c.plant is tractor.TRACTOR
    assert a.subsystems == b.subsystems == c.subsystems
    assert params_digest(a) == params_digest(b) == params_digest(c)  # every resolved parameter value


def test_a_scenario_of_another_plant_is_refused_by_the_tractors_loader(tmp_path):
    from tractor_sim_ros import tractor

    path = _scenario_file(tmp_path, "plant: harvester\n")
    with pytest.raises(ConfigError) as err:
        tractor.load_scenario(path)
    assert "a scenario of plant 'harvester', loaded as one of 'tractor'" in str(err.value)
    assert err.value.key == "plant"


def test_the_run_request_plans_what_plan_gives_and_reuses_its_loaded_scenario(tmp_path, monkeypatch):
    """RunRequest.plan is launch_plan.plan with the launcher's run parameters; a scenario the
    request carries is not loaded again."""
    from tractor_sim_ros import plants
    from tractor_sim_ros.nodes.launch_plan import RunRequest, plan

    scenario = plants.load_scenario(SCENARIO, {}, 0.2)
    request = RunRequest(
        os.path.relpath(SCENARIO), duration_s=0.2, rtf=1.5, timeout_s=4.0, run_id="rabc", scenario=scenario
    )
    assert os.path.isabs(request.scenario_path) and request.mode == "ros-processes"
    loads = []
    real = plants.load_scenario
    monkeypatch.setattr(plants, "load_scenario", lambda *a, **k: loads.append(a) or real(*a, **k))
    got = request.plan(str(tmp_path))
    assert loads == []  # the request's scenario
    expected = plan(
        SCENARIO,
        duration_s=0.2,
        run={
            "timeout_s": 4.0,
            "startup_timeout_s": 60.0,
            "stats_dir": str(tmp_path / "stats"),
            "deadline_policy": "strict",
        },
        conductor={
            "rtf": 1.5,
            "results_json": str(tmp_path / "results.json"),
            "timeseries_csv": "",
            "mode": "ros-processes",
            "bag_storage": "mcap",
            "views_rate_hz": 30.0,  # the default rate; no views_every_ticks (deprecated, not given)
        },
        run_id="rabc",
    )
    assert len(loads) == 1  # plan without a scenario loads it
    assert got.common == expected.common and got.nodes == expected.nodes and got.run_id == "rabc"
