"""``tractor-sim``: the command line of the virtual tractor.

Every module of this package that defines ``add_parser(subparsers)`` and ``main(args)`` is a
command, listed in the order of its ``ORDER``: a new command is one new file. Bad input
(unknown variant or key, wrong type or range, broken CSV, missing file, not a bag) prints one
line naming the file, key and value, and exits with code 2; a run that cannot go on exits 1.
"""

from __future__ import annotations

import argparse
import importlib
import logging
import pkgutil
import sys
import warnings
from collections.abc import Callable

from .. import __version__, process_defaults  # noqa: F401  (process_defaults: before numpy loads)
from ..cosim.errors import ComponentError, ConfigError, SimulationError

EXIT_BAD_INPUT = 2

#: the ``extra=`` key of a record that keeps its own words before the message instead of the
#: level's (``tractor-sim launch: first tick ...``, ``tractor-sim: interrupted``): lines older
#: than the level prefixes, which users and tests read as they are
LINE_PREFIX = "line_prefix"

LOG = logging.getLogger(__name__)


def commands() -> list:
    """The command modules, in their ``ORDER``."""
    found = []
    for info in pkgutil.iter_modules(__path__):
        if info.name.startswith("_"):
            continue
        module = importlib.import_module(f"{__name__}.{info.name}")
        if hasattr(module, "add_parser") and hasattr(module, "main"):
            found.append(module)
    return sorted(found, key=lambda m: (getattr(m, "ORDER", 100), m.__name__))


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="tractor-sim",
        description="Virtual agricultural tractor: engine, power-split CVT, body, tyre-soil and drawbar load, "
        "as components of a co-simulation kernel (in one process or as ROS 2 nodes).",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    add_verbose(parser, default=False)
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for module in commands():
        p = module.add_parser(sub)
        p.set_defaults(_main=module.main)
        # after the command too (`tractor-sim run -v ...`); SUPPRESS: not given there keeps the
        # value given before the command
        add_verbose(p, default=argparse.SUPPRESS)
        try:  # a command without its own -q/--quiet (which says what else it leaves out)
            p.add_argument("-q", "--quiet", action="store_true", help="no notes: warnings and errors only")
        except argparse.ArgumentError:
            pass
    return parser


def add_verbose(p: argparse.ArgumentParser, default: object) -> None:
    """``-v/--verbose``: the debug lines of the package's modules too (``tractor-sim: debug: ...``)."""
    p.add_argument(
        "-v", "--verbose", action="store_true", default=default, help="debug lines of every module too (on stderr)"
    )


def main(argv: list[str] | None = None) -> int:
    # a renamed public name that a user's plug-in still uses (cosim.deprecation) is shown, once per
    # place: by default Python shows a DeprecationWarning only for the code of __main__
    warnings.filterwarnings("default", category=DeprecationWarning, message=r"tractor_sim_ros\.")
    parser = build_parser()
    args = parser.parse_args(argv)
    restore_logging = configure_logging(log_level(args))
    try:
        return args._main(args)
    except ConfigError as exc:
        LOG.error("%s", exc)
        return EXIT_BAD_INPUT
    except (SimulationError, ComponentError) as exc:
        LOG.error("the run failed: %s", " ".join(str(exc).split()))
        return 1
    except OSError as exc:  # an output path that cannot be written (a directory, no permission, disk full)
        LOG.error("%s: %s", exc.filename or "", exc.strerror or exc)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        LOG.warning("interrupted", extra={LINE_PREFIX: "tractor-sim"})
        return 130
    finally:
        restore_logging()


#: how a record of the package is shown on stderr, by level (the command's other lines' style)
_PREFIX = {logging.DEBUG: "debug", logging.INFO: "note", logging.WARNING: "warning", logging.ERROR: "error"}


class _StderrHandler(logging.Handler):
    """``tractor-sim: note: ...`` (or the record's own words, :data:`LINE_PREFIX`) on the stderr
    of the moment (``sys.stderr`` looked up at each record: pytest's capsys and a caller's
    redirection swap it after the handler is made)."""

    def emit(self, record: logging.LogRecord) -> None:
        try:
            text = record.getMessage()
            if record.exc_info:
                text += "\n" + logging.Formatter().formatException(record.exc_info)
            own = getattr(record, LINE_PREFIX, None)
            if own is not None:  # a line with its own words (LINE_PREFIX)
                print(f"{own}: {text}", file=sys.stderr, flush=True)
                return
            prefix = _PREFIX.get(record.levelno, "error" if record.levelno > logging.ERROR else "debug")
            # a debug line says where it comes from (tractor_sim_ros.cosim.master -> cosim.master)
            where = f"{record.name.removeprefix('tractor_sim_ros.')}: " if record.levelno < logging.INFO else ""
            print(f"tractor-sim: {prefix}: {where}{text}", file=sys.stderr, flush=True)
        except Exception:
            self.handleError(record)


def log_level(args: argparse.Namespace) -> int:
    """The level of the package's logger for a command's options: ``-v/--verbose`` DEBUG (wins),
    ``-q/--quiet`` WARNING (what went wrong only), else INFO (notes too)."""
    if getattr(args, "verbose", False):
        return logging.DEBUG
    return logging.WARNING if getattr(args, "quiet", False) else logging.INFO


def configure_logging(level: int) -> Callable[[], None]:
    """The one configuration point of the command line's logging: every record of the
    ``tractor_sim_ros`` loggers at ``level`` or above goes to stderr as ``tractor-sim: LEVEL:
    message`` (LEVEL: debug, note, warning, error), not on to the root logger; returns what puts
    the package's logger back (``main`` may be called many times in one process: the tests)."""
    log = logging.getLogger("tractor_sim_ros")
    saved = (log.level, log.propagate, list(log.handlers))
    log.handlers[:] = [_StderrHandler()]
    log.propagate = False
    log.setLevel(level)

    def restore() -> None:
        log.setLevel(saved[0])
        log.propagate = saved[1]
        log.handlers[:] = saved[2]

    return restore
