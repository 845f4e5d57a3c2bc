"""The node host of ``tractor-sim launch``'s separate layout: one process imports what every node
needs once, then forks one child per node, and each child becomes that node::

    python -m tractor_sim_ros.nodes.executables --host conductor engine tcu ... --ros-args --params-file F ...

Why: seven node processes started at once on a small machine spend most of their start-up
importing the same modules (the interpreter's, numpy, this package, rclpy and the message
classes: ~0.4 s of CPU each, docs/reference/speed.md "Start-up"); a forked child has them
already, its memory shared with the host's until written.

A child is the node its own process would be (``python -m tractor_sim_ros.nodes.executables
ROLE --ros-args ...``): a session of its own (``setsid``: the launcher signals its group), SIGTERM
when its parent (the host) dies (PR_SET_PDEATHSIG), that command line in ``/proc/PID/cmdline``
(written over the host's, which is longer: ``ps`` and ``nodes.census`` read it), its role as
its name (``comm``, PR_SET_NAME: ``ps``/``top`` show it), ``rclpy.init`` and everything after it
in the child, its exit code. The host makes no ROS context, no DDS participant and no Python
thread. It reports to the launcher on the pipe whose descriptor ``TRACTOR_SIM_NODE_HOST_FD``
names, one line per event: ``forked ROLE PID`` per child once it is the node's process (its
session, its parent-death signal, its command line), ``failed WHY`` if it cannot fork one (the
launcher then stops the others), then ``exited PID CODE`` as it reaps
each (the code as ``subprocess.Popen.returncode`` gives it: ``-N`` for death by signal N), and it
exits 0 once every child is gone. It dies with the launcher (the launcher's PR_SET_PDEATHSIG),
and its children with it.

Fork safety: the host forks from its only Python thread, and knows every other thread of its
own: importing numpy and scipy may start OpenBLAS's worker threads (each of their copies of
OpenBLAS stops its workers in its own ``pthread_atfork`` handler and starts them again at its
next call: test/test_node_host.py checks it), and ``import rclpy`` loads LTTng-UST
(ros2_tracing's tracer, linked into rcl and rmw), whose library constructor starts its two
session-daemon listener threads: the host calls LTTng-UST's own fork protocol around each
``fork`` (``ust_before_fork`` takes its locks and blocks signals, ``ust_after_fork_child``
starts a fresh tracer in the child), as ``liblttng-ust-fork.so`` does for a program that forks.
Any other thread (by the module whose import started it), or LTTng-UST without its protocol,
and the host does not go on from the fork: each child execs the node's own process
(slower, as without the host) and the host says why on stderr.
"""

from __future__ import annotations

import ctypes
import gc
import importlib
import os
import signal
import sys
import threading

