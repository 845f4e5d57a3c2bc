"""The node executable ``tractor_sim_node``: any node of a run, its role given by its node name.

    ros2 run tractor_sim_ros tractor_sim_node --ros-args -r __node:=engine --params-file FILE.yaml
    ros2 run tractor_sim_ros tractor_sim_node hitch --ros-args --params-file FILE.yaml

The role is ``conductor`` (it also hosts the recorder when ``bag_path`` is set), ``recorder`` (a
recorder of its own, ``recorder_host: own``) or any component of the scenario: the plant's, an
added one (``hitch``, an implement, a PTO) or a user's ``module:Class``. Several roles in one
process (composed mode: one context, one wait set for all of them)::

    python -m tractor_sim_ros.nodes.executables conductor engine tcu ... --ros-args ...

``--host`` before the roles makes the process a node host instead (``nodes.node_host``, the
separate layout of ``tractor-sim launch``): it imports once and forks one process per role.

Exit codes: 0 done, 1 the run failed (the message names who), 2 bad parameters (before t0),
130/143 stopped by SIGINT/SIGTERM.
"""

from __future__ import annotations

import json
import os
import signal
import sys
import time
from dataclasses import dataclass
from typing import NoReturn

from ..cosim.errors import ComponentError, ConfigError, SimulationError, one_line
from .census import claimed_elsewhere, process_start_monotonic
from .config import (
    PARAMETERS,
    RUN_CODE_SUFFIX,
    check_participants,
    check_rtf_set,
    declare_component_parameters,
    make_node,
    read_config,
)
from .entry import (
    EXIT_BAD_INPUT,
    EXIT_FAILED,
    EXIT_OK,
    ROLE_NAME,
    command_roles,
    exit_process,
    process_label,
    refused_at_start,
)
from .teardown import guarded_teardown

#: Where a node process's start goes, in order (monotonic times in its statistics, the launcher's
#: ``startup_phases_s``): the process started (a node forked by the separate layout's node host,
#: nodes.node_host: its fork, after the host's imports); the package imported; rclpy initialised; its nodes
#: made and their parameters read (the scenario loaded); a participant's component prepared
#: before the bus (``prepared``); the t0 bus solved (conductor) or received; its actors built
#: (the conductor's roll call may still run); the conductor's first tick (``t0``).
STARTUP_PHASES = ("process", "imported", "rclpy", "configured", "prepared", "bus", "actors", "t0")
#: The roles that are not components of a scenario.
SERVICE_ROLES = ("conductor", "recorder")

ACK_LIMIT_S = 1.0  # the last states and statuses reaching their readers, all writers together
#: a run refused on a busy domain: its status reaches its own nodes at once on loopback, and the
#: readers its writers matched are mostly the other run's, which never acknowledge
REFUSED_ACK_LIMIT_S = 0.2
USAGE = """usage: {prog} [ROLE ...] --ros-args -r __node:=ROLE [--params-file FILE.yaml] [-p NAME:=VALUE ...]

Node(s) of a tractor lockstep run: {nodes}. The role is the node name: conductor, recorder, or a
component of the scenario (engine, tcu, cvt, body, tyre_soil, load, hitch, ...).
Run parameters (all nodes, or the role named):
{params}
Physics parameters: any dotted key of the parameter file (-p vehicle.front_ballast_kg:=1500.0),
given to every node (the params file's /** block).
Exit codes: 0 done, 1 run failed, 2 bad parameters, 130/143 SIGINT/SIGTERM.
"""


def _params_source(args: list[str]) -> str:
    files = [args[i + 1] for i, a in enumerate(args[:-1]) if a == "--params-file"]
    return ", ".join(files) if files else "--params-file"


