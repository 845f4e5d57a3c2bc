"""``tractor-sim launch``: start the lockstep nodes, watch them, stop them, clean up.

* Default: every node in its own process; ``composed``: all nodes in one process.
* The separate layout's node processes are forked by one node host (:class:`NodeHost`,
  ``nodes.node_host``), which imports what they all need once; each node is then the process
  it would be on its own (its command line, its session, its exit code, rclpy in it), and
  the launcher watches it as its own child: the host reports each fork and exit on a pipe.
* Each node runs in its own process group (its own session) and gets SIGTERM if its parent
  dies (PR_SET_PDEATHSIG; the host's nodes when the host dies, the host and a composed process
  when the launcher dies), so no child outlives a run. DDS stays on this machine:
  ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST and a ROS_DOMAIN_ID are set for the children unless
  ``network`` is asked for (then the DDS environment is passed on untouched).
* On any failure or SIGINT/SIGTERM: SIGTERM to every child's group, SIGKILL after a grace
  period, wait, then remove the Fast DDS shared-memory files (/dev/shm/fastrtps_*,
  sem.fastrtps_*) that the children had mapped or open and that no living process still uses
  (a SIGKILLed process cannot remove its own).
* Exit codes: 0 done, 1 run failure, 2 bad input, 130 SIGINT, 143 SIGTERM.
"""

from __future__ import annotations

import contextlib
import ctypes
import functools
import glob
import importlib.util
import json
import logging
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field

from . import process_defaults
from .nodes.config import RUN_CODE_SUFFIX, T0_FILE
from .nodes.launch_plan import RunRequest

LOG = logging.getLogger(__name__)
#: the words before the launcher's lines on the command line's stderr (``cli.LINE_PREFIX``: the
#: record keeps them instead of the level's; tests and bench/fault_campaign.py read them)
LINE = {"line_prefix": "tractor-sim launch"}

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT, EXIT_SIGINT, EXIT_SIGTERM = 0, 1, 2, 130, 143
GRACE_S = 3.0
#: How long the node host may take to import and fork every node (~0.5 s on an idle machine)
HOST_FORK_S = 120.0
#: How long the launcher listens for another run's conductor on the domain (Fast DDS discovery of
#: a new participant on this machine: 20 ms to ~3 s, its announcement period, under load)
ROLL_CALL_S = 3.5
#: How often the roll call looks at its domain on this machine (nodes.census) while it listens [s]
CENSUS_EVERY_S = 0.05
SHM_DIR = "/dev/shm"
#: How long the clean-up waits for a stale Fast DDS file (its lock free) that a process still
#: maps to be unmapped: a participant starting on the machine looks at the pool's ports one by one
#: (Fast DDS's health check of a port: up to 1 s each) [s]
SHM_RETRY_S = 2.0
#: How long the clean-up waits beyond the stop's own waits for the run's processes to be gone [s]
REAP_S = 10.0
#: How often the launcher notes the shared-memory files each of its processes maps or holds open
#: (:func:`shm_files_of`, for the clean-up after a killed node) [s]: every 0.5 s until the first
#: tick, while the nodes make their participants, then every 2 s: a node opens its own files when
#: it makes its participant, and any file made later is a new one, which the clean-up finds
#: anyway (it appeared during the run). A look is ~3 ms of CPU a node (:func:`shm_files_of`),
#: 0.5 s apart about 5 % of a core for a separate launch's eight processes.
SHM_SNAPSHOT_START_S, SHM_SNAPSHOT_RUN_S = 0.5, 2.0
_SHM_NAME = re.compile(r"^(sem\.)?fastrtps_")
PACKAGE_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def choose_domain_id(env: dict) -> int:
    """The environment's ROS_DOMAIN_ID, 0 when unset — like every ROS tool, so that a second
    shell (ros2 topic echo, a user's node) sees the run. Private domains are for tests and for
    the runs of a sweep (``--domain-id``)."""
    text = env.get("ROS_DOMAIN_ID", "").strip()
    if not text:
        return 0
    if text.isdigit() and 0 <= int(text) <= 232:
        return int(text)
    from .cosim.errors import ConfigError

    raise ConfigError(f"ROS_DOMAIN_ID={text!r} is not a domain id (0..232)", file="environment", key="ROS_DOMAIN_ID")


def child_environment(base: dict, network: bool = False, domain_id: int | None = None) -> dict:
    """The environment of every child: loopback-only discovery and a domain, unless ``network``;
    the programs' defaults where ``base`` has no value of its own (:mod:`tractor_sim_ros.process_defaults`)."""
    env = dict(base)
    process_defaults.apply(env)
    if not network:
        env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
        env["ROS_DOMAIN_ID"] = str(choose_domain_id(base) if domain_id is None else domain_id)
    path = env.get("PYTHONPATH", "")
    if PACKAGE_ROOT not in path.split(os.pathsep):
        env["PYTHONPATH"] = PACKAGE_ROOT + (os.pathsep + path if path else "")
    env.setdefault("PYTHONUNBUFFERED", "1")
    return env


def write_params(path: str, data: dict) -> None:
    """A ROS params file (``{"/**": {"ros__parameters": {...}}, "/tractor/conductor": ...}``)."""
    from .nodes.launch_plan import dump_params_file

    with open(path, "w", encoding="utf-8") as fh:
        dump_params_file(data, fh)


def compile_package(package_dir: str = os.path.join(PACKAGE_ROOT, "tractor_sim_ros")) -> bool:
    """Write the package's bytecode next to its sources where it is missing or stale, as an
    installation does (``pip install``, colcon), so that no node compiles the package again:
    under ``PYTHONDONTWRITEBYTECODE=1`` (many container images; this project's development
    machine) Python reads cached bytecode but never writes it, and each node process compiled
    the ~60 modules it imports at every launch (docs/reference/speed.md). Only this package's
    own modules; nothing where its directory is not writable. True if it could check."""
    if not os.access(package_dir, os.W_OK):
        return False
    import compileall

    return bool(compileall.compile_dir(package_dir, quiet=2))


def _set_pdeathsig() -> None:  # runs in the child between fork and exec
    try:
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM, 0, 0, 0)  # PR_SET_PDEATHSIG
    except Exception:
        pass


def start_node_process(cmd: list[str], env: dict, **popen_kwargs) -> subprocess.Popen:
    """Start a node process (or the node host) as the launcher starts each: a session of its own
    (the launcher signals its group), SIGTERM when the launcher dies, no stdin."""
    return subprocess.Popen(
        cmd, env=env, start_new_session=True, preexec_fn=_set_pdeathsig, stdin=subprocess.DEVNULL, **popen_kwargs
    )


@functools.lru_cache(maxsize=4)
def _mapped_in(shm_dir: str) -> re.Pattern[bytes]:
    """A mapping's path in /proc/PID/maps that lies in ``shm_dir``: from the directory to the end
    of its line (made for the SHM_DIR of the call, as the open files' check reads it)."""
    return re.compile(re.escape(shm_dir.encode() + b"/") + rb"[^\n]*")


