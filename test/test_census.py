"""nodes/census.py: the live participants of a ROS domain on this machine, read from Fast DDS's
shared-memory port files and the kernel's lock table, without DDS discovery.

The port numbers are the RTPS mapping's (OMG DDSI-RTPS 2.3, 9.6.1.1, Fast DDS's defaults
PB = 7400, DG = 250, PG = 2, d3 = 11), checked by hand; the files are made here and locked with
``flock`` as Fast DDS locks its ``_el`` files, so ``/proc/locks`` lists this test's processes."""

import contextlib
import fcntl
import os
import signal
import subprocess
import sys
import time

from tractor_sim_ros.nodes import census


def test_the_port_range_of_a_domain_is_the_rtps_mapping():
    # domain 61, participant 0: 7400 + 250 x 61 + 11 = 22661; participant 2: + 2 x 2 = 22665
    ports = census.domain_port_range(61)
    assert ports[0] == 22661 and ports[2] == 22665
    assert ports[-1] < 7400 + 250 * 62  # within the domain's 250 ports
    assert 7400 + 250 * 62 + 11 not in ports


def test_lock_holders_reads_proc_locks_and_skips_waiters():
    text = (
        "1: FLOCK  ADVISORY  WRITE 6043 00:1c:1849315 0 EOF\n"
        "2: FLOCK  ADVISORY  WRITE 7001 00:1c:1849248 0 EOF\n"
        "2: -> FLOCK  ADVISORY  WRITE 7002 00:1c:1849248 0 EOF\n"
        "3: POSIX  ADVISORY  READ 88 fd:01:42 0 EOF\n"
    )
    holders = census.lock_holders(text)
    assert holders[(0, 0x1C, 1849315)] == {6043}
    assert holders[(0, 0x1C, 1849248)] == {7001}  # 7002 only waits
    assert holders[(0xFD, 0x01, 42)] == {88}


def _port_file(tmp_path, port):
    path = tmp_path / f"fastrtps_port{port}_el"
    path.write_text("")
    return path


def test_a_domain_holds_the_locked_port_files_of_its_range(tmp_path):
    ports = census.domain_port_range(61)
    mine = _port_file(tmp_path, ports[0])
    _port_file(tmp_path, ports[1])  # a file nobody holds: a participant gone
    other_domain = _port_file(tmp_path, census.domain_port_range(62)[0])
    with open(mine) as a, open(other_domain) as b:
        fcntl.flock(a, fcntl.LOCK_EX)
        fcntl.flock(b, fcntl.LOCK_EX)
        with open("/proc/locks") as fh:
            found = census.domain_participants(61, str(tmp_path), fh.read())
    assert found == {ports[0]: {os.getpid()}}


def test_alone_unless_another_process_holds_a_port_of_the_domain(tmp_path):
    env = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    ports = census.domain_port_range(63)
    mine = _port_file(tmp_path, ports[0])
    with open(mine) as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        assert census.alone_on_domain(63, environ=env, shm_dir=str(tmp_path))
        # discovery beyond this machine: the census cannot tell
        assert not census.alone_on_domain(63, environ={}, shm_dir=str(tmp_path))
        # a stranger: another process (not of this run) holds a port of the domain
        theirs = _port_file(tmp_path, ports[1])
        holder = subprocess.Popen(
            [
                sys.executable,
                "-c",
                f"import fcntl,time; f=open({str(theirs)!r}); fcntl.flock(f, fcntl.LOCK_EX); "
                "print('locked', flush=True); time.sleep(30)",
            ],
            stdout=subprocess.PIPE,
            text=True,
        )
        try:
            assert holder.stdout.readline().strip() == "locked"
            assert not census.alone_on_domain(63, environ=env, shm_dir=str(tmp_path))
        finally:
            holder.kill()
            holder.wait()
        t = time.monotonic()  # the kernel drops a dead process's lock: alone again
        while not census.alone_on_domain(63, environ=env, shm_dir=str(tmp_path)) and time.monotonic() - t < 5:
            time.sleep(0.05)
        assert census.alone_on_domain(63, environ=env, shm_dir=str(tmp_path))
    # its own port not seen (no lock of this process): it cannot tell
    assert not census.alone_on_domain(63, environ=env, shm_dir=str(tmp_path))


