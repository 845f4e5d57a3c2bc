"""Run a launch file the way ``ros2 launch`` does, where the ``launch`` package is not installable.

``ros2 launch PKG FILE k:=v`` evaluates the launch description (XML: its arguments and includes;
Python: ``generate_launch_description()`` and its actions, ``OpaqueFunction``s evaluated with
the launch configurations), then starts every ``launch_ros`` ``Node`` as ``ros2 run`` would:
``<prefix>/lib/<package>/<executable> --ros-args -r __node:=NAME -r __ns:=NS --params-file ...``
(a params file as given; a dict of parameters written to a temporary ``/**`` params file, nested
keys dotted). A node whose exit emits ``Shutdown`` ends the launch: the others get SIGINT, then
SIGTERM and SIGKILL after a grace period, as ``launch`` does.

:func:`describe` evaluates a launch file with stand-ins for the ``launch``/``launch_ros`` classes
the package's launch files use (anything else is an error, so nothing is silently ignored);
:func:`run` starts what it describes. Where the real ``launch`` package is importable,
:func:`run_with_launch` runs the same file with it instead.
"""

from __future__ import annotations

import contextlib
import importlib.util
import os
import re
import signal
import subprocess
import sys
import tempfile
import time
import types
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

import yaml


def real_launch_available() -> bool:
    try:
        import launch  # noqa: F401
        import launch_ros  # noqa: F401

        return True
    except ImportError:
        return False


@dataclass
class Process:
    """One process of the launch: its command, environment changes and whether its exit ends it."""

    name: str
    cmd: list[str]
    shutdown_on_exit: bool = False


@dataclass
class Description:
    processes: list[Process] = field(default_factory=list)
    env: dict = field(default_factory=dict)
    configurations: dict = field(default_factory=dict)


# ---------------------------------------------------------------------------- the stand-ins
class _Context:
    def __init__(self, configurations: dict, env: dict):
        self.launch_configurations = configurations
        self.environment = env


def _perform(value, context) -> str:
    if isinstance(value, (list, tuple)):
        return "".join(_perform(v, context) for v in value)
    if hasattr(value, "perform"):
        return value.perform(context)
    return str(value)


def _stand_ins() -> dict[str, types.ModuleType]:
    class LaunchConfiguration:
        def __init__(self, name, default=None):
            self.name, self.default = name, default

        def perform(self, context):
            if self.name in context.launch_configurations:
                return context.launch_configurations[self.name]
            if self.default is None:
                raise KeyError(f"launch configuration {self.name!r} not set")
            return _perform(self.default, context)

    class EnvironmentVariable:
        def __init__(self, name, default_value=""):
            self.name, self.default_value = name, default_value

        def perform(self, context):
            return context.environment.get(self.name, os.environ.get(self.name, _perform(self.default_value, context)))

    class LaunchDescription:
        def __init__(self, actions=()):
            self.actions = list(actions)

    class DeclareLaunchArgument:
        def __init__(self, name, default_value=None, description=""):
            self.name, self.default_value, self.description = name, default_value, description

    class SetEnvironmentVariable:
        def __init__(self, name, value):
            self.name, self.value = name, value

    class OpaqueFunction:
        def __init__(self, function, args=None, kwargs=None):
            self.function, self.args, self.kwargs = function, args or [], kwargs or {}

    class OnProcessExit:
        def __init__(self, target_action=None, on_exit=()):
            self.target_action, self.on_exit = target_action, list(on_exit)

    class RegisterEventHandler:
        def __init__(self, event_handler):
            self.event_handler = event_handler

    class Shutdown:
        def __init__(self, reason=""):
            self.reason = reason

    class EmitEvent:
        def __init__(self, event):
            self.event = event

    class Node:
        def __init__(
            self, package, executable, name=None, namespace="", parameters=(), output="log", arguments=(), remappings=()
        ):
            self.package, self.executable, self.name, self.namespace = package, executable, name, namespace
            self.parameters, self.arguments, self.remappings = list(parameters), list(arguments), list(remappings)

    modules = {}
    for name, members in {
        "launch": {"LaunchDescription": LaunchDescription},
        "launch.actions": {
            "DeclareLaunchArgument": DeclareLaunchArgument,
            "SetEnvironmentVariable": SetEnvironmentVariable,
            "OpaqueFunction": OpaqueFunction,
            "RegisterEventHandler": RegisterEventHandler,
            "EmitEvent": EmitEvent,
        },
        "launch.event_handlers": {"OnProcessExit": OnProcessExit},
        "launch.events": {"Shutdown": Shutdown},
        "launch.substitutions": {
            "LaunchConfiguration": LaunchConfiguration,
            "EnvironmentVariable": EnvironmentVariable,
        },
        "launch_ros": {},
        "launch_ros.actions": {"Node": Node},
    }.items():
        mod = types.ModuleType(name)
        mod.__dict__.update(members)
        modules[name] = mod
    return modules


