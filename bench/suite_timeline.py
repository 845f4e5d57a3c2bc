"""Where the test suite's wall goes (not a test): a pytest plugin that records every test's wall
time and CPU time on each xdist worker, and a report of the recording.

    TRACTOR_SIM_SUITE_TIMELINE=/tmp/tl.jsonl PYTHONPATH=bench PYTEST_ADDOPTS="-p suite_timeline" make test
    python bench/suite_timeline.py /tmp/tl.jsonl [--top 25]

Each test gives one JSON line: its worker (``-`` without xdist), id, start and end [s, Unix time],
``self`` (the worker's own CPU over the test: user + system, ``RUSAGE_SELF``) and ``kids`` (the
CPU of the child processes the worker reaped during it, ``RUSAGE_CHILDREN``: a launch and every
node it waited for; a child reaped later counts in the test that reaped it). The xdist controller
writes nothing (it only relays its workers' reports).

The report gives the tests' CPU over the span of the run (the cores they kept busy: 2.0 on two
cores means no idle core), each worker's tests, end and CPU, the ROS chains' wall (the workers
that ran ``mark.ros`` tests: test/conftest.py ROS_CHAINS), and the test files by CPU and the tests
by wall minus CPU (real-time waits, or waiting for a core). On a machine whose cores the tests
keep busy, only less CPU shortens the suite; while the chains end it, only shorter chains do
(docs/explanation/testing.md).
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import resource
import sys
import time

ENV = "TRACTOR_SIM_SUITE_TIMELINE"

_started: dict[str, tuple[float, float, float]] = {}
_writes = False  # whether this process writes rows (set at pytest_configure)
_worker = "-"  # its xdist worker's name


def _cpu() -> tuple[float, float]:
    """(this process's CPU, its reaped children's CPU) [s], user + system."""
    me, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime, kids.ru_utime + kids.ru_stime


def pytest_configure(config) -> None:
    # the xdist controller gets its workers' logstart/logfinish too: only a test's own process
    # writes (a worker has ``workerinput``; the controller has workers to start and none)
    # (the worker's name from its own config, not the environment: a plain pytest started by a
    # test on a worker inherits PYTEST_XDIST_WORKER)
    global _writes, _worker
    worker = getattr(config, "workerinput", {}).get("workerid")
    controller = bool(getattr(config.option, "numprocesses", None)) and worker is None
    _writes, _worker = bool(os.environ.get(ENV)) and not controller, worker or "-"


def pytest_runtest_logstart(nodeid, location) -> None:
    if _writes:
        _started[nodeid] = (time.time(), *_cpu())


def pytest_runtest_logfinish(nodeid, location) -> None:
    if not _writes or nodeid not in _started:
        return
    t0, self0, kids0 = _started.pop(nodeid)
    self1, kids1 = _cpu()
    row = {
        "w": _worker,
        "id": nodeid,
        "t0": t0,
        "t1": time.time(),
        "self": self1 - self0,
        "kids": kids1 - kids0,
    }
    with open(os.environ[ENV], "a", encoding="utf-8") as fh:  # one line, appended: workers share the file
        fh.write(json.dumps(row) + "\n")


# ----------------------------------------------------------------------------- the report
def read(path: str) -> list[dict]:
    """The recorded rows (a row of the controller's, from an older recording, left out)."""
    with open(path, encoding="utf-8") as fh:
        rows = [json.loads(line) for line in fh if line.strip()]
    workers = {r["w"] for r in rows}
    return [r for r in rows if r["w"] != "-" or workers == {"-"}]


def summary(rows: list[dict], ros_files: set[str] | None = None) -> dict:
    """The figures of a recording: ``cpu_s`` (every test's self + kids), ``span_s`` (first start
    to last end), ``cores`` (cpu_s / span_s), per worker its ``tests``, ``end_s`` (from the first
    start) and ``cpu_s``, and per worker that ran a test of ``ros_files`` (test files) the wall
    of those tests, ``ros_wall_s``."""
    t0 = min(r["t0"] for r in rows)
    span = max(r["t1"] for r in rows) - t0
    cpu = sum(r["self"] + r["kids"] for r in rows)
    workers: dict[str, dict] = {}
    for r in rows:
        w = workers.setdefault(r["w"], {"tests": 0, "end_s": 0.0, "cpu_s": 0.0, "ros_wall_s": 0.0})
        w["tests"] += 1
        w["end_s"] = max(w["end_s"], r["t1"] - t0)
        w["cpu_s"] += r["self"] + r["kids"]
        if ros_files is not None and r["id"].split("::")[0] in ros_files:
            w["ros_wall_s"] += r["t1"] - r["t0"]
    return {"cpu_s": cpu, "span_s": span, "cores": cpu / span if span > 0 else 0.0, "workers": workers}


def _ros_files(rows: list[dict], root: str) -> set[str]:
    """The test files of the rows that mark tests ``ros`` (read from the files under ``root``)."""
    out = set()
    for name in {r["id"].split("::")[0] for r in rows}:
        try:
            with open(os.path.join(root, name), encoding="utf-8") as fh:
                if "mark.ros" in fh.read():
                    out.add(name)
        except OSError:
            pass
    return out


def report(rows: list[dict], top: int = 25, root: str = ".") -> str:
    """The report (module doc) as text."""
    s = summary(rows, _ros_files(rows, root))
    out = [
        f"{len(rows)} tests: {s['cpu_s']:.0f} s of CPU over a span of {s['span_s']:.0f} s = "
        f"{s['cores']:.2f} cores busy",
        "worker  tests   end [s]   CPU [s]   wall of ROS tests [s]",
    ]
    for name, w in sorted(s["workers"].items()):
        out.append(f"{name:>6} {w['tests']:6d} {w['end_s']:9.0f} {w['cpu_s']:9.0f} {w['ros_wall_s']:12.0f}")
    files: dict[str, list[float]] = collections.defaultdict(lambda: [0.0, 0.0, 0])
    for r in rows:
        f = files[r["id"].split("::")[0]]
        f[0] += r["self"] + r["kids"]
        f[1] += r["t1"] - r["t0"]
        f[2] += 1
    out.append(f"\ntest files by CPU (top {top}): CPU [s], wall [s], tests")
    for name, (c, w, n) in sorted(files.items(), key=lambda kv: -kv[1][0])[:top]:
        out.append(f"{c:7.1f} {w:7.1f} {n:4d}  {name}")
    out.append(f"\ntests by wall minus CPU (top {top}): the waits [s], wall [s], CPU [s]")
    waits = sorted(rows, key=lambda r: -((r["t1"] - r["t0"]) - (r["self"] + r["kids"])))
    for r in waits[:top]:
        wall, c = r["t1"] - r["t0"], r["self"] + r["kids"]
        out.append(f"{wall - c:7.1f} {wall:7.1f} {c:7.1f}  {r['w']}  {r['id'][:110]}")
    return "\n".join(out)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("timeline", help=f"the JSON lines the plugin wrote (${ENV})")
    parser.add_argument("--top", type=int, default=25, help="rows of each list (default 25)")
    parser.add_argument("--root", default=os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
    args = parser.parse_args(argv)
    try:
        rows = read(args.timeline)
    except (OSError, ValueError) as exc:
        print(f"suite_timeline: {args.timeline}: {exc}", file=sys.stderr)
        return 2
    if not rows:
        print(f"suite_timeline: {args.timeline}: no test recorded", file=sys.stderr)
        return 2
    print(report(rows, args.top, args.root))
    return 0


if __name__ == "__main__":
    sys.exit(main())
