"""The t0 bus solved beside the nodes: the launcher's hand-over to the conductor (separate layout).

In the separate layout the conductor's process solves the start (:func:`cosim.start.start`: the
steady start's scipy import and every component built once, ~0.5 s of CPU uncontended, 1-1.5 s
while six other node processes start) before it sends the t0 bus, and every participant waits
for that bus. ``tractor-sim launch`` has loaded the scenario already: right after starting the
nodes it solves the same start in a thread of its own process (:func:`solve_in_background`) and
writes the bus into the run's work directory, the file the conductor's ``start_file`` parameter
names. The conductor takes the bus from that file when the key the file carries is the key of
the scenario the conductor loaded itself (:func:`start_key`: every parameter value, the files
by content, the duration, the step and the components), and solves the start itself when the
file is missing, late (:data:`WAIT_S`), unreadable, marked failed or of other values
(:func:`conductor_bus`): ``ros2 launch`` (no launcher, no ``start_file``) works as before.

The composed layout does not use it: its process builds every component anyway, and the
engine's fuel map (scipy.interpolate, which imports scipy.optimize) costs the import the steady
start would have saved (docs/reference/speed.md, "Start-up").

The bus travels as JSON: Python writes a float as its shortest repr, which reads back to the
same double (NaN and infinities too), and an int stays an int: the bus read is the bus solved,
bit for bit.
"""

from __future__ import annotations

import hashlib
import json
import os
import threading
import time

from ..cosim.errors import one_line
from .config import params_digest

#: the file's name in the run's work directory (``tractor-sim launch``'s temporary directory)
START_FILE = "t0_bus.json"
#: how long the conductor waits for a file that is named but not written yet [s]: the
#: launcher's solve starts with the nodes' processes and takes about as long as the conductor's
#: own (1-1.5 s on a loaded 2-core machine), the conductor needs the bus ~1.5 s after its start;
#: past this, solving itself is the shorter way
WAIT_S = 3.0
_POLL_S = 0.01


def start_key(scenario) -> str:
    """The key of what a start is solved from [a hex digest]: the scenario's parameter values
    (``nodes.config.params_digest``: files by content, the duration and the step) and its
    components (name, variant, external: the classes the start asks)."""
    entries = [[e.name, e.spec, bool(e.external)] for e in scenario.entries]
    text = json.dumps([params_digest(scenario), entries])
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def _write(path: str, data: dict) -> None:
    """``data`` as JSON into ``path``, atomically (a reader sees the whole file or none)."""
    tmp = path + ".tmp"
    with open(tmp, "w", encoding="utf-8") as fh:
        json.dump(data, fh)
    os.replace(tmp, path)


def write_start_file(path: str, load) -> None:
    """Solve the start of the scenario ``load()`` gives and write ``{"key", "bus", "solve_s"}``
    into ``path``; a start that fails writes ``{"key", "failed"}`` instead (the conductor then
    solves itself and reports the error as it would without the file). A scenario that does not
    load (the conductor then says why) writes nothing; nor does a directory removed meanwhile
    (the run is over)."""
    from ..cosim.start import start

    t = time.monotonic()
    try:
        scenario = load()
        key = start_key(scenario)
    except Exception:
        return
    try:
        _components, bus = start(scenario)
        data: dict = {"key": key, "bus": bus, "solve_s": time.monotonic() - t}
    except Exception as exc:
        data = {"key": key, "failed": one_line(exc)}
    try:
        _write(path, data)
    except OSError:
        pass


def solve_in_background(path: str, load) -> threading.Thread:
    """:func:`write_start_file` in a daemon thread of this process (the launcher's), started."""
    thread = threading.Thread(target=write_start_file, args=(path, load), name="t0-bus", daemon=True)
    thread.start()
    return thread


def read_start_file(
    path: str, key: str, outputs, wait_s: float = WAIT_S, clock=time.monotonic
) -> tuple[dict | None, str]:
    """The t0 bus in ``path`` if it was solved from ``key`` and holds every name of ``outputs``
    (waiting up to ``wait_s`` [s] for the file to appear): ``(bus, "")``, or ``(None, why)``."""
    end = clock() + wait_s
    while not os.path.exists(path):
        if clock() >= end:
            return None, f"{path} not written within {wait_s:g} s"
        time.sleep(_POLL_S)
    try:
        with open(path, encoding="utf-8") as fh:
            data = json.load(fh)
    except (OSError, ValueError) as exc:
        return None, f"{path} unreadable: {one_line(exc)}"
    found = data.get("key") if isinstance(data, dict) else None
    if found != key:
        return None, f"{path} was solved from other parameters (key {found}, not {key})"
    if "failed" in data:
        return None, f"the launcher's start failed: {data['failed']}"
    bus = data.get("bus")
    if not isinstance(bus, dict) or any(n not in bus for n in outputs):
        return None, f"{path} lacks outputs of the run"
    if not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in bus.values()):
        return None, f"{path} holds a value that is not a number"
    return bus, ""


def conductor_bus(scenario, path: str, wait_s: float = WAIT_S) -> tuple[dict, dict]:
    """The conductor's t0 bus when it hosts no component: from ``path`` (:func:`read_start_file`,
    the key of its own ``scenario``), else solved here (:func:`cosim.start.start`). Returns
    ``(bus, how)``: how is ``{"from": "file" or "solved", "why": the reason the file was not
    taken, "waited_s": how long the conductor waited for the file [s]}``."""
    t = time.monotonic()
    if path:
        outputs = [n for e in scenario.entries for n in e.outputs]
        bus, why = read_start_file(path, start_key(scenario), outputs, wait_s)
        if bus is not None:
            return bus, {"from": "file", "waited_s": time.monotonic() - t}
    else:
        why = "no start_file"
    waited = time.monotonic() - t
    from ..cosim.start import start

    return start(scenario)[1], {"from": "solved", "why": why, "waited_s": waited}
