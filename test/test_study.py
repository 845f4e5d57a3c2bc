"""``tractor-sim sweep``: the full product, one row per run, equal rows on every executor.

* local worker processes (``--jobs 2``) give the rows of the sequential run, bit for bit;
* a Dask cluster (scheduler and two workers as separate processes, on 127.0.0.1) gives the same
  rows too (only the run's own wall time differs, and is left out of the comparison);
* ``--launch`` (each run through the ROS nodes, in its own domain) gives the in-process rows;
* a failed run keeps its row with the reason, the exit code is 1, the others are complete;
* a bad key or value is refused before any run starts (exit 2, nothing written);
* the shipped ballast study runs and draws its plots from the runs' bags.
"""

import json
import os

import pytest
from conftest import CONFIG, SCENARIOS

from tractor_sim_ros.cli import main

PLOUGH_1D = os.path.join(SCENARIOS, "plough_1d.yaml")
VARY = ["--vary", "vehicle.front_ballast_kg=1064,2000", "--vary", "cycle.target_ground_speed_kmh=6,8"]


def _rows(path):
    with open(path) as fh:
        return [{k: v for k, v in r.items() if k != "wall_s"} for r in json.load(fh)]


@pytest.fixture(scope="module")
def sequential(tmp_path_factory):
    out = tmp_path_factory.mktemp("seq") / "rows.json"
    assert main(["sweep", PLOUGH_1D, *VARY, "--duration", "10", "--jobs", "1", "--json", str(out), "--quiet"]) == 0
    return _rows(out)


def test_the_full_product_in_order(sequential):
    assert [(r["vehicle.front_ballast_kg"], r["cycle.target_ground_speed_kmh"]) for r in sequential] == [
        (1064, 6),
        (1064, 8),
        (2000, 6),
        (2000, 8),
    ]
    assert all(r["status"] == "ok" for r in sequential)
    for r in sequential:
        for key in (
            "fuel_l_per_h",
            "driveline_efficiency",
            "distance_m",
            "slip_front_mean",
            "slip_rear_max",
            "fz_front_mean_n",
        ):
            assert isinstance(r[key], float), key
    # physics, not just bookkeeping: more front ballast loads the front axle, a faster target goes further
    assert sequential[2]["fz_front_mean_n"] > sequential[0]["fz_front_mean_n"]
    assert sequential[1]["distance_m"] > sequential[0]["distance_m"]


def test_worker_processes_give_the_same_rows(sequential, tmp_path):
    out = tmp_path / "rows.json"
    assert main(["sweep", PLOUGH_1D, *VARY, "--duration", "10", "--jobs", "2", "--json", str(out), "--quiet"]) == 0
    assert _rows(out) == sequential


#: dask's idle timers in the cluster's processes (dask's configuration by environment variable,
#: read when a process starts): the event loop's health check every 1 s (dask: 20 ms), the
#: workers' statistical profiler off (dask: a sample every 10 ms), the system monitor every 5 s
#: (dask: 500 ms). The cluster lives from the first test that asks for it to the last
#: (conftest.DaskCluster); idle, the scheduler and its two workers (7 processes with
#: the nannies) took 7.6 s of CPU in 40 s with dask's defaults (19 % of a core), 1.6 s with these.
#: Nothing the tests compare depends on them (they watch, they do not schedule).
QUIET_DASK = {
    "DASK_DISTRIBUTED__ADMIN__TICK__INTERVAL": "1s",
    "DASK_DISTRIBUTED__WORKER__PROFILE__ENABLED": "False",
    "DASK_DISTRIBUTED__ADMIN__SYSTEM_MONITOR__INTERVAL": "5s",
}


@pytest.fixture
def dask_cluster(request, monkeypatch):
    """The address of the session's Dask scheduler and its two workers, separate processes on
    127.0.0.1 (conftest.DaskCluster: one cluster for every test that asks for it, started with
    this process's environment, :data:`QUIET_DASK` in it)."""
    for key, value in QUIET_DASK.items():
        monkeypatch.setenv(key, value)
    return request.getfixturevalue("dask_scheduler").address()


def test_a_dask_cluster_gives_the_same_rows(sequential, dask_cluster, tmp_path):
    out = tmp_path / "rows.json"
    assert (
        main(
            [
                "sweep",
                PLOUGH_1D,
                *VARY,
                "--duration",
                "10",
                "--executor",
                "dask",
                "--scheduler",
                dask_cluster,
                "--json",
                str(out),
                "--quiet",
            ]
        )
        == 0
    )
    assert _rows(out) == sequential


