"""Logging (issue 32, item 6): a logger per module, one configuration point for the command line
(``-v/--verbose`` DEBUG, default INFO as ``tractor-sim: note: ...``, ``-q/--quiet`` WARNING), and
the nodes' handler that hands the package's records to the node's ROS logger."""

import logging
import os

import pytest
from conftest import SCENARIOS

from tractor_sim_ros.cli import build_parser, configure_logging, log_level, main
from tractor_sim_ros.cosim import fast

PLOUGH = os.path.join(SCENARIOS, "plough_1d.yaml")
# load.implement_draft and the hitch have no compiled kernel: the run says so once, as a note
IMPLEMENT = os.path.join(SCENARIOS, "plough_implement.yaml")
DEBUG_LINE = "tractor-sim: debug: cosim.master: co-simulation of plough_1d: "
FALLBACK = "steps every component in Python"


def test_a_modules_debug_line_shows_under_verbose_only(capsys):
    assert main(["run", PLOUGH, "--duration", "0.2", "--quiet"]) == 0
    assert DEBUG_LINE not in capsys.readouterr().err
    for argv in (["-v", "run", PLOUGH], ["run", PLOUGH, "-v"], ["run", PLOUGH, "--verbose"]):
        assert main([*argv, "--duration", "0.2", "--quiet"]) == 0
        err = capsys.readouterr().err
        assert DEBUG_LINE in err, (argv, err)
        assert f"{DEBUG_LINE}20 steps of 0.01 s" in err  # 0.2 s / 10 ms (the scenario's step) = 20 steps


@pytest.mark.parametrize("quiet", [[], ["-q"], ["--quiet"]])
def test_a_note_shows_by_default_and_not_under_quiet(capsys, monkeypatch, quiet):
    monkeypatch.setattr(fast, "_SAID", set())  # said once per process: forget the other tests' runs
    # a run that asks for the compiled path (a run this short steps in Python by default, and
    # has nothing to say)
    monkeypatch.setattr(fast, "MODE", "compiled")
    assert main(["run", IMPLEMENT, "--duration", "0.2", *quiet]) == 0
    notes = [line for line in capsys.readouterr().err.splitlines() if FALLBACK in line]
    if quiet:
        assert notes == []
    else:
        assert len(notes) == 1 and notes[0].startswith("tractor-sim: note: "), notes


def test_the_levels_of_the_options():
    parse = build_parser().parse_args
    assert log_level(parse(["report", "a.mcap"])) == logging.INFO
    assert log_level(parse(["report", "a.mcap", "-q"])) == logging.WARNING
    assert log_level(parse(["report", "a.mcap", "-v"])) == logging.DEBUG
    assert log_level(parse(["-v", "report", "a.mcap", "-q"])) == logging.DEBUG  # -v wins


def test_each_level_has_its_prefix_and_the_logger_is_put_back(capsys):
    log = logging.getLogger("tractor_sim_ros.analysis.some_module")
    package = logging.getLogger("tractor_sim_ros")
    before = (package.level, package.propagate, list(package.handlers))
    restore = configure_logging(logging.INFO)
    try:
        log.debug("hidden")
        log.info("a note")
        log.warning("a warning")
        log.error("an error")
    finally:
        restore()
    assert capsys.readouterr().err.splitlines() == [
        "tractor-sim: note: a note",
        "tractor-sim: warning: a warning",
        "tractor-sim: error: an error",
    ]
    assert (package.level, package.propagate, list(package.handlers)) == before
    restore = configure_logging(logging.WARNING)
    try:
        log.info("a note")
        log.warning("a warning")
    finally:
        restore()
    assert capsys.readouterr().err.splitlines() == ["tractor-sim: warning: a warning"]


class FakeRosLogger:
    """What a node's logger offers the handler: a method per severity (no fatal: CRITICAL goes
    to error) and its effective severity (rclpy's LoggingSeverity numbers)."""

    def __init__(self, severity: int = 10):
        self.lines: list[tuple[str, str]] = []
        self.severity = severity

    def get_effective_level(self) -> int:
        return self.severity

    def debug(self, text):
        self.lines.append(("debug", text))

    def info(self, text):
        self.lines.append(("info", text))

    def warning(self, text):
        self.lines.append(("warning", text))

    def error(self, text):
        self.lines.append(("error", text))


