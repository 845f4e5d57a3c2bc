"""Who is on a ROS domain on this machine, without DDS discovery (which under load takes seconds).

Fast DDS (the rmw of the PyPI rclpy) gives every participant on domain d a shared-memory port
file ``/dev/shm/fastrtps_port<P>``, P its user-traffic unicast port of the RTPS port mapping
P = 7400 + 250 d + 11 + 2 i (participant id i), with a lock file ``..._el`` the kernel holds
for its process while it lives (``flock``; listed in ``/proc/locks`` with the process id). The
live participants of domain d are then the port files of its range whose lock is held, and their
processes are known at once. A conductor alone on its domain with the processes of its own run
(:func:`alone_on_domain`) need not wait for discovery to show it another run: there is none on
this machine, and with discovery on LOCALHOST none elsewhere. Anything it cannot tell (no port
file of its own process: another transport or rmw; discovery beyond this machine) is "not
alone": the caller then waits its full claim window. A participant of another run of this
package (:func:`rival_runs`: its launcher or its conductor's process) is a run whose wiring
discovery has not brought yet: the caller then waits for that wiring, which decides who gives
way, however long discovery takes (up to its own bound).
"""

from __future__ import annotations

import json
import os
import re
import tempfile
import time
from collections.abc import Callable

SHM_DIR = "/dev/shm"
#: RTPS port mapping (OMG DDSI-RTPS 2.3, 9.6.1.1; Fast DDS defaults): PB + DG d + d3 + PG i
PORT_BASE, DOMAIN_GAIN, USER_UNICAST_OFFSET, PARTICIPANT_GAIN = 7400, 250, 11, 2
_PORT = re.compile(r"^fastrtps_port(\d+)_el$")


def domain_port_range(domain: int) -> range:
    """The user-traffic unicast ports of domain ``domain``'s participants (ids 0, 1, ...)."""
    low = PORT_BASE + DOMAIN_GAIN * domain
    return range(low + USER_UNICAST_OFFSET, low + DOMAIN_GAIN, PARTICIPANT_GAIN)


def lock_holders(locks_text: str) -> dict[tuple[int, int, int], set[int]]:
    """``/proc/locks``'s text as (major, minor, inode) -> the process ids holding a lock on it."""
    out: dict[tuple[int, int, int], set[int]] = {}
    for line in locks_text.splitlines():
        fields = line.split()
        if len(fields) < 6 or "->" in fields:  # ("->": a waiter, not a holder)
            continue
        try:
            major, minor, inode = fields[5].split(":")
            key = (int(major, 16), int(minor, 16), int(inode))
            out.setdefault(key, set()).add(int(fields[4]))
        except ValueError:
            continue
    return out


def domain_participants(domain: int, shm_dir: str = SHM_DIR, locks_text: str | None = None) -> dict[int, set[int]]:
    """The live participants of ``domain`` on this machine: port -> the process ids holding its lock."""
    if locks_text is None:
        with open("/proc/locks", encoding="ascii", errors="replace") as fh:
            locks_text = fh.read()
    holders = lock_holders(locks_text)
    ports = domain_port_range(domain)
    out: dict[int, set[int]] = {}
    for name in os.listdir(shm_dir):
        m = _PORT.match(name)
        if m is None or int(m.group(1)) not in ports:
            continue
        try:
            st = os.stat(os.path.join(shm_dir, name))
        except OSError:  # gone meanwhile
            continue
        pids = holders.get((os.major(st.st_dev), os.minor(st.st_dev), st.st_ino))
        if pids:
            out[int(m.group(1))] = pids
    return out


def _cmdline(pid: int) -> list[str]:
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as fh:
            return fh.read().decode(errors="replace").split("\0")
    except OSError:
        return []


def _params_files(pid: int) -> set[str]:
    args = _cmdline(pid)
    return {args[i + 1] for i, a in enumerate(args[:-1]) if a == "--params-file"}


#: the package's executables (pyproject.toml [project.scripts]) by the name they run as
PACKAGE_EXECUTABLES = frozenset({"tractor-sim", "tractor_sim_node"})


