"""The launcher's clean-up of Fast DDS shared-memory files never takes a live participant's port.

Fast DDS (the rmw of the PyPI rclpy) gives every participant, next to its domain's ports, a
listening port from one pool for the whole machine (``/dev/shm/fastrtps_port7000`` and up, the
lowest free number, whatever the ROS domain), and marks a live listener by a flock on the port's
``_el`` file. A port file removed under a live listener cuts it off from every process that
opens the port afterwards (that one creates a new file nobody reads): in a loaded suite, a node
of another run took the pool port a killed node had just left while that run's launcher was
still scanning /proc, and two of its nodes never got the t0 bus in 60 s. These tests build the
files Fast DDS builds (names and locks), with a lock held by another process, and hide that
process from the /proc scan, as a process that starts during the scan is hidden."""

import fcntl
import os
import subprocess
import sys
import time

import pytest

from tractor_sim_ros import launcher


def _port_files(tmp_path, number: int) -> dict[str, str]:
    base = str(tmp_path / f"fastrtps_port{number}")
    files = {"port": base, "el": base + "_el", "sem": str(tmp_path / f"sem.fastrtps_port{number}_mutex")}
    for path in files.values():
        with open(path, "w") as fh:
            fh.write("x")
    return files


def _holder(path: str, mode: int):
    """A process that holds a flock on ``path`` (as a live Fast DDS listener holds its ``_el``)."""
    code = (
        "import fcntl, os, sys, time\n"
        f"fd = os.open({path!r}, os.O_RDWR)\n"
        f"fcntl.flock(fd, {mode})\n"
        "print('locked', flush=True)\n"
        "time.sleep(60)\n"
    )
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "locked"
    return proc


@pytest.fixture
def in_tmp(tmp_path, monkeypatch):
    """remove_stale_shm on files under tmp_path, with a /proc scan that sees no process (the
    race: the listener opened the port after the scan passed it)."""
    monkeypatch.setattr(launcher, "SHM_DIR", str(tmp_path))
    monkeypatch.setattr(launcher, "shm_in_use", lambda exclude=(): set())
    monkeypatch.setattr(launcher, "shm_users", lambda exclude=(): {})
    return tmp_path


@pytest.mark.parametrize("mode", [fcntl.LOCK_EX, fcntl.LOCK_SH])
def test_a_port_whose_lock_a_living_process_holds_is_kept(in_tmp, mode):
    files = _port_files(in_tmp, 7003)
    holder = _holder(files["el"], mode)
    try:
        removed = launcher.remove_stale_shm(set(files.values()))
    finally:
        holder.kill()
        holder.wait()
    assert removed == [], removed
    assert all(os.path.exists(p) for p in files.values())


def test_a_port_whose_listener_died_is_removed(in_tmp):
    files = _port_files(in_tmp, 7004)
    holder = _holder(files["el"], fcntl.LOCK_EX)
    holder.kill()  # SIGKILL: the kernel drops its lock, the files stay (as a killed node leaves them)
    holder.wait()
    removed = launcher.remove_stale_shm(set(files.values()))
    assert sorted(removed) == sorted(files.values())
    assert not any(os.path.exists(p) for p in files.values())


def test_while_the_files_go_no_new_listener_can_take_the_port(in_tmp, monkeypatch):
    """The lock is held until the lock file itself is gone: a listener that tries to lock the
    port meanwhile fails (Fast DDS then takes the next port) instead of listening on a file that
    is removed under it."""
    files = _port_files(in_tmp, 7005)
    seen = []
    unlink = os.unlink

    def unlink_and_try(path):
        if path == files["port"]:  # a new listener, between the port file's removal and its lock's
            fd = os.open(files["el"], os.O_RDWR)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                seen.append("took the lock")
            except OSError:
                seen.append("refused")
            finally:
                os.close(fd)
        unlink(path)

    monkeypatch.setattr(launcher.os, "unlink", unlink_and_try)
    launcher.remove_stale_shm({files["port"]})
    assert seen == ["refused"]
    assert not os.path.exists(files["port"]) and not os.path.exists(files["el"])