@contextlib.contextmanager
def _modules(modules: dict):
    saved = {name: sys.modules.get(name) for name in modules}
    sys.modules.update(modules)
    try:
        yield
    finally:
        for name, mod in saved.items():
            if mod is None:
                sys.modules.pop(name, None)
            else:
                sys.modules[name] = mod


@contextlib.contextmanager
def _environment(env: dict):
    saved = dict(os.environ)
    os.environ.update(env)
    try:
        yield
    finally:
        os.environ.clear()
        os.environ.update(saved)


# ---------------------------------------------------------------------------- evaluation
def _share(package: str) -> str:
    from ament_index_python.packages import get_package_share_directory

    return get_package_share_directory(package)


def _prefix(package: str) -> str:
    from ament_index_python.packages import get_package_prefix

    return get_package_prefix(package)


def _substitute_xml(text: str, configurations: dict) -> str:
    def one(m):
        kind, _, rest = m.group(1).partition(" ")
        if kind == "var":
            return configurations[rest.strip()]
        if kind == "find-pkg-share":
            return _share(rest.strip())
        if kind == "env":
            name, _, default = rest.strip().partition(" ")
            return os.environ.get(name, default)
        raise ValueError(f"substitution $({m.group(1)}) not supported by the harness")

    return re.sub(r"\$\(([^()]*)\)", one, text)


def _describe_xml(path: str, arguments: dict, out: Description, tmp: str) -> None:
    root = ET.parse(path).getroot()
    if root.tag != "launch":
        raise ValueError(f"{path}: root element {root.tag}, expected launch")
    configurations = {}
    for el in root:
        if el.tag == "arg":
            name = el.get("name")
            configurations[name] = arguments.get(name, _substitute_xml(el.get("default", ""), configurations))
        elif el.tag == "include":
            child_args = {
                a.get("name"): _substitute_xml(a.get("value", ""), configurations) for a in el if a.tag == "arg"
            }
            _describe_file(_substitute_xml(el.get("file"), configurations), child_args, out, tmp)
        else:
            raise ValueError(f"{path}: element <{el.tag}> not supported by the harness")
    unknown = set(arguments) - set(configurations)
    if unknown:
        raise ValueError(f"{path}: unknown launch arguments {sorted(unknown)}")


def _params_file(values: dict, tmp: str) -> str:
    fd, path = tempfile.mkstemp(prefix="launch_params_", suffix=".yaml", dir=tmp)
    with os.fdopen(fd, "w") as fh:
        yaml.safe_dump({"/**": {"ros__parameters": values}}, fh)
    return path


