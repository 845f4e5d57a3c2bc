"""``tractor_sim_node``, the node executable's entry point (pyproject.toml ``[project.scripts]``;
colcon installs it as ``lib/tractor_sim_ros/tractor_sim_node`` for ``ros2 run`` and launch files).

It reads the roles of its command line and the claims of its ROS domain (:mod:`nodes.census`)
before it imports anything of the start-up, then hands over to :func:`nodes.executables.main`.
Why first: a launch file starts seven node processes at once, and on a domain another run holds
each is refused; refused here, a node costs the interpreter, this module and the census (about
0.03 s of CPU) and rclpy's logging for its line (0.13 s), not ``nodes.executables``' imports
(the package, numpy: 0.25 s) - on one busy core the launch's seven refusals came 5.73 s after
its start against 5 s (``taskset -c 0 make test``, test_ros_isolation_paths). Standard library,
``nodes.census`` and the programs' environment defaults (``process_defaults``, set here before
anything loads numpy) only at import (test_import_budget)."""

from __future__ import annotations

import os
import re
import signal
import sys
from typing import NoReturn

from .census import claimed_elsewhere, process_start_monotonic

EXECUTABLE = "tractor_sim_node"
EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2
#: a role's name: the service roles (conductor, recorder) or a component of the scenario
ROLE_NAME = re.compile(r"^[a-z][a-z0-9_]*$")


def role_from_remap(argv: list[str]) -> str | None:
    """The node name a ``--ros-args -r __node:=NAME`` (or ``--remap``) gives, if any."""
    if "--ros-args" not in argv:
        return None
    ros = argv[argv.index("--ros-args") + 1 :]
    for i, arg in enumerate(ros):
        rule = ros[i + 1] if arg in ("-r", "--remap") and i + 1 < len(ros) else ""
        if rule.startswith("__node:=") or rule.startswith("__name:="):
            return rule.split(":=", 1)[1]
    return None


def command_roles(argv: list[str]) -> tuple[list[str], list[str], str]:
    """The roles a ``tractor_sim_node [ROLE ...] [OPTION ...] [--ros-args ...]`` command line
    ``argv`` names (its arguments before ``--ros-args``, or the one a ``__node`` remap gives),
    its options before ``--ros-args``, and an error line if the two disagree ("" if not)."""
    end = argv.index("--ros-args") if "--ros-args" in argv else len(argv)
    names = [a for a in argv[1:end] if not a.startswith("-")]
    options = [a for a in argv[1:end] if a.startswith("-")]
    remapped = role_from_remap(argv)
    if remapped is not None:
        if names and names != [remapped]:
            return (
                names,
                options,
                f"{EXECUTABLE}: error: the roles {' '.join(names)} and -r __node:={remapped} disagree: a __node "
                "remap renames every node of the process; give the roles as arguments to host several",
            )
        names = [remapped]
    return names, options, ""


def process_label(names: list[str]) -> str:
    """How a node process names itself in its lines: ``tractor_sim_ros engine+cvt``."""
    return "tractor_sim_ros " + "+".join(names)


def refused_at_start(prog: str, names: list[str], message: str) -> int:
    """The refusal of :func:`nodes.census.claimed_elsewhere`: one line on stderr and through each
    node's logger as its node would log it (``tractor.<name>``, the console and its log file; no
    node, no /rosout yet), exit 1. SIGINT and SIGTERM are ignored from here: ``launch`` stops a
    launch file's other nodes with SIGINT once its conductor has refused, and one taken while this
    line is written would end it with a KeyboardInterrupt traceback instead (no signal handler yet)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    print(f"{prog}: error: {message}", file=sys.stderr, flush=True)
    import rclpy.logging

    for name in names:
        rclpy.logging.get_logger(f"tractor.{name}").error(message)
    return EXIT_FAILED


def exit_process(code: int) -> NoReturn:
    """End the node process with exit code ``code`` without the interpreter's finalization (once
    its teardown is done: bags closed, nodes destroyed, the context shut down): Fast DDS's static
    destructors can hang at process exit (eProsima/Fast-DDS#1921, ros2/rmw_fastrtps#761), with
    SIGINT and SIGTERM ignored by then, so a node that had finished its run was SIGKILLed by
    `launch` after its grace periods (exit -9; seen once in a whole suite)."""
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


def main(args: list[str] | None = None) -> NoReturn:
    """``tractor_sim_node [ROLE ...] [--ros-args ...]``: refused at once if a run's claim holds
    its domain (:func:`nodes.census.claimed_elsewhere`), else :func:`nodes.executables.main`
    (which reads the claims again: the node host's forked nodes and ``python -m`` start there)."""
    argv = list(sys.argv if args is None else args)
    names, options, error = command_roles(argv)
    asks_help = "-h" in options or "--help" in options
    if names and not error and not asks_help and all(ROLE_NAME.match(n) for n in names):
        refusal = claimed_elsewhere(names, process_start_monotonic())
        if refusal:
            exit_process(refused_at_start(process_label(names), names, refusal))
    from .executables import main as run_main

    run_main(args)