def is_run_process(argv: list[str]) -> bool:
    """Whether a command line (``argv``, as /proc/PID/cmdline splits it) is a run of this
    package: ``tractor-sim launch`` (its roll call is a participant), a process hosting a
    conductor (``... nodes.executables conductor ...``, the composed process too) or the
    conductor node of a launch file (``tractor_sim_node ... __node:=conductor``). The package's
    executables count directly or through an interpreter (the program or its first argument),
    as does ``python -m tractor_sim_ros...``. A user's own node (an external TCU, a script in a
    folder of any name) is none, nor is one of the package's nodes started alone."""
    package = any(os.path.basename(a) in PACKAGE_EXECUTABLES for a in argv[:2]) or any(
        a == "-m" and (b == "tractor_sim_ros" or b.startswith("tractor_sim_ros.")) for a, b in zip(argv, argv[1:])
    )
    if not package:
        return False
    command = argv[: argv.index("--ros-args")] if "--ros-args" in argv else argv
    return "launch" in argv[:4] or "conductor" in command or "__node:=conductor" in argv


def rival_runs(domain: int, pid: int | None = None, shm_dir: str = SHM_DIR) -> set[int]:
    """The processes of another run of this package (:func:`is_run_process`; not of this run,
    :func:`own_run_processes`) with a live participant on ``domain`` (an empty set where the
    census cannot be read)."""
    pid = os.getpid() if pid is None else pid
    try:
        found = domain_participants(domain, shm_dir)
        own = own_run_processes(pid)
    except OSError:
        return set()
    strangers = set().union(*found.values()) - own if found else set()
    return {p for p in strangers if is_run_process(_cmdline(p))}


#: Where each conductor on this machine leaves its run's wiring (key -> value, as it publishes it
#: on the wiring topic) while its run holds a ROS domain (:func:`write_claim`): another start's
#: roll call reads it at once (:func:`older_claim`), where Fast DDS discovery brings the published
#: wiring to a new participant only 0.12-4.56 s later (median 2.6 s: 16 probes against a run
#: paced at rtf 0.1, 2 cores at load 0.3, 2026-12-24; the reliable late-joiner exchange), so that
#: a ``tractor-sim launch`` on a busy domain is refused in 0.3 s (docs/how-to/ros.md, isolation).
#: One file per conductor process, world-writable directory with the sticky bit (every user's
#: runs share it, each removes only its own).
CLAIMS_DIR = os.path.join(tempfile.gettempdir(), "tractor_sim_ros_claims")


def stat_fields(pid: int | str = "self") -> list[str] | None:
    """The fields of ``/proc/PID/stat`` from field 3 on (field N at index N - 3: the command name,
    field 2, is in parentheses and may hold spaces and ')', so they follow its last ')'); None
    when the process is gone."""
    try:
        with open(f"/proc/{pid}/stat", encoding="ascii", errors="replace") as fh:
            stat = fh.read()
    except OSError:
        return None
    return stat[stat.rfind(")") + 2 :].split()


def process_start_ticks(pid: int | str = "self") -> int | None:
    """The start time of process ``pid`` (``/proc/PID/stat`` field 22, clock ticks since boot):
    with the pid, it names one process (a pid is reused, never with the same start); None where
    it cannot be read (the process is gone)."""
    fields = stat_fields(pid)
    return int(fields[22 - 3]) if fields is not None and len(fields) > 22 - 3 else None


def claim_path(domain: int, pid: int, claims_dir: str | None = None) -> str:
    """The claim file of the conductor process ``pid`` on ``domain`` (in ``claims_dir``, default
    :data:`CLAIMS_DIR`)."""
    claims_dir = CLAIMS_DIR if claims_dir is None else claims_dir
    return os.path.join(claims_dir, f"domain{domain}_pid{pid}.json")


def write_claim(domain: int, wiring: dict, claims_dir: str | None = None, t0_unix_s: float | None = None) -> str | None:
    """Leave this process's run wiring (key -> value) as its claim of ``domain`` (written whole:
    a reader never sees half of it), with ``t0_unix_s`` once its run has sent t0 (written again
    then); its path, or None if it cannot be written (a directory of another user's without the
    sticky bit's rights, a full disk): then starts on the domain learn of this run through
    discovery alone, as before the claims, later but as surely."""
    pid = os.getpid()
    claims_dir = CLAIMS_DIR if claims_dir is None else claims_dir
    path = claim_path(domain, pid, claims_dir)
    try:
        if not os.path.isdir(claims_dir):
            os.makedirs(claims_dir, exist_ok=True)
            try:
                os.chmod(claims_dir, 0o1777)  # every user's runs; each removes only its own
            except OSError:
                pass
        record = {"domain": domain, "pid": pid, "start_ticks": process_start_ticks(pid), "wiring": wiring}
        if t0_unix_s is not None:
            record["t0_unix_s"] = repr(t0_unix_s)
        with open(path + ".tmp", "w", encoding="utf-8") as fh:
            json.dump(record, fh)
        os.replace(path + ".tmp", path)
    except OSError:
        return None
    return path