def shm_files_of(pid: int) -> set[str]:
    """Fast DDS shared-memory files a process has mapped or open. The maps are read whole and
    searched with one regular expression: a node's ~1,600 lines in ~3 ms of CPU, 2.5 ms of it the
    kernel writing them out, where reading them line by line took ~4 ms (the launcher looks at
    its processes as SHM_SNAPSHOT_START_S and SHM_SNAPSHOT_RUN_S say, and at every process on
    the machine at its clean-up: :func:`shm_users`)."""
    found: set[str] = set()
    try:
        with open(f"/proc/{pid}/maps", "rb") as fh:
            maps = fh.read()
        found.update(m.decode("utf-8", "replace").strip() for m in _mapped_in(SHM_DIR).findall(maps))
    except OSError:
        pass
    try:
        for fd in os.listdir(f"/proc/{pid}/fd"):
            try:
                target = os.readlink(f"/proc/{pid}/fd/{fd}")
            except OSError:
                continue
            if target.startswith(SHM_DIR + "/"):
                found.add(target)
    except OSError:
        pass
    out = {p for p in found if _SHM_NAME.match(os.path.basename(p))}
    for p in list(out):  # the named semaphore of a port segment
        sem = _port_semaphore(p)
        if sem is not None:
            out.add(sem)
    return out


def _port_semaphore(path: str) -> str | None:
    """The named semaphore Fast DDS keeps beside a port segment (``fastrtps_portN`` ->
    ``sem.fastrtps_portN_mutex``), None for any other file."""
    m = re.match(r"^fastrtps_(port\d+)$", os.path.basename(path))
    return os.path.join(SHM_DIR, f"sem.fastrtps_{m.group(1)}_mutex") if m else None


def _shm_files() -> set[str]:
    """Every Fast DDS shared-memory file (and its lock files) in /dev/shm now."""
    try:
        names = os.listdir(SHM_DIR)
    except OSError:
        return set()
    return {os.path.join(SHM_DIR, n) for n in names if _SHM_NAME.match(n)}


def _shm_identities() -> dict[str, tuple[int, int]]:
    """Every Fast DDS shared-memory file in /dev/shm now, with its identity (device, inode): a
    file removed and made again under the same name (Fast DDS makes a dead listener's port anew
    for the next participant that takes its number) is another file."""
    out = {}
    for path in _shm_files():
        with contextlib.suppress(OSError):
            st = os.stat(path)
            out[path] = (st.st_dev, st.st_ino)
    return out


def shm_users(exclude=()) -> dict[str, set[int]]:
    """Every Fast DDS shm file some living process maps or holds open, with those processes;
    the processes in ``exclude`` (pids) are not looked at."""
    users: dict[str, set[int]] = {}
    for d in glob.glob("/proc/[0-9]*"):
        pid = int(os.path.basename(d))
        if pid not in exclude:
            for f in shm_files_of(pid):
                users.setdefault(f, set()).add(pid)
    return users


def shm_in_use(exclude=()) -> set[str]:
    """Every Fast DDS shm file some living process maps or holds open (:func:`shm_users`)."""
    return set(shm_users(exclude))


def living_pids() -> set[int]:
    """The processes alive now."""
    return {int(os.path.basename(d)) for d in glob.glob("/proc/[0-9]*")}


def _take_locks(base: str) -> list[int] | None:
    """Fast DDS marks a live port listener or segment owner with a flock on ``<base>_el``
    (exclusive) or ``<base>_sl`` (shared), which the kernel drops when the process dies: both
    taken exclusively, without waiting. The open descriptors (held while the files go, so that no
    new listener takes the port meanwhile: its lock fails and Fast DDS takes the next port), or
    None when a living process holds one."""
    import fcntl

    fds: list[int] = []
    for lock in (base + "_el", base + "_sl"):
        try:
            fd = os.open(lock, os.O_RDONLY)
        except FileNotFoundError:
            continue
        except OSError:
            fd = -1
        try:
            if fd < 0:
                raise OSError(lock)
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            for f in fds + ([fd] if fd >= 0 else []):
                os.close(f)
            return None
        fds.append(fd)
    return fds


def remove_stale_shm(candidates: set[str], exclude=(), wait_s: float = 0.0, older=frozenset()) -> list[str]:
    """Remove the candidates (and their lock files, and a port's named semaphore) that no living
    process uses: none whose Fast DDS lock a living process holds (:func:`_take_locks`, taken
    until the files are gone: a live listener or segment owner) and none that a process maps or
    holds open (:func:`shm_users`, a scan of /proc that a process starting meanwhile escapes;
    the processes in ``exclude`` are not looked at: the launcher itself, whose roll call's
    participant is gone but whose Fast DDS unmaps what it mapped of other participants only
    later). The port numbers 7000 and up are one pool for every ROS domain on the machine (a new
    participant of any run takes the lowest free one, the number a killed node just left), so a
    port removed under a live listener cuts that listener off from every process that opens the
    port later (docs/explanation/lockstep.md).

    A candidate whose lock is free but that some process still maps has no owner left: a sender
    to a port whose listener was killed, or a participant starting anywhere on the machine that
    opens the pool's ports one by one to find a free one (for up to its health check, ~1 s). It
    is looked at again every 50 ms until it is unmapped (then removed), a process takes its lock
    (then kept), or ``wait_s`` is over (then left: a living process still maps it). Not when
    every process that maps it is in ``older`` (alive before the run started): another run's
    node that remembers a dead participant unmaps it only when it forgets it (its lease, 10 s and
    more), and waiting for it would delay every refused launch (refused within 5 s)."""
    removed: list[str] = []
    pending = set(candidates)
    deadline: float | None = None  # from the end of the first look (a look at /proc takes ~1 s under load)
    while pending:
        users = shm_users(exclude)
        mapped: set[str] = set()
        for path in sorted(pending):
            base = path[:-3] if path.endswith(("_el", "_sl")) else path
            m = re.match(r"^sem\.fastrtps_(port\d+)_mutex$", os.path.basename(path))
            if m:
                base = os.path.join(SHM_DIR, f"fastrtps_{m.group(1)}")
            sem = _port_semaphore(base)
            group = {base, base + "_el", base + "_sl", path, *([sem] if sem else [])}
            locks = _take_locks(base)
            if locks is None:  # a living owner: not stale
                continue
            try:
                mappers = set().union(*(users.get(f, set()) for f in group))
                if mappers:
                    if mappers - set(older):  # a process of the run, or one started since: it goes
                        mapped.add(path)
                    continue
                # the lock files last: while they stand (locked), no new process takes the port
                for p in (path, *([sem] if sem else []), base + "_sl", base + "_el") if path == base else (path,):
                    try:
                        os.unlink(p)
                        removed.append(p)
                    except OSError:  # gone already, or not ours to remove
                        pass
            finally:
                for fd in locks:
                    os.close(fd)
        pending = mapped
        if deadline is None:
            deadline = time.monotonic() + wait_s
        if pending and time.monotonic() < deadline:
            time.sleep(0.05)
        else:
            break
    return removed