def _describe_py(path: str, arguments: dict, out: Description, tmp: str) -> None:
    modules = _stand_ins()
    with _modules(modules):
        spec = importlib.util.spec_from_file_location("_launch_file", path)
        mod = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(mod)
        description = mod.generate_launch_description()
        context = _Context(dict(arguments), out.env)
        declared = set()
        nodes = {}
        actions = list(description.actions)
        while actions:
            action = actions.pop(0)
            kind = type(action).__name__
            if kind == "DeclareLaunchArgument":
                declared.add(action.name)
                if action.name not in context.launch_configurations:
                    if action.default_value is None:
                        raise ValueError(f"{path}: launch argument {action.name} needs a value")
                    context.launch_configurations[action.name] = _perform(action.default_value, context)
            elif kind == "SetEnvironmentVariable":
                out.env[_perform(action.name, context)] = _perform(action.value, context)
            elif kind == "OpaqueFunction":
                actions = list(action.function(context, *action.args, **action.kwargs) or []) + actions
            elif kind == "Node":
                args = [os.path.join(_prefix(action.package), "lib", action.package, action.executable)]
                args += [_perform(a, context) for a in action.arguments]
                args += ["--ros-args", "-r", f"__node:={_perform(action.name, context)}"]
                if action.namespace:
                    args += ["-r", f"__ns:={_perform(action.namespace, context)}"]
                for p in action.parameters:
                    if isinstance(p, dict):
                        values = {
                            _perform(k, context): (
                                v if isinstance(v, (bool, int, float, list, dict)) else _perform(v, context)
                            )
                            for k, v in p.items()
                        }
                        if values:
                            args += ["--params-file", _params_file(values, tmp)]
                    else:
                        args += ["--params-file", _perform(p, context)]
                proc = Process(_perform(action.name, context), args)
                nodes[id(action)] = proc
                out.processes.append(proc)
            elif kind == "RegisterEventHandler":
                handler = action.event_handler
                if type(handler).__name__ != "OnProcessExit" or not all(
                    type(a).__name__ == "EmitEvent" and type(a.event).__name__ == "Shutdown" for a in handler.on_exit
                ):
                    raise ValueError(f"{path}: event handler not supported by the harness")
                nodes[id(handler.target_action)].shutdown_on_exit = True
            else:
                raise ValueError(f"{path}: action {kind} not supported by the harness")
        unknown = set(arguments) - declared
        if unknown:
            raise ValueError(f"{path}: unknown launch arguments {sorted(unknown)}")
        out.configurations.update(context.launch_configurations)


def _describe_file(path: str, arguments: dict, out: Description, tmp: str) -> None:
    if path.endswith(".xml"):
        _describe_xml(path, arguments, out, tmp)
    elif path.endswith(".py"):
        _describe_py(path, arguments, out, tmp)
    else:
        raise ValueError(f"{path}: not a launch file the harness reads")


def describe(path: str, arguments: dict, env: dict, tmp: str) -> Description:
    """What ``ros2 launch`` would start for the launch file ``path`` with ``arguments`` (k:=v),
    in a sourced workspace whose environment is ``env``."""
    out = Description()
    with _environment({k: v for k, v in env.items() if k in ("AMENT_PREFIX_PATH", "PYTHONPATH")}):
        _describe_file(path, dict(arguments), out, tmp)
    return out


# ---------------------------------------------------------------------------- running
@dataclass
class LaunchOutcome:
    codes: dict
    stderr: dict
    pids: list


def run(
    description: Description, env: dict, cwd: str, timeout_s: float = 180.0, extra: list[Process] = ()
) -> LaunchOutcome:
    """Start every process of ``description`` (and ``extra``, e.g. a user's node), wait for the one
    whose exit shuts the launch down, then stop the rest as ``launch`` does."""
    env = {**env, **description.env}
    procs, logs = {}, {}
    for p in list(description.processes) + list(extra):
        log = tempfile.TemporaryFile(mode="w+")
        logs[p.name] = log
        procs[p.name] = subprocess.Popen(
            p.cmd, env=env, cwd=cwd, stdout=subprocess.DEVNULL, stderr=log, start_new_session=True
        )
    ender = [p.name for p in description.processes if p.shutdown_on_exit]
    deadline = time.monotonic() + timeout_s
    try:
        while time.monotonic() < deadline:
            if any(procs[n].poll() is not None for n in ender) or all(p.poll() is not None for p in procs.values()):
                break
            time.sleep(0.05)
        for sig, grace in ((signal.SIGINT, 5.0), (signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0)):
            alive = [p for p in procs.values() if p.poll() is None]
            for p in alive:
                with contextlib.suppress(ProcessLookupError):
                    os.killpg(p.pid, sig)
            end = time.monotonic() + grace
            while alive and time.monotonic() < end and any(p.poll() is None for p in alive):
                time.sleep(0.02)
    finally:
        for p in procs.values():
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()
    stderr = {}
    for name, log in logs.items():
        log.seek(0)
        stderr[name] = log.read()
        log.close()
    return LaunchOutcome({n: p.returncode for n, p in procs.items()}, stderr, [p.pid for p in procs.values()])