def test_a_run_is_known_by_its_command_line():
    """Another run's processes: its launcher (roll call), the process hosting its conductor, a
    launch file's conductor node; not the package's other nodes, nor a user's own node."""
    py = "/usr/bin/python3"
    runs = [
        [py, "-m", "tractor_sim_ros.cli", "launch", "plough_1d.yaml", "--composed"],
        ["/home/u/.venv/bin/tractor-sim", "launch", "plough_1d.yaml"],
        [py, "/home/u/.venv/bin/tractor-sim", "launch", "x.yaml"],
        [py, "-m", "tractor_sim_ros.nodes.executables", "conductor", "engine", "--ros-args", "-r", "__ns:=/tractor"],
        ["/ws/install/tractor_sim_ros/lib/tractor_sim_ros/tractor_sim_node", "--ros-args", "-r", "__node:=conductor"],
    ]
    not_runs = [
        [py, "-m", "tractor_sim_ros.nodes.executables", "engine", "--ros-args", "-r", "__ns:=/tractor"],
        ["/ws/lib/tractor_sim_ros/tractor_sim_node", "--ros-args", "-r", "__node:=tcu"],
        [py, "/home/u/tractor_sim_ros/my_tcu.py", "launch", "conductor"],  # a user's script, whatever its folder
        [py, "-m", "tractor_sim_ros.cli", "sweep", "study.yaml", "--launch"],  # its runs are launchers of their own
        [py, "-m", "pytest", "test"],
        [],
    ]
    assert [census.is_run_process(a) for a in runs] == [True] * len(runs)
    assert [census.is_run_process(a) for a in not_runs] == [False] * len(not_runs)


def _holder(path, *argv):
    proc = subprocess.Popen(
        [
            sys.executable,
            "-c",
            f"import fcntl,time; f=open({str(path)!r}); fcntl.flock(f, fcntl.LOCK_EX); "
            "print('locked', flush=True); time.sleep(30)",
            *argv,
        ],
        stdout=subprocess.PIPE,
        text=True,
    )
    assert proc.stdout.readline().strip() == "locked"
    return proc


def test_rival_runs_are_the_strangers_on_the_domain_that_are_runs(tmp_path):
    ports = census.domain_port_range(64)
    mine = _port_file(tmp_path, ports[0])
    with open(mine) as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        run = _holder(_port_file(tmp_path, ports[1]), "-m", "tractor_sim_ros.nodes.executables", "conductor")
        user = _holder(_port_file(tmp_path, ports[2]), "my_tcu")
        elsewhere = _holder(
            _port_file(tmp_path, census.domain_port_range(65)[0]), "-m", "tractor_sim_ros.cli", "launch"
        )
        try:
            assert census.rival_runs(64, shm_dir=str(tmp_path)) == {run.pid}
        finally:
            for p in (run, user, elsewhere):
                p.kill()
                p.wait()