@pytest.mark.ros
def test_launched_runs_give_the_in_process_rows(sequential, tmp_path):
    out = tmp_path / "rows.json"
    assert (
        main(
            [
                "sweep",
                PLOUGH_1D,
                "--vary",
                "vehicle.front_ballast_kg=1064,2000",
                "--set",
                "cycle.target_ground_speed_kmh=6",
                "--duration",
                "10",
                "--launch",
                "--jobs",
                "2",
                "--json",
                str(out),
                "--quiet",
            ]
        )
        == 0
    )
    rows = _rows(out)
    expect = [r for r in sequential if r["cycle.target_ground_speed_kmh"] == 6]
    assert len(rows) == len(expect) == 2
    for got, want in zip(rows, expect):
        assert got == {k: v for k, v in want.items() if k != "cycle.target_ground_speed_kmh"}


def test_a_failed_run_keeps_its_row_and_the_others_finish(tmp_path, capsys):
    out, csv = tmp_path / "rows.json", tmp_path / "rows.csv"
    rc = main(
        [
            "sweep",
            PLOUGH_1D,
            "--vary",
            "cycle.peak_pull_kn=85,250",
            "--duration",
            "80",
            "--jobs",
            "2",
            "--json",
            str(out),
            "--csv",
            str(csv),
            "--quiet",
        ]
    )
    assert rc == 1
    rows = json.loads(out.read_text())
    assert rows[0]["status"] == "ok" and rows[0]["distance_m"] > 100.0
    assert rows[1]["status"] == "failed" and "dragged backwards" in rows[1]["reason"]
    assert "\n" not in rows[1]["reason"]
    assert "1 of 2 runs failed" in capsys.readouterr().err
    assert csv.read_text().splitlines()[0].startswith("cycle.peak_pull_kn,fuel_l_per_h")


@pytest.mark.parametrize(
    "vary, message",
    [
        ("vehicle.front_ballst_kg=1064,2000", "vehicle.front_ballst_kg: no such parameter key"),
        ("vehicle.front_ballast_kg=1064,-5", "value -5 out of range"),
        ("vehicle.front_ballast_kg", "expected KEY=V1,V2"),
    ],
)
def test_bad_keys_and_values_are_refused_before_any_run(vary, message, tmp_path, capsys):
    out = tmp_path / "rows.json"
    assert (
        main(
            [
                "sweep",
                PLOUGH_1D,
                "--vary",
                vary,
                "--duration",
                "5",
                "--json",
                str(out),
                "--bags",
                str(tmp_path / "bags"),
            ]
        )
        == 2
    )
    assert message in capsys.readouterr().err
    assert not out.exists() and not (tmp_path / "bags").exists()


def test_the_ballast_study_file_runs_with_plots(tmp_path):
    out, plots, bags = tmp_path / "rows.json", tmp_path / "plots", tmp_path / "bags"
    assert (
        main(
            [
                "sweep",
                "--study",
                os.path.join(CONFIG, "studies", "ballast.yaml"),
                "--duration",
                "4",
                "--json",
                str(out),
                "--plots",
                str(plots),
                "--bags",
                str(bags),
                "--quiet",
            ]
        )
        == 0
    )
    rows = json.loads(out.read_text())
    assert [r["vehicle.front_ballast_kg"] for r in rows] == [1064, 1500, 2000]
    assert rows[0]["fz_front_mean_n"] < rows[1]["fz_front_mean_n"] < rows[2]["fz_front_mean_n"]
    assert rows[0]["axle_height_front_mean_m"] > rows[2]["axle_height_front_mean_m"]
    for name in ("slip_per_setting", "axles", "axle_heights", "wheel_loads", "cabin"):
        assert (plots / f"{name}.png").stat().st_size > 10_000, name
    assert sorted(os.listdir(bags)) == ["run000", "run001", "run002"]


def test_sweep_prints_its_table_and_progress(capsys):
    """Without --quiet: a progress line per run on stderr and the Markdown table on stdout, one
    row per combination with the varied value first and the status last."""
    from tractor_sim_ros.cli import main as cli_main

    rc = cli_main(
        [
            "sweep",
            os.path.join(SCENARIOS, "plough_1d.yaml"),
            "--vary",
            "vehicle.front_ballast_kg=1064,2000",
            "--duration",
            "3",
            "--jobs",
            "1",
        ]
    )
    out, err = capsys.readouterr()
    assert rc == 0
    lines = [ln for ln in out.splitlines() if ln.startswith("|")]
    assert lines[0].startswith("| vehicle.front_ballast_kg | average fuel consumption [L/h] |")
    assert lines[0].endswith("| status |") and set(lines[1]) <= set("|-")
    assert [ln.split("|")[1].strip() for ln in lines[2:]] == ["1064", "2000"]
    assert all(ln.rstrip(" |").endswith("ok") for ln in lines[2:])
    assert "sweep: 2 runs of plough_1d.yaml" in err and "2/2" in err