#: the environment variable naming the descriptor of the launcher's pipe
REPORT_FD_ENV = "TRACTOR_SIM_NODE_HOST_FD"
#: the option that makes ``nodes.executables`` a node host (before ``--ros-args``)
HOST_OPTION = "--host"
#: the module a node's own process runs (``python -m ...``), whose command line a child takes
NODE_MODULE = "tractor_sim_ros.nodes.executables"
_PR_SET_PDEATHSIG, _PR_SET_NAME = 1, 15
#: what a node process imports before its first tick, beyond ``nodes.executables`` itself (the
#: modules a forked node of plough_1d still imported, listed from its ``sys.modules``): rclpy,
#: the message classes (``wire``; the services' and type descriptions' that rclpy's parameter
#: and type services use), the loop, the actors of every role, the start's solver, the plant,
#: its models and the scipy parts that the conductor's t0 solve and the engine's maps use. A
#: module that cannot be imported here is left to the child (which fails on it as its own
#: process would).
PRELOAD = (
    "rclpy",  # with rcl and rmw, LTTng-UST: its listener threads (LttngFork)
    "rclpy.node",
    "rclpy.duration",
    "rclpy.parameter",
    "rclpy.executors",
    "rcl_interfaces.msg",
    "service_msgs.msg",
    "type_description_interfaces.msg",
    "tractor_sim_ros.wire",
    "tractor_sim_ros.nodes.ros_logging",
    "tractor_sim_ros.nodes.loop",
    "tractor_sim_ros.nodes.participant",
    "tractor_sim_ros.nodes.conductor",
    "tractor_sim_ros.nodes.recorder",
    "tractor_sim_ros.nodes.views",
    "tractor_sim_ros.nodes.kernel_step",
    "tractor_sim_ros.nodes.census",
    "tractor_sim_ros.cosim.start",
    "tractor_sim_ros.cosim.deprecation",
    "tractor_sim_ros.plants",
    "tractor_sim_ros.tractor.plant",
    "tractor_sim_ros.tractor.engine_tests",
    "tractor_sim_ros.tractor.urdf",
    "tractor_sim_ros.tractor.views",
    "rosbags.serde.primitives",
    "encodings.ascii",
)
#: the modules whose import may start OpenBLAS's worker threads (numpy's copy of OpenBLAS and
#: scipy's: each stops its workers in its ``pthread_atfork`` handler before a fork and starts
#: them again at its next call; test/test_node_host.py checks it), imported first: the scipy
#: parts the conductor's t0 solve and the engine's maps use
BLAS_MODULES = ("numpy", "scipy.optimize", "scipy.interpolate", "scipy.special", "scipy.fft")


def load_type_support() -> int:
    """Load the C type support of every ROS message and service class imported so far (what
    rclpy does at a class's first publisher, subscription or service: ``__import_type_support__``
    of its metaclass, once per class); how many classes."""
    count = 0
    for name, module in list(sys.modules.items()):
        if module is None or not name.endswith((".msg", ".srv")):
            continue
        for attr in dir(module):
            load = getattr(type(getattr(module, attr, None)), "__import_type_support__", None)
            if load is not None:
                try:
                    load()
                    count += 1
                except Exception:  # the child's own first use says what is wrong
                    pass
    return count


def _tasks() -> set[int]:
    """The thread ids of this process (/proc/self/task)."""
    try:
        return {int(t) for t in os.listdir("/proc/self/task")}
    except OSError:
        return set()


class LttngFork:
    """LTTng-UST's fork protocol: ``ust_before_fork``, ``ust_after_fork_parent`` and
    ``ust_after_fork_child`` (``lttng_ust_...`` from LTTng-UST 2.13 on) of the liblttng-ust this
    process has loaded (/proc/self/maps); nothing to do where none is loaded, ``usable`` False
    where one is loaded without them."""

    NAMES = (
        ("ust_before_fork", "ust_after_fork_parent", "ust_after_fork_child"),
        ("lttng_ust_before_fork", "lttng_ust_after_fork_parent", "lttng_ust_after_fork_child"),
    )

    def __init__(self) -> None:
        self.functions: tuple | None = None
        self._sigset = ctypes.create_string_buffer(256)  # a sigset_t (128 bytes on glibc), with room
        loaded = self._loaded()
        self.usable = not loaded
        for path in loaded:
            try:  # RTLD_NOLOAD: the copy loaded already (an auditwheel'd wheel may ship several)
                lib = ctypes.CDLL(path, mode=os.RTLD_NOLOAD | os.RTLD_LAZY)
            except OSError:
                continue
            for names in self.NAMES:
                try:
                    self.functions = tuple(getattr(lib, n) for n in names)
                except AttributeError:
                    continue
                self.usable = True
                return

    @staticmethod
    def _loaded() -> list[str]:
        """The LTTng-UST libraries in this process's memory map."""
        found: list[str] = []
        try:
            with open("/proc/self/maps", encoding="utf-8", errors="replace") as fh:
                for line in fh:
                    parts = line.split(None, 5)
                    path = parts[5].strip() if len(parts) == 6 else ""
                    if os.path.basename(path).startswith("liblttng-ust") and path not in found:
                        found.append(path)
        except OSError:
            pass
        return found

    def fork(self) -> int:
        """``os.fork()`` inside the protocol; 0 in the child, the child's process id in the host."""
        if self.functions is None:
            return os.fork()
        before, parent, child = self.functions
        before(self._sigset)
        try:
            pid = os.fork()
        except BaseException:
            parent(self._sigset)
            raise
        (child if pid == 0 else parent)(self._sigset)
        return pid


