"""The fault campaign (issue 33, item 6; not a test): N seeded runs of a short lockstep, each with
ONE fault injected, each checked to end as documented.

    python bench/fault_campaign.py [--n 100] [--seed 1] [--domain-id 80] [--json out/faults.json]
                                   [--kinds sigkill,sigstop,...] [--keep DIR]

Every run is ``tractor-sim launch`` of ``config/scenarios/plough_1d.yaml`` (the 1-D plough, a few
simulated seconds) with ``--bag --json --timeseries``. Run i injects the fault kind
``kinds[i % len(kinds)]`` (every kind equally often) and draws the rest from
``random.Random(f"{seed}:{i}")``: the victim node, the tick k (t = k H), the delay, the disk size,
the bad value, the layout (separate processes or ``--composed`` where the fault needs no process
of its own). The faults and how each is made:

* ``sigkill`` / ``sigstop`` — SIGKILL or SIGSTOP of one node's process (the conductor or a
  participant), at a random wall time after the launcher reports the first tick; the run is
  paced (``--rtf 1``), so the tick hit is random; ``--timeout 3``.
* ``delay`` — the TCU's reply to tick k held back 0.5-2.5 s of wall time (below ``--timeout``
  5 s): ``bench/fault_plugins.py:SleepyTcu`` (the built-in TCU's numbers otherwise).
* ``drop`` — one state message of a participant at tick k never sent, as if DDS lost it: the
  participant's test hook ``TRACTOR_SIM_DROP_STATE=NODE:K`` (``nodes/participant.py``).
* ``nan`` — the TCU's speed request NaN from tick k on (``fault_plugins:NanTcu``).
* ``missing_output`` — the TCU's step at tick k leaves out ``pump_setting``
  (``fault_plugins:OmittingTcu``).
* ``bad_parameter`` — a ``--set`` at start: out of range, breaking a relation, or a key no
  component reads.
* ``disk_full`` — the bag directory on a tmpfs of 36-120 kB (the bag of this run is about
  160 kB): an unprivileged user and mount namespace (``unshare -rm``, no root needed where the
  kernel allows user namespaces) mounts it, the run inside it, the bag copied out when the
  command has returned. Only the bag is on the small disk; the JSON and CSV are not.

What "as documented" means, per kind (``docs/how-to/errors.md``, ``docs/how-to/ros.md``,
``docs/explanation/lockstep.md``, ``doc/controllers.md``; written out in :func:`expectations`):
the named error, the exit code, a readable bag (read with ``wire/bag.read_series``) whose ticks
run from t = 0 without a gap up to the last completed tick, the JSON and CSV kept, and no process
of the run alive once the command has returned (every process of a run carries a marker in its
environment: ``/proc/*/environ`` is searched for it). A run that survives its fault (delay,
drop) must give the in-process run's time series to the last bit.

Prints a table fault x outcome and writes every run's record (the checks that failed, with what
was seen) as JSON. Every process it starts has ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import random
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
from dataclasses import asdict, dataclass, field

import numpy as np
import yaml

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
HERE = os.path.dirname(os.path.abspath(__file__))
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

SCENARIO = os.path.join(ROOT, "config", "scenarios", "plough_1d.yaml")
PARAMETERS = os.path.join(ROOT, "config", "tractor_t7.yaml")
STEP_S = 0.01  # plough_1d's macro step H [s]
KINDS = ("sigkill", "sigstop", "delay", "drop", "nan", "missing_output", "bad_parameter", "disk_full")
PARTICIPANTS = ("engine", "tcu", "cvt", "body", "tyre_soil", "load")
NODES = ("conductor", *PARTICIPANTS)
#: simulated seconds: the paced runs of the process faults, the others
DURATION_PACED_S, DURATION_S = 4.0, 3.0
TIMEOUT_PACED_S = 3.0  # --timeout of the process faults [s]
TIMEOUT_S = 5.0  # --timeout of the others (the default): the delay stays below it
#: how long a run may take before it is called hung [s wall]: start-up under load is up to ~20 s
HANG_S = 150.0
MARKER = "TRACTOR_SIM_FAULT_RUN"
#: the bad values at start: (--set argument, the line errors.md documents for it)
BAD_PARAMETERS = (
    ("engine.inertia_kgm2={v}", "tractor-sim: error: --set engine.inertia_kgm2={v}: value {v} out of range (0, inf]"),
    (
        "engine.min_speed_rpm={v}",
        "tractor-sim: error: --set engine.min_speed_rpm={v}: min_speed_rpm must be below max_speed_rpm",
    ),
    (
        "trailer.mass_kg={v}",
        "tractor-sim: error: --set trailer.mass_kg={v}: no component of the scenario plough_1d reads "
        "trailer.mass_kg, so it would change nothing; it is read by load.duty_cycle: set variants.load: "
        "load.duty_cycle (now load.drawbar_cycle)",
    ),
)


@dataclass
class Plan:
    """One run of the campaign: its fault and the values drawn for it."""

    index: int
    kind: str
    victim: str = ""  # the node (sigkill, sigstop, drop)
    tick: int = 0  # the fault's tick k (nan, missing_output, drop, delay): t = k H
    wait_s: float = 0.0  # sigkill/sigstop: wall time after the first tick [s]
    delay_s: float = 0.0  # delay: how long the reply is held back [s]
    disk_kb: int = 0  # disk_full: the tmpfs size [kB]
    bad: str = ""  # bad_parameter: the --set argument
    bad_line: str = ""  # and the line expected for it
    composed: bool = False

    @property
    def duration_s(self) -> float:
        return DURATION_PACED_S if self.kind in ("sigkill", "sigstop") else DURATION_S


def plan_runs(n: int, seed: int, kinds: tuple[str, ...] = KINDS) -> list[Plan]:
    """The campaign's runs: run i has the kind ``kinds[i % len(kinds)]``, everything else drawn
    from ``random.Random(f"{seed}:{i}")`` (so a run is reproduced by its seed and index alone)."""
    plans = []
    for i in range(n):
        rng = random.Random(f"{seed}:{i}")
        kind = kinds[i % len(kinds)]
        p = Plan(i, kind)
        ticks = round(p.duration_s / STEP_S)
        if kind in ("sigkill", "sigstop"):
            p.victim = rng.choice(NODES)
            p.wait_s = round(rng.uniform(0.2, 0.8 * DURATION_PACED_S), 3)
        elif kind == "drop":
            p.victim = rng.choice(PARTICIPANTS)
            p.tick = rng.randint(1, ticks)  # the state stamped t_k, k >= 1 (t0's is the bus)
        elif kind in ("nan", "missing_output", "delay"):
            p.tick = rng.randint(1, ticks - 1)
            if kind == "delay":
                p.delay_s = round(rng.uniform(0.5, 0.5 * TIMEOUT_S), 3)
        elif kind == "bad_parameter":
            arg, line = rng.choice(BAD_PARAMETERS)
            value = {
                "engine.inertia_kgm2": -rng.randint(1, 1000),
                "engine.min_speed_rpm": rng.randint(2200, 5000),
                "trailer.mass_kg": rng.randint(1, 20000),
            }[arg.split("=")[0]]
            p.bad, p.bad_line = arg.format(v=value), line.format(v=value)
        elif kind == "disk_full":
            p.disk_kb = 4 * rng.randint(9, 30)  # 36..120 kB, tmpfs pages of 4 kB
        if kind not in ("sigkill", "sigstop"):
            p.composed = rng.random() < 0.5
        plans.append(p)
    return plans


@dataclass
class Record:
    """What one run did and which documented outcomes it missed (``failures`` empty: as documented)."""

    plan: dict
    rc: int | None = None
    wall_s: float = 0.0
    fault_t_s: float | None = None  # the simulated time the fault hit (as the run names it), if known
    bag_end_s: float | None = None
    csv_end_s: float | None = None
    json_status: str | None = None
    last_line: str = ""
    stderr_tail: list[str] = field(default_factory=list)  # the command's last stderr lines (evidence)
    failures: list[str] = field(default_factory=list)

    @property
    def as_documented(self) -> bool:
        return not self.failures


# ----------------------------------------------------------------------------- running
def _env(marker: str, extra: dict | None = None) -> dict:
    env = dict(os.environ)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"  # DDS stays on this machine
    env["PYTHONPATH"] = os.pathsep.join([ROOT, HERE, env.get("PYTHONPATH", "")])
    env[MARKER] = marker
    env.update(extra or {})
    return env


def survivors(marker: str) -> list[int]:
    """The living (not zombie) processes whose environment carries ``MARKER=marker``."""
    needle = f"{MARKER}={marker}".encode() + b"\0"
    found = []
    for entry in os.listdir("/proc"):
        if not entry.isdigit() or int(entry) == os.getpid():
            continue
        try:
            with open(f"/proc/{entry}/environ", "rb") as fh:
                if needle not in fh.read():
                    continue
            with open(f"/proc/{entry}/stat") as fh:
                if fh.read().rsplit(") ", 1)[1][0] in "ZX":
                    continue
        except OSError:
            continue
        found.append(int(entry))
    return found


class Launch:
    """One ``tractor-sim launch`` in a session of its own: its stderr lines as they come (the
    node pids, the first tick), and the whole process group killed if it hangs."""

    def __init__(self, cmd: list[str], env: dict):
        self.t_start = time.monotonic()
        self.proc = subprocess.Popen(
            cmd, cwd=ROOT, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, start_new_session=True
        )
        self.lines: list[str] = []
        self.pids: dict[str, int] = {}
        self.first_tick = threading.Event()
        self._reader = threading.Thread(target=self._read, daemon=True)
        self._reader.start()

    def _read(self) -> None:
        assert self.proc.stderr is not None
        for line in self.proc.stderr:
            self.lines.append(line.rstrip("\n"))
            if " pid " in line and "tractor-sim launch:" in line and not self.pids:
                self.pids = {n: int(p) for n, p in re.findall(r"(\w+) pid (\d+)", line)}
            if "first tick after" in line:
                self.first_tick.set()
        self.first_tick.set()  # the stream ended: nothing more to wait for

    def wait(self, timeout: float) -> tuple[int | None, bool]:
        """(exit code, hung): a run still going after ``timeout`` s is killed, group and nodes."""
        try:
            rc = self.proc.wait(timeout=max(1.0, timeout - (time.monotonic() - self.t_start)))
            hung = False
        except subprocess.TimeoutExpired:
            hung = True
            for pid in [self.proc.pid, *self.pids.values()]:
                with contextlib.suppress(ProcessLookupError, PermissionError):
                    os.killpg(pid, signal.SIGCONT)
                    os.killpg(pid, signal.SIGKILL)
            rc = self.proc.wait(timeout=30)
        self._reader.join(timeout=10)
        return rc, hung


def reference_series(tmp: str, duration_s: float) -> dict[str, np.ndarray]:
    """The in-process run's time series (``tractor-sim run``) the surviving runs must equal."""
    from tractor_sim_ros.cli import main as tractor_sim
    from tractor_sim_ros.cosim.io import read_timeseries_csv

    path = os.path.join(tmp, f"reference_{duration_s:g}.csv")
    if not os.path.exists(path):
        # `tractor-sim run` called in this process (the command's own code, as test_ros_runs_apart
        # does): a few hundredths of a second of simulation, where a process of its own spent
        # about 2 s of a loaded machine starting Python and importing the package
        cmd = ["run", SCENARIO, "--duration", f"{duration_s:g}", "--quiet", "--timeseries", path]
        if tractor_sim(cmd) != 0:
            raise RuntimeError(f"the reference run failed: tractor-sim {' '.join(cmd)}")
    return read_timeseries_csv(path)