def remove_claim(path: str | None) -> None:
    """Remove a claim file written by :func:`write_claim` (nothing if it is gone or None)."""
    if path:
        try:
            os.remove(path)
        except OSError:
            pass


def older_claim(
    domain: int,
    own_run_id: str,
    before_unix_s: float,
    claims_dir: str | None = None,
    shm_dir: str | None = None,
    locks_text: str | None = None,
    ticking: bool = False,
) -> dict | None:
    """The wiring of the oldest other run that claims ``domain`` on this machine and whose
    conductor started before ``before_unix_s`` (the asking start's own beginning, Unix time [s]):
    a younger run gives way itself, as the conductors decide on each other's wiring. ``ticking``:
    only a run that sent its t0 before ``before_unix_s`` (``t0_unix_s`` in its claim,
    :func:`write_claim` at t0) - a node that started after a run's t0 cannot be one of its
    nodes (its conductor sends t0 once every node is ready), as a tick it takes tells it. A claim
    counts only while its process lives (the same pid and start time, :func:`process_start_ticks`) and
    holds a participant on the domain (:func:`domain_participants`): a conductor killed, or one
    whose run ended and whose participant is gone, claims nothing. None if no run claims it (or
    the claims cannot be read: then discovery decides, as before)."""
    prefix = f"domain{domain}_pid"
    claims_dir = CLAIMS_DIR if claims_dir is None else claims_dir
    try:
        names = [n for n in os.listdir(claims_dir) if n.startswith(prefix) and n.endswith(".json")]
    except OSError:
        return None
    live: set[int] | None = None
    oldest: tuple[float, str, dict] | None = None
    for name in names:
        try:
            with open(os.path.join(claims_dir, name), encoding="utf-8") as fh:
                claim = json.load(fh)
            pid, wiring = int(claim["pid"]), dict(claim["wiring"])
            started = float(wiring.get("started_unix_s", "nan"))
            t0 = float(claim.get("t0_unix_s", "nan"))  # (nan: not sent yet)
        except (OSError, ValueError, KeyError, TypeError):
            continue
        run_id = str(wiring.get("run_id", ""))
        if run_id == own_run_id or not started < before_unix_s:
            continue
        if ticking and not t0 < before_unix_s:
            continue
        ticks = process_start_ticks(pid)
        if ticks is None:  # its process is gone (killed): the file goes too, where this user may
            remove_claim(os.path.join(claims_dir, name))
            continue
        if ticks != claim.get("start_ticks"):
            continue  # its pid is another process's now (which may write its own claim here)
        if live is None:
            try:
                found = domain_participants(domain, SHM_DIR if shm_dir is None else shm_dir, locks_text)
                live = set().union(*found.values())
            except OSError:
                return None
        if pid in live and (oldest is None or (started, run_id) < oldest[:2]):
            oldest = (started, run_id, wiring)
    return None if oldest is None else oldest[2]


#: The first words of the line that refuses a run on a domain another run holds.
BUSY_MARK = "another run is on ROS domain"


def other_run_message(wiring: dict, domain: str) -> str:
    """Why a run is refused: the run whose wiring (key -> value) holds the domain, and the way out."""
    try:
        started = time.strftime("%H:%M:%S", time.localtime(float(wiring.get("started_unix_s", ""))))
    except ValueError:
        started = "earlier"
    suggestion = (int(domain) + 1) % 233 if str(domain).isdigit() else 1
    return (
        f"{BUSY_MARK} {domain}: run {wiring.get('run_id') or '(no id)'} of scenario "
        f"{wiring.get('scenario', '?')} (conductor pid {wiring.get('conductor_pid', '?')} on "
        f"{wiring.get('host', '?')}, started {started}); give this run a domain of its own: tractor-sim launch "
        f"--domain-id {suggestion} (or ROS_DOMAIN_ID={suggestion})"
    )


def process_start_monotonic(pid: int | str = "self") -> float | None:
    """When process ``pid`` started, on the ``time.monotonic`` clock [s] (Linux: its start time
    in /proc/PID/stat, clock ticks since boot, 10 ms steps, taken back from CLOCK_BOOTTIME);
    None where that cannot be read."""
    ticks = process_start_ticks(pid)
    if ticks is None:
        return None
    try:
        since_boot = time.clock_gettime(time.CLOCK_BOOTTIME) - ticks / os.sysconf("SC_CLK_TCK")
    except (ValueError, AttributeError):  # (no CLOCK_BOOTTIME)
        return None
    return time.monotonic() - since_boot