def test_the_claim_waits_for_a_rival_runs_wiring():
    """nodes.conductor.Conductor._claimed, by hand: alone - at once; not alone - after CLAIM_S;
    another run's process on the domain - past CLAIM_S until some other run's wiring has come
    (which then decides, nodes.conductor._judge_wiring), at most RIVAL_WAIT_S."""
    from types import SimpleNamespace

    from tractor_sim_ros.nodes import conductor as c

    logged = []
    node = SimpleNamespace(count_publishers=lambda topic: 1, get_logger=lambda: SimpleNamespace(info=logged.append))

    def stand_in(alone, rivals):
        s = SimpleNamespace(node=node, claim_until=10.0, alone=alone, rivals=rivals, others={}, rival_said=False)
        return s

    alone = stand_in(True, set())
    assert c.Conductor._claimed(alone, 0.0)
    lonely = stand_in(False, set())
    assert not c.Conductor._claimed(lonely, 9.9) and c.Conductor._claimed(lonely, 10.0)
    rival = stand_in(False, {4242})
    assert not c.Conductor._claimed(rival, 9.9)
    assert not c.Conductor._claimed(rival, 10.0 + c.RIVAL_WAIT_S - 0.1)
    assert len(logged) == 1 and "pid 4242" in logged[0]  # said once
    assert c.Conductor._claimed(rival, 10.0 + c.RIVAL_WAIT_S)  # at most RIVAL_WAIT_S longer
    rival = stand_in(False, {4242})
    rival.others["r123"] = {"run_id": "r123"}  # its wiring came (and did not refuse this run)
    assert c.Conductor._claimed(rival, 10.0)


# ----------------------------------------------------------------------------- the launcher's roll call
def _udp_line(port, inode):
    """One line of /proc/net/udp (its columns: sl, local address:port in hex, remote, st, queues,
    timer, retransmits, uid, timeout, inode, ...) for a socket bound to ``port``."""
    return f"  1: 00000000:{port:04X} 00000000:0000 07 00000000:00000000 00:00000000 00000000  0  0 {inode} 2 0 0"


UDP_HEADER = "  sl  local_address rem_address   st tx_queue rx_queue tr tm->when retrnsmt   uid  timeout inode"


def test_the_port_block_of_a_domain_is_its_250_ports():
    # domain 61: 7400 + 250 x 61 = 22650 (discovery multicast) .. 22899; participant 0's
    # metatraffic unicast 22660 and user unicast 22661 within it
    block = census.domain_port_block(61)
    assert (block[0], block[-1]) == (22650, 22899)
    assert 22660 in block and census.domain_port_range(61)[0] in block
    assert 22900 not in block


def test_bound_udp_ports_reads_the_kernels_table():
    """A socket bound here shows in this machine's /proc/net/udp with its port and inode (the
    inode of its file descriptor): a physical identity, not the code's output."""
    import socket

    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
        bound = census.bound_udp_ports(census._udp_texts())
        assert os.fstat(s.fileno()).st_ino in bound[port]
        assert os.fstat(s.fileno()).st_ino in census.socket_inodes({os.getpid()})
    assert census.bound_udp_ports([UDP_HEADER + "\n" + _udp_line(0x7BAD, 42) + "\nbroken line\n"]) == {31661: {42}}


