"""nodes/node_host.py: the separate layout's node host imports once and forks the node processes.

What is checked: the threads a fork would copy (OpenBLAS's workers stop at a fork, as the host
counts on; nothing but them and LTTng-UST's listeners is running when it forks), a child's
command line and name written as its own process's, the host's report of forks and exit codes
on its pipe, and (ROS) a launch's process tree: launcher -> host -> one node per role, each
with its own session, command line and name, all gone after the run.
"""

import contextlib
import json
import os
import re
import signal
import subprocess
import sys
import time

import pytest
from conftest import ROOT, SCENARIOS

from tractor_sim_ros.nodes import census, node_host

PY = sys.executable


def _env() -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = ROOT + os.pathsep + env.get("PYTHONPATH", "")
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    return env


def _python(code: str) -> dict:
    out = subprocess.run([PY, "-c", code], env=_env(), capture_output=True, text=True, timeout=120, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_openblas_stops_its_workers_at_a_fork():
    """numpy's and scipy's OpenBLAS start worker threads at import (none on one core) and stop
    them in their pthread_atfork handlers: right after a fork the parent has none of them left."""
    seen = _python(
        "import json, os\n"
        "tasks = lambda: set(os.listdir('/proc/self/task'))\n"
        "main = tasks()\n"
        "import numpy, scipy.optimize, scipy.interpolate, scipy.special, scipy.fft\n"
        "blas = tasks() - main\n"
        "pid = os.fork()\n"
        "if pid == 0:\n"
        "    os._exit(0)\n"
        "left = tasks() & blas\n"
        "os.waitpid(pid, 0)\n"
        "print(json.dumps({'cores': os.cpu_count(), 'blas': len(blas), 'left': len(left)}))"
    )
    assert seen["left"] == 0, seen


def test_the_host_knows_every_thread_before_it_forks():
    """After the host's imports: one Python thread, and every other thread either OpenBLAS's or
    (with rclpy's libraries) LTTng-UST's, whose fork protocol is then found."""
    seen = _python(
        "import json, threading\n"
        "from tractor_sim_ros.nodes import node_host\n"
        "threads, problems = node_host.preload()\n"
        "lttng = node_host.LttngFork()\n"
        "print(json.dumps({'problems': problems, 'lttng': len(threads['lttng']), 'usable': lttng.usable,\n"
        "                  'protocol': lttng.functions is not None, 'python': threading.active_count()}))"
    )
    assert seen["problems"] == [] and seen["python"] == 1, seen
    assert seen["usable"], seen
    if seen["lttng"]:
        assert seen["protocol"], seen


def test_a_node_takes_the_command_line_its_own_process_would_have():
    # the host's sys.argv (`python -m tractor_sim_ros.nodes.executables --host ...`: runpy puts
    # the module's file first)
    host = [
        "/x/tractor_sim_ros/nodes/executables.py",
        "--host",
        "conductor",
        "engine",
        "tcu",
        "--ros-args",
        "-r",
        "__ns:=/tractor",
        "--params-file",
        "/tmp/p.yaml",
    ]
    # the launcher's command for the engine's own process (launcher._commands)
    assert node_host._node_argv(host, "engine") == [
        sys.executable,
        "-m",
        "tractor_sim_ros.nodes.executables",
        "engine",
        "--ros-args",
        "-r",
        "__ns:=/tractor",
        "--params-file",
        "/tmp/p.yaml",
    ]


def test_a_forked_child_shows_its_own_command_line_and_name():
    """set_cmdline and PR_SET_NAME in a forked child: what /proc (and ps) read of it."""
    seen = _python(
        "import ctypes, json, os, sys, time\n"
        "from tractor_sim_ros.nodes import node_host\n"
        "r, w = os.pipe()\n"
        "pid = os.fork()\n"
        "if pid == 0:\n"
        "    ok = node_host.set_cmdline(['python', '-m', 'tractor_sim_ros.nodes.executables', 'tyre_soil'])\n"
        "    ctypes.CDLL(None).prctl(15, b'tyre_soil', 0, 0, 0)\n"
        "    os.write(w, b'1' if ok else b'0')\n"
        "    time.sleep(5)\n"
        "    os._exit(0)\n"
        "ok = os.read(r, 1) == b'1'\n"
        "cmdline = open(f'/proc/{pid}/cmdline', 'rb').read().decode().rstrip(chr(0)).split(chr(0))\n"
        "comm = open(f'/proc/{pid}/comm').read().strip()\n"
        "own = open('/proc/self/cmdline', 'rb').read().decode().split(chr(0))\n"
        "os.kill(pid, 9)\n"
        "os.waitpid(pid, 0)\n"
        "print(json.dumps({'ok': ok, 'cmdline': cmdline, 'comm': comm, 'own': own[:2]}))"
    )
    assert seen["ok"]
    assert seen["cmdline"] == ["python", "-m", "tractor_sim_ros.nodes.executables", "tyre_soil"]
    assert seen["comm"] == "tyre_soil"
    assert seen["own"] == [PY, "-c"]  # the parent's own command line is untouched


def test_the_host_reports_each_fork_and_each_exit_code_on_its_pipe():
    """Two roles that are no node names (exit 2 before rclpy, nodes.executables): the host says
    it forked each, then each exit code 2, and exits 0; each child was its own session."""
    r, w = os.pipe()
    env = dict(_env(), **{node_host.REPORT_FD_ENV: str(w)})
    proc = subprocess.Popen(
        [PY, "-m", "tractor_sim_ros.nodes.executables", "--host", "Bad1", "Bad2", "--ros-args"],
        env=env,
        pass_fds=(w,),
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    os.close(w)
    _out, err = proc.communicate(timeout=120)
    with os.fdopen(r, "rb") as fh:
        lines = fh.read().decode().split("\n")
    assert proc.returncode == 0, err
    forked = dict(line.split()[1:] for line in lines if line.startswith("forked "))
    exited = {int(p): int(c) for p, c in (line.split()[1:] for line in lines if line.startswith("exited "))}
    assert list(forked) == ["Bad1", "Bad2"]
    assert exited == {int(forked["Bad1"]): 2, int(forked["Bad2"]): 2}
    assert "unknown node Bad1" in err and "unknown node Bad2" in err
    assert "execs its own process" not in err  # forked into, not exec'd


def _cmdline(pid: int) -> list[str]:
    with open(f"/proc/{pid}/cmdline", "rb") as fh:
        return fh.read().decode().rstrip("\0").split("\0")


def _stat(pid: int) -> list[str]:
    with open(f"/proc/{pid}/stat") as fh:
        return fh.read().rsplit(") ", 1)[1].split()


def _alive(pid: int) -> bool:
    try:
        return _stat(pid)[0] not in ("Z", "X")
    except (OSError, IndexError):
        return False


def _launch_plough(*args: str, stdout=subprocess.PIPE) -> subprocess.Popen:
    """``tractor-sim launch plough_1d.yaml ARGS`` (separate processes: the node host) in a session
    of its own, its stderr piped (the node pids' line, the first tick, the failure)."""
    cmd = [PY, "-m", "tractor_sim_ros.cli", "launch", os.path.join(SCENARIOS, "plough_1d.yaml"), *args]
    return subprocess.Popen(
        cmd, cwd=ROOT, env=_env(), stdout=stdout, stderr=subprocess.PIPE, text=True, start_new_session=True
    )


def _alive_after(pids, seconds: float) -> list[int]:
    """Those of ``pids`` still running once they all ended or ``seconds`` [s] passed."""
    deadline = time.monotonic() + seconds
    alive = list(pids)
    while alive and time.monotonic() < deadline:
        time.sleep(0.05)
        alive = [pid for pid in alive if _alive(pid)]
    return alive


@pytest.mark.ros
def test_a_separate_launch_forks_its_nodes_from_one_host():
    """launcher -> node host -> the nodes: each node a child of the host in a session of its own,
    its command line the one its own process had, its name its role; the census counts the
    launcher, the host and every node as the conductor's run; all gone when the launch returns."""
    p = _launch_plough("--duration", "3", "--rtf", "1")
    nodes: dict[str, int] = {}
    host = 0
    try:
        line = ""
        deadline = time.monotonic() + 120
        while " pid " not in line and time.monotonic() < deadline:
            line = p.stderr.readline()
            assert line or p.poll() is None, "the launcher ended before it printed its node pids"
        nodes = {n: int(pid) for n, pid in re.findall(r"(\w+) pid (\d+)", line) if n != "host"}
        host = int(re.search(r"node host pid (\d+)", line).group(1))
        roles = ["conductor", "engine", "tcu", "cvt", "body", "tyre_soil", "load"]
        assert list(nodes) == roles, line
        host_cmd = _cmdline(host)
        assert host_cmd[1 : 4 + len(roles)] == ["-m", "tractor_sim_ros.nodes.executables", "--host", *roles], host_cmd
        assert int(_stat(host)[1]) == p.pid  # the host's parent: the launcher
        ros_args = host_cmd[host_cmd.index("--ros-args") :]
        for role, pid in nodes.items():
            stat = _stat(pid)
            assert int(stat[1]) == host and int(stat[3]) == pid, (role, stat[:4])  # parent, session
            assert _cmdline(pid) == [host_cmd[0], "-m", "tractor_sim_ros.nodes.executables", role, *ros_args]
            with open(f"/proc/{pid}/comm") as fh:
                assert fh.read().strip() == role[:15]
        # the census (nodes.census): the conductor's process is a run's, the engine's is not;
        # every process of the tree is the conductor's run
        assert census.is_run_process(_cmdline(nodes["conductor"]))
        assert not census.is_run_process(_cmdline(nodes["engine"]))
        assert census.own_run_processes(nodes["conductor"]) == {p.pid, host, *nodes.values()}
        _out, err = p.communicate(timeout=120)
        assert p.returncode == 0, err
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait(timeout=10)
    alive = _alive_after([host, *nodes.values()], 5.0)
    assert alive == [], f"still running after the launch: {alive}"


@pytest.mark.ros
def test_the_host_killed_during_the_run_stops_every_node_and_is_named():
    """SIGKILL of the node host mid-run: its nodes get their parent-death signal (SIGTERM), the
    launcher names the host, the run fails (exit 1), and no node survives."""
    p = _launch_plough("--duration", "60", "--rtf", "4", "--timeout", "5", stdout=subprocess.DEVNULL)
    nodes: list[int] = []
    try:
        seen = []
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and not any("first tick after" in x for x in seen):
            line = p.stderr.readline()
            assert line or p.poll() is None, f"the launcher ended before the first tick: {''.join(seen)}"
            seen.append(line)
        pids_line = next(x for x in seen if " pid " in x)
        nodes = [int(pid) for n, pid in re.findall(r"(\w+) pid (\d+)", pids_line) if n != "host"]
        host = int(re.search(r"node host pid (\d+)", pids_line).group(1))
        os.kill(host, signal.SIGKILL)
        _out, err = p.communicate(timeout=60)
        assert p.returncode == 1, err
        assert f"the node host (pid {host}) killed by SIGKILL" in err, err
    finally:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
            p.wait(timeout=10)
    alive = _alive_after(nodes, 5.0)
    for pid in alive:  # no orphan outlives the test, whatever it asserts
        with contextlib.suppress(ProcessLookupError):
            os.killpg(pid, signal.SIGKILL)
    assert alive == [], f"nodes still running after their host was killed: {alive}"


def _fake_host(script: str):
    """A ``launcher.NodeHost`` around a stand-in host: ``script`` writes to ``fd`` (the pipe)."""
    from tractor_sim_ros.launcher import NodeHost

    code = f"import os, sys, time\nfd = int(os.environ[{node_host.REPORT_FD_ENV!r}])\n{script}"
    return NodeHost([PY, "-c", code], _env())


def test_the_launcher_reads_the_hosts_forks_exit_codes_and_failure():
    """launcher.NodeHost and HostedProcess against a stand-in host: the pids it says it forked,
    each exit code it reports (Popen's: -9 for SIGKILL), a fork it could not make."""
    host = _fake_host(
        "os.write(fd, b'forked a 4242' + chr(10).encode())\n"
        "os.write(fd, b'exited 4242 -9' + chr(10).encode())\n"
        "os.write(fd, b'failed cannot fork b: [Errno 11] EAGAIN' + chr(10).encode())\n"
        "time.sleep(0.5)\n"
    )
    try:
        why = host.wait_forked(["a", "b"], 30.0, lambda: False)
        assert why == f"the node host (pid {host.pid}): cannot fork b: [Errno 11] EAGAIN"
        a = host.process("a")
        assert a.pid == 4242 and a.poll() == -9 and a.wait(timeout=1.0) == -9
    finally:
        host.close()
    assert host.proc.returncode == 0


def test_a_node_whose_host_died_first_is_gone_once_its_process_is():
    """The host exits without reporting its node's exit (killed, in a run): the node counts as
    running while its process lives and as stopped by its parent-death signal (SIGTERM) after."""
    host = _fake_host(
        "pid = os.fork()\n"
        "if pid == 0:\n"
        "    os.close(fd)\n"  # as a node does
        "    time.sleep(60)\n"  # until the test's SIGKILL: the host is gone by then
        "    os._exit(0)\n"
        "os.write(fd, f'forked a {pid}'.encode() + chr(10).encode())\n"
    )
    try:
        assert host.wait_forked(["a"], 30.0, lambda: False) == ""
        a = host.process("a")
        host.proc.wait(timeout=30)
        assert a.poll() is None  # its host is gone, it is not
        os.kill(a.pid, signal.SIGKILL)
        assert a.wait(timeout=10.0) == -signal.SIGTERM
    finally:
        if "a" in host.pids:  # the stand-in's child: no orphan outlives the test
            with contextlib.suppress(ProcessLookupError):
                os.kill(host.pids["a"], signal.SIGKILL)
        host.close()