def _scenario(tmp: str, tcu: str) -> str:
    """plough_1d with the TCU of ``fault_plugins`` (absolute parameter path: it lives in ``tmp``)."""
    with open(SCENARIO, encoding="utf-8") as fh:
        raw = yaml.safe_load(fh)
    raw.update(parameters=PARAMETERS)
    raw["variants"]["tcu"] = f"fault_plugins:{tcu}"
    path = os.path.join(tmp, f"plough_1d_{tcu}.yaml")
    with open(path, "w", encoding="utf-8") as fh:
        yaml.safe_dump(raw, fh)
    return path


def run_one(plan: Plan, work: str, domain_id: int, reference: dict[str, np.ndarray]) -> Record:
    """Run ``plan`` in the directory ``work`` (made here), inject its fault, check the outcome."""
    os.makedirs(work, exist_ok=True)
    marker = f"{os.getpid()}-{plan.index}-{time.time_ns()}"
    bag, js, csv = (os.path.join(work, n) for n in ("bag", "r.json", "r.csv"))
    scenario, extra_env, args = SCENARIO, {}, []
    if plan.kind in ("sigkill", "sigstop"):
        args += ["--rtf", "1", "--timeout", f"{TIMEOUT_PACED_S:g}"]
    if plan.kind == "delay":
        scenario = _scenario(work, "SleepyTcu")
        args += ["--set", f"fault.time_s={plan.tick * STEP_S:.2f}", "--set", f"fault.delay_s={plan.delay_s}"]
    elif plan.kind in ("nan", "missing_output"):
        scenario = _scenario(work, "NanTcu" if plan.kind == "nan" else "OmittingTcu")
        args += ["--set", f"fault.time_s={plan.tick * STEP_S:.2f}"]
    elif plan.kind == "drop":
        extra_env["TRACTOR_SIM_DROP_STATE"] = f"{plan.victim}:{plan.tick}"
    elif plan.kind == "bad_parameter":
        args += ["--set", plan.bad]
    if plan.composed:
        args.append("--composed")
    launch = [sys.executable, "-m", "tractor_sim_ros.cli", "launch", scenario, "--duration", f"{plan.duration_s:g}"]
    launch += ["--domain-id", str(domain_id), "--json", js, "--timeseries", csv, *args]
    mnt = os.path.join(work, "disk")
    if plan.kind == "disk_full":
        os.makedirs(mnt)
        inner_bag = os.path.join(mnt, "bag")
        # the run in a mount namespace of its own with the small disk; the bag copied out after it
        script = (
            f'mount -t tmpfs -o size={plan.disk_kb}k none "$0" || exit 97; "$@"; rc=$?; '
            f'cp -a "$0/bag" "{bag}" 2>/dev/null; exit $rc'
        )
        cmd = ["unshare", "-rm", "sh", "-c", script, mnt, *launch, "--bag", inner_bag]
    else:
        inner_bag = bag
        cmd = [*launch, "--bag", bag]
    record = Record(plan=asdict(plan))
    t0 = time.monotonic()
    run = Launch(cmd, _env(marker, extra_env))
    if plan.kind in ("sigkill", "sigstop"):
        run.first_tick.wait(HANG_S)
        time.sleep(plan.wait_s)
        pid = run.pids.get(plan.victim)
        if pid is not None and run.proc.poll() is None:
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL if plan.kind == "sigkill" else signal.SIGSTOP)
        else:
            record.failures.append(f"the fault was not injected: the run ended first (pids {run.pids})")
    rc, hung = run.wait(HANG_S)
    record.wall_s = round(time.monotonic() - t0, 2)
    record.rc = rc
    left = survivors(marker)
    if left:  # a process mid-exit gets 1 s; one still there then is an orphan
        time.sleep(1.0)
        left = survivors(marker)
    if left:
        record.failures.append(f"orphan processes after the command returned: {left}")
        for pid in left:
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.kill(pid, signal.SIGCONT)
                os.kill(pid, signal.SIGKILL)
    if hung:
        record.failures.append(f"hung: still running after {HANG_S:g} s, killed")
    stderr = "\n".join(run.lines)
    record.last_line = run.lines[-1] if run.lines else ""
    record.stderr_tail = run.lines[-8:]
    check(plan, record, stderr, bag, js, csv, reference, inner_bag)
    return record