def claimed_elsewhere(names: list[str], process_start: float | None) -> str:
    """Why the nodes ``names`` of a process started at monotonic ``process_start`` [s] are
    refused before they start, from the claims of their ROS domain on this machine
    (:func:`older_claim`): a conductor by any older run's claim (a conductor never joins another
    run), other nodes by the claim of a run that sent its t0 before this process began (its
    conductor sends t0 once every one of its nodes is ready: a node started since is none of
    them, as the tick it would take says). The refusal line naming that run, or "". Read by a
    node process first thing (nodes.entry), before the imports of its start-up."""
    domain = os.environ.get("ROS_DOMAIN_ID", "0") or "0"
    if not domain.isdigit():
        return ""
    began_unix_s = time.time() - (time.monotonic() - process_start if process_start is not None else 0.0)
    claim = older_claim(int(domain), "", began_unix_s, ticking="conductor" not in names)
    return "" if claim is None else other_run_message(claim, domain)


def parent_of(pid: int) -> int:
    """The parent process id of process ``pid`` (-1 where it cannot be read)."""
    fields = stat_fields(pid)  # field 4: the parent's pid
    return int(fields[4 - 3]) if fields is not None and len(fields) > 4 - 3 else -1


def own_run_processes(pid: int | None = None) -> set[int]:
    """The processes of this run as far as this machine shows them: this one, its parent (the
    launcher, whose roll call is a participant too) and the parent's other children started
    with one of this process's ``--params-file`` files (every node of a ``tractor-sim launch``
    gets the same one). A parent with that params file too is the separate layout's node host
    (``nodes.node_host``, which forks the nodes): then its parent, the launcher, is the run's,
    and so are the launcher's other children with the file. Any other process is a stranger's,
    however it was started."""
    pid = os.getpid() if pid is None else pid
    parent = parent_of(pid)
    own = {pid, parent}
    mine = _params_files(pid)
    if not mine or parent <= 1:
        return own
    parents = {parent}
    if _params_files(parent) & mine:  # a node host: the launcher is its parent
        launcher = parent_of(parent)
        if launcher > 1:
            own.add(launcher)
            parents.add(launcher)
    for entry in os.listdir("/proc"):
        if entry.isdigit() and int(entry) not in own and parent_of(int(entry)) in parents:
            if _params_files(int(entry)) & mine:
                own.add(int(entry))
    return own


def alone_on_domain(domain: int, pid: int | None = None, environ=os.environ, shm_dir: str = SHM_DIR) -> bool:
    """Whether the live participants of ``domain`` on this machine all belong to this run's
    processes (:func:`own_run_processes`), one of them this process, and discovery stays on this
    machine (ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST). False whenever it cannot tell."""
    if environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "") != "LOCALHOST":
        return False
    pid = os.getpid() if pid is None else pid
    try:
        found = domain_participants(domain, shm_dir)
        if not any(pid in pids for pids in found.values()):
            return False  # its own port not seen: the census cannot be read here
        own = own_run_processes(pid)
    except OSError:
        return False
    return all(pids <= own for pids in found.values())


#: the kernel's tables of this network namespace's bound UDP sockets (IPv4, IPv6)
UDP_TABLES = ("/proc/net/udp", "/proc/net/udp6")
#: what makes Fast DDS discover beyond this machine whatever ROS_AUTOMATIC_DISCOVERY_RANGE says
#: (peers named by address, a discovery server, an XML profile that may name either)
_REMOTE_DISCOVERY = (
    "ROS_STATIC_PEERS",
    "ROS_DISCOVERY_SERVER",
    "FASTRTPS_DEFAULT_PROFILES_FILE",
    "FASTDDS_DEFAULT_PROFILES_FILE",
)
#: the profile file Fast DDS loads from the working directory when it is there
DEFAULT_PROFILE_FILE = "DEFAULT_FASTRTPS_PROFILES.xml"


def domain_port_block(domain: int) -> range:
    """Every port the RTPS mapping gives domain ``domain``: PB + DG d .. PB + DG (d + 1) - 1
    (discovery multicast d0 = 0, user multicast d2 = 1, each participant's metatraffic unicast
    d1 + PG i = 10 + 2 i and user unicast d3 + PG i = 11 + 2 i)."""
    low = PORT_BASE + DOMAIN_GAIN * domain
    return range(low, low + DOMAIN_GAIN)