def _write_stats(
    stats_dir: str,
    names,
    cpu_s: float,
    wall_s: float,
    ticks: int,
    prof=None,
    startup: dict | None = None,
    compiled: list[str] | None = None,
) -> None:
    """The process's CPU statistics, with ``prof`` (node or ``loop`` -> phase -> s, nodes.profile)
    where its ticks went, with ``startup`` (:data:`STARTUP_PHASES` -> monotonic time [s])
    when it reached each phase of its start and, in a process hosting several components, with
    ``compiled``, the components it stepped through their kernels (nodes.kernel_step), into
    ``stats_dir``."""
    if not stats_dir:
        return
    data = {
        "nodes": list(names),
        "pid": os.getpid(),
        "cpu_s": cpu_s,
        "wall_s": wall_s,
        "ticks": ticks,
        "env": {k: os.environ.get(k) for k in ("ROS_AUTOMATIC_DISCOVERY_RANGE", "ROS_DOMAIN_ID")},
    }
    if compiled is not None:
        data["compiled_steps"] = list(compiled)
    if prof:
        data["profile"] = prof
    if startup:
        data["startup_monotonic_s"] = startup
    path = os.path.join(stats_dir, "-".join(names) + ".json")
    with open(path + ".tmp", "w", encoding="utf-8") as fh:
        json.dump(data, fh)
    os.replace(path + ".tmp", path)


def _usage_or_bad_names(names: list[str], argv: list[str], prog: str) -> int | None:
    """``--help`` (exit 0) or node names that cannot be (exit 2); None to go on."""
    user_args = argv[1 : argv.index("--ros-args")] if "--ros-args" in argv else argv[1:]
    if "-h" in user_args or "--help" in user_args:
        params = "\n".join(
            f"  {n} ({p.kind}, default {p.default!r}; {'/'.join(p.roles)}{', live' if p.live else ''}): {p.text}"
            for n, p in PARAMETERS.items()
        )
        print(
            USAGE.format(
                prog=os.path.basename(argv[0]) if argv else prog, nodes=", ".join(names) or "(by name)", params=params
            )
        )
        return EXIT_OK
    # the service roles, or a component of the scenario (checked once the scenario is read)
    bad = [n for n in names if not ROLE_NAME.match(n)]
    if bad or not names:
        print(
            f"{prog}: error: {'unknown node ' + bad[0] if bad else 'no role given'}: name the node "
            "(--ros-args -r __node:=ROLE) as conductor, recorder or a component of the scenario (engine, tcu, "
            "cvt, body, tyre_soil, load, ...)",
            file=sys.stderr,
        )
        return EXIT_BAD_INPUT
    return None


def _configure(names: list[str], loop, source: str, nodes: list, argv: list[str] | None = None) -> list:
    """One node per name (appended to ``nodes`` as it is made, so a failure still destroys it),
    each with its run parameters read and checked and its component's parameters declared,
    read-only; the configs."""
    cfgs = []
    for name in names:
        node = make_node(name)
        nodes.append(node)
        cfg = read_config(node, source, argv)
        cfgs.append(cfg)
        if name == "conductor":  # `ros2 param set ... rtf` checked from now on (start-up spins the node)
            node.add_on_set_parameters_callback(check_rtf_set)
        if name in cfg.scenario.subsystems:  # its component's parameters, before t0
            declare_component_parameters(node, cfg.scenario, name)
        loop.add_services(node)  # `ros2 param list/get` answer while the node runs
        check_participants(cfg)
        if name not in ("conductor", "recorder") and name not in cfg.scenario.subsystems:
            raise ConfigError(
                f"unknown node {name}; the scenario's components: {', '.join(cfg.scenario.subsystems)}",
                file=source,
                key="scenario",
            )
        if name == "recorder" and not cfg.bag_path:  # before waiting for anything
            raise ConfigError("the recorder needs bag_path", file=source, key="bag_path")
    return cfgs