# ----------------------------------------------------------------------------- the checks
def expectations(plan: Plan) -> str:
    """What the documentation says the run ends with (one line, for the table)."""
    v = plan.victim
    if plan.kind in ("sigkill", "sigstop") and v != "conductor":
        return (
            f"exit 1; 'no acknowledgement of t = ... within 3 s from: {v}'"
            + (f", 'node {v} (pid ...) killed by SIGKILL during the run'" if plan.kind == "sigkill" else "")
            + "; JSON failed, CSV and bag to the last tick"
        )
    if plan.kind == "sigkill":
        return "exit 1; 'conductor (pid ...) killed by SIGKILL during the run'; the bag read as far as it got"
    if plan.kind == "sigstop":
        return "exit 1; the silent conductor named; JSON failed, CSV and bag to the last tick"
    if plan.kind in ("delay", "drop"):
        return "exit 0; the in-process run's numbers to the bit; the bag complete"
    if plan.kind in ("nan", "missing_output"):
        return "exit 1; 'tcu (fault_plugins:...) failed at t = k H: ...'; JSON, CSV and bag to t_k"
    if plan.kind == "bad_parameter":
        return "exit 2; the one line of errors.md; nothing written"
    return "exit 1; one line naming the bag and the disk error; JSON, CSV kept; the bag read as far as it got"