def test_strangers_on_a_domain_are_other_processes_participants_and_sockets(tmp_path):
    ports = census.domain_port_range(66)  # participant 0: 7400 + 250 x 66 + 11 = 23911
    assert ports[0] == 23911
    mine = _port_file(tmp_path, ports[0])
    own_udp = [_udp_line(23910, 1), _udp_line(23911, 2)]  # its metatraffic and user unicast ports
    with open(mine) as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        texts = [UDP_HEADER + "\n" + "\n".join(own_udp)]
        assert census.strangers_on_domain(66, {os.getpid()}, shm_dir=str(tmp_path), udp_texts=texts) == (True, [])
        # a socket in the domain's block that no port file explains and no own process holds: a
        # participant without shared memory (UDP only, another rmw)
        texts = [UDP_HEADER + "\n" + "\n".join(own_udp + [_udp_line(23913, 99999999)])]
        assert census.strangers_on_domain(66, {os.getpid()}, shm_dir=str(tmp_path), udp_texts=texts) == (
            True,
            ["udp port 23913"],
        )
        # a socket gone when the table is read again after the descriptors: a process that was
        # closing it (one of this run's nodes ending, its descriptors already unreadable), no stranger
        reads = iter([texts, [UDP_HEADER + "\n" + "\n".join(own_udp)]])
        assert census.strangers_on_domain(66, {os.getpid()}, shm_dir=str(tmp_path), udp_texts=lambda: next(reads)) == (
            True,
            [],
        )
        # the same port held by one of this run's processes; another domain's port: nobody's business
        import socket

        with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
            own_inode = os.fstat(s.fileno()).st_ino
            texts = [UDP_HEADER + "\n" + "\n".join(own_udp + [_udp_line(23913, own_inode), _udp_line(24161, 7)])]
            assert census.strangers_on_domain(66, {os.getpid()}, shm_dir=str(tmp_path), udp_texts=texts) == (True, [])
        # another process's participant (a user's node): named by its pid, unless it is one of this run's
        user = _holder(_port_file(tmp_path, ports[1]), "my_tcu")
        try:
            texts = [UDP_HEADER + "\n" + "\n".join(own_udp + [_udp_line(23912, 5), _udp_line(23913, 6)])]
            assert census.strangers_on_domain(66, {os.getpid()}, shm_dir=str(tmp_path), udp_texts=texts) == (
                True,
                [f"pid {user.pid} (port {ports[1]})"],
            )
            assert census.strangers_on_domain(66, {os.getpid(), user.pid}, shm_dir=str(tmp_path), udp_texts=texts) == (
                True,
                [],
            )
            # a fork of this run's node host (nodes.node_host): its parent is one of own_parents
            assert census.strangers_on_domain(
                66, {os.getpid()}, shm_dir=str(tmp_path), udp_texts=texts, own_parents={os.getpid()}
            ) == (True, [])
            # seen from the user's process: its own port is there, this one is a stranger
            assert census.strangers_on_domain(66, {user.pid}, pid=user.pid, shm_dir=str(tmp_path), udp_texts=texts)[0]
        finally:
            user.kill()
            user.wait()
    # its own port not seen (no lock of this process): the census does not show its transport
    assert census.strangers_on_domain(66, {os.getpid()}, shm_dir=str(tmp_path), udp_texts=[UDP_HEADER])[0] is False


def test_discovery_stays_here_only_with_localhost_and_nothing_that_names_peers(tmp_path):
    local = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    assert census.discovery_stays_here(local, str(tmp_path))
    assert not census.discovery_stays_here({}, str(tmp_path))  # the default range is the subnet
    assert not census.discovery_stays_here({"ROS_AUTOMATIC_DISCOVERY_RANGE": "SUBNET"}, str(tmp_path))
    for name, value in (
        ("ROS_STATIC_PEERS", "192.168.0.7"),
        ("ROS_DISCOVERY_SERVER", "10.0.0.1:11811"),
        ("FASTRTPS_DEFAULT_PROFILES_FILE", "/etc/fastdds.xml"),
        ("FASTDDS_DEFAULT_PROFILES_FILE", "/etc/fastdds.xml"),
    ):
        assert not census.discovery_stays_here({**local, name: value}, str(tmp_path)), name
    assert census.discovery_stays_here({**local, "ROS_STATIC_PEERS": ""}, str(tmp_path))
    (tmp_path / census.DEFAULT_PROFILE_FILE).write_text("<profiles/>")  # Fast DDS loads it from the cwd
    assert not census.discovery_stays_here(local, str(tmp_path))