@pytest.mark.ros
def test_the_pool_ports_are_shared_by_every_domain_on_the_machine():
    """Two participants on two ROS domains listen on two ports of the one 7000+ pool (the
    measurement behind this module: the pool is not per domain)."""
    code = (
        "import os, time, rclpy\n"
        "rclpy.init(); n = rclpy.create_node('pool_probe')\n"
        "d = '/proc/%d/fd/' % os.getpid()\n"
        "fds = []\n"
        "for f in os.listdir(d):\n"
        "    try: fds.append(os.readlink(d + f))\n"
        "    except OSError: pass\n"
        "print(' '.join(sorted(p for p in fds if p.endswith('_el') and 'port' in p)), flush=True)\n"
        "time.sleep(3)\n"
    )
    procs, ports = [], []
    try:
        for domain in ("230", "231"):
            env = dict(os.environ, ROS_DOMAIN_ID=domain, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
            procs.append(subprocess.Popen([sys.executable, "-c", code], env=env, stdout=subprocess.PIPE, text=True))
            time.sleep(0.2)
        ports = [p.stdout.readline().split() for p in procs]
    finally:
        for p in procs:
            p.kill()
            p.wait()
    numbers = [[int(os.path.basename(f)[len("fastrtps_port") : -len("_el")]) for f in fs] for fs in ports]
    # each listens on a port of its domain (the RTPS mapping, 7400 + 250 d + ...) and one of the pool
    for d, ns in zip((230, 231), numbers):
        assert [n for n in ns if 7400 + 250 * d <= n < 7400 + 250 * (d + 1)], ports
        assert len([n for n in ns if 7000 <= n < 7400]) == 1, ports
    pool = [n for ns in numbers for n in ns if 7000 <= n < 7400]
    assert pool[0] != pool[1], ports  # one pool: two numbers, whatever the domains


def _mapper(path: str):
    """A process that maps ``path`` (as a sender maps a port whose listener is gone, or a
    participant starting elsewhere looks at a pool port) without any lock, until its stdin closes."""
    code = (
        "import mmap, os, sys\n"
        f"fd = os.open({path!r}, os.O_RDWR)\n"
        "m = mmap.mmap(fd, 0)\n"
        "print('mapped', flush=True)\n"
        "sys.stdin.read()\n"
    )
    proc = subprocess.Popen([sys.executable, "-c", code], stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "mapped"
    return proc


@pytest.fixture
def in_tmp_seen(tmp_path, monkeypatch):
    """remove_stale_shm on files under tmp_path, with the real /proc scan (it sees the mappers)."""
    monkeypatch.setattr(launcher, "SHM_DIR", str(tmp_path))
    return tmp_path


def test_a_stale_port_a_process_still_maps_goes_once_that_process_has_exited(in_tmp_seen, monkeypatch):
    """No lock held (its listener is dead), but mapped: kept while mapped, removed on the next
    look once the mapper is gone, within ``wait_s``. The mapper exits at the first pause between
    two looks (the pause is where the clean-up waits), so no clock decides the outcome."""
    files = _port_files(in_tmp_seen, 7006)
    mapper = _mapper(files["port"])
    looks = []

    def pause(_s):  # between two looks: the mapper exits (its mapping goes with it)
        looks.append(all(os.path.exists(p) for p in files.values()))
        if mapper.poll() is None:
            mapper.stdin.close()
            mapper.wait()

    monkeypatch.setattr(launcher.time, "sleep", pause)
    try:
        removed = launcher.remove_stale_shm(set(files.values()), wait_s=60.0)
    finally:
        if mapper.poll() is None:
            mapper.kill()
            mapper.wait()
    assert looks == [True], looks  # the first look kept every file (mapped); one pause, then removed
    assert sorted(removed) == sorted(files.values())
    assert not any(os.path.exists(p) for p in files.values())


def test_a_stale_port_a_living_process_maps_is_left_when_the_wait_is_over(in_tmp_seen):
    files = _port_files(in_tmp_seen, 7007)
    mapper = _mapper(files["port"])
    try:
        removed = launcher.remove_stale_shm(set(files.values()), wait_s=0.0)
    finally:
        mapper.stdin.close()
        mapper.wait()
    assert removed == [], removed
    assert all(os.path.exists(p) for p in files.values())


def test_a_stale_port_only_the_excluded_process_maps_is_removed(in_tmp_seen):
    """The launcher does not count its own mappings (``exclude``): its roll call's participant is
    destroyed, but Fast DDS unmaps what it mapped of other participants' files only later."""
    import mmap

    files = _port_files(in_tmp_seen, 7008)
    fd = os.open(files["port"], os.O_RDWR)
    m = mmap.mmap(fd, 0)
    try:
        assert launcher.remove_stale_shm(set(files.values())) == []  # this process maps it: kept
        removed = launcher.remove_stale_shm(set(files.values()), exclude={os.getpid()})
    finally:
        m.close()
        os.close(fd)
    assert sorted(removed) == sorted(files.values())


def test_a_port_made_anew_under_a_name_there_at_the_start_is_the_runs(in_tmp, monkeypatch):
    """A name there before the run is not enough to keep a file: a node of the run that took over
    a dead listener's port (Fast DDS removes the old file and makes a new one under the same name)
    and was then killed before any snapshot leaves the new file, and the port's semaphore that
    Fast DDS opens again (the same file). Another user's stale files, untouched, stay."""
    taken = _port_files(in_tmp, 7009)
    untouched = _port_files(in_tmp, 7010)
    run = object.__new__(launcher.Launcher)  # only the clean-up's state: no run request needed
    run.children, run.host, run.roll_call, run.pids_at_start = [], None, None, set()
    run.shm_at_start = launcher._shm_identities()
    assert set(run.shm_at_start) == set(taken.values()) | set(untouched.values())
    for key in ("port", "el"):  # made anew by the run's node: a new file is written, then takes the name
        with open(taken[key] + ".new", "w") as fh:
            fh.write("y")
        os.replace(taken[key] + ".new", taken[key])
    removed = run._cleanup_shm()
    assert sorted(removed) == sorted(taken.values())
    assert all(os.path.exists(p) for p in untouched.values())


def test_a_port_the_roll_call_mapped_is_the_runs_even_under_its_old_name_and_inode(in_tmp):
    """The launcher's own participant (its roll call, the domain's first: participant 0) takes
    the domain's first port; a file left there by an earlier run, taken over as it is (same name,
    same inode), is the run's once the roll call was seen to map it."""
    taken = _port_files(in_tmp, 7011)
    untouched = _port_files(in_tmp, 7012)
    run = object.__new__(launcher.Launcher)
    run.children, run.host, run.pids_at_start = [], None, set()
    run.roll_call = type("SeenRollCall", (), {"shm": {taken["port"]}})()
    run.shm_at_start = launcher._shm_identities()  # nothing made anew: only the roll call's look names it
    removed = run._cleanup_shm()
    assert sorted(removed) == sorted(taken.values())
    assert all(os.path.exists(p) for p in untouched.values())


def test_a_stale_port_only_processes_older_than_the_run_map_is_left_without_waiting(in_tmp_seen, monkeypatch):
    """Another run's node that remembers a dead participant maps its files until it forgets it
    (its lease, 10 s and more): no wait for it (a refused launch is refused within 5 s), the
    files stay, as any file a living process maps."""
    files = _port_files(in_tmp_seen, 7013)
    mapper = _mapper(files["port"])

    def pause(_s):
        raise AssertionError("waited for a process older than the run")

    monkeypatch.setattr(launcher.time, "sleep", pause)
    try:
        removed = launcher.remove_stale_shm(set(files.values()), wait_s=60.0, older={mapper.pid})
    finally:
        mapper.stdin.close()
        mapper.wait()
    assert removed == [], removed
    assert all(os.path.exists(p) for p in files.values())
