"""bench/suite_timeline.py, the suite's per-test timeline: a pytest session of three tests whose
costs are known by construction (one sleeps 0.3 s, one burns 0.3 s of its own CPU, one runs a
child process that burns 0.3 s) is recorded through the plugin on two xdist workers and without
xdist, and each row and the report's totals are checked against those costs."""

import json
import os
import subprocess
import sys

import pytest
from conftest import ROOT

sys.path.insert(0, os.path.join(ROOT, "bench"))
import suite_timeline  # noqa: E402

BURN_S = 0.3
TESTS = f"""
import subprocess, sys, time

BURN = "import time\\nt = time.process_time()\\nwhile time.process_time() - t < {BURN_S}: pass"


def test_sleeps():
    time.sleep({BURN_S})


def test_burns():
    exec(BURN)


def test_child_burns():
    subprocess.run([sys.executable, "-c", BURN], check=True)
"""


def _record(tmp_path, *args):
    (tmp_path / "test_costs.py").write_text(TESTS)
    timeline = tmp_path / "timeline.jsonl"
    env = dict(os.environ, PYTHONPATH=os.path.join(ROOT, "bench"), **{suite_timeline.ENV: str(timeline)})
    env.pop("PYTEST_ADDOPTS", None)
    # as for a plain pytest that a test on a worker starts: the worker's name is in the
    # environment, and the rows must not take it
    env["PYTEST_XDIST_WORKER"] = "gw9"
    cmd = [sys.executable, "-m", "pytest", "-q", "-p", "suite_timeline", "-p", "no:cacheprovider", *args, "."]
    p = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stdout + p.stderr
    return timeline


def _by_name(rows):
    return {r["id"].split("::")[-1]: r for r in rows}


@pytest.mark.parametrize("workers", [["-n", "2"], []], ids=["xdist", "plain"])
def test_each_test_is_one_row_with_its_wall_and_cpu(tmp_path, workers):
    timeline = _record(tmp_path, *workers)
    with open(timeline) as fh:
        raw = [json.loads(line) for line in fh]
    assert len(raw) == 3  # the xdist controller writes none of its own
    assert {r["w"] for r in raw} <= ({"gw0", "gw1"} if workers else {"-"})
    rows = _by_name(suite_timeline.read(str(timeline)))
    assert set(rows) == {"test_sleeps", "test_burns", "test_child_burns"}
    for r in rows.values():
        assert r["t1"] >= r["t0"]
    sleeps, burns, child = rows["test_sleeps"], rows["test_burns"], rows["test_child_burns"]
    assert sleeps["t1"] - sleeps["t0"] >= BURN_S and sleeps["self"] + sleeps["kids"] < BURN_S / 2
    assert burns["self"] >= 0.95 * BURN_S and burns["kids"] < 0.05
    assert child["kids"] >= 0.95 * BURN_S  # a reaped child's CPU counts in the test that ran it


def test_the_report_adds_the_rows_up(tmp_path):
    rows = [
        {"w": "gw0", "id": "test/a.py::x", "t0": 100.0, "t1": 110.0, "self": 4.0, "kids": 2.0},
        {"w": "gw0", "id": "test/a.py::y", "t0": 110.0, "t1": 112.0, "self": 1.0, "kids": 0.0},
        {"w": "gw1", "id": "test/b.py::z", "t0": 101.0, "t1": 105.0, "self": 0.5, "kids": 5.5},
        {"w": "-", "id": "test/b.py::z", "t0": 101.0, "t1": 105.0, "self": 0.0, "kids": 0.0},
    ]
    path = tmp_path / "t.jsonl"
    path.write_text("".join(json.dumps(r) + "\n" for r in rows))
    kept = suite_timeline.read(str(path))
    assert len(kept) == 3  # a controller's row beside the workers' is left out
    s = suite_timeline.summary(kept, ros_files={"test/b.py"})
    # by hand: CPU 6 + 1 + 6 = 13 s over 100..112 s
    assert s["cpu_s"] == pytest.approx(13.0) and s["span_s"] == pytest.approx(12.0)
    assert s["cores"] == pytest.approx(13.0 / 12.0)
    assert s["workers"]["gw0"] == {"tests": 2, "end_s": 12.0, "cpu_s": 7.0, "ros_wall_s": 0.0}
    assert s["workers"]["gw1"] == {"tests": 1, "end_s": 5.0, "cpu_s": 6.0, "ros_wall_s": 4.0}
    text = suite_timeline.report(kept, top=5, root=str(tmp_path))
    assert text.splitlines()[0] == "3 tests: 13 s of CPU over a span of 12 s = 1.08 cores busy"
    # the waits: x 10 - 6 = 4 s first, then y 1 s
    waits = text.split("tests by wall minus CPU")[1].splitlines()[1:]
    assert waits[0].split()[:3] == ["4.0", "10.0", "6.0"] and waits[0].endswith("test/a.py::x")


def test_a_missing_or_empty_recording_is_one_line_and_exit_2(tmp_path, capsys):
    assert suite_timeline.main([str(tmp_path / "none.jsonl")]) == 2
    (tmp_path / "empty.jsonl").write_text("")
    assert suite_timeline.main([str(tmp_path / "empty.jsonl")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and err[1].endswith("empty.jsonl: no test recorded")
