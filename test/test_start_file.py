"""The t0 bus the launcher solves for the conductor (nodes.start_file): taken only when it is the
bus the conductor would have solved from its own parameters, bit for bit; a missing, late,
failed, unreadable or mismatched file falls back to solving.

Expected values come from outside the code under test: the bus the conductor would solve is
``cosim.start.start`` of the same scenario; "bit for bit" is each double's exact hex digits
(``float.hex``) and each value's type (the range index stays an int, as the conductor's own
start gives it).
"""

import json
import math
import os
import threading
import time

import pytest
from conftest import SCENARIOS

from tractor_sim_ros.cosim.start import start
from tractor_sim_ros.nodes import start_file
from tractor_sim_ros.nodes.start_file import conductor_bus, read_start_file, start_key, write_start_file
from tractor_sim_ros.plants import load_scenario

pytestmark = pytest.mark.check

SCENARIO = os.path.join(SCENARIOS, "plough_1d.yaml")


def _scenario(overrides=None, path=SCENARIO):
    return load_scenario(path, overrides or {}, 0.1)


def _bits(bus: dict) -> list:
    """(name, type, exact bits) of every value, in order: NaN as the word nan."""
    return [
        (k, type(v).__name__, ("nan" if math.isnan(v) else v.hex()) if isinstance(v, float) else v)
        for k, v in bus.items()
    ]


@pytest.fixture(scope="module")
def solved():
    """The scenario and the bus its conductor solves itself."""
    sc = _scenario()
    return sc, start(sc)[1]


def _outputs(sc):
    return [n for e in sc.entries for n in e.outputs]


def test_the_launcher_s_file_gives_the_conductor_the_bus_it_would_solve_bit_for_bit(tmp_path, solved):
    sc, own = solved
    path = str(tmp_path / start_file.START_FILE)
    launcher_scenario = _scenario()  # loaded by the launcher, not the conductor's object
    write_start_file(path, lambda: launcher_scenario)
    bus, how = conductor_bus(_scenario(), path, wait_s=1.0)
    assert how["from"] == "file"
    assert _bits(bus) == _bits(own)
    assert isinstance(bus["range_index"], int)  # as the conductor's own start gives it


def test_a_file_solved_from_other_parameters_is_not_taken(tmp_path, solved):
    sc, own = solved
    path = str(tmp_path / start_file.START_FILE)
    other = _scenario({"vehicle.front_ballast_kg": 1500.0})
    assert start_key(other) != start_key(sc)
    write_start_file(path, lambda: other)
    bus, how = conductor_bus(_scenario(), path, wait_s=1.0)
    assert how["from"] == "solved" and "other parameters" in how["why"]
    assert _bits(bus) == _bits(own)


def test_the_key_covers_the_components_not_only_the_parameter_values(solved):
    sc, _ = solved
    brixius = _scenario(path=os.path.join(SCENARIOS, "plough_1d_brixius.yaml"))  # another tyre law
    assert [e.spec for e in brixius.entries] != [e.spec for e in sc.entries]
    assert start_key(brixius) != start_key(sc)
    assert start_key(_scenario()) == start_key(sc)  # a second load of the same run: the same key


def test_a_missing_file_is_waited_for_then_solved(tmp_path, solved):
    _, own = solved
    t = time.monotonic()
    bus, how = conductor_bus(_scenario(), str(tmp_path / "never.json"), wait_s=0.2)
    assert how["from"] == "solved" and "not written within 0.2 s" in how["why"]
    assert time.monotonic() - t >= 0.2 and how["waited_s"] >= 0.2
    assert _bits(bus) == _bits(own)


def test_no_start_file_solves_at_once(solved):
    _, own = solved
    bus, how = conductor_bus(_scenario(), "", wait_s=5.0)
    assert how == {"from": "solved", "why": "no start_file", "waited_s": how["waited_s"]}
    assert how["waited_s"] < 0.1
    assert _bits(bus) == _bits(own)


def test_a_file_written_while_the_conductor_waits_is_taken(tmp_path, solved):
    sc, own = solved
    path = str(tmp_path / start_file.START_FILE)
    conductor_scenario = _scenario()
    late = threading.Timer(0.15, write_start_file, (path, lambda: sc))
    late.start()
    try:
        bus, how = conductor_bus(conductor_scenario, path, wait_s=5.0)
    finally:
        late.join()
    assert not late.is_alive() and how["from"] == "file"
    assert 0.1 < how["waited_s"] < 5.0  # it waited for the file (~0.15 s), not for the limit
    assert _bits(bus) == _bits(own)


def test_a_failed_launcher_start_is_not_waited_for(tmp_path, solved):
    sc, own = solved
    path = str(tmp_path / start_file.START_FILE)

    def broken():  # the launcher's start raised: it says so in the file
        raise RuntimeError("no steady start")

    sc_key = start_key(sc)
    with open(path, "w", encoding="utf-8") as fh:
        json.dump({"key": sc_key, "failed": "ConfigError: no steady start"}, fh)
    t = time.monotonic()
    bus, how = conductor_bus(_scenario(), path, wait_s=5.0)
    assert how["from"] == "solved" and "start failed" in how["why"] and time.monotonic() - t < 5.0
    assert _bits(bus) == _bits(own)
    # a scenario that does not load in the launcher writes nothing (the conductor says why itself)
    write_start_file(str(tmp_path / "none.json"), broken)
    assert not os.path.exists(tmp_path / "none.json")


@pytest.mark.parametrize(
    "text",
    [
        '{"key": "',  # cut short
        "[1, 2]",  # not a mapping
        None,  # the right key, the bus without the run's outputs
        "nonnumber",  # the right key, a value that is no number
    ],
)
def test_an_unreadable_or_incomplete_file_is_not_taken(tmp_path, solved, text):
    sc, own = solved
    path = str(tmp_path / start_file.START_FILE)
    if text is None:
        text = json.dumps({"key": start_key(sc), "bus": {"engine_speed_rad_s": 200.0}})
    elif text == "nonnumber":
        text = json.dumps({"key": start_key(sc), "bus": {**own, "engine_speed_rad_s": "fast"}})
    with open(path, "w", encoding="utf-8") as fh:
        fh.write(text)
    bus, why = read_start_file(path, start_key(sc), _outputs(sc), wait_s=0.0)
    assert bus is None and why
    bus, how = conductor_bus(_scenario(), path, wait_s=0.0)
    assert how["from"] == "solved" and _bits(bus) == _bits(own)


def test_only_the_separate_layout_s_plan_names_a_start_file(tmp_path):
    from tractor_sim_ros.nodes.launch_plan import RunRequest

    separate = RunRequest(SCENARIO, duration_s=0.1).plan(str(tmp_path)).node("conductor").parameters
    composed = RunRequest(SCENARIO, duration_s=0.1, composed=True).plan(str(tmp_path)).node("conductor").parameters
    assert separate["start_file"] == str(tmp_path / start_file.START_FILE)
    assert "start_file" not in composed