def finished_then_hung_in_the_middleware(stderr: str) -> bool:
    """A node's log shows it completed its run and then hung deleting its DDS participant: its
    "stopped ... (exit code 0)" line, then the stack faulthandler writes once the teardown has
    held the GIL for TEARDOWN_DUMP_S, inside rclpy's destroy_node. That is the upstream hang the
    node cannot end with its own code (tractor_sim_ros/nodes/executables.py, _close;
    test_node_teardown.py makes that hang on purpose). Any other non-zero exit fails a test."""
    from tractor_sim_ros.nodes.teardown import TEARDOWN_HANG_MARK

    finished = re.search(r"stopped after \d+ ticks \(exit code 0\)", stderr)
    return bool(finished) and TEARDOWN_HANG_MARK in stderr[finished.end() :] and "in destroy_node" in stderr


#: the exit codes of a node that finished its run and then hung in its participant's deletion:
#: 1, faulthandler's exit once it has written the stacks (nodes/executables.py, _close), or -9 if
#: whoever started it SIGKILLed it first
HUNG_IN_TEARDOWN_CODES = (1, -signal.SIGKILL)


def assert_every_node_ended_well(codes: dict, stderr: dict) -> set:
    """Every node of a launch (or of processes started by hand) exited 0, or is the one
    documented exception: it finished its run and hung in its participant's deletion
    (:func:`finished_then_hung_in_the_middleware`), then ended with one of
    HUNG_IN_TEARDOWN_CODES; a warning is issued for each. Returns the names of those. Otherwise
    raises AssertionError naming each node that ended otherwise, with its exit code and its whole
    log (a string message: pytest shortens the repr of a dict of logs to 240 characters, which hid
    which node it was)."""
    import warnings

    hung = {
        name
        for name, code in codes.items()
        if code in HUNG_IN_TEARDOWN_CODES and finished_then_hung_in_the_middleware(stderr.get(name, ""))
    }
    for name in sorted(hung):
        warnings.warn(
            f"{name}: finished its run, then its DDS participant's deletion hung (Fast DDS 2.14, "
            f"the stack in its log) and it ended with exit {codes[name]}",
            stacklevel=2,
        )
    bad = sorted(name for name, code in codes.items() if code != 0 and name not in hung)
    if bad:
        raise AssertionError(
            f"nodes that did not end well: {', '.join(f'{n} (exit {codes[n]})' for n in bad)}; codes {codes}\n"
            + "\n".join(f"--- {name} (exit {codes[name]}), its whole log:\n{stderr.get(name, '')}" for name in bad)
        )
    return hung


def run_with_launch(path: str, arguments: dict, env: dict, timeout_s: float = 180.0) -> int:
    """The same launch file through the real ``launch`` package (a ROS workspace)."""
    code = (
        "import sys; from launch import LaunchDescription, LaunchService; "
        "from launch.actions import IncludeLaunchDescription; "
        "from launch.launch_description_sources import AnyLaunchDescriptionSource; "
        "ls = LaunchService(); args = dict(a.split(':=', 1) for a in sys.argv[2:]); "
        "ls.include_launch_description(LaunchDescription([IncludeLaunchDescription("
        "AnyLaunchDescriptionSource(sys.argv[1]), launch_arguments=args.items())])); sys.exit(ls.run())"
    )
    p = subprocess.run(
        [sys.executable, "-c", code, path] + [f"{k}:={v}" for k, v in arguments.items()], env=env, timeout=timeout_s
    )
    return p.returncode