def bound_udp_ports(texts: list[str]) -> dict[int, set[int]]:
    """``/proc/net/udp`` and ``udp6``'s texts as local port -> the inodes of the sockets bound to it."""
    out: dict[int, set[int]] = {}
    for text in texts:
        for line in text.splitlines()[1:]:
            fields = line.split()
            try:
                port = int(fields[1].rsplit(":", 1)[1], 16)
                out.setdefault(port, set()).add(int(fields[9]))
            except (IndexError, ValueError):
                continue
    return out


def _udp_texts() -> list[str]:
    texts = []
    for path in UDP_TABLES:
        try:
            with open(path, encoding="ascii", errors="replace") as fh:
                texts.append(fh.read())
        except FileNotFoundError:  # (no IPv6 in this kernel)
            continue
    return texts


def socket_inodes(pids: set[int]) -> set[int]:
    """The inodes of the sockets that the processes ``pids`` hold open (``/proc/PID/fd``)."""
    out: set[int] = set()
    for pid in pids:
        try:
            fds = os.listdir(f"/proc/{pid}/fd")
        except OSError:  # gone
            continue
        for fd in fds:
            try:
                target = os.readlink(f"/proc/{pid}/fd/{fd}")
            except OSError:
                continue
            if target.startswith("socket:["):
                out.add(int(target[8:-1]))
    return out


def strangers_on_domain(
    domain: int,
    own: set[int],
    pid: int | None = None,
    shm_dir: str = SHM_DIR,
    udp_texts: list[str] | Callable[[], list[str]] | None = None,
    own_parents: set[int] | None = None,
    seen_by_own: bool = False,
) -> tuple[bool, list[str]]:
    """What this machine shows on ``domain`` beside the processes ``own``: (whether process
    ``pid``, this one by default, holds a port of the domain - its participant is seen, so the
    census reads the transport it uses; with ``seen_by_own``, whether any of ``own`` does -, the
    others). The others are each live participant of
    another process (``"pid P (port N)"``) and each UDP socket bound in the domain's port block
    (:func:`domain_port_block`) that is neither a participant's with a port file (its user unicast
    port N or metatraffic N - 1) nor one of ``own``'s (``"udp port N"``): a participant without a
    shared-memory port file (Fast DDS on UDP only, another rmw) still binds its domain's ports.
    A process whose parent is in ``own_parents`` counts as one of ``own`` (a node host's forks).
    A socket counts only if it is still bound after the file descriptors were read: one of
    ``own`` that exits between the two reads (a run's node ending) has closed its sockets by then,
    and its inode, not among the descriptors any more, would otherwise read as a stranger's.
    ``udp_texts``: the UDP tables' texts (a list every read sees, or a callable read each time;
    None: the kernel's, :data:`UDP_TABLES`). Raises OSError when the census cannot be read."""
    read_udp = _udp_texts if udp_texts is None else udp_texts if callable(udp_texts) else lambda: udp_texts
    pid = os.getpid() if pid is None else pid
    found = domain_participants(domain, shm_dir)
    if own_parents:
        own = own | {p for pids in found.values() for p in pids if parent_of(p) in own_parents}
    seen = any((pids & own if seen_by_own else pid in pids) for pids in found.values())
    others = [
        f"pid {', '.join(map(str, sorted(pids - own)))} (port {port})"
        for port, pids in sorted(found.items())
        if not pids <= own
    ]
    known = {p for port in found for p in (port - 1, port)}
    block = domain_port_block(domain)
    unknown = {
        port: inodes for port, inodes in bound_udp_ports(read_udp()).items() if port in block and port not in known
    }
    if unknown:  # (only then the file descriptors of this run's processes)
        if own_parents:  # a fork binds its sockets before its port file shows it
            own = own | {int(e) for e in os.listdir("/proc") if e.isdigit() and parent_of(int(e)) in own_parents}
        mine = socket_inodes(own | {pid})
        still = bound_udp_ports(read_udp())  # after the descriptors: a socket closed since was own's
        for port, inodes in sorted(unknown.items()):
            theirs = (inodes & still.get(port, set())) - mine
            if theirs:
                others.append(f"udp port {port}")
    return seen, others


def discovery_stays_here(environ=os.environ, cwd: str | None = None) -> bool:
    """Whether DDS discovery of a process with environment ``environ`` (working directory
    ``cwd``) reaches no other machine: ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST, and neither peers
    named by address, a discovery server nor a Fast DDS XML profile (which may name either: the
    profile variables, or its default file in ``cwd``)."""
    if environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE", "") != "LOCALHOST":
        return False
    if any(environ.get(name, "").strip() for name in _REMOTE_DISCOVERY):
        return False
    return not os.path.exists(os.path.join(os.getcwd() if cwd is None else cwd, DEFAULT_PROFILE_FILE))