def test_the_roll_call_is_moot_once_settled_if_nobody_else_was_ever_on_the_domain(tmp_path):
    """launcher.DomainWatch, the rule that ends the launcher's roll call before ROLL_CALL_S: only
    after the run is settled (t0 sent: a run whose processes come later is younger and gives way
    to this one's wiring), only if no look since the start saw anyone else (a run that was ending
    or starting meanwhile may still answer), only with its own port seen and discovery local."""
    from tractor_sim_ros.launcher import DomainWatch

    local = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    ports = census.domain_port_range(67)
    texts = [UDP_HEADER]

    def watch(environ=local):
        w = DomainWatch(67, environ=environ, shm_dir=str(tmp_path), udp_texts=texts)
        w.own_processes([])
        return w

    quiet = watch()
    assert not quiet.look()  # its participant not there yet: not settled either
    quiet.settle()
    assert not quiet.look()  # settled, but its own port not seen: the census cannot be read
    mine = _port_file(tmp_path, ports[0])
    with open(mine) as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)
        assert quiet.look() and quiet.moot and quiet.strangers == []

        early = watch()
        assert not early.look()  # alone, but its conductor has not claimed the domain yet
        early.settle()
        assert early.look()

        remote = watch({})  # discovery beyond this machine: runs elsewhere are not in the census
        remote.settle()
        assert not remote.look()

        ending = watch()  # another process on the domain once (a run ending, a user's node)
        other = _holder(_port_file(tmp_path, ports[1]), "-m", "tractor_sim_ros.nodes.executables", "engine")
        try:
            assert not ending.look()
        finally:
            other.kill()
            other.wait()
        t = time.monotonic()  # the kernel drops its lock: the domain is this run's alone again ...
        while census.domain_participants(67, str(tmp_path)).keys() != {ports[0]} and time.monotonic() - t < 5:
            time.sleep(0.05)
        assert census.domain_participants(67, str(tmp_path)).keys() == {ports[0]}
        ending.settle()
        assert not ending.look()  # ... but it was seen: the full window
        assert ending.strangers == [f"pid {other.pid} (port {ports[1]})"]

        hidden = watch()  # a participant without a port file (UDP only)
        texts.append(UDP_HEADER + "\n" + _udp_line(ports[0] + 2, 99999999))  # (each table has its header)
        hidden.settle()
        assert not hidden.look() and hidden.strangers == [f"udp port {ports[0] + 2}"]
        texts.pop()

    unreadable = DomainWatch(67, environ=local, shm_dir=str(tmp_path / "none"), udp_texts=texts)
    unreadable.settle()
    assert not unreadable.look() and unreadable.strangers[0].startswith("no census")


def test_the_roll_call_without_a_participant_of_its_own_takes_its_nodes_ports_as_proof(tmp_path):
    """launcher.DomainWatch when the launcher has no participant (the roll call asks DDS only once
    the census shows a stranger: RollCall._census_only): the census reads the transport in use if
    a look saw a port of one of the run's node processes (here a process of its own holding one),
    and stays proof after that node has ended (a run shorter than the window: it is settled only
    once its nodes are gone); a run whose nodes' ports were never seen keeps its full window."""
    from tractor_sim_ros.launcher import DomainWatch

    local = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST"}
    ports = census.domain_port_range(67)
    texts = [UDP_HEADER]
    node = _holder(_port_file(tmp_path, ports[0]), "-m", "tractor_sim_ros.nodes.executables", "engine")
    try:
        w = DomainWatch(67, environ=local, shm_dir=str(tmp_path), udp_texts=texts)
        assert not w.look() and w.strangers  # before the launcher knows its node: a stranger
        w = DomainWatch(67, environ=local, shm_dir=str(tmp_path), udp_texts=texts)
        w.own_processes([node.pid])
        assert not w.look() and w.own_port_seen and w.strangers == []  # its node's port: not settled yet
    finally:
        node.kill()
        node.wait()
    t = time.monotonic()  # the kernel drops the node's lock
    while census.domain_participants(67, str(tmp_path)) and time.monotonic() - t < 5:
        time.sleep(0.05)
    assert census.domain_participants(67, str(tmp_path)) == {}
    w.settle()
    assert w.look() and w.moot  # settled, nobody else ever seen, its node's port seen once
    never = DomainWatch(67, environ=local, shm_dir=str(tmp_path), udp_texts=texts)
    never.own_processes([node.pid])
    never.settle()
    assert not never.look() and not never.own_port_seen  # no port of its own ever seen: the full window