def _hosted_components(names, nodes, cfgs, loop, marks: dict | None = None):
    """The t0 bus, the components this process hosts and, with the conductor, what its roll
    call heard so far (:class:`RollCallStart`, else None): the conductor solves the start (and
    sends the bus); without it, build what each component can before the bus
    (``cosim.start.prepare_component``), wait for the conductor's bus and build each from it.
    ``marks`` takes the monotonic times [s] of ``prepared`` and ``bus`` (:data:`STARTUP_PHASES`)."""
    marks = {} if marks is None else marks
    from ..cosim.start import build_component, prepare_component, start
    from .participant import DomainProbe, InitialBusWaiter

    scenario = cfgs[0].scenario
    hosts = [name for name in names if name in scenario.graph.names]
    if "conductor" in names:
        # another run's /clock on the domain refuses this one before the conductor announces it;
        # the probe's wiring watch is the first part of the conductor's roll call (RollCallStart)
        probe = DomainProbe(nodes[names.index("conductor")], loop, cfgs[names.index("conductor")].run_id)
        listening_since = time.monotonic()
        components, bus0 = probe.solve(lambda: start(scenario))
        marks["bus"] = time.monotonic()
        heard = RollCallStart(listening_since, tuple(probe.watch.others.values()))
        return bus0, {c.name: c for c in components if c.name in hosts}, heard
    waiter = InitialBusWaiter(nodes[0], loop, cfgs[0].startup_timeout_s, cfgs[0].run_id, cfgs[0].params_digest)
    # while the conductor solves the start (its bus comes in a second or so; DDS takes it in its
    # own threads meanwhile), build what each component can without it (the engine's fuel map)
    for name in hosts:
        prepare_component(scenario, scenario.graph.entry(name))
    warm_caller_lookup()
    marks["prepared"] = time.monotonic()
    loop.actors = [waiter]
    loop.run()
    marks["bus"] = time.monotonic()
    return waiter.bus, {name: build_component(scenario, scenario.graph.entry(name), waiter.bus) for name in hosts}, None


def warm_caller_lookup() -> None:
    """rclpy's logger finds the source line of its caller with ``inspect``, whose first call in
    a process scans every module loaded (~25 ms; a node's first log line took ~50 ms, more under
    load). Done once where the process would wait anyway (a participant, for the t0 bus), its
    "ready" line after the bus costs ~1 ms."""
    import inspect

    inspect.getframeinfo(inspect.currentframe())


@dataclass(frozen=True)
class RollCallStart:
    """What the conductor's roll call already has when the conductor is built: the monotonic
    time [s] its probe began listening for other runs' wirings (:class:`participant.DomainProbe`,
    during the steady start) and the wirings (key -> value) it took."""

    since_s: float
    wirings: tuple[dict, ...]


def attach_parameters(conductor) -> None:
    """``ros2 param set /tractor/conductor rtf X`` from now on changes the run's pace (the
    conductor's ``on_set_parameters``), and a value set during start-up, before the conductor
    existed (checked by config.check_rtf_set, taken by the parameter), is its pace from t0: rclpy
    answers the parameter services whenever the node is spun, and start-up spins it (the domain
    probe while the start is solved), so such a set was answered "successful" and then ignored."""
    # the conductor's callback checks as check_rtf_set did, then applies: one check from here on
    conductor.node.remove_on_set_parameters_callback(check_rtf_set)
    conductor.node.add_on_set_parameters_callback(conductor.on_set_parameters)
    rtf = float(conductor.node.get_parameter("rtf").value)
    if rtf != conductor.rtf:
        conductor.set_rtf(rtf)
        conductor.node.get_logger().info(f"rtf set to {rtf:g} before t0")