def _bag_end(bag: str, record: Record, complete: bool | None) -> float | None:
    """The bag's last complete tick [s] after checking that its ticks run from 0 without a gap;
    ``complete``: the bag must (True) or may not (False) have been closed (metadata.yaml)."""
    from tractor_sim_ros.wire.bag import read_series

    if not os.path.isdir(bag):
        record.failures.append("no bag directory")
        return None
    closed = os.path.isfile(os.path.join(bag, "metadata.yaml"))
    if complete is True and not closed:
        record.failures.append("the bag was not closed (no metadata.yaml)")
    try:
        series, _ = read_series(bag)
    except Exception as exc:  # the bag reader's ConfigError names what is wrong
        record.failures.append(f"the bag is not readable: {exc}")
        return None
    t = series["t_s"]
    k = np.rint(t / STEP_S)
    if t[0] != 0.0 or not np.array_equal(k, np.arange(len(t))):
        record.failures.append(f"the bag's ticks have a gap or do not start at 0 ({len(t)} ticks to {t[-1]:g} s)")
    record.bag_end_s = float(t[-1])
    return float(t[-1])


def _csv(csv: str, record: Record) -> dict[str, np.ndarray] | None:
    from tractor_sim_ros.cosim.io import read_timeseries_csv

    if not os.path.isfile(csv):
        record.failures.append("no --timeseries CSV written")
        return None
    s = read_timeseries_csv(csv)
    t = s["t_s"]
    if not np.array_equal(np.rint(t / STEP_S), np.arange(len(t))):
        record.failures.append("the CSV's ticks have a gap")
    record.csv_end_s = float(t[-1])
    return s


