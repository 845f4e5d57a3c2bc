"""Recording runs with the recorder node: complete bags (one message per topic and tick), the
same results from the bag alone as from the live run, and a readable bag however the run ends
(normal end, SIGINT, a participant killed). Existing bag paths are never overwritten."""

import json
import os
import re
import signal
import time
from pathlib import Path

import pytest

pytestmark = pytest.mark.ros

from test_ros_lockstep import PY, SCENARIO, _wait_for_run, procs  # noqa: E402,F401  (procs: the shared fixture)

from tractor_sim_ros.wire.bag import META_PARAMETER_FILE, META_RUN, META_SCENARIO_FILE, TYPESTORE  # noqa: E402

STATE_TOPICS = [f"/tractor/{s}/state" for s in ("engine", "tcu", "cvt", "body", "tyre_soil", "load")]
#: the simulated seconds of the complete-bag runs
DURATION_S = 5.0
RESULT_KEYS = (
    "fuel_l_per_h",
    "driveline_efficiency",
    "distance_m",
    "slip_front_mean",
    "slip_rear_mean",
    "duration_s",
    "wall_s",
    "real_time_factor",
)


def _read_all(path):
    """Open the bag with rosbags and decode every message; returns {topic: count}."""
    from rosbags.rosbag2 import Reader

    counts = {}
    with Reader(Path(path)) as reader:
        for conn, _t, data in reader.messages():
            TYPESTORE.deserialize_cdr(data, conn.msgtype)
            counts[conn.topic] = counts.get(conn.topic, 0) + 1
    return counts


@pytest.mark.parametrize(
    "mode, storage", [("separate", "mcap"), ("composed-own-process", "mcap"), ("composed", "sqlite3")]
)
def test_recorded_bag_is_complete_and_reports_the_live_numbers(procs, tmp_path, mode, storage):
    """The default layout records in the conductor; a recorder of its own (--recorder-process)
    subscribes to every topic over DDS, whatever the nodes' layout (composed here: the cheaper one)."""
    bag = tmp_path / "run"
    extra = {"composed": ["--composed"], "composed-own-process": ["--composed", "--recorder-process"]}.get(mode, [])
    # DURATION_S of simulated time: one message per topic and tick, and the report's numbers equal
    # to the live run's, hold for any number of ticks; five simulated seconds still span five of
    # the recorder's chunk flushes (one per simulated second, docs/how-to/ros.md "Bags"), so the
    # bag is written during the run, not only when it closes (20 s until 2026-12-24: ~2 s more
    # of wall per case for the same assertions)
    rc, _out, err = procs.launch(
        "--duration",
        f"{DURATION_S:g}",
        "--quiet",
        "--json",
        str(tmp_path / "live.json"),
        "--bag",
        str(bag),
        "--bag-storage",
        storage,
        *extra,
    )
    assert rc == 0, err
    live = json.loads((tmp_path / "live.json").read_text())
    # the layout asked for: one process composed, a recorder of its own beside it (two), or every
    # node in its own (the conductor, six components); a hosted recorder has no process of its own
    processes = {"separate": 7, "composed-own-process": 2, "composed": 1}[mode]
    assert live["processes"] == processes, live["cpu_s_per_process"]
    assert ("recorder" in live["cpu_s_per_process"]) == (mode == "composed-own-process"), live["cpu_s_per_process"]
    counts = _read_all(bag)
    ticks = round(DURATION_S / 0.01)  # 10 ms ticks (config/scenarios/plough_1d.yaml step_s)
    assert ticks == 500
    assert counts["/clock"] == ticks  # t_0 .. t_499 published by the conductor
    for topic in STATE_TOPICS:
        assert counts[topic] == ticks + 1, topic  # the t0 outputs and one state per tick
    from tractor_sim_ros.cli import main

    assert main(["report", str(bag), "--json", str(tmp_path / "rep.json")]) == 0
    rep = json.loads((tmp_path / "rep.json").read_text())
    for key in RESULT_KEYS:
        assert rep[key] == pytest.approx(live[key], rel=1e-9), key
    meta = __import__("tractor_sim_ros.wire.bag", fromlist=["bag_custom_data"]).bag_custom_data(str(bag))
    assert "variants:" in meta[META_SCENARIO_FILE] and "engine:" in meta[META_PARAMETER_FILE]
    assert json.loads(meta[META_RUN])["version"]


def test_existing_bag_path_is_refused(procs, tmp_path):
    bag = tmp_path / "exists"
    bag.mkdir()
    rc, _out, err = procs.launch("--duration", "1", "--bag", str(bag))
    assert rc == 2 and "exists already" in err
    assert list(bag.iterdir()) == []


def _interrupted_run(procs, tmp_path, action):
    bag = tmp_path / "cut"
    p = procs.start(
        [
            PY,
            "-m",
            "tractor_sim_ros.cli",
            "launch",
            SCENARIO,
            "--duration",
            "60",
            "--rtf",
            "4",
            "--timeout",
            "2",
            "--bag",
            str(bag),
        ]
    )
    pids, line = _wait_for_run(p)
    procs.node_pids += pids
    data = bag / "cut.mcap"
    # until the run is well under way (start-up takes a while): the recorder closes a chunk every
    # simulated second (~36 kB of this run, test_bag_recovery), so 100 kB on disk is over 2.5 s
    # recorded, twice what the tests ask of the bag (over 100 ticks, a report of over 1 s). 300 kB
    # until 2026-12-24: ~5.5 s more of simulated time for the same asserts (1.4 s of wall at --rtf
    # 4; 2-4 s on a loaded machine, where the run fell behind its pace to ~1.5 x real time)
    deadline = time.monotonic() + 40.0
    while time.monotonic() < deadline and (not data.exists() or data.stat().st_size < 100_000):
        time.sleep(0.05)
    assert data.exists() and data.stat().st_size >= 100_000, "the recording did not start"
    action(p, line)
    _out, err = p.communicate(timeout=40)
    return p.returncode, err, bag


def test_bag_readable_after_sigint(procs, tmp_path):
    rc, err, bag = _interrupted_run(procs, tmp_path, lambda p, _line: p.send_signal(signal.SIGINT))
    assert rc == 130, err
    counts = _read_all(bag)
    assert counts["/clock"] > 100
    assert all(counts[t] >= counts["/clock"] for t in STATE_TOPICS)
    from tractor_sim_ros.cli import main  # the report works on what was recorded, and says so

    assert main(["report", str(bag), "--json", str(tmp_path / "rep.json")]) == 0
    rep = json.loads((tmp_path / "rep.json").read_text())
    assert rep["complete"] is False and 1.0 < rep["duration_s"] < 60.0


def test_bag_readable_after_a_participant_failure(procs, tmp_path):
    def kill_cvt(_p, line):
        os.kill(int(re.search(r"cvt pid (\d+)", line).group(1)), signal.SIGKILL)

    rc, err, bag = _interrupted_run(procs, tmp_path, kill_cvt)
    assert rc == 1, err
    assert "cvt" in err
    counts = _read_all(bag)
    assert counts["/clock"] > 100
    assert counts.get("/tractor/lockstep/status", 0) >= 1  # the error that ended the run is in the bag