def preload() -> tuple[dict[str, set[int]], list[str]]:
    """Import what every node needs (:data:`BLAS_MODULES`, ``nodes.executables``,
    :data:`PRELOAD`, the message classes' type support) and say which threads came with it:
    ``blas`` (OpenBLAS's workers, started by :data:`BLAS_MODULES`) and ``lttng`` (LTTng-UST's
    listeners, started by ``import rclpy``), known to be safe across a fork (module doc), and
    the problems that make a fork unsafe: a Python thread, any other thread (by the module whose
    import started it). A module that fails to import is left to the children."""
    threads: dict[str, set[int]] = {"blas": set(), "lttng": set()}
    problems: list[str] = []
    seen = _tasks()

    def load(name: str, kind: str | None) -> None:
        try:
            importlib.import_module(name)
        except Exception:  # the child's own import says what is wrong
            pass
        new = _tasks() - seen
        seen.update(new)
        if new and kind is not None:
            threads[kind] |= new
        elif new:
            problems.append(f"{len(new)} thread(s) started by importing {name}")

    for name in BLAS_MODULES:
        load(name, "blas")
    load(NODE_MODULE, None)
    from . import executables

    executables.light_type_support_import()  # before the first message class, as a node does
    for name in PRELOAD:
        load(name, "lttng" if name == "rclpy" else None)
    load_type_support()
    if _tasks() - seen:
        problems.append("thread(s) started by loading the messages' type support")
    if threading.active_count() != 1:
        problems.append(f"{threading.active_count()} Python threads")
    return threads, problems


def is_host_command(argv: list[str]) -> bool:
    """Whether ``nodes.executables``' command line ``argv`` makes a node host (:data:`HOST_OPTION`
    before ``--ros-args``)."""
    end = argv.index("--ros-args") if "--ros-args" in argv else len(argv)
    return HOST_OPTION in argv[1:end]


def _node_argv(argv: list[str], role: str) -> list[str]:
    """The node's own command line (the launcher's for its own process): the host's with the
    host option and every other role left out."""
    end = argv.index("--ros-args") if "--ros-args" in argv else len(argv)
    head = [a for a in argv[1:end] if a != HOST_OPTION and a.startswith("-")]
    return [sys.executable, "-m", NODE_MODULE, *head, role, *argv[end:]]


def set_cmdline(args: list[str]) -> bool:
    """Write ``args`` over this process's command line (the memory /proc/self/cmdline reads,
    between ``arg_start`` and ``arg_end`` of /proc/self/stat, fields 48 and 49), the rest filled
    with NULs; nothing where it does not fit or cannot be read. True if written."""
    from .census import stat_fields

    fields = stat_fields()
    try:
        start, end = int(fields[48 - 3]), int(fields[49 - 3])
    except (TypeError, ValueError, IndexError):  # (None: unreadable)
        return False
    data = b"\0".join(os.fsencode(a) for a in args) + b"\0"
    if start <= 0 or end <= start or len(data) > end - start:
        return False
    ctypes.memmove(start, data.ljust(end - start, b"\0"), end - start)
    return True