def _json(js: str, record: Record) -> dict | None:
    if not os.path.isfile(js):
        record.failures.append("no --json written")
        return None
    with open(js, encoding="utf-8") as fh:
        r = json.load(fh)
    record.json_status = r.get("status")
    return r


def _same_as_reference(series: dict | None, reference: dict, record: Record) -> None:
    if series is None:
        return
    diff = [c for c in reference if c not in series or not np.array_equal(series[c], reference[c], equal_nan=True)]
    if diff:
        record.failures.append(f"the time series differs from the in-process run in {len(diff)} columns ({diff[0]})")


def _close(a: float | None, b: float | None) -> bool:
    return a is not None and b is not None and abs(a - b) < 0.5 * STEP_S


def check(plan: Plan, r: Record, stderr: str, bag: str, js: str, csv: str, reference: dict, inner_bag: str) -> None:
    """Append to ``r.failures`` every documented outcome this run missed."""
    f = r.failures
    v = plan.victim
    if plan.kind == "bad_parameter":
        if r.rc != 2:
            f.append(f"exit {r.rc}, not 2")
        if stderr.strip() != plan.bad_line:
            f.append(f"stderr is not the one documented line: {stderr.strip()[-300:]!r}")
        for path, what in ((bag, "a bag"), (js, "a JSON"), (csv, "a CSV")):
            if os.path.exists(path):
                f.append(f"{what} was written although nothing ran")
        return
    if plan.kind in ("delay", "drop"):
        if r.rc != 0:
            f.append(f"exit {r.rc}, not 0: {r.last_line[-300:]}")
        res = _json(js, r)
        if res is not None and res.get("status") != "ok":
            f.append(f"status {res.get('status')}: {res.get('reason')}")
        if plan.kind == "drop" and res is not None and not res.get("reannounced_ticks", 0) >= 1:
            f.append("no tick re-announced: the drop was not recovered by the re-announce")
        _same_as_reference(_csv(csv, r), reference, r)
        end = _bag_end(bag, r, complete=True)
        if end is not None and not _close(end, plan.duration_s):
            f.append(f"the bag ends at {end:g} s, not {plan.duration_s:g} s")
        return
    # the failing runs: exit 1
    if r.rc != 1:
        f.append(f"exit {r.rc}, not 1")
    if not r.last_line.startswith("tractor-sim: error: "):
        f.append(f"the last line is not the error: {r.last_line[-300:]!r}")
    if plan.kind in ("nan", "missing_output"):
        t = plan.tick * STEP_S
        cls = "NanTcu" if plan.kind == "nan" else "OmittingTcu"
        what = (
            "its step returned engine_speed_request_rad_s = nan [rad/s] (not a finite number)"
            if plan.kind == "nan"
            else "its step left out the declared output pump_setting"
        )
        line = f"tcu (fault_plugins:{cls}) failed at t = {t:.2f} s: {what}"
        r.fault_t_s = t
        if r.last_line != f"tractor-sim: error: the run failed: {line}":
            f.append(f"the last line is not {line!r}: {r.last_line[-300:]!r}")
        expect_end: float | None = t
    elif plan.kind in ("sigkill", "sigstop") and v != "conductor":
        # (the nodes waiting for the victim's state are silent too: the line names them all)
        m = re.search(r"no acknowledgement of t = ([\d.]+) s within [\d.]+ s from: ([\w, ]+)", stderr)
        if m is None or v not in m.group(2).replace(",", " ").split():
            f.append(f"the conductor did not name {v} as silent: {r.last_line[-300:]!r}")
        else:
            r.fault_t_s = float(m.group(1))
        if plan.kind == "sigkill" and not re.search(rf"node {v} \(pid \d+\) killed by SIGKILL during the run", stderr):
            f.append(f"the launcher did not say how {v} died")
        if v not in r.last_line:
            f.append(f"the last line does not name {v}: {r.last_line[-300:]!r}")
        expect_end = None  # the run's last completed tick: the JSON's duration
    elif plan.kind == "sigkill":  # the conductor (and its recorder) killed
        if not re.search(r"conductor \(pid \d+\) killed by SIGKILL during the run", stderr):
            f.append("the launcher did not say the conductor was killed")
        expect_end = None
    elif plan.kind == "sigstop":  # the conductor stopped: a silent node, to be named
        # named as what it is: silent (stopped), not dead
        if "conductor" not in r.last_line or "died" in r.last_line:
            f.append(f"the last line does not name the silent conductor: {r.last_line[-300:]!r}")
        expect_end = None
    else:  # disk_full
        if inner_bag not in r.last_line or "No space left on device" not in r.last_line:
            f.append(f"the last line does not name the bag and the disk error: {r.last_line[-300:]!r}")
        expect_end = None
    res = _json(js, r)
    if res is not None:
        if res.get("status") != "failed":
            f.append(f"JSON status {res.get('status')!r}, not 'failed'")
        if expect_end is None and res.get("duration_s") is not None:
            expect_end = float(res["duration_s"])
        elif expect_end is not None and not _close(res.get("duration_s"), expect_end):
            f.append(f"JSON duration {res.get('duration_s')} s, not {expect_end:g} s")
    series = _csv(csv, r)
    if series is not None and expect_end is not None and not _close(r.csv_end_s, expect_end):
        f.append(f"the CSV ends at {r.csv_end_s:g} s, not {expect_end:g} s")
    if series is not None:  # what it holds is the in-process run's, up to its end
        n = len(series["t_s"])
        cut = {c: a[:n] for c, a in reference.items() if len(a) >= n}
        if plan.kind in ("nan", "missing_output"):
            cut = {c: a for c, a in cut.items() if not c.startswith(("engine_speed_request", "pump_setting"))}
        _same_as_reference({c: series[c] for c in series}, cut, r)
    end = _bag_end(bag, r, complete=None)
    # the conductor hosts the recorder: killed or stopped (then killed), its bag holds what it
    # flushed (a chunk every simulated second, ros.md "Bags"); a full disk holds what fitted
    as_far_as_it_got = v == "conductor" or plan.kind == "disk_full"
    if end is not None and expect_end is not None and not as_far_as_it_got and not _close(end, expect_end):
        f.append(f"the bag ends at {end:g} s, not at the last completed tick {expect_end:g} s")


