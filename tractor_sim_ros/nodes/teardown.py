"""The guards around the middleware's teardown of a process whose run's outcome is known.

Fast DDS 2.14.5 (the rmw of the PyPI rclpy) can hang deleting a participant: measured under load
about once in 30 launches of nine processes, the last ``destroy_node`` -> rmw's
``destroy_participant`` -> ``DomainParticipant::set_listener(nullptr)``, which busy-waits for a
discovery callback of another thread to end, and that callback (a remote writer's removal) waits
for a mutex in ``onWriterDiscovery`` (gdb of a hung node: the main thread at 100 % of a core for
the 90 s it was given; docs/explanation/lockstep.md "End"). Without a guard such a process spins
until SIGKILLed, for ever under ``ros2 run``. Two guards, because the outcome is known:

* a hang that releases the GIL: a Python watchdog exits with the run's code after
  ``TEARDOWN_LIMIT_S``;
* a hang that holds it cannot be ended from Python with a chosen code: faulthandler's own C
  thread writes every thread's stack to stderr after ``TEARDOWN_DUMP_S`` (so the log names
  where it hung) and ends the process with exit 1.

Used by the node executable (``nodes.executables``) and ``tractor-sim play`` (``nodes.player``).
"""

from __future__ import annotations

import contextlib
import datetime
import faulthandler
import os
import sys
import threading
from collections.abc import Iterator

TEARDOWN_LIMIT_S = 3.0  # acks + destroying the nodes after the run: more is a middleware hang
#: When a teardown that holds the GIL is still running, its stack goes to stderr and the process
#: ends with exit 1 (faulthandler's own thread, which needs no GIL, calls ``_exit(1)``: no thread
#: that could give the run's code can run). Before ``launch``'s SIGKILL: it sends SIGINT when the
#: conductor exits, SIGTERM 5 s later, SIGKILL 5 s after that.
TEARDOWN_DUMP_S = 6.0
#: The first line of that stack, as faulthandler writes it.
TEARDOWN_HANG_MARK = f"Timeout ({datetime.timedelta(seconds=TEARDOWN_DUMP_S)})!"


@contextlib.contextmanager
def guarded_teardown(prog: str, code: int) -> Iterator[None]:
    """Run the block (acknowledgements, ``destroy_node``, ``rclpy.try_shutdown``) under both
    guards: a block that takes over ``TEARDOWN_LIMIT_S`` with the GIL free ends the process with
    ``code`` (one line on stderr naming ``prog``); one that holds the GIL for ``TEARDOWN_DUMP_S``
    ends it with exit 1 after every thread's stack. Both are disarmed when the block ends."""
    faulthandler.dump_traceback_later(TEARDOWN_DUMP_S, exit=True)
    watchdog = threading.Timer(TEARDOWN_LIMIT_S, _exit_after_hung_teardown, (prog, code))
    watchdog.daemon = True
    watchdog.start()
    try:
        yield
    finally:
        watchdog.cancel()
        faulthandler.cancel_dump_traceback_later()


def _exit_after_hung_teardown(prog: str, code: int) -> None:
    print(
        f"{prog}: the middleware's teardown took over {TEARDOWN_LIMIT_S:g} s; exiting with the run's code {code}",
        file=sys.stderr,
        flush=True,
    )
    os._exit(code)