def _become(role: str, argv: list[str], host_pid: int, ready_fd: int, inherited: list[int], forked: bool) -> None:
    """In the child: be the node ``role`` until its run ends; never returns (``os._exit``).
    ``ready_fd`` is closed once it is the node's process (its session, its parent-death signal,
    its command line and name): the host reports the fork only then, so that the launcher never
    signals a group that does not exist yet. ``inherited``: the host's descriptors it closes."""
    code = 1
    try:
        for fd in inherited:
            os.close(fd)
        os.setsid()  # its own session and process group, as the launcher gave each node process
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)
        if os.getppid() != host_pid:  # the host died before the line above: so does the node
            os._exit(128 + signal.SIGTERM)
        node_argv = _node_argv(argv, role)
        if not forked:  # a fork unsafe to go on from: the node's own process
            os.close(ready_fd)
            os.execv(sys.executable, node_argv)
        libc.prctl(_PR_SET_NAME, os.fsencode(role)[:15], 0, 0, 0)
        set_cmdline(node_argv)
        os.close(ready_fd)
        # a new process's dispositions (the host's: SIGINT and SIGTERM by default)
        signal.signal(signal.SIGINT, signal.default_int_handler)
        signal.signal(signal.SIGPIPE, signal.SIG_DFL)  # as nodes.executables' __main__
        from . import executables

        sys.argv = [executables.__file__, *node_argv[3:]]  # as runpy leaves it for `-m module ROLE ...`
        executables.main(list(sys.argv))  # ends the process (os._exit with the run's code)
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else 1
    except BaseException:
        import traceback

        traceback.print_exc()
    finally:
        try:
            sys.stdout.flush()
            sys.stderr.flush()
        finally:
            os._exit(code)


def main(argv: list[str] | None = None) -> int:
    """The host: import once, fork a child per role named before ``--ros-args``, report each
    fork and each exit on the launcher's pipe, return 0 once every child is gone (1 when it
    could not fork them all)."""
    argv = list(sys.argv if argv is None else argv)
    end = argv.index("--ros-args") if "--ros-args" in argv else len(argv)
    roles = [a for a in argv[1:end] if not a.startswith("-")]
    fd_text = os.environ.pop(REPORT_FD_ENV, "")
    report_fd = int(fd_text) if fd_text.isdigit() else os.open(os.devnull, os.O_WRONLY)
    # the host is killed, not stopped: SIGINT and SIGTERM end it (its children get their
    # parent-death signal); a node sets its own handlers
    signal.signal(signal.SIGINT, signal.SIG_DFL)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    threads, problems = preload()
    lttng = LttngFork()
    if threads["lttng"] and lttng.functions is None:
        problems.append(
            f"{len(threads['lttng'])} thread(s) started by importing rclpy, without LTTng-UST's fork protocol"
        )
    elif not lttng.usable:
        problems.append("LTTng-UST is loaded without its fork functions")
    forked = not problems
    if problems:
        print(
            f"tractor_sim_ros node host: {'; '.join(problems)}: each node execs its own process instead",
            file=sys.stderr,
            flush=True,
        )
    sys.stdout.flush()
    sys.stderr.flush()
    gc.freeze()  # the imported objects stay out of the children's collections (no copy of their pages)
    host_pid = os.getpid()
    children: dict[int, str] = {}
    ready: dict[int, int] = {}  # pid -> the read end of its ready pipe (EOF: it is the node's process)
    for role in roles:
        ready_r, ready_w = os.pipe()
        try:
            pid = lttng.fork()
        except OSError as exc:
            os.close(ready_r)
            os.close(ready_w)
            # said to the launcher at once (it stops the nodes forked so far); then their exits
            os.write(report_fd, f"failed cannot fork {role}: {exc}\n".encode(errors="replace"))
            break
        if pid == 0:
            _become(role, argv, host_pid, ready_w, [report_fd, ready_r, *ready.values()], forked)
        os.close(ready_w)
        children[pid] = role
        ready[pid] = ready_r
    for pid, fd in ready.items():  # EOF once the child closed its end (or died)
        while os.read(fd, 64):
            pass
        os.close(fd)
        os.write(report_fd, f"forked {children[pid]} {pid}\n".encode())
    code = 0 if len(children) == len(roles) else 1
    while children:
        try:
            pid, status = os.wait()
        except ChildProcessError:
            break
        if children.pop(pid, None) is not None:
            os.write(report_fd, f"exited {pid} {os.waitstatus_to_exitcode(status)}\n".encode())
    os.close(report_fd)
    return code