# ----------------------------------------------------------------------------- the table
def table(records: list[Record]) -> str:
    """Markdown table: fault kind x outcome (runs, as documented, the reasons of the others)."""
    rows = ["| fault | runs | as documented | not as documented: why (runs) |", "|---|---|---|---|"]
    kinds = [k for k in KINDS if any(r.plan["kind"] == k for r in records)]
    for kind in kinds:
        rs = [r for r in records if r.plan["kind"] == kind]
        for sub in sorted({_variant(r) for r in rs}):
            group = [r for r in rs if _variant(r) == sub]
            ok = sum(r.as_documented for r in group)
            reasons: dict[str, int] = {}
            for r in group:
                for why in r.failures:
                    key = re.sub(r"\d+(\.\d+)?", "N", why)[:160]
                    reasons[key] = reasons.get(key, 0) + 1
            why = "; ".join(f"{k} ({n})" for k, n in sorted(reasons.items(), key=lambda x: -x[1])) or "-"
            rows.append(f"| {sub} | {len(group)} | {ok} ({100.0 * ok / len(group):.0f} %) | {why} |")
    total = sum(r.as_documented for r in records)
    rows.append(f"| all | {len(records)} | {total} ({100.0 * total / max(1, len(records)):.0f} %) | |")
    return "\n".join(rows)