def other_run(
    domain_id: int,
    own_run_id: str,
    wait_s: float = 0.6,
    stop=None,
    moot=None,
    seen: set[str] | None = None,
    claimed=None,
) -> dict | None:
    """The wiring (key -> value) of another run's conductor on ``domain_id``, if one answers
    within ``wait_s`` (its wiring is transient-local: discovery brings it to a new reader 0.1-4.6 s
    after it joins, nodes.census.CLAIMS_DIR); None if the domain is free (or ``stop``, a
    threading.Event, is set first, or ``moot``, a callable asked every ``CENSUS_EVERY_S``, says
    that nobody can answer: :class:`DomainWatch`; its participant then goes once the graph is
    quiet, :func:`_quiet_graph`, within ``wait_s``). ``claimed``, asked first and then every
    ``CENSUS_EVERY_S``: the wiring of an older run that claims the domain on this machine
    (nodes.census.older_claim), an answer without discovery. ``seen`` gets the Fast DDS files this
    process maps while its participant lives (its own ports, and what it mapped of the others'):
    files of the run, which its launcher's clean-up looks at."""
    if claimed is not None:
        claim = claimed()
        if claim is not None:  # no participant to start (nor to wait for)
            return claim
    import rclpy
    from diagnostic_msgs.msg import DiagnosticStatus
    from rclpy.executors import SingleThreadedExecutor

    from . import wire

    ctx = rclpy.context.Context()
    rclpy.init(context=ctx, domain_id=domain_id, signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    try:
        node = rclpy.create_node(
            "tractor_sim_roll_call",
            namespace=wire.NAMESPACE,
            context=ctx,
            start_parameter_services=False,
            enable_rosout=False,
        )
        found: list[dict] = []

        def on_wiring(msg):
            kv = {v.key: v.value for v in msg.values}
            if kv.get("run_id", "") != own_run_id:
                found.append(kv)

        if seen is not None:  # its own ports are mapped from here to its end
            seen |= shm_files_of(os.getpid())
        node.create_subscription(DiagnosticStatus, wire.WIRING_TOPIC, on_wiring, wire.qos(wire.LATCHED))
        executor = SingleThreadedExecutor(context=ctx)
        executor.add_node(node)
        end = next_look = time.monotonic() + wait_s

        def going_on() -> bool:
            return time.monotonic() < end and not (stop is not None and stop.is_set())

        if moot is not None or claimed is not None:
            next_look = time.monotonic()
        while not found and going_on():
            if time.monotonic() >= next_look:
                next_look = time.monotonic() + CENSUS_EVERY_S
                claim = claimed() if claimed is not None else None
                if claim is not None:
                    found.append(claim)
                    break
                if moot is not None and moot():
                    executor.spin_once(timeout_sec=0)  # a wiring DDS has taken already is an answer
                    answer = found[:1]  # (one coming later is a younger run's, which gives way)
                    _quiet_graph(node, executor, going_on)
                    found[:] = answer
                    break
            executor.spin_once(timeout_sec=0.02)
        if seen is not None:
            seen |= shm_files_of(os.getpid())
        executor.shutdown()
        node.destroy_node()
        return found[0] if found else None
    finally:
        rclpy.try_shutdown(context=ctx)


def _quiet_graph(node, executor, going_on) -> None:
    """Spin ``node`` until the ROS graph it sees holds no other node, twice 20 ms apart (or
    ``going_on()`` is false), so that its participant is destroyed while no discovery callback
    runs: Fast DDS 2.14 destroying a participant waits for the callbacks in flight in a loop that
    can starve them, holding the GIL, for minutes (eProsima/Fast-DDS#6513; a launcher spun 20
    minutes so, its roll call's participant destroyed as its run's nodes left), and nodes that
    leave are such callbacks."""
    quiet = 0
    while quiet < 2 and going_on():
        executor.spin_once(timeout_sec=0.02)
        alone = all(name == node.get_name() for name, _ns in node.get_node_names_and_namespaces())
        quiet = quiet + 1 if alone else 0


class DomainWatch:
    """The roll call's look at ROS domain ``domain_id`` on this machine (nodes.census: port files,
    locks and sockets, no discovery), every ``CENSUS_EVERY_S`` from the roll call's start. Its
    question is moot (:meth:`look` true) once this run is settled (:meth:`settle`: its conductor
    sent t0, or ended) if every look since the start showed no participant and no socket on the
    domain but those of this run's processes (``own``: this process, the launcher's node children
    and its node host's forks), a look made after the settling, a port of one of those processes
    seen at some look (so the census reads the transport they use: :attr:`own_port_seen`), and
    discovery stays on this machine (``nodes.census.discovery_stays_here``). Anything else keeps
    the full window: a stranger seen once (a user's node, a run starting or ending), a look that
    failed, no port of its own (another rmw or transport). Why no run the window would refuse
    this one for is then missed: docs/how-to/ros.md, the isolation section."""

    def __init__(self, domain_id: int, environ=os.environ, shm_dir: str | None = None, udp_texts=None):
        import threading

        from .nodes import census

        self.domain_id = domain_id
        self.own: set[int] = {os.getpid()}
        self.host: int | None = None  # the separate layout's node host (nodes.node_host)
        self.local = census.discovery_stays_here(environ)
        self.shm_dir = census.SHM_DIR if shm_dir is None else shm_dir
        self.udp_texts = udp_texts  # (None: the kernel's; tests give their own)
        self.strangers: list[str] = []  # what the first look that saw anyone else saw
        self.own_port_seen = False  # a look saw a port of this run's processes
        self.moot = False  # once a look has found the question moot
        self._settled = threading.Event()

    def own_processes(self, pids, host: int | None = None) -> None:
        """This run's node processes (the launcher's children, or its node host's), beside this
        one; ``host``: the node host, whose children are this run's too (while it forks them)."""
        self.own = {os.getpid(), *pids}
        if host is not None:
            self.host = host

    def settle(self) -> None:
        """This run's conductor has sent t0 (its claim is made) or has ended."""
        self._settled.set()

    def look(self) -> bool:
        """One look at the census; true when the question is moot (class doc)."""
        from .nodes import census

        settled = self._settled.is_set()  # before the census: a look after the settling decides
        try:  # seen: a port of this process, its node children or its host's forks
            seen, others = census.strangers_on_domain(
                self.domain_id,
                self.own,
                None,
                self.shm_dir,
                self.udp_texts,
                {self.host} if self.host else None,
                seen_by_own=True,
            )
        except OSError as exc:
            seen, others = False, [f"no census ({exc})"]
        if others and not self.strangers:
            self.strangers = others
        self.own_port_seen = self.own_port_seen or seen
        self.moot = settled and self.own_port_seen and self.local and not self.strangers
        return self.moot


class RollCall:
    """Asks, in a thread, whether another run's conductor holds ROS domain ``domain_id``: start
    it as early as possible (discovery under load takes up to ~3 s); ``refusal`` is then the
    reason to refuse this run, or "" (also when the question could not be asked: the conductor
    asks again itself). It listens ``ROLL_CALL_S`` (``wait_s``), or until the census shows that
    nobody can answer (``watch``, :class:`DomainWatch`: tell it the run's processes,
    :meth:`own_processes`, and when the run is settled, :meth:`settle`)."""

    def __init__(self, domain_id: int, run_id: str, wait_s: float | None = None):
        import threading

        from .nodes.census import other_run_message

        self.refusal = ""
        self.error = ""
        self.asked_dds = False  # whether its own DDS participant listened (a stranger was seen)
        self._stop = threading.Event()
        self.shm: set[str] = set()  # the Fast DDS files its participant was seen to map (other_run's seen)
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"  # DDS stays on this machine
        os.environ["ROS_DOMAIN_ID"] = str(domain_id)
        self.watch = DomainWatch(domain_id)
        began_unix_s = time.time()  # a run whose conductor started before this claims the domain first

        def older_claim():
            from .nodes.census import older_claim

            return older_claim(domain_id, run_id, began_unix_s)

        # the claims first, here (a file or two, no DDS): a run that holds the domain refuses
        # this one before its launcher starts a node (Launcher._run)
        try:
            claim = older_claim()
        except Exception:  # (unreadable claims: the thread asks again, then discovery decides)
            claim = None
        if claim is not None:
            self.refusal = other_run_message(claim, str(domain_id))

        def ask():
            if self.refusal:
                return
            end = time.monotonic() + (ROLL_CALL_S if wait_s is None else wait_s)
            try:
                # the census first: while it shows nobody but this run on the domain, nobody can
                # answer, and no participant of this process need ask (rclpy and a participant:
                # about 0.3 s of a short launch's CPU and wall, docs/how-to/ros.md)
                wiring = self._census_only(end, older_claim) if self.watch.local else None
                if wiring is None:  # a stranger seen (or discovery beyond this machine): ask DDS
                    self.asked_dds = True
                    wiring = other_run(
                        domain_id,
                        run_id,
                        max(0.0, end - time.monotonic()),
                        self._stop,
                        self.watch.look,
                        self.shm,
                        older_claim,
                    )
            except Exception as exc:
                self.error = f"roll call of ROS domain {domain_id} failed: {exc}"
                return
            self.refusal = other_run_message(wiring, str(domain_id)) if wiring else ""

        self.thread = threading.Thread(target=ask, name="roll-call", daemon=True)
        self.thread.start()

    def _census_only(self, end: float, claimed) -> dict | None:
        """The roll call without DDS, until monotonic ``end`` [s]: every ``CENSUS_EVERY_S`` the
        claims (``claimed``: an older run's wiring, the answer) and the census (:class:`DomainWatch`).
        {} once the question is moot, the window is over or the roll call is stopped (nobody
        answered: as a participant listening alone on the domain would have heard nothing); the
        claim's wiring; None as soon as a look shows anyone but this run on the domain (then a
        participant listens for the rest of the window, as before)."""
        while time.monotonic() < end and not self._stop.is_set():
            claim = claimed()
            if claim is not None:
                return claim
            if self.watch.look():
                return {}
            if self.watch.strangers:
                return None
            self._stop.wait(CENSUS_EVERY_S)
        return {}

    def done(self) -> bool:
        return not self.thread.is_alive()

    def own_processes(self, pids, host: int | None = None) -> None:
        """This run's node processes (:meth:`DomainWatch.own_processes`)."""
        self.watch.own_processes(pids, host)

    def settle(self) -> None:
        """This run's conductor sent t0 or ended (:meth:`DomainWatch.settle`)."""
        self.watch.settle()

    def stop(self) -> None:
        """End the question now and wait for the thread (its DDS participant must close before
        the process exits)."""
        self._stop.set()
        self.thread.join(timeout=5.0)


class NodeHost:
    """The separate layout's node host (``nodes.node_host``): one process that imports what every
    node needs once and forks the nodes, started like a node process was (a session of its own,
    SIGTERM when the launcher dies), reporting on a pipe each node it forked (``forked ROLE PID``)
    and each exit it reaped (``exited PID CODE``), or that it could not fork one (``failed WHY``).
    :meth:`process` gives a node's stand-in for its
    ``subprocess.Popen`` (:class:`HostedProcess`)."""

    def __init__(self, cmd: list[str], env: dict):
        from .nodes.node_host import REPORT_FD_ENV

        read_fd, write_fd = os.pipe()
        try:
            self.proc = start_node_process(cmd, {**env, REPORT_FD_ENV: str(write_fd)}, pass_fds=(write_fd,))
        except BaseException:
            os.close(read_fd)
            raise
        finally:
            os.close(write_fd)
        os.set_blocking(read_fd, False)
        self._fd: int | None = read_fd
        self._buffer = b""
        self.pids: dict[str, int] = {}  # role -> pid, as forked
        self.codes: dict[int, int] = {}  # pid -> exit code, as reaped
        self._pidfds: dict[int, int] = {}  # pid -> pidfd: whether a node lives once its host is gone
        self.failure = ""  # the host's ``failed`` line: it could not fork every node

    @property
    def pid(self) -> int:
        return self.proc.pid

    def pump(self) -> None:
        """Read what the host has written so far (never waits)."""
        while self._fd is not None:
            try:
                data = os.read(self._fd, 65536)
            except BlockingIOError:
                return
            if not data:  # the host is gone (or closed its end)
                os.close(self._fd)
                self._fd = None
                return
            self._buffer += data
            *lines, self._buffer = self._buffer.split(b"\n")
            for line in lines:
                self._take(line.decode(errors="replace").split())

    def _take(self, words: list[str]) -> None:
        if len(words) == 3 and words[0] == "forked" and words[2].isdigit():
            pid = int(words[2])
            self.pids[words[1]] = pid
            with contextlib.suppress(OSError, AttributeError):  # gone already: its exit line follows
                self._pidfds[pid] = os.pidfd_open(pid)
        elif words[:1] == ["failed"]:
            self.failure = " ".join(words[1:])
        elif len(words) == 3 and words[0] == "exited":
            with contextlib.suppress(ValueError):
                self.codes[int(words[1])] = int(words[2])

    def gone(self) -> bool:
        """The host has exited and said all it will say."""
        self.pump()
        return self._fd is None and self.proc.poll() is not None

    def wait_forked(self, roles: list[str], timeout_s: float, stop) -> str:
        """Wait until the host has forked every role: "" then, else why not (the host exited, it
        took over ``timeout_s``, or ``stop()`` became true)."""
        import select

        deadline = time.monotonic() + timeout_s
        while True:
            self.pump()
            if all(r in self.pids for r in roles):
                return ""
            if self.failure:
                return f"the node host (pid {self.pid}): {self.failure}"
            if self.gone():
                how = Launcher._describe(self.proc.returncode)
                return f"the node host (pid {self.pid}) {how} before it forked every node"
            if stop():
                return "stopped"
            left = deadline - time.monotonic()
            if left <= 0:
                return f"the node host (pid {self.pid}) did not fork every node within {timeout_s:g} s"
            if self._fd is not None:
                select.select([self._fd], [], [], min(0.05, left))
            else:
                time.sleep(min(0.02, left))

    def returncode_of(self, pid: int) -> int | None:
        """The exit code of node ``pid`` (Popen's: -N for signal N), None while it runs."""
        self.pump()
        if pid in self.codes:
            self._close_pidfd(pid)
            return self.codes[pid]
        if not self.gone():
            return None
        # the host died first (killed): its nodes got their parent-death signal, SIGTERM, and
        # their exit codes went to whoever reaped them; gone is gone
        if self._alive(pid):
            return None
        self.codes[pid] = -signal.SIGTERM
        self._close_pidfd(pid)
        return self.codes[pid]

    def _alive(self, pid: int) -> bool:
        fd = self._pidfds.get(pid)
        if fd is not None:
            import select

            return not select.select([fd], [], [], 0)[0]  # a pidfd reads ready once its process exits
        return Launcher._proc_state(pid) not in ("", "Z", "X")

    def _close_pidfd(self, pid: int) -> None:
        fd = self._pidfds.pop(pid, None)
        if fd is not None:
            os.close(fd)

    def process(self, role: str) -> HostedProcess:
        return HostedProcess(self, self.pids[role])

    def close(self) -> None:
        """Wait for the host (its nodes are gone: it exits), SIGKILL it after ``GRACE_S``, and
        close the pipe and the pidfds."""
        try:
            self.proc.wait(timeout=GRACE_S)
        except subprocess.TimeoutExpired:
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(self.proc.pid, signal.SIGKILL)
            with contextlib.suppress(subprocess.TimeoutExpired):
                self.proc.wait(timeout=5.0)
        self.pump()
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None
        for pid in list(self._pidfds):
            self._close_pidfd(pid)


class HostedProcess:
    """A node forked by the :class:`NodeHost`, as far as the launcher uses a ``subprocess.Popen``:
    ``pid``, ``returncode``, ``poll()``, ``wait(timeout)`` (the exit code as the host reaped it)."""

    def __init__(self, host: NodeHost, pid: int):
        self.host = host
        self.pid = pid
        self.returncode: int | None = None

    def poll(self) -> int | None:
        if self.returncode is None:
            self.returncode = self.host.returncode_of(self.pid)
        return self.returncode

    def wait(self, timeout: float | None = None) -> int:
        deadline = None if timeout is None else time.monotonic() + timeout
        while self.poll() is None:
            if deadline is not None and time.monotonic() >= deadline:
                raise subprocess.TimeoutExpired(f"node pid {self.pid}", timeout or 0.0)
            time.sleep(0.01)
        return self.returncode  # type: ignore[return-value]


@dataclass
class Child:
    name: str
    proc: subprocess.Popen | HostedProcess
    shm: set = field(default_factory=set)
    reported: bool = False

    @property
    def pid(self) -> int:
        return self.proc.pid


@dataclass
class LaunchResult:
    code: int
    results: dict | None
    message: str = ""
    pids: dict = field(default_factory=dict)


class Launcher:
    """Runs one :class:`~tractor_sim_ros.nodes.launch_plan.RunRequest` (what the run is: the
    scenario, its overrides, the layout, pacing, timeouts, outputs, the bag) as ROS 2 node
    processes and watches them (module doc). The keyword arguments say how it runs here: the
    DDS environment (``network``, ``domain_id``), its console (``quiet``, ``log``), the
    interpreter of the nodes (``python``), the roll call already asking (``roll_call``)."""

    def __init__(
        self,
        request: RunRequest,
        *,
        network: bool = False,
        domain_id: int | None = None,
        quiet: bool = False,
        log=None,
        python: str | None = None,
        roll_call: RollCall | None = None,
    ):
        self.request = request
        self.network = network
        self.domain_id = domain_id
        self.quiet = quiet
        self.sink = log  # None: the module's logger (Launcher.log)
        self.python = python or sys.executable
        self.run_id = request.run_id  # the plan's, once planned (a new one when the request has none)
        self.roll_call = roll_call
        self.run_domain: int | None = None  # the ROS domain its nodes run on, once started
        self.run_plan = None
        self.children: list[Child] = []
        self.host: NodeHost | None = None  # the separate layout's (nodes.node_host)
        self.shm_at_start: dict[str, tuple[int, int]] | None = None  # the Fast DDS files before the first child
        self.pids_at_start: set[int] = set()  # the processes alive then
        self._signal: list[int] = []

    def log(self, text: str, level: int = logging.INFO) -> None:
        """One line of the launcher: to the ``log`` callable it was given, else to the module's
        logger at ``level`` (the command line shows it as ``tractor-sim launch: text``)."""
        if self.sink is not None:
            self.sink(text)
        else:
            LOG.log(level, "%s", text, extra=LINE)

    # ------------------------------------------------------------------ set-up
    def _params(self, tmp: str):
        from .nodes.launch_plan import params_file_data

        self.run_plan = self.request.plan(tmp)
        self.run_id = self.run_plan.run_id
        os.makedirs(os.path.join(tmp, "stats"), exist_ok=True)
        path = os.path.join(tmp, "tractor_nodes.yaml")
        write_params(path, params_file_data(self.run_plan))
        return path

    def _commands(self, params: str) -> list[tuple[str, list[str]]]:
        base = [self.python, "-m", "tractor_sim_ros.nodes.executables"]
        # the nodes log start, stop and errors to /rosout (and their log files); the console is
        # the launcher's, which prints its own summary and each failure in one line
        ros = ["--ros-args", "-r", "__ns:=/tractor", "--params-file", params, "--disable-stdout-logs"]
        names = [n.name for n in self.run_plan.nodes]  # the conductor first
        if self.request.composed:
            # a recorder of its own (--recorder-process) beside the composed process: an observer
            # subscribing over DDS (recorder_host own) as in the separate layout
            own = [n for n in names if n == "recorder"]
            composed = [("composed", base + [n for n in names if n not in own] + ros)]
            return composed + [(n, base + [n] + ros) for n in own]
        return [(name, base + [name] + ros) for name in names]

    def _host_command(self, commands: list[tuple[str, list[str]]]) -> list[str]:
        """The node host's command line: a node's, with ``--host`` and every role (the census
        reads its params file and its ``conductor``: nodes.census; each node it forks takes its
        own command line, nodes.node_host)."""
        first = commands[0][1]
        i = first.index("--ros-args")
        from .nodes.node_host import HOST_OPTION

        return first[: i - 1] + [HOST_OPTION] + [name for name, _ in commands] + first[i:]

    # ------------------------------------------------------------------ process management
    def _on_signal(self, signum, _frame):
        self._signal.append(signum)

    def _snapshot_shm(self) -> None:
        for c in self.children:
            if c.proc.poll() is None:
                c.shm |= shm_files_of(c.pid)

    def _kill_now(self) -> None:
        self._snapshot_shm()
        for c in self.children:
            with contextlib.suppress(ProcessLookupError, PermissionError):
                os.killpg(c.pid, signal.SIGKILL)

    def _stop_all(self) -> None:
        alive = [c for c in self.children if c.proc.poll() is None]
        self._snapshot_shm()
        for c in alive:
            try:
                os.killpg(c.pid, signal.SIGTERM)
                # a stopped (SIGSTOP) process handles its pending SIGTERM only once continued: a
                # stopped conductor then writes its partial results and closes its bag
                os.killpg(c.pid, signal.SIGCONT)
            except (ProcessLookupError, PermissionError):
                pass
        deadline = time.monotonic() + GRACE_S
        while time.monotonic() < deadline and any(c.proc.poll() is None for c in alive):
            time.sleep(0.02)
        for c in self.children:
            try:  # the whole group: the child and any grandchild
                os.killpg(c.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                pass
        for c in self.children:
            try:
                c.proc.wait(timeout=5.0)
            except subprocess.TimeoutExpired:
                pass
        if self.host is not None:  # its nodes gone, it exits (SIGKILLed after a grace period)
            self.host.close()

    def _await_reaped(self) -> None:
        """Wait, up to ``REAP_S``, until every process of the run is gone (reaped, by this process
        or by the node host): a SIGKILLed process maps its files until the kernel has torn it
        down, which takes seconds on a loaded core, and the clean-up leaves a mapped file."""
        procs = [c.proc for c in self.children] + ([self.host.proc] if self.host is not None else [])
        deadline = time.monotonic() + REAP_S
        while any(p.poll() is None for p in procs) and time.monotonic() < deadline:
            time.sleep(0.02)

    def _cleanup_shm(self) -> list[str]:
        self._await_reaped()
        candidates: set[str] = set()
        for c in self.children:
            candidates |= c.shm
        # and the roll call's (its participant in this process: the domain's first, whose port a
        # file left by an earlier run may be, taken over under the same name and inode)
        if self.roll_call is not None:
            candidates |= self.roll_call.shm
        # and every Fast DDS file that appeared during the run, or was made anew under a name that
        # was there at the start (a dead listener's port, taken over), and no living process uses:
        # a node killed between two snapshots leaves files no snapshot saw (remove_stale_shm keeps
        # any in use)
        if self.shm_at_start is not None:
            candidates |= {f for f, ident in _shm_identities().items() if self.shm_at_start.get(f) != ident}
        return remove_stale_shm(candidates, exclude={os.getpid()}, wait_s=SHM_RETRY_S, older=self.pids_at_start)

    def _remove_claims(self) -> None:
        """The claim files of this run's processes (nodes.census.write_claim) once they are gone:
        a conductor removes its own when its run ends; one killed (a fault, a hung teardown
        SIGKILLed) cannot."""
        from .nodes.census import claim_path, remove_claim

        if self.run_domain is None:  # (stopped before its nodes started)
            return
        pids = [c.pid for c in self.children] + ([self.host.pid] if self.host is not None else [])
        for pid in pids:
            remove_claim(claim_path(self.run_domain, pid))

    @staticmethod
    def _proc_state(pid: int) -> str:
        """The process's state letter in /proc/PID/stat (``T``: stopped by a signal, ``t``:
        stopped by a tracer; ``R``, ``S``, ``D``, ``Z``...), "" when it is gone."""
        from .nodes.census import stat_fields

        fields = stat_fields(pid)  # field 3: the state
        return fields[0] if fields else ""

    @staticmethod
    def _describe(rc: int) -> str:
        if rc < 0:
            try:
                return f"killed by {signal.Signals(-rc).name}"
            except ValueError:
                return f"killed by signal {-rc}"
        return f"exited with code {rc}"

    def run(self) -> LaunchResult:
        tmp = tempfile.mkdtemp(prefix="tractor-launch-")
        old = {s: signal.signal(s, self._on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
        try:
            return self._run(tmp)
        finally:
            if self.roll_call is not None:
                self.roll_call.stop()
            self._stop_all()
            removed = self._cleanup_shm()
            if removed and not self.quiet:
                self.log(f"removed {len(removed)} stale shared-memory file(s) of stopped nodes")
            self._remove_claims()
            for s, h in old.items():
                signal.signal(s, h)
            shutil.rmtree(tmp, ignore_errors=True)

    def _run(self, tmp: str) -> LaunchResult:
        if self.roll_call is not None and self.roll_call.done() and self.roll_call.refusal:
            # refused by a claim of the domain on this machine before any node was started
            self.log(f"refused: {self.roll_call.refusal}", logging.ERROR)
            return LaunchResult(EXIT_FAILED, None, self.roll_call.refusal, {})
        compile_package()  # before any node imports the package
        params = self._params(tmp)
        self.shm_at_start = _shm_identities()
        self.pids_at_start = living_pids()
        env = child_environment(os.environ, self.network, self.domain_id)
        self.run_domain = int(env.get("ROS_DOMAIN_ID") or 0)  # (its nodes' claims: _remove_claims)
        self.launched = time.monotonic()
        commands = self._commands(params)
        if self.request.composed:
            for name, cmd in commands:
                self.children.append(Child(name, start_node_process(cmd, env)))
        else:  # one process imports, then forks every node (nodes.node_host)
            self.host = NodeHost(self._host_command(commands), env)
        # while the nodes start (seconds), ask whether another run holds the domain: if so, stop
        # them before any of them has published a thing (the conductor asks too, and keeps
        # listening: the later of two runs gives way)
        if self.roll_call is None and not self.network:
            self.roll_call = RollCall(int(env["ROS_DOMAIN_ID"]), self.run_id)
        roll_call = self.roll_call
        if roll_call is not None and self.host is not None:  # the nodes it forks are this run's
            roll_call.own_processes([self.host.pid], host=self.host.pid)
        if self.host is not None:
            why = self.host.wait_forked([n for n, _ in commands], HOST_FORK_S, lambda: bool(self._signal))
            self.children = [Child(n, self.host.process(n)) for n, _ in commands if n in self.host.pids]
            if why:
                pids = {c.name: c.pid for c in self.children} | {"host": self.host.pid}
                if self._signal:
                    signum = self._signal[0]
                    self.log(f"{signal.Signals(signum).name}: stopping every node", logging.WARNING)
                    code = EXIT_SIGINT if signum == signal.SIGINT else EXIT_SIGTERM
                    return LaunchResult(code, None, f"stopped by {signal.Signals(signum).name}", pids)
                self.log(f"{why}: stopping every node", logging.ERROR)
                return LaunchResult(EXIT_FAILED, None, why, pids)
        pids = {c.name: c.pid for c in self.children}
        if roll_call is not None:
            roll_call.own_processes([*pids.values(), *([self.host.pid] if self.host is not None else [])])
        where = (
            "network discovery (environment untouched)"
            if self.network
            else f"ROS_DOMAIN_ID={env['ROS_DOMAIN_ID']}, discovery LOCALHOST"
        )
        if not self.quiet:
            self.log(
                f"{'composed' if self.request.composed else 'separate processes'}, {where}; "
                + ", ".join(f"{n} pid {p}" for n, p in pids.items())
                + (f"; forked by their node host pid {self.host.pid}" if self.host is not None else "")
                + (f"; left out (external): {', '.join(self.request.without)}" if self.request.without else "")
            )
            views_on = (
                self.request.views_rate_hz > 0
                if self.request.views_every_ticks < 0
                else self.request.views_every_ticks > 0
            )
            if views_on and importlib.util.find_spec("tf2_msgs") is None:
                # the nodes run this Python: said here, where the user reads (docs/how-to/ros.md)
                self.log(
                    "no live /tf and /tf_static: tf2_msgs is not importable (the PyPI wheels lack it); "
                    "they are in the bag (--bag). For live /tf, source a ROS 2 Jazzy installation "
                    "(apt: ros-jazzy-tf2-msgs) before starting"
                )
        conductor = self.children[0]
        t0_file = os.path.join(tmp, "stats", T0_FILE)
        started: float | None = None  # monotonic time of t0, once the conductor has published it
        failed_at: float | None = None
        # the conductor names a silent node after its timeout, then shuts down (status delivery up to
        # 1 s, DDS teardown): give it that long before concluding it is stuck too
        wait_for_conductor = (self.request.timeout_s if self.request.timeout_s > 0 else 0.0) + 5.0
        # a conductor stopped (SIGSTOP) this long is a silent node: the run's --timeout (5 s without one)
        stopped_for = self.request.timeout_s if self.request.timeout_s > 0 else 5.0
        stopped_since: float | None = None
        host_reported = self.host is None
        next_snapshot = time.monotonic() + 0.3
        while True:
            if roll_call is not None and roll_call.done():
                if roll_call.error and not self.quiet:
                    self.log(roll_call.error, logging.WARNING)
                if roll_call.refusal:
                    self.log(f"refused: {roll_call.refusal}", logging.ERROR)
                    self._kill_now()  # still starting: nothing to close, nothing published
                    return LaunchResult(EXIT_FAILED, None, roll_call.refusal, pids)
                roll_call = None
            if self._signal:
                signum = self._signal[0]
                self.log(f"{signal.Signals(signum).name}: stopping every node", logging.WARNING)
                return LaunchResult(
                    EXIT_SIGINT if signum == signal.SIGINT else EXIT_SIGTERM,
                    None,
                    f"stopped by {signal.Signals(signum).name}",
                    pids,
                )
            now = time.monotonic()
            if not host_reported and self.host is not None and self.host.proc.poll() not in (None, 0):
                # killed: its nodes stop on their parent-death signal, and are named as they go
                host_reported = True
                self.log(
                    f"the node host (pid {self.host.pid}) {self._describe(self.host.proc.returncode)}: "
                    "its nodes get SIGTERM (their parent-death signal)",
                    logging.ERROR,
                )
            if now >= next_snapshot:
                self._snapshot_shm()
                next_snapshot = now + (SHM_SNAPSHOT_START_S if started is None else SHM_SNAPSHOT_RUN_S)
            if started is None:
                started = self._read_t0(t0_file)
                if started is not None and roll_call is not None:
                    roll_call.settle()  # the conductor has claimed the domain
                if started is not None and not self.quiet:
                    self.log(f"first tick after {started - self.launched:.2f} s (start-up)")
            rc = conductor.proc.poll()
            if rc is not None:
                if rc == 0:  # the others end after the conductor's done (composed: a recorder of its own, if any)
                    self._await_participants()
                done = self._conductor_done(rc, tmp, pids, started is not None or self._read_t0(t0_file) is not None)
                return self._refused_after_the_run(done, roll_call, pids)
            state = self._proc_state(conductor.pid)
            if state in ("T", "t"):
                stopped_since = now if stopped_since is None else stopped_since
                if now - stopped_since >= stopped_for:
                    started = started if started is not None else self._read_t0(t0_file)
                    what = (
                        f"{conductor.name} (pid {conductor.pid}) stopped (SIGSTOP, state {state} for "
                        f"{now - stopped_since:.1f} s){self._about_t(started, stopped_since)}"
                    )
                    self.log(f"{what}: stopping every node", logging.ERROR)
                    return self._conductor_lost(tmp, pids, started, what)
            else:
                stopped_since = None
            for c in self.children[1:]:
                rc = c.proc.poll()
                if rc is not None and rc != 0 and not c.reported:
                    c.reported = True
                    # exit 1: stopped after the conductor's error (or said why itself and told the
                    # conductor): before t0 too, the conductor names the cause; not this node
                    if started is None and self._read_t0(t0_file) is None and rc != EXIT_FAILED:
                        # before t0 nobody waits for a dead node: stop now and name it
                        if rc == EXIT_BAD_INPUT:
                            return LaunchResult(EXIT_BAD_INPUT, None, f"node {c.name} rejected its parameters", pids)
                        what = self._describe(rc).replace("killed by ", "")
                        self.log(
                            f"{c.name} (pid {c.pid}) died during start-up ({what}): stopping every node", logging.ERROR
                        )
                        return LaunchResult(EXIT_FAILED, None, f"{c.name} died during start-up ({what})", pids)
                    if rc == EXIT_FAILED:  # stopped after the conductor's error, or said why itself
                        if failed_at is None:
                            failed_at = now
                        continue
                    self.log(f"node {c.name} (pid {c.pid}) {self._describe(rc)} during the run", logging.ERROR)
                    if rc == EXIT_BAD_INPUT:
                        return LaunchResult(EXIT_BAD_INPUT, None, f"node {c.name} rejected its parameters", pids)
                    if failed_at is None:
                        failed_at = now
            if failed_at is not None and now - failed_at > wait_for_conductor:
                # no node died: the conductor lives but did not end the run after a node stopped
                started = started if started is not None else self._read_t0(t0_file)
                what = (
                    f"{conductor.name} (pid {conductor.pid}) made no progress for {now - failed_at:.1f} s after "
                    f"a node stopped (state {state or '?'}){self._about_t(started, failed_at)}"
                )
                self.log(f"{what}: stopping every node", logging.ERROR)
                return self._conductor_lost(tmp, pids, started, what)
            time.sleep(0.02)

    @staticmethod
    def _read_t0(path: str) -> float | None:
        try:
            with open(path, encoding="utf-8") as fh:
                return float(fh.read())
        except (OSError, ValueError):
            return None

    def _await_participants(self) -> None:
        deadline = time.monotonic() + GRACE_S + 2.0
        next_snapshot = 0.0
        while time.monotonic() < deadline and any(c.proc.poll() is None for c in self.children[1:]):
            if time.monotonic() >= next_snapshot:  # each 0.5 s, as at the start (SHM_SNAPSHOT_START_S)
                self._snapshot_shm()
                next_snapshot = time.monotonic() + SHM_SNAPSHOT_START_S
            time.sleep(0.02)

    @staticmethod
    def _run_code(tmp: str, role: str) -> int | None:
        """The exit code the process whose first role is ``role`` ended its run with, as it wrote
        it before the middleware's teardown (nodes.config.RUN_CODE_SUFFIX), or None."""
        for path in glob.glob(os.path.join(tmp, "stats", role + "*" + RUN_CODE_SUFFIX)):
            try:
                with open(path, encoding="utf-8") as fh:
                    return int(fh.read().strip())
            except (OSError, ValueError):
                return None
        return None

    def _hung_after_its_run(self, child, role: str, rc: int | None, tmp: str, what: str) -> bool:
        """True, with one warning, when ``child`` (whose process's first role is ``role``: the
        composed process's is the conductor) ended its run with code 0 and then hung in the
        middleware's teardown holding the GIL (Fast DDS 2.14.5, docs/explanation/lockstep.md
        "End"): faulthandler ends such a process with exit 1 (``rc``), or it is still in the
        teardown (``rc`` None). Its run, and ``what`` it made, are complete."""
        if rc not in (None, EXIT_FAILED) or self._run_code(tmp, role) != EXIT_OK:
            return False
        state = "was ended after its stacks were written (exit 1)" if rc is not None else "is still in it"
        self.log(
            f"{child.name} (pid {child.pid}) ended its run with exit code 0, then hung in the middleware's "
            f"teardown and {state}: {what} complete",
            logging.WARNING,
        )
        return True

    @staticmethod
    def _read_results(tmp: str) -> dict | None:
        try:
            with open(os.path.join(tmp, "results.json"), encoding="utf-8") as fh:
                return json.load(fh)
        except (OSError, ValueError):
            return None

    def _refused_after_the_run(self, done: LaunchResult, roll_call: RollCall | None, pids: dict) -> LaunchResult:
        """A run shorter than the roll call's window (``ROLL_CALL_S``: discovery under load takes
        seconds) ended before the question was answered: wait for the answer (bounded by the
        window; at once when the census shows that nobody can answer, :class:`DomainWatch`), and
        if another run held the domain, this run failed - its nodes may have taken that run's
        messages for their own - whatever its conductor reported."""
        if roll_call is None:
            return done
        roll_call.settle()
        roll_call.thread.join(timeout=ROLL_CALL_S + 5.0)
        if not roll_call.refusal:
            return done
        self.log(f"refused: {roll_call.refusal}", logging.ERROR)
        results = done.results
        if results is not None:
            results["status"] = "failed"
            results["reason"] = f"refused: {roll_call.refusal}"
        return LaunchResult(EXIT_FAILED, results, roll_call.refusal, pids)

    def _about_t(self, started: float | None, when: float) -> str:
        """The words ``at about t = ... s``: the simulated time at monotonic ``when`` [s] of a paced
        run, t = (when - t0) x rtf, at most the duration (an upper bound: a run behind its pace is
        earlier); "" when unpaced or before t0 (the JSON says the last tick)."""
        if started is None or self.request.rtf <= 0:
            return ""
        t = max(0.0, (when - started) * self.request.rtf)
        if self.request.duration_s:
            t = min(t, self.request.duration_s)
        return f" at about t = {t:.2f} s (by its pace: wall time since t0 x rtf {self.request.rtf:g})"

    def _conductor_lost(self, tmp: str, pids: dict, started: float | None, what: str) -> LaunchResult:
        """The conductor killed by a signal or stopped (``what`` names it): stop every node now
        (SIGTERM+SIGCONT, then SIGKILL), then the run's ``--json`` results (status failed, the
        reason ``what``) - the conductor's own when it wrote them on SIGTERM, else the launcher's
        from the bag (:meth:`_results_from_bag`) - and exit 1."""
        self._stop_all()
        results = self._read_results(tmp)
        end = None
        if results is not None:  # a stopped conductor, continued with SIGTERM, wrote its partial results
            if results.get("reason"):
                results["conductor_reason"] = results["reason"]
            results.pop("t0_monotonic_s", None)
            if results.get("duration_s") is not None:
                end = f"its last completed tick t = {results['duration_s']:.2f} s"
        else:
            results = self._results_from_bag(tmp, started, what)
            if results.get("duration_s") is not None:
                end = f"its bag holds the ticks to t = {results['duration_s']:.2f} s (flushed every simulated second)"
        reason = f"{what}; {end}" if end else what
        results.update(status="failed", reason=reason)
        return LaunchResult(EXIT_FAILED, results, reason, pids)

    def _results_from_bag(self, tmp: str, started: float | None, reason: str) -> dict:
        """The results of a run whose conductor wrote none (killed): what the launcher knows (the
        scenario, the mode, the ticks its participants' stats say) and, when the run has a bag,
        the declared results and the ``--timeseries`` CSV computed from the bag's ticks
        (``wire.bag.read_series``, then ``cosim.master.finish_run`` as the conductor does: the
        same columns); without a bag, ``timeseries`` says why there is no CSV."""
        import numpy as np

        from .cosim.errors import ConfigError
        from .cosim.io import write_timeseries_csv
        from .cosim.master import finish_run
        from .cosim.metrics import TimeSeries
        from .plants import load_scenario

        mode = self.request.mode
        wall = time.monotonic() - started if started is not None else 0.0
        info: dict = {"mode": mode, "run_id": self.run_id, "results_by": "launcher (the conductor wrote none)"}
        ticks = []
        for path in glob.glob(os.path.join(tmp, "stats", "*.json")):  # the participants' at their exit
            with contextlib.suppress(OSError, ValueError, KeyError), open(path, encoding="utf-8") as fh:
                ticks.append(int(json.load(fh)["ticks"]))
        if ticks:
            info["ticks"] = max(ticks)
        try:
            scenario = load_scenario(
                self.request.scenario_path, self.request.overrides, self.request.duration_s or None
            )
        except Exception as exc:  # loaded once already by the command: not expected
            return {"status": "failed", "reason": reason, **info, "timeseries": f"none: {exc}"}
        info.update(scenario=scenario.name, step_s=scenario.step_s, variants=scenario.variants)
        if not self.request.bag_path:
            why = "none: no --bag, the time series lived in the conductor"
            return {"status": "failed", "reason": reason, "duration_s": None, **info, "timeseries": why}
        from .wire.bag import read_series

        try:
            series, _ = read_series(self.request.bag_path)
        except ConfigError as exc:
            return {"status": "failed", "reason": reason, "duration_s": None, **info, "timeseries": f"none: {exc}"}
        signals = scenario.logged_signals()
        log = TimeSeries(len(series["t_s"]) - 1, signals)
        # t_k = k H as the conductor logs it (the bag's stamps are integer nanoseconds: t_k rounded)
        log.t[:] = np.rint(series["t_s"] / scenario.step_s) * scenario.step_s
        for j, name in enumerate(signals):
            if name in series:
                log.data[:, j] = series[name]
        log.rows = len(series["t_s"])
        out = finish_run(scenario, log, wall, mode, failure=reason)
        results = dict(out.results)
        results.update(info, ticks=log.rows - 1, bag=self.request.bag_path)
        results["timeseries"] = "from the bag (the conductor's last flushed tick)"
        if self.request.timeseries_csv:
            write_timeseries_csv(self.request.timeseries_csv, out.series)
        return results

    def _conductor_done(self, rc: int, tmp: str, pids: dict, started: bool) -> LaunchResult:
        if self._hung_after_its_run(self.children[0], "conductor", rc, tmp, "the run is"):
            rc = EXIT_OK
        if rc != 0:
            code = EXIT_BAD_INPUT if rc == EXIT_BAD_INPUT else EXIT_FAILED
            if rc < 0:
                when = "during the run" if started else "during start-up"
                self.log(
                    f"{self.children[0].name} (pid {self.children[0].pid}) {self._describe(rc)} {when}", logging.ERROR
                )
                if started and self._read_results(tmp) is None:  # it wrote nothing: the launcher does
                    t0 = self._read_t0(os.path.join(tmp, "stats", T0_FILE))
                    what = (
                        f"{self.children[0].name} (pid {self.children[0].pid}) {self._describe(rc)} "
                        f"during the run{self._about_t(t0, time.monotonic())}"
                    )
                    return self._conductor_lost(tmp, pids, t0, what)
            partial = self._read_results(tmp)  # a failed run's results up to its last tick, if written
            reason = (partial or {}).get("reason")
            return LaunchResult(code, partial, f"the run failed: {reason}" if reason else "the run failed", pids)
        recorder = next((c for c in self.children if c.name == "recorder"), None)
        recorder_rc = recorder.proc.poll() if recorder is not None else 0
        if recorder_rc != 0 and not self._hung_after_its_run(
            recorder, "recorder", recorder_rc, tmp, "its bag is closed and"
        ):
            state = "still running" if recorder_rc is None else self._describe(recorder_rc)
            return LaunchResult(EXIT_FAILED, None, f"the recorder {state}: the bag may be incomplete", pids)
        results = self._read_results(tmp)
        if results is None:
            return LaunchResult(EXIT_FAILED, None, "the conductor wrote no results", pids)
        cpu, env_seen, per_process, profiles, phases, compiled = 0.0, {}, {}, {}, {}, {}
        for path in glob.glob(os.path.join(tmp, "stats", "*.json")):
            with open(path, encoding="utf-8") as fh:
                st = json.load(fh)
            cpu += st["cpu_s"]
            env_seen["+".join(st["nodes"])] = st["env"]
            per_process["+".join(st["nodes"])] = st["cpu_s"]
            if "compiled_steps" in st:  # a composed process: what stepped through its kernel
                compiled["+".join(st["nodes"])] = st["compiled_steps"]
            if "profile" in st:  # TRACTOR_SIM_PROFILE_TICKS (nodes.profile): phase sums [s]
                profiles["+".join(st["nodes"])] = st["profile"]
            if "startup_monotonic_s" in st:  # nodes.executables.STARTUP_PHASES, from the nodes' start
                phases["+".join(st["nodes"])] = {
                    k: v - self.launched for k, v in st["startup_monotonic_s"].items() if v is not None
                }
        ticks = results.get("ticks", 0)
        t0 = results.pop("t0_monotonic_s", None)
        if t0 is not None:
            results["startup_s"] = t0 - self.launched  # the nodes' start -> first tick
            from .nodes.census import process_start_monotonic

            started = process_start_monotonic()
            if started is not None:  # the command's start (the interpreter's) -> first tick
                results["startup_command_s"] = t0 - started
        results["cpu_s"] = cpu
        results["cpu_per_tick_s"] = cpu / ticks if ticks else 0.0
        results["processes"] = len(self.children)
        results["cpu_s_per_process"] = per_process
        results["child_environment"] = env_seen
        if compiled:
            results["compiled_steps"] = compiled
        if profiles:
            results["profile_ticks"] = profiles
        if phases:
            results["startup_phases_s"] = phases
        return LaunchResult(EXIT_OK, results, "done", pids)