@pytest.fixture(autouse=True)
def no_node_handler_of_an_earlier_test():
    """A node an earlier test made in this worker process may have left its handler on the
    package's logger (one per process, nodes.ros_logging.install): each test here starts without
    one, and the earlier one is put back after."""
    package = logging.getLogger("tractor_sim_ros")
    earlier = [h for h in package.handlers if type(h).__name__ == "RosLogHandler"]
    level = package.level
    for h in earlier:
        package.removeHandler(h)
    yield
    for h in earlier:
        package.addHandler(h)
    package.setLevel(level)


class FakeNode:
    def __init__(self, logger):
        self.logger = logger
        self.up = True
        self.context = self  # rclpy's node.context, whose ok() is False once it is shut down

    def ok(self):
        return self.up

    def get_logger(self):
        return self.logger


def _log_each_level(name="tractor_sim_ros.cosim.fast"):
    log = logging.getLogger(name)
    log.debug("d")
    log.info("i")
    log.warning("w")
    log.error("e")
    log.critical("c")


def test_the_nodes_handler_routes_each_level_to_the_ros_logger():
    from tractor_sim_ros.nodes.ros_logging import install

    package = logging.getLogger("tractor_sim_ros")
    level = package.level
    ros = FakeRosLogger(severity=10)  # DEBUG
    uninstall = install(FakeNode(ros))
    try:
        install(FakeNode(FakeRosLogger()))  # a second node of the process: the first one's handler stays the only one
        assert sum(type(h).__name__ == "RosLogHandler" for h in package.handlers) == 1
        _log_each_level()
    finally:
        uninstall()
    assert ros.lines == [
        ("debug", "[cosim.fast] d"),
        ("info", "[cosim.fast] i"),
        ("warning", "[cosim.fast] w"),
        ("error", "[cosim.fast] e"),
        ("error", "[cosim.fast] c"),
    ]
    assert package.level == level and not any(type(h).__name__ == "RosLogHandler" for h in package.handlers)


def test_the_nodes_handler_follows_the_nodes_severity_and_leaves_with_its_context():
    from tractor_sim_ros.nodes.ros_logging import install

    package = logging.getLogger("tractor_sim_ros")
    ros = FakeRosLogger(severity=30)  # --log-level warn
    node = FakeNode(ros)
    uninstall = install(node)
    try:
        _log_each_level("tractor_sim_ros.analysis.report")
        assert [s for s, _ in ros.lines] == ["warning", "error", "error"]
        node.up = False  # rclpy.shutdown()
        _log_each_level()
        assert len(ros.lines) == 3
        assert not any(type(h).__name__ == "RosLogHandler" for h in package.handlers)
    finally:
        uninstall()


def test_the_nodes_handler_with_an_rclpy_node(capfd):
    """A real node's logger (rclpy's RcutilsLogger, which refuses a second severity from one
    calling line: the handler calls each from its own line), on ROS's console (stderr)."""
    rclpy = pytest.importorskip("rclpy")
    from rclpy.node import Node

    from tractor_sim_ros.nodes.ros_logging import RosLogHandler, install

    context = rclpy.Context()
    rclpy.init(context=context)
    failed = []
    try:
        node = Node("logging_probe", context=context)
        uninstall = install(node)
        try:
            handler = next(h for h in logging.getLogger("tractor_sim_ros").handlers if isinstance(h, RosLogHandler))
            handler.handleError = failed.append  # what logging does with an exception in emit
            _log_each_level()
            _log_each_level()  # again: the same severities from the same lines
        finally:
            uninstall()
            node.destroy_node()
    finally:
        rclpy.shutdown(context=context)
    err = capfd.readouterr().err
    assert failed == []
    # rclpy's default severity is INFO: no debug line
    shown = [line.split("]: ", 1)[1] for line in err.splitlines() if "[logging_probe]: " in line]
    assert shown == ["[cosim.fast] i", "[cosim.fast] w", "[cosim.fast] e", "[cosim.fast] c"] * 2, err
    for severity in ("[INFO]", "[WARN]", "[ERROR]", "[FATAL]"):
        assert severity in err


def test_every_command_takes_verbose_and_quiet(capsys):
    from tractor_sim_ros.cli import commands

    for module in commands():
        name = module.__name__.rsplit(".", 1)[1]
        with pytest.raises(SystemExit) as stop:
            main([name, "--help"])
        assert stop.value.code == 0, name
        usage = capsys.readouterr().out
        assert "-v, --verbose" in usage and "-q, --quiet" in usage, name