def _variant(r: Record) -> str:
    kind = r.plan["kind"]
    if kind in ("sigkill", "sigstop"):
        return f"{kind} {'conductor' if r.plan['victim'] == 'conductor' else 'participant'}"
    return kind


def campaign(
    n: int, seed: int, domain_id: int, kinds: tuple[str, ...], keep: str | None, progress=print, only=None
) -> list[Record]:
    """Run the campaign's ``n`` runs one after another (``only``: those indices); returns their records."""
    root = keep or tempfile.mkdtemp(prefix="tractor-faults-")
    os.makedirs(root, exist_ok=True)
    refs = {d: reference_series(root, d) for d in (DURATION_S, DURATION_PACED_S)}
    records = []
    try:
        for plan in plan_runs(n, seed, kinds):
            if only is not None and plan.index not in only:
                continue
            rec = run_one(plan, os.path.join(root, f"run{plan.index:03d}"), domain_id, refs[plan.duration_s])
            records.append(rec)
            what = "as documented" if rec.as_documented else "NOT: " + "; ".join(rec.failures)[:300]
            progress(f"run {plan.index:3d} {_variant(rec):22s} rc={rec.rc} {rec.wall_s:5.1f} s  {what}")
    finally:
        if keep is None:
            shutil.rmtree(root, ignore_errors=True)
    return records


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=len(KINDS), help="number of runs (default: one per kind)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--domain-id", type=int, default=80, help="ROS_DOMAIN_ID of every run (default 80)")
    ap.add_argument("--kinds", default=",".join(KINDS), help=f"comma-separated subset of {','.join(KINDS)}")
    ap.add_argument("--runs", help="only these run indices (comma-separated): a run repeated by its seed and index")
    ap.add_argument("--json", help="write every run's record here")
    ap.add_argument("--keep", help="keep every run's files (bag, JSON, CSV) under this directory")
    args = ap.parse_args(argv)
    kinds = tuple(k for k in args.kinds.split(",") if k)
    bad = [k for k in kinds if k not in KINDS]
    if bad:
        print(f"fault_campaign: error: --kinds: unknown {', '.join(bad)}; valid: {', '.join(KINDS)}", file=sys.stderr)
        return 2
    t0 = time.monotonic()
    only = {int(i) for i in args.runs.split(",")} if args.runs else None
    records = campaign(args.n, args.seed, args.domain_id, kinds, args.keep, only=only)
    print(table(records))
    print(f"{len(records)} runs in {time.monotonic() - t0:.0f} s (seed {args.seed})")
    if args.json:
        os.makedirs(os.path.dirname(os.path.abspath(args.json)), exist_ok=True)
        with open(args.json, "w", encoding="utf-8") as fh:
            out = {
                "seed": args.seed,
                "n": len(records),
                "kinds": list(kinds),
                "expected": {k: expectations(Plan(0, k, victim="engine")) for k in kinds},
                "runs": [dict(asdict(r), as_documented=r.as_documented) for r in records],
            }
            json.dump(out, fh, indent=1)
    return 0 if all(r.as_documented for r in records) else 1


if __name__ == "__main__":
    sys.exit(main())
