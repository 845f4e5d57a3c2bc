"""ROS 2 lockstep: the distributed tractor equals the embedded one, and every fault ends cleanly.

Every rclpy process here inherits ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and this test
process's ROS_DOMAIN_ID (conftest); the launcher sets them for its children as well.
"""

import glob
import json
import os
import re
import signal
import subprocess
import sys
import threading
import time

import pytest
import yaml
from conftest import CONFIG, PRIVATE_DOMAIN_CLAIM, ROOT, SCENARIOS

pytestmark = pytest.mark.ros

SCENARIO = os.path.join(SCENARIOS, "plough_1d.yaml")
SHORT = "20"  # s of the cycle for the equality tests (>= 20 s)
PY = sys.executable
EXTERNAL = os.path.join(os.path.dirname(__file__), "ros_external_tcu.py")


def _env(**extra):
    env = dict(os.environ)
    env["PYTHONPATH"] = ROOT + os.pathsep + env.get("PYTHONPATH", "")
    env.update(extra)
    return env


class ShmWatch:
    """The Fast DDS shared-memory files of this run's processes: every process a test starts and
    its descendants (the launcher's nodes), polled every 0.2 s while they live with the
    launcher's own attribution (``launcher.shm_files_of``: the files a process maps or holds
    open), and the port files of this test session's private ROS domain that appeared meanwhile
    (a node killed between two polls). Other users' and other runs' files are not this run's."""

    #: a poll reads the maps of every process of the run (~10 ms of CPU for a separate-nodes run);
    #: a node lives for seconds at least, and one killed between polls leaves port files of the
    #: domain, which are counted as this run's too
    PERIOD_S = 0.2

    def __init__(self):
        self.pids: set[int] = set()  # the living processes of the run
        self.files: set[str] = set()
        self.before = _shm()
        self.until: set[str] | None = None  # the files at stop(), once stopped
        self._stop = threading.Event()
        self._lock = threading.Lock()
        self._thread = threading.Thread(target=self._run, name="shm-watch", daemon=True)
        self._thread.start()

    def add(self, pid: int) -> None:
        with self._lock:
            self.pids.add(pid)
        self.poll()

    def poll(self) -> None:
        from tractor_sim_ros.launcher import shm_files_of

        with self._lock:
            watched = set(self.pids)
        # descendants by their parent pid (the launcher's nodes run in sessions of their own)
        for stat in glob.glob("/proc/[0-9]*/stat"):
            try:
                with open(stat) as fh:
                    ppid = int(fh.read().rsplit(") ", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            if ppid in watched:
                watched.add(int(stat.split("/")[2]))
        found = set()
        for pid in watched:
            found |= shm_files_of(pid)
        gone = {pid for pid in watched if not os.path.exists(f"/proc/{pid}")}  # its number may be reused
        with self._lock:
            self.pids = (self.pids | watched) - gone
            self.files |= found

    def _run(self) -> None:
        while not self._stop.wait(self.PERIOD_S):
            self.poll()

    def stop(self) -> None:
        """No more polls; the domain's port files that appear after this are not this run's (a
        module's shared launch is checked by tests that run after others launched)."""
        if self.until is None:
            self.until = _shm()
        self._stop.set()
        self._thread.join(timeout=5)

    def own_files(self) -> set[str]:
        """This run's files seen so far, with their lock files (``_el``, ``_sl``), and the new
        port files of this session's domain (ports 7400 + 250 d ... + 249, the RTPS port mapping)."""
        domain = int(os.environ["ROS_DOMAIN_ID"])
        ports = range(7400 + 250 * domain, 7400 + 250 * (domain + 1))
        with self._lock:  # a mapping of a removed file reads "<path> (deleted)" in /proc/<pid>/maps
            own = {f.removesuffix(" (deleted)") for f in self.files}
        for path in (_shm() if self.until is None else self.until) - self.before:
            m = re.match(r"^(?:sem\.)?fastrtps_port(\d+)", os.path.basename(path))
            if m and int(m.group(1)) in ports:
                own.add(path)
        segments = {f for f in own if not f.endswith(("_el", "_sl")) and "/sem." not in f}
        return own | {f + suffix for f in segments for suffix in ("_el", "_sl")}


class Procs:
    """Processes a test starts; teardown kills whatever is left (whole process groups). Their
    shared-memory files are watched (``ShmWatch``) from the first start on."""

    def __init__(self):
        self.procs: list[subprocess.Popen] = []
        self.node_pids: list[int] = []
        self.shm: ShmWatch | None = None

    def start(self, cmd, **kw):
        p = subprocess.Popen(
            cmd,
            cwd=ROOT,
            env=kw.pop("env", _env()),
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            start_new_session=True,
            **kw,
        )
        if self.shm is None:
            self.shm = ShmWatch()
        self.shm.add(p.pid)
        self.procs.append(p)
        return p

    def launch(self, *args, timeout=120, **kw):
        return self.launch_scenario(SCENARIO, *args, timeout=timeout, **kw)

    def launch_scenario(self, scenario, *args, timeout=120, **kw):
        p = self.start([PY, "-m", "tractor_sim_ros.cli", "launch", scenario, *args], **kw)
        out, err = p.communicate(timeout=timeout)
        self.node_pids += _pids(err)
        return p.returncode, out, err

    def close(self):
        for p in self.procs:  # SIGINT first: rclpy processes remove their shm files
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        for p in self.procs:
            try:
                p.wait(timeout=5)
            except subprocess.TimeoutExpired:
                try:
                    os.killpg(p.pid, signal.SIGKILL)
                except ProcessLookupError:
                    pass
                p.wait(timeout=10)
        for pid in self.node_pids:
            try:
                os.killpg(pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
        if self.shm is not None:
            self.shm.stop()


@pytest.fixture
def procs():
    p = Procs()
    yield p
    p.close()


def _pids(stderr: str) -> list[int]:
    line = next((ln for ln in stderr.splitlines() if " pid " in ln and "tractor-sim launch:" in ln), "")
    return [int(x) for x in re.findall(r"\w+ pid (\d+)", line)]


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().split(") ", 1)[1][0] != "Z"
    except OSError:
        return False


def _group_alive(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
        return True
    except ProcessLookupError:
        return False
    except PermissionError:
        return True


def _assert_no_orphans(pids, procs, files_expected=True):
    """No process of the run survived, and no shared-memory file of the run (``procs.shm``)
    stayed once no living process uses it. ``files_expected``: the run got far enough for its
    nodes to open DDS shared memory, so the watch must have seen some (a check of the watch);
    a run stopped in its nodes' start-up may never have created any."""
    assert pids, "the launcher did not print its node pids"
    deadline = time.monotonic() + 5
    while time.monotonic() < deadline and any(_alive(p) or _group_alive(p) for p in pids):
        time.sleep(0.05)
    assert not [p for p in pids if _alive(p) or _group_alive(p)], "node processes survived the launcher"
    from tractor_sim_ros.launcher import shm_in_use

    procs.shm.poll()
    seen = procs.shm.own_files()
    assert seen or not files_expected, "no shared-memory file of this run was seen: the watch saw none of its processes"
    # a file of the run that no living process maps is stale once it stays: a process mid-exit
    # (unmapped, not yet removed) gets 5 s; a leaked file stays and is named
    deadline = time.monotonic() + 5
    while True:
        stale = {f for f in procs.shm.own_files() if os.path.exists(f)} - shm_in_use()
        if not stale or time.monotonic() > deadline:
            break
        time.sleep(0.2)
    assert not stale, f"stale shared-memory files of this run left: {sorted(stale)}"


def _shm() -> set[str]:
    return {os.path.join("/dev/shm", f) for f in os.listdir("/dev/shm") if "fastrtps" in f}


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """`tractor-sim run` on the shortened cycle: time series bytes and results."""
    d = tmp_path_factory.mktemp("ref")
    from tractor_sim_ros.cli import main

    assert (
        main(
            [
                "run",
                SCENARIO,
                "--duration",
                SHORT,
                "--quiet",
                "--json",
                str(d / "r.json"),
                "--timeseries",
                str(d / "r.csv"),
            ]
        )
        == 0
    )
    return (d / "r.csv").read_bytes(), json.loads((d / "r.json").read_text())


def _compare(csv_bytes: bytes, ref_bytes: bytes) -> None:
    if csv_bytes == ref_bytes:
        return
    import numpy as np

    a = np.genfromtxt(ref_bytes.decode().splitlines(), delimiter=",", names=True)
    b = np.genfromtxt(csv_bytes.decode().splitlines(), delimiter=",", names=True)
    worst = max((float(np.max(np.abs(a[c] - b[c]) / np.maximum(np.abs(a[c]), 1e-300))), c) for c in a.dtype.names)
    pytest.fail(f"time histories differ (worst relative difference {worst[0]:.3g} in {worst[1]})")


#: a composed launch whose components step through their kernels whatever its length
#: (nodes/kernel_step.py KERNEL_MIN_TICKS)
COMPILED_ENV = {"TRACTOR_SIM_KERNEL_MIN_TICKS": "0"}


def _composed_short(d, env):
    """``launch --duration SHORT --json --timeseries --composed`` from ``env``, in a Procs of its
    own whose shared-memory watch stops when the launch has ended (so that a later test's files
    are not taken for this run's): yields the exit code, stdout, stderr, the launch's wall time
    [s], the paths of its JSON results and time series, and that Procs (closed at the end)."""
    procs = Procs()
    try:
        res, csv = d / "l.json", d / "l.csv"
        began = time.monotonic()
        rc, out, err = procs.launch(
            "--duration", SHORT, "--json", str(res), "--timeseries", str(csv), "--composed", env=env
        )
        wall_s = time.monotonic() - began
        procs.shm.stop()
        yield {"rc": rc, "out": out, "err": err, "wall_s": wall_s, "json": res, "csv": csv, "procs": procs}
    finally:
        procs.close()


@pytest.fixture(scope="module")
def composed_run(tmp_path_factory):
    """The composed run of SHORT as every test launches it, once in the module: the composed case
    of test_launch_equals_run_to_the_last_bit and the first of test_repeated_runs_are_identical
    (a launch's start-up is most of its wall time; each test launched its own before). Its
    components step through their compiled kernels although SHORT is below KERNEL_MIN_TICKS, so
    that the kernels' bits through a launch are what is compared (test_kernel_step: in process)."""
    yield from _composed_short(tmp_path_factory.mktemp("composed"), dict(_env(), **COMPILED_ENV))


@pytest.fixture(scope="module")
def composed_run_again(tmp_path_factory):
    """The same launch again, from an environment without ROS_AUTOMATIC_DISCOVERY_RANGE: the second
    of test_repeated_runs_are_identical (the launcher sets the variable for its children, so the
    run is the same) and the run of test_launcher_sets_discovery_range_for_its_children. As a
    user's run of SHORT (2,000 ticks, below KERNEL_MIN_TICKS) its components step in Python, so the
    two runs compared are the two stepping paths of a composed process."""
    env = _env()
    env.pop("ROS_AUTOMATIC_DISCOVERY_RANGE", None)
    yield from _composed_short(tmp_path_factory.mktemp("composed_again"), env)


# ----------------------------------------------------------------------------- (1) same numbers
@pytest.mark.check
@pytest.mark.parametrize("mode", ["separate", "composed"])
def test_launch_equals_run_to_the_last_bit(mode, request, reference, tmp_path):
    ref_csv, ref_json = reference
    if mode == "composed":  # (the module's shared launch: composed_run)
        run = request.getfixturevalue("composed_run")
        procs = run["procs"]
        rc, out, err, launch_wall = run["rc"], run["out"], run["err"], run["wall_s"]
        csv_path, json_path = run["csv"], run["json"]
    else:
        procs = request.getfixturevalue("procs")
        csv_path, json_path = tmp_path / "l.csv", tmp_path / "l.json"
        began = time.monotonic()
        rc, out, err = procs.launch("--duration", SHORT, "--json", str(json_path), "--timeseries", str(csv_path))
        launch_wall = time.monotonic() - began
    assert rc == 0, err
    _compare(csv_path.read_bytes(), ref_csv)
    res = json.loads(json_path.read_text())
    assert res["mode"] == ("ros-composed" if mode == "composed" else "ros-processes")
    for key in (
        "fuel_l_per_h",
        "driveline_efficiency",
        "distance_m",
        "slip_front_mean",
        "slip_rear_mean",
        "duration_s",
    ):
        assert res[key] == ref_json[key], key
    assert set(ref_json) - {"mode"} <= set(res)
    assert res["ticks"] == 2000 and res["cpu_per_tick_s"] > 0
    assert 0 < res["startup_s"] < launch_wall - res["wall_s"]  # launch -> t0, inside the whole command
    # (5) every node saw loopback-only discovery and the launcher's domain
    for env in res["child_environment"].values():
        assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
        assert env["ROS_DOMAIN_ID"] == os.environ["ROS_DOMAIN_ID"]
    assert len(res["child_environment"]) == (1 if mode == "composed" else 7)
    assert "average fuel consumption" in out
    # no live /tf is said where the user reads, never silently missing (issue 30 item 8)
    import importlib.util

    assert ("no live /tf and /tf_static" in err) == (importlib.util.find_spec("tf2_msgs") is None), err
    _assert_no_orphans(_pids(err), procs)


# ----------------------------------------------------------------------------- (2) repeatable
def test_repeated_runs_are_identical(composed_run, composed_run_again):
    """The same composed run launched twice (the module's shared launches of SHORT), once through
    the compiled kernels and once, as a run this short steps by default, in Python: the same bytes."""
    from tractor_sim_ros.nodes.kernel_step import KERNEL_MIN_TICKS

    for run in (composed_run, composed_run_again):
        assert run["rc"] == 0, run["err"]
    assert composed_run["csv"].read_bytes() == composed_run_again["csv"].read_bytes()
    compiled = json.loads(composed_run["json"].read_text())["compiled_steps"]
    plain = json.loads(composed_run_again["json"].read_text())["compiled_steps"]
    assert json.loads(composed_run["json"].read_text())["ticks"] < KERNEL_MIN_TICKS
    assert [sorted(v) for v in compiled.values()] == [["body", "cvt", "engine", "load", "tcu", "tyre_soil"]], compiled
    assert list(plain.values()) == [[]], plain


def test_lost_state_message_is_recovered(procs, reference, tmp_path):
    """Best-effort streams: a state message dropped on the way (fault injection) stalls the
    barrier until the conductor re-announces the tick; the re-sent state restores the run, and
    the numbers are still those of `tractor-sim run`. (Composed: the drop is at the publisher,
    the recovery in the conductor; neither depends on the layout.)"""
    rc, _out, err = procs.launch(
        "--composed",
        "--duration",
        SHORT,
        "--quiet",
        "--json",
        str(tmp_path / "l.json"),
        "--timeseries",
        str(tmp_path / "l.csv"),
        env=_env(TRACTOR_SIM_DROP_STATE="cvt:50"),
    )
    assert rc == 0, err
    assert json.loads((tmp_path / "l.json").read_text())["reannounced_ticks"] >= 1
    _compare((tmp_path / "l.csv").read_bytes(), reference[0])


# ----------------------------------------------------------------------------- (5) environment
def test_child_environment_sets_loopback_discovery():
    from tractor_sim_ros.launcher import child_environment

    env = child_environment({"PATH": "/bin", "ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"})
    assert env["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "LOCALHOST"
    assert env["ROS_DOMAIN_ID"] == "0"  # like every ROS tool: 0 when unset
    assert child_environment({"ROS_DOMAIN_ID": "7"})["ROS_DOMAIN_ID"] == "7"
    assert child_environment({"ROS_DOMAIN_ID": "7"}, domain_id=9)["ROS_DOMAIN_ID"] == "9"
    net = child_environment({"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}, network=True)
    assert net["ROS_AUTOMATIC_DISCOVERY_RANGE"] == "SUBNET" and "ROS_DOMAIN_ID" not in net


def test_launcher_sets_discovery_range_for_its_children(composed_run_again):
    """Even when the caller's environment lacks it, every child runs with LOCALHOST (the module's
    second composed launch, from an environment without ROS_AUTOMATIC_DISCOVERY_RANGE)."""
    run = composed_run_again
    rc, err = run["rc"], run["err"]
    assert rc == 0, err
    seen = json.loads(run["json"].read_text())["child_environment"]
    assert [e["ROS_AUTOMATIC_DISCOVERY_RANGE"] for e in seen.values()] == ["LOCALHOST"]


# ----------------------------------------------------------------------------- (4) faults
# No test assumes how long start-up or a tick takes: each waits for an event the launcher prints
# (the node pids, the first tick), with a deadline far above any machine's start-up.
EVENT_DEADLINE_S = 120.0


def _wait_for_line(p, pattern: str, what: str, timeout=EVENT_DEADLINE_S) -> str:
    """Block until the launcher writes a stderr line matching ``pattern``; returns it."""
    deadline = time.monotonic() + timeout
    seen = []
    while time.monotonic() < deadline:
        line = p.stderr.readline()
        if not line and p.poll() is not None:
            break
        seen.append(line)
        if re.search(pattern, line):
            return line
    pytest.fail(f"the launcher never reported {what}: {''.join(seen)}")


def _wait_for_run(p, timeout=EVENT_DEADLINE_S):
    """Block until the launcher's nodes are up (it prints their pids), return them."""
    line = _wait_for_line(p, r" pid \d+", "its node pids", timeout)
    return [int(x) for x in re.findall(r"\w+ pid (\d+)", line)], line


def _wait_for_first_tick(p) -> float:
    """Block until the launcher reports t0; returns the start-up time it measured [s]."""
    line = _wait_for_line(p, r"first tick after [\d.]+ s", "the first tick")
    return float(re.search(r"first tick after ([\d.]+) s", line).group(1))


def test_node_killed_during_the_run_is_named_and_everything_stops(procs):
    p = procs.start(
        [PY, "-m", "tractor_sim_ros.cli", "launch", SCENARIO, "--duration", "60", "--rtf", "4", "--timeout", "2"]
    )
    pids, line = _wait_for_run(p)
    procs.node_pids += pids
    engine = int(re.search(r"engine pid (\d+)", line).group(1))
    _wait_for_first_tick(p)  # the run is under way: 15 s of wall time left
    os.kill(engine, signal.SIGKILL)
    _out, err = p.communicate(timeout=60)
    assert p.returncode == 1, err
    # the conductor names it within --timeout (its message says so), the launcher says how it died
    assert re.search(r"conductor: error: no acknowledgement of t = [\d.]+ s within 2 s from: engine", err), err
    assert re.search(r"node engine \(pid \d+\) killed by SIGKILL during the run", err), err
    assert "the conductor did not stop" not in err
    _assert_no_orphans(pids, procs)


def test_node_killed_during_start_up_is_named_and_everything_stops(procs):
    """Before t0 nobody waits for a dead node: the launcher names it and stops at once. The run
    is held in start-up for certain: the TCU is left to an external node that never comes."""
    p = procs.start(
        [
            PY,
            "-m",
            "tractor_sim_ros.cli",
            "launch",
            SCENARIO,
            "--duration",
            "60",
            "--without",
            "tcu",
            "--startup-timeout",
            "60",
        ]
    )
    pids, line = _wait_for_run(p)
    procs.node_pids += pids
    os.kill(int(re.search(r"engine pid (\d+)", line).group(1)), signal.SIGKILL)
    t_kill = time.monotonic()
    _out, err = p.communicate(timeout=90)
    took = time.monotonic() - t_kill
    assert p.returncode == 1, err
    assert re.search(r"engine \(pid \d+\) died during start-up \(SIGKILL\)", err), err
    assert "error: engine died during start-up (SIGKILL)" in err
    assert "first tick" not in err and "during the run" not in err
    assert took < 60, f"the launcher took {took:.1f} s, more than the start-up timeout"
    _assert_no_orphans(pids, procs, files_expected=False)  # killed in start-up: maybe before any DDS file


def test_external_participant_that_never_acknowledges_is_named(procs):
    ext = procs.start([PY, EXTERNAL, "silent", SCENARIO, "20"])
    rc, _out, err = procs.launch(
        "--duration",
        "20",
        "--without",
        "tcu",
        "--timeout",
        "2",
        "--composed",
        timeout=60,
        env=_env(**PRIVATE_DOMAIN_CLAIM),
    )
    assert rc == 1, err
    assert re.search(r"no acknowledgement of t = 0\.01 s within 2 s from: tcu", err), err
    ext.send_signal(signal.SIGINT)
    ext.communicate(timeout=20)


def test_external_participant_replaces_a_builtin(procs, tmp_path):
    """A user's own TCU (plain rclpy, standard messages) gives the same numbers as the built-in."""
    from tractor_sim_ros.cli import main

    assert main(["run", SCENARIO, "--duration", "3", "--quiet", "--timeseries", str(tmp_path / "r.csv")]) == 0
    ext = procs.start([PY, EXTERNAL, "good", SCENARIO, "3"])
    rc, _out, err = procs.launch(
        "--composed",
        "--duration",
        "3",
        "--without",
        "tcu",
        "--quiet",
        "--timeseries",
        str(tmp_path / "l.csv"),
        timeout=90,
        env=_env(**PRIVATE_DOMAIN_CLAIM),
    )
    assert rc == 0, err
    _compare((tmp_path / "l.csv").read_bytes(), (tmp_path / "r.csv").read_bytes())
    ext.wait(timeout=20)


@pytest.mark.parametrize("signum, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_signal_stops_every_node(procs, signum, code):
    p = procs.start([PY, "-m", "tractor_sim_ros.cli", "launch", SCENARIO, "--duration", "60", "--rtf", "4"])
    pids, _line = _wait_for_run(p)
    procs.node_pids += pids
    _wait_for_first_tick(p)
    p.send_signal(signum)
    _out, err = p.communicate(timeout=30)
    assert p.returncode == code, err
    assert signal.Signals(signum).name in err
    _assert_no_orphans(pids, procs)


def _params_file(tmp_path, **values):
    with open(os.path.join(CONFIG, "ros", "tractor_nodes.yaml")) as fh:
        data = yaml.safe_load(fh)
    params = data["/**"]["ros__parameters"]
    params.update(values)
    path = tmp_path / "params.yaml"
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.mark.parametrize(
    "change, expect",
    [
        ({"scenario": "no/such/scenario.yaml"}, r"scenario\.yaml: file not found"),
        ({"timeout_s": "soon"}, r"timeout_s: expected a number >= 0, got 'soon'"),
        ({"scenaro": "x.yaml"}, r"scenaro: unknown parameter; valid for engine: scenario"),
        ({"vehicle": {"no_such_key": 1}}, r"vehicle\.no_such_key"),
        ({"rtf": 1.0}, r"rtf: a parameter of the conductor, not of engine: give it in the /tractor/conductor block"),
        ({"deadline_policy": "sometimes"}, r"deadline_policy: expected strict or hold, got 'sometimes'"),
    ],
)
def test_bad_parameter_file_is_a_clear_error_before_t0(tmp_path, change, expect):
    path = _params_file(tmp_path, **change)
    p = subprocess.run(
        [PY, "-m", "tractor_sim_ros.nodes.executables", "engine", "--ros-args", "--params-file", str(path)],
        cwd=ROOT,
        env=_env(),
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert p.returncode == 2, p.stderr
    lines = [ln for ln in p.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and re.search(expect, lines[0]), p.stderr


def test_malformed_parameter_file_is_a_clear_error(tmp_path):
    path = tmp_path / "broken.yaml"
    path.write_text("/**:\n  ros__parameters:\n    scenario: [unclosed\n")
    p = subprocess.run(
        [PY, "-m", "tractor_sim_ros.nodes.executables", "conductor", "--ros-args", "--params-file", str(path)],
        cwd=ROOT,
        env=_env(),
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert p.returncode == 2, p.stderr
    assert "cannot read the ROS arguments" in p.stderr and str(path) in p.stderr


def test_launch_bad_input_exits_2(procs):
    rc, _out, err = procs.launch("--without", "gearbox", "--duration", "1")
    assert rc == 2 and "--without: gearbox: unknown node" in err
    rc, _out, err = procs.launch("--set", "vehicle.front_ballast_kg=-5", "--duration", "1")
    assert rc == 2 and "front_ballast_kg" in err