def test_a_node_host_and_its_launcher_are_the_run_of_the_nodes_it_forked(tmp_path):
    """The separate layout's tree (nodes.node_host): this process (the launcher) -> a host with
    the params file on its command line -> two nodes with it. A node's run: itself, the other
    node, the host and the launcher; not a process of the launcher's with another params file."""
    params, other = str(tmp_path / "run.yaml"), str(tmp_path / "other.yaml")
    node = "import time; time.sleep(30)"
    host_code = (
        "import subprocess, sys, time\n"
        f"kids = [subprocess.Popen([sys.executable, '-c', {node!r}, '--params-file', {params!r}]) for _ in range(2)]\n"
        "print(' '.join(str(k.pid) for k in kids), flush=True)\n"
        "time.sleep(30)\n"
    )
    argv = [sys.executable, "-c", host_code, "--host", "a", "b", "--params-file", params]
    host = subprocess.Popen(argv, stdout=subprocess.PIPE, text=True)
    stranger = subprocess.Popen([sys.executable, "-c", node, "--params-file", other])
    nodes: list[int] = []
    try:
        nodes += [int(x) for x in host.stdout.readline().split()]
        # Popen returns once the child's exec has closed its error pipe, a moment before the
        # kernel has set the new command line (/proc/PID/cmdline reads empty meanwhile, seen
        # once in 20 tries on this machine): the tree is the run's once every node shows its own
        deadline = time.monotonic() + 10.0
        while not all(census._cmdline(p)[1:2] == ["-c"] for p in nodes) and time.monotonic() < deadline:
            time.sleep(0.01)
        assert census.own_run_processes(nodes[0]) == {*nodes, host.pid, os.getpid()}
    finally:
        for pid in nodes:  # the host's children: not this process's to wait for
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
        for p in (host, stranger):
            p.kill()
            p.wait()


def _claim_of(pid, start_ticks, run_id, started_unix_s):
    """A claim file's record as census.write_claim writes it, for process ``pid``."""
    wiring = {"run_id": run_id, "conductor_pid": str(pid), "started_unix_s": repr(started_unix_s)}
    return {"domain": 67, "pid": pid, "start_ticks": start_ticks, "wiring": wiring}