def _actors(names, nodes, cfgs, loop, bus0, hosted) -> list:
    """The conductor (with the recorder it hosts when a bag is asked for), a recorder of its
    own, and a participant per hosted component, in ``names`` order."""
    from .participant import Participant

    Conductor = None  # a participant's process imports no conductor
    if "conductor" in names or "recorder" in names:
        from .conductor import Conductor

    actors = []
    for node, name, cfg in zip(nodes, names, cfgs):
        graph = cfg.scenario.graph
        if name == "conductor":
            actor = Conductor(node, loop, cfg, bus0)
            if cfg.bag_path and cfg.recorder_host == "conductor" and "recorder" not in names:
                from .recorder import Recorder  # fed with the bytes the conductor takes

                actors.append(actor)
                actor = Recorder(node, loop, cfg, bus0, actor)
        elif name == "recorder":
            from .recorder import Recorder

            host = next((a for a in actors if isinstance(a, Conductor)), None)  # composed: tap it
            actor = Recorder(node, loop, cfg, bus0, host)
        else:
            # the conductor and the external consumers (the package's read the relayed bus; a
            # recorder of its own acknowledges t0 only once it has matched every state topic, and
            # the conductor waits for that)
            readers = 1 + sum(
                1
                for p in graph.readers_of[name]
                if p in cfg.participants and p not in cfg.free_running and p in cfg.external
            )
            actor = Participant(node, loop, cfg, hosted[name], bus0, graph, readers)
        actors.append(actor)
    return actors


def _close(actors, nodes, prog: str, code: int, ack_limit_s: float = ACK_LIMIT_S, code_path: str = "") -> int:
    """Close every bag (readable whatever ended the run), let the last status go out, destroy;
    the run's code written to ``code_path`` (if given) before the middleware's teardown."""
    for a in actors:
        close = getattr(a, "close", None)
        if close is not None:
            try:
                close()
            except Exception as exc:
                print(f"{prog}: error: closing the bag: {one_line(exc)}", file=sys.stderr)
                code = max(code, EXIT_FAILED)
    # From here on only the middleware works, under the guards of nodes.teardown (the run's
    # outcome is known: a hang ends the process, with this code where the GIL is free)
    if code_path:
        try:
            with open(code_path, "w", encoding="utf-8") as fh:
                fh.write(f"{code}\n")
        except OSError:
            pass  # the launcher then takes the process's exit code as it is
    with guarded_teardown(prog, code):
        _destroy(actors, nodes, ack_limit_s)
    return code


def _destroy(actors, nodes, ack_limit_s: float) -> None:
    """The last states and statuses acknowledged (up to ``ack_limit_s`` for all), the nodes
    destroyed, rclpy shut down."""
    import rclpy
    from rclpy.duration import Duration

    acked_by = time.monotonic() + ack_limit_s
    for a in actors:
        # the last states and the status reach their readers first: destroying a node whose
        # reliable writers still hold unacknowledged samples can block inside Fast DDS. One
        # limit for all writers: a composed process has two per node.
        for pub in (getattr(a, "state_pub", None), getattr(a, "status_pub", None)):
            if pub is not None:
                try:
                    pub.wait_for_all_acked(Duration(seconds=max(0.0, acked_by - time.monotonic())))
                except Exception:
                    pass
    for node in nodes:
        node.destroy_node()
    rclpy.try_shutdown()


def light_type_support_import() -> bool:
    """Every generated ROS message class imports ``import_type_support`` from
    ``rosidl_generator_py``, whose package ``__init__`` also imports its code generator (lark,
    empy, rosidl_parser: ~60 ms of CPU per node process, ~0.4 s in a separate-process launch).
    A node needs the function only: the package is entered in ``sys.modules`` without running
    its ``__init__``, with that function from its own module. Nothing is changed where the
    package is imported already or is not laid out so (then it is imported as usual). True if
    the light package is in place."""
    import importlib.util
    import types

    name = "rosidl_generator_py"
    if name in sys.modules:
        return False
    try:
        spec = importlib.util.find_spec(name)
        locations = list(spec.submodule_search_locations or []) if spec is not None else []
        if not any(os.path.isfile(os.path.join(d, "import_type_support_impl.py")) for d in locations):
            return False
        package = types.ModuleType(name, "rosidl_generator_py without its code generator (nodes.executables)")
        package.__path__ = locations
        package.__spec__ = spec
        sys.modules[name] = package
        from rosidl_generator_py.import_type_support_impl import import_type_support
    except Exception:
        sys.modules.pop(name, None)
        sys.modules.pop(name + ".import_type_support_impl", None)
        return False
    package.import_type_support = import_type_support
    package.__all__ = ["import_type_support"]
    return True