def test_a_claim_refuses_a_younger_start_while_its_process_holds_a_participant(tmp_path):
    """A conductor's claim (census.write_claim: its wiring, its pid and process start time) is an
    older run's (census.older_claim) for a start that began after that run's conductor, while the
    claim's process lives with a participant on the domain (its port file locked, as Fast DDS
    holds it); never for the run itself, a start that began first (it does not give way), a dead
    process, a reused pid (another start time) or a process whose participant is gone."""
    import json

    claims, shm = tmp_path / "claims", tmp_path / "shm"
    shm.mkdir()
    ports = census.domain_port_range(67)
    path = census.write_claim(67, {"run_id": "rA", "started_unix_s": repr(1000.0)}, str(claims))
    assert path == census.claim_path(67, os.getpid(), str(claims)) and os.path.exists(path)
    record = json.loads(open(path).read())
    assert record["pid"] == os.getpid() and record["start_ticks"] == census.process_start_ticks(os.getpid())
    with open(_port_file(shm, ports[0])) as fh:
        look = dict(claims_dir=str(claims), shm_dir=str(shm))
        assert census.older_claim(67, "rB", 999.0, **look) is None  # not yet locked: no participant
        fcntl.flock(fh, fcntl.LOCK_EX)
        assert census.older_claim(67, "rB", 1001.0, **look)["run_id"] == "rA"  # began after rA
        assert census.older_claim(67, "rB", 999.0, **look) is None  # began before rA: rA gives way
        assert census.older_claim(67, "rA", 1001.0, **look) is None  # its own run
        assert census.older_claim(68, "rB", 1001.0, **look) is None  # another domain
        # the oldest of two claims; one of a reused pid (another start time) counts for nothing
        other = census.claim_path(67, 1, str(claims))
        with open(other, "w") as out:
            json.dump(_claim_of(1, census.process_start_ticks(1), "r0", 500.0), out)
        assert census.older_claim(67, "rB", 1001.0, **look)["run_id"] == "rA"  # pid 1: no participant
        with open(other, "w") as out:
            json.dump(_claim_of(os.getpid(), -1, "r0", 500.0), out)
        assert census.older_claim(67, "rB", 1001.0, **look)["run_id"] == "rA"
        with open(other, "w") as out:
            json.dump(_claim_of(os.getpid(), census.process_start_ticks(os.getpid()), "r0", 500.0), out)
        assert census.older_claim(67, "rB", 1001.0, **look)["run_id"] == "r0"
        # a claim of a process that has died
        dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"], capture_output=True, text=True)
        with open(other, "w") as out:
            json.dump(_claim_of(int(dead.stdout), 0, "r0", 500.0), out)
        assert census.older_claim(67, "rB", 1001.0, **look)["run_id"] == "rA"
        assert not os.path.exists(other)  # the dead process's claim: swept
    census.remove_claim(path)
    assert not os.path.exists(path)
    census.remove_claim(path)  # (gone already: nothing)
    census.remove_claim(None)
    # a directory that cannot be written: no claim, no error (discovery alone then, as before)
    blocked = tmp_path / "file"
    blocked.write_text("")
    assert census.write_claim(67, {"run_id": "rA"}, str(blocked / "claims")) is None
    assert census.older_claim(67, "rB", 1001.0, claims_dir=str(blocked / "claims"), shm_dir=str(shm)) is None


def test_a_node_is_refused_at_start_by_a_claim_only_once_that_run_has_sent_t0(tmp_path, monkeypatch):
    """nodes.census.claimed_elsewhere, before a node process imports anything heavy: a
    conductor is refused by an older run's claim at once (it never joins another run); a node
    of another role only by the claim of a run whose t0 (``t0_unix_s``, written at t0) came
    before the node's process began - a run's conductor sends t0 once all its nodes are ready,
    so such a node is none of them, as the tick it would take tells it - not by a run still
    starting (which may be its own, waiting for it)."""
    import time

    claims, shm = tmp_path / "claims", tmp_path / "shm"
    shm.mkdir()
    monkeypatch.setattr(census, "CLAIMS_DIR", str(claims))
    monkeypatch.setattr(census, "SHM_DIR", str(shm))
    monkeypatch.setenv("ROS_DOMAIN_ID", "69")
    started = time.time() - 60.0  # the running run's conductor, a minute ago
    wiring = {"run_id": "rA", "scenario": "plough_1d", "conductor_pid": str(os.getpid())}
    wiring["started_unix_s"] = repr(started)
    path = census.write_claim(69, wiring)
    now = time.monotonic()
    with open(_port_file(shm, census.domain_port_range(69)[0])) as fh:
        fcntl.flock(fh, fcntl.LOCK_EX)  # the conductor's participant (as Fast DDS holds it)
        line = census.claimed_elsewhere(["conductor"], now)
        assert line.startswith("another run is on ROS domain 69: run rA of scenario plough_1d"), line
        assert census.claimed_elsewhere(["engine"], now) == ""  # rA has not sent t0: it may be engine's run
        census.write_claim(69, wiring, t0_unix_s=time.time() - 1.0)
        assert census.claimed_elsewhere(["engine"], now).startswith("another run is on ROS domain 69: run rA")
        assert census.claimed_elsewhere(["engine"], now - 5.0) == ""  # began before that t0
    census.remove_claim(path)
    assert census.claimed_elsewhere(["conductor"], now) == ""