def run_nodes(names: list[str], args: list[str] | None = None) -> int:
    """Host the named nodes in this process until the run ends; returns the exit code."""
    argv = list(sys.argv if args is None else args)
    marks = {"process": process_start_monotonic(), "imported": time.monotonic()}  # STARTUP_PHASES
    prog = process_label(names)
    early = _usage_or_bad_names(names, argv, prog)
    if early is not None:
        return early
    refusal = claimed_elsewhere(names, marks["process"])
    if refusal:  # before the start-up's imports and DDS: a second or more of CPU each, on a busy machine
        return refused_at_start(prog, names, refusal)
    light_type_support_import()  # before the first message class
    from .loop import install_signal_handlers

    install_signal_handlers()
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    source = _params_source(argv)
    try:
        rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    except Exception as exc:
        print(f"{prog}: error: cannot read the ROS arguments ({source}): {one_line(exc)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    marks["rclpy"] = time.monotonic()

    from .. import wire
    from .loop import StopRequested, WaitLoop
    from .participant import RunFailure, RunRefused

    nodes, actors, cfgs = [], [], []
    code = EXIT_OK
    ack_limit_s = ACK_LIMIT_S
    try:
        loop = WaitLoop(rclpy.get_default_context())
        cfgs = _configure(names, loop, source, nodes, argv)
        marks["configured"] = time.monotonic()
        bus0, hosted, heard = _hosted_components(names, nodes, cfgs, loop, marks)
        from .kernel_step import compile_steps, kernel_min_ticks

        compiled = None if len(hosted) < 2 else []
        if compiled is not None and cfgs[0].steps >= kernel_min_ticks():
            compiled = compile_steps(hosted, bus0)  # composed, and long enough: through the kernels
        actors = loop.actors = _actors(names, nodes, cfgs, loop, bus0, hosted)
        marks["actors"] = time.monotonic()
        for actor in actors:  # `ros2 param set /tractor/conductor rtf X` during the run
            if getattr(actor, "name", "") == "conductor":
                attach_parameters(actor)
                if heard is not None:  # its roll call began with the probe, before the steady start
                    actor.roll_call_began(heard.since_s, heard.wirings)
        for node, name, c in zip(nodes, names, cfgs):  # through the node logger: /rosout and the console
            node.get_logger().info(
                f"ready: {name} of scenario {c.scenario.name} "
                f"({c.scenario.variants.get(name, 'lockstep')}), {c.steps} ticks of "
                f"{c.scenario.step_s * 1e3:g} ms"
            )
        cpu0, wall0 = time.process_time(), time.monotonic()
        loop.run()
        code = max((getattr(a, "exit_code", 0) for a in actors), default=0)
        ticks = max((getattr(a, "k", 0) for a in actors), default=0)
        for node in nodes:
            (node.get_logger().info if code == EXIT_OK else node.get_logger().error)(
                f"stopped after {ticks} ticks (exit code {code})"
            )
        # from the first tick on (start-up and DDS discovery are not part of the cost per tick)
        started = [a.cpu_start for a in actors if getattr(a, "cpu_start", None) is not None]
        cpu_from = min(started) if started else cpu0
        prof = {getattr(a, "name", type(a).__name__): a.prof.as_dict() for a in actors if getattr(a, "prof", None)}
        if loop.prof is not None:
            prof["loop"] = loop.prof.as_dict()
        conductor = next((a for a in actors if getattr(a, "name", "") == "conductor"), None)
        if conductor is not None and conductor.t_start:
            marks["t0"] = conductor.t_start
        cpu_s, wall_s = time.process_time() - cpu_from, time.monotonic() - wall0
        _write_stats(cfgs[0].stats_dir, names, cpu_s, wall_s, ticks, prof, marks, compiled)
    except ConfigError as exc:
        print(f"{prog}: error: {exc}", file=sys.stderr)
        code = EXIT_BAD_INPUT
    except StopRequested as exc:
        # `ros2 launch` stops every node as soon as the conductor exits: a participant that
        # has stepped and published every tick has done its run, whether `done` reached it or not
        participants = [a for a in actors if hasattr(a, "complete")]
        complete = bool(participants) and len(participants) == len(actors) and all(a.complete for a in participants)
        code = EXIT_OK if complete else 128 + exc.signum
        for a in actors:
            if getattr(a, "name", "") == "conductor" and a.running and not a.finished:
                a.report(wire.STATUS_ERROR, f"stopped by {exc}")
                a.write_partial(f"stopped by {exc}")
    except RunRefused as exc:
        # another run holds the domain: said here, and on the status topic under this run's id
        # only (a node without one would stop whatever run holds the domain)
        code = _failed(prog, nodes, [a for a in actors if getattr(a, "run_id", "")], " ".join(str(exc).split()))
        ack_limit_s = REFUSED_ACK_LIMIT_S
    except (RunFailure, ComponentError, SimulationError) as exc:
        code = _failed(prog, nodes, actors, " ".join(str(exc).split()))
    except Exception as exc:  # a codec or node error: name the node(s), stop the run
        code = _failed(prog, nodes, actors, f"{'+'.join(names)}: {one_line(exc)}")
    finally:
        stats_dir = cfgs[0].stats_dir if cfgs else ""
        code_path = os.path.join(stats_dir, "-".join(names) + RUN_CODE_SUFFIX) if stats_dir else ""
        code = _close(actors, nodes, prog, code, ack_limit_s, code_path)
    # The run is over and its code known. `ros2 launch` (and its harness) sends SIGINT to every
    # node as soon as the conductor exits; Python's finalization puts SIGINT and SIGTERM back to
    # their default action (death by the signal, exit -2) unless they are ignored, so a node that
    # finished its run would be reported as killed. From here on, both are ignored.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    return code


def _failed(prog: str, nodes, actors, message: str) -> int:
    """A run that cannot go on: one line on stderr and /rosout, the error on the status topic."""
    print(f"{prog}: error: {message}", file=sys.stderr)
    _log_error(nodes, message)
    _report(actors, message)
    return EXIT_FAILED


def _log_error(nodes, message: str) -> None:
    """The error through each node's logger too (/rosout), besides the one line on stderr."""
    for node in nodes:
        try:
            node.get_logger().error(message)
        except Exception:  # a logger of a context already shut down: stderr has it
            pass


def _report(actors, message: str) -> None:
    """The error on the status topic (every node stops) and, where the conductor runs here, the
    run's results and time series up to the last completed tick (``status: failed``)."""
    from .. import wire

    for a in actors:
        try:
            if hasattr(a, "report_error"):
                a.report_error(message)
            elif hasattr(a, "report"):
                a.report(wire.STATUS_ERROR, message)
            if hasattr(a, "write_partial"):
                a.write_partial(message)
        except Exception:
            pass


def main(args: list[str] | None = None) -> NoReturn:
    """``tractor_sim_node [ROLE ...] [--ros-args ...]``: the roles given, or the one the
    ``__node`` remap names. The executable's entry point: it ends the process (see
    :func:`exit_process`); :func:`run_nodes` returns the exit code instead."""
    exit_process(run(args))


def run(args: list[str] | None = None) -> int:
    """The node(s) of ``tractor_sim_node``'s command line, run to the end; the exit code."""
    argv = list(sys.argv if args is None else args)
    names, options, error = command_roles(argv)
    if error:
        print(error, file=sys.stderr)
        return EXIT_BAD_INPUT
    end = argv.index("--ros-args") if "--ros-args" in argv else len(argv)
    return run_nodes(names, [argv[0]] + options + argv[end:])


if __name__ == "__main__":
    from . import node_host  # (standard library only at its import)

    if node_host.is_host_command(sys.argv):  # the separate layout's: imports once, forks a node per role
        sys.exit(node_host.main())
    signal.signal(signal.SIGPIPE, signal.SIG_DFL)
    main()
