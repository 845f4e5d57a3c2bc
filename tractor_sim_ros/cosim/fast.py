"""The fast path of the in-process master: the same two-phase macro step, compiled into one loop.

Where every component of a run offers a compiled step kernel (``Component.fast_kernel()``
returns a :class:`Kernel`), :func:`prepare` lays the bus out as one float64 array (port ->
index, in the bus's order), generates the source of one loop that, per macro step, calls every
kernel in stepping order on the bus of t_k (each writes its outputs into the bus being built
for t_k+1: the Jacobi scheme of :mod:`cosim.master`, unchanged), tests the step's outputs
(the sum of every value that must be finite, as :class:`cosim.outputs.Guard` does), merges and
logs into the run's preallocated :class:`cosim.metrics.TimeSeries`. The loop is compiled once
with numba and its machine code cached, in a file named by a digest of its source and of the
kernels' own sources (``Kernel.version``), so a change to either compiles afresh.

A kernel is a second implementation of its component's plain ``step``, which stays the
reference: the same arithmetic in the same order, so both give the same bits (checked by
``test/test_fast_path.py``). The loop hands a step back to the plain Python components where a
kernel says its step would stop the run (an engine out of its envelope) or an output is not
finite: every state goes back to t_k (:meth:`Kernel.load_state`), the bus of t_k becomes a dict
again and the master's Python loop runs from that step on, raising the error with its own
message (or going on, for a false alarm of the sum).

A component without a kernel (a user's plug-in, a subclass that overrides ``step``) runs the
whole run in Python, as before; the master says so once per component class (a note, INFO, on the
``tractor_sim_ros.cosim.fast`` logger). ``NUMBA_DISABLE_JIT=1`` runs the same loop as Python.

When a run takes the compiled loop (:data:`MODE`): getting it costs a process numba's import and
the loop's cached machine code, ~0.6 s of CPU, which a short run never pays back (``tractor-sim
run`` of 10 s of ``plough_1d``: 1.73 s compiled against 0.96 s in Python, medians of 5, at 0.47 us
per unit of the speed yardstick; docs/reference/speed.md). So,
by default (``"auto"``), a run first steps :data:`PROBE_STEPS` in Python, timed, and then takes
the compiled loop from that step on only if its remaining steps at that rate, with what this
process has already spent in Python on runs of the same components, would cost at least what
the loop costs to get (:func:`cost_to_compile_s`; nothing once the process holds it): the rule
of ski rental (rent until the rent paid equals the price, then buy), at most twice the cost of
the better choice made knowing the future. A process that runs many short runs (a study's
worker, the test suite) thus takes the loop once it has spent that much in Python, and every run
after from its first step. The loop takes over from the Python components' state at that step
(each kernel is built from its component's state then): the same bits as either path alone
(``test/test_fast_path.py``). The price assumes the machine code is cached: on a machine's first
long run the loop is compiled instead (8-25 s), as without the tier-up.
"""

from __future__ import annotations

import hashlib
import importlib.util
import logging
import os
import sys
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from types import ModuleType
from typing import Any

import numpy as np

from .metrics import TimeSeries

LOG = logging.getLogger(__name__)
_MODES = {"": "auto", "auto": "auto", "1": "compiled", "0": "python"}
if os.environ.get("TRACTOR_SIM_FAST_PATH", "") not in _MODES:
    LOG.warning("TRACTOR_SIM_FAST_PATH=%s is not one of 0, 1, auto: taken as auto", os.environ["TRACTOR_SIM_FAST_PATH"])
#: How the runs of this process step (``TRACTOR_SIM_FAST_PATH``): ``"auto"`` (unset or ``auto``;
#: the module doc's tier-up), ``"compiled"`` (``1``: the compiled loop from the first step,
#: wherever every component has a kernel; the benchmarks and the equality tests set it) or
#: ``"python"`` (``0``: every step in Python).
MODE = _MODES.get(os.environ.get("TRACTOR_SIM_FAST_PATH", ""), "auto")
#: The steps [macro steps] an ``"auto"`` run takes in Python, timed, before it decides.
PROBE_STEPS = 100
#: numba's import [s of CPU], its first load of compiled code and its share of the process's exit,
#: which the compiled loop needs and a 1-D run in Python does not: ``tractor-sim run`` of 1 s of
#: ``plough_1d`` took 0.59 s more CPU compiled than in Python (means of 6, alternated, calib.py
#: 0.42 -> 0.25 us per unit; docs/reference/speed.md).
NUMBA_IMPORT_S = 0.5
#: The generated loop's cached machine code loaded [s of CPU] where numba runs already (the 3-D
#: path's Python steps use its compiled forces): 0.03-0.05 s for ``plough_3d`` (the same page).
LOOP_LOAD_S = 0.05
_SAID: set[str] = set()  # the component classes whose fallback was reported (once each)
_RENT_S: dict[tuple[str, ...], float] = {}  # Python seconds spent on runs of these components
_HELD: set[tuple[str, ...]] = set()  # the component tuples whose loop this process holds
_NO_LOOP: set[tuple[str, ...]] = set()  # those with a component without a kernel ("auto" stops asking)
#: how the last run of this process stepped: "compiled" (some steps or all) or "python"
last_path = ""


def components_key(components: Sequence[Any]) -> tuple[str, ...]:
    """The classes of a run's components, in stepping order: what the tier-up counts by."""
    return tuple(f"{type(c).__module__}.{type(c).__qualname__}" for c in components)


def cost_to_compile_s(key: tuple[str, ...]) -> float:
    """What taking the compiled loop costs this process for runs of the components ``key`` [s]:
    0 once it holds the loop, else :data:`LOOP_LOAD_S`, plus :data:`NUMBA_IMPORT_S` where numba
    is not imported yet."""
    if key in _HELD:
        return 0.0
    return LOOP_LOAD_S + (0.0 if "numba" in sys.modules else NUMBA_IMPORT_S)


def first_try_step(components: Sequence[Any], n_steps: int) -> int:
    """The step at which a run of ``n_steps`` steps asks :func:`worth_compiling` (-1: never): 0
    in ``"compiled"`` mode or where this process holds the loop, -1 in ``"python"`` mode or for
    components of which one has no kernel, else the end of the probe (``n_steps`` at most: a run
    no longer than the probe steps in Python)."""
    global last_path
    last_path = "python"
    key = components_key(components)
    if MODE == "python" or (MODE == "auto" and key in _NO_LOOP):
        return -1
    if MODE == "compiled" or key in _HELD:
        return 0
    return min(PROBE_STEPS, n_steps)


def worth_compiling(components: Sequence[Any], python_s: float, steps_done: int, steps_left: int) -> bool:
    """Whether a run that has stepped ``steps_done`` steps in Python in ``python_s`` seconds takes
    the compiled loop for its ``steps_left`` (the module doc's ski rental): always in
    ``"compiled"`` mode; in ``"auto"``, where this process's Python seconds on runs of the same
    components, this run's and its remaining steps' at the same rate reach
    :func:`cost_to_compile_s`."""
    if MODE != "auto":
        return MODE == "compiled"
    key = components_key(components)
    rate_s = python_s / steps_done if steps_done else 0.0
    return _RENT_S.get(key, 0.0) + python_s + steps_left * rate_s >= cost_to_compile_s(key)


def pay_rent(components: Sequence[Any], python_s: float) -> None:
    """Count a run's seconds of Python steps for its components (:func:`worth_compiling`)."""
    key = components_key(components)
    if key not in _HELD:
        _RENT_S[key] = _RENT_S.get(key, 0.0) + python_s


@dataclass
class Kernel:
    """A component's compiled step: ``step`` is a numba function
    ``(t, h, bus, new, inp, out, st, p, tb) -> int`` (models.kernels_1d's doc), defined at
    module level (the generated loop imports it by ``step.__module__`` and ``__name__``);
    ``inputs`` and ``outputs`` the bus names behind ``inp`` and ``out``, in the kernel's order;
    ``state``, ``params`` float64 arrays, ``tables`` a tuple of float64 arrays; ``load_state``
    writes a state array back into the component (for the hand-over to its plain step);
    ``version``: a digest of the sources the kernel is compiled from. An entry of ``inputs``
    that is an int is passed as it is (a flag, -1 for "none"), not looked up on the bus."""

    step: Any
    inputs: tuple[str | int, ...]
    outputs: tuple[str, ...]
    state: np.ndarray
    params: np.ndarray
    tables: tuple[np.ndarray, ...]
    load_state: Callable[[np.ndarray], None]
    version: str


def kernel_of(component: Any) -> Kernel | None:
    """The component's :class:`Kernel`, or None (no ``fast_kernel``, or it offers none: its
    class is a subclass it was not written for, or its ``step`` was replaced)."""
    make = getattr(component, "fast_kernel", None)
    if make is None or "step" in vars(component):
        return None
    # the class whose step runs: a kernel stands for it only as it was declared (a step
    # replaced on the class afterwards, e.g. a timing wrapper, has none)
    owner = next(k for k in type(component).__mro__ if "step" in vars(k))
    if vars(owner)["step"] is not getattr(owner, "_step_as_declared", None):
        return None
    kernel: Kernel | None = make()
    return kernel


def _say_fallback(component: Any, why: str) -> None:
    cls = type(component)
    key = f"{cls.__module__}.{cls.__qualname__}"
    if key in _SAID:
        return
    _SAID.add(key)
    # a note, not a fault: the run's results are the same, only slower (shown by default, not under -q)
    LOG.info(
        "%s (%s) %s: this run steps every component in Python (the fast path needs a compiled kernel for each)",
        getattr(component, "name", "?"),
        getattr(component, "spec", cls.__name__),
        why,
    )


def _cache_base() -> str:
    user = os.environ.get("NUMBA_CACHE_DIR")
    if user:
        return os.path.join(user, "tractor_sim_ros-loops")
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "tractor_sim_ros", "loops")


def _loop_source(kernels: Sequence[Kernel]) -> str:
    """The source of the compiled loop over ``kernels`` (module doc)."""
    lines = ["import math", "", "import numba", ""]
    for j, k in enumerate(kernels):
        lines.append(f"from {k.step.__module__} import {k.step.__name__} as kernel{j}")
    args = ", ".join(f"st{j}, pv{j}, in{j}, out{j}, p{j}, tb{j}" for j in range(len(kernels)))
    lines += [
        "",
        "",
        "@numba.njit(cache=True)",
        f"def loop(k_from, k_to, h, bus, new, n_checked, log_t, log_data, log_idx, {args}):",
        "    for k in range(k_from, k_to):",
        "        t = k * h",
    ]
    lines += [f"        pv{j}[:] = st{j}" for j in range(len(kernels))]
    calls = " and ".join(
        f"kernel{j}(t, h, bus, new, in{j}, out{j}, st{j}, p{j}, tb{j}) == 0" for j in range(len(kernels))
    )
    lines += [
        f"        if {calls}:",
        "            total = 0.0",
        "            for i in range(n_checked):",
        "                total += new[i]",
        "            if math.isfinite(total):",
        "                bus[:] = new",
        "                log_t[k + 1] = (k + 1) * h",
        "                for i in range(log_idx.shape[0]):",
        "                    log_data[k + 1, i] = bus[log_idx[i]]",
        "                continue",
        "        # a step to hand back: every state and the bus being built go back to t_k",
    ]
    lines += [f"        st{j}[:] = pv{j}" for j in range(len(kernels))]
    lines += ["        new[:] = bus", "        return k", "    return k_to", ""]
    return "\n".join(lines)


def _loop_module(kernels: Sequence[Kernel]) -> ModuleType:
    """The generated loop's module, written once under :func:`_cache_base` (numba caches its
    machine code next to it, keyed on the file: its name is the digest of its content)."""
    source = _loop_source(kernels)
    digest = hashlib.sha256("\n".join([source, *(k.version for k in kernels)]).encode()).hexdigest()[:16]
    name = f"loop_{digest}"
    directory = _cache_base()
    path = os.path.join(directory, f"{name}.py")
    if not os.path.exists(path):
        os.makedirs(directory, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=directory, suffix=".tmp")
        with os.fdopen(fd, "w") as fh:
            fh.write(source)
        if not os.path.exists(path):  # another process may have written it meanwhile
            os.replace(tmp, path)
        else:
            os.unlink(tmp)
    # a top-level module in sys.modules: numba's cached code imports it by name when it loads
    module_name = f"tractor_sim_ros_{name}"
    if module_name in sys.modules:
        return sys.modules[module_name]
    spec = importlib.util.spec_from_file_location(module_name, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[module_name] = module
    spec.loader.exec_module(module)
    return module


_MODULES: dict[tuple[str, ...], ModuleType] = {}


class FastRun:
    """A prepared fast run: the bus array and every kernel's arrays (module doc)."""

    def __init__(self, components: Sequence[Any], kernels: Sequence[Kernel], bus: dict[str, float], n_nan: int):
        self.components = components
        self.kernels = kernels
        self.names = tuple(bus)
        self.ints = {k for k, v in bus.items() if isinstance(v, int) and not isinstance(v, bool)}
        index = {name: i for i, name in enumerate(self.names)}
        self.bus = np.array([float(v) for v in bus.values()], dtype=np.float64)
        self.new = self.bus.copy()
        self.n_checked = len(self.names) - n_nan
        self.args: list[Any] = []
        for k in kernels:
            inp = np.array([index[n] if isinstance(n, str) else n for n in k.inputs], dtype=np.int64)
            out = np.array([index[n] for n in k.outputs], dtype=np.int64)
            self.args += [k.state, k.state.copy(), inp, out, k.params, k.tables]
        key = tuple(f"{k.step.__module__}.{k.step.__name__}:{k.version}" for k in kernels)
        module = _MODULES.get(key)
        if module is None:
            module = _MODULES[key] = _loop_module(kernels)
        self.loop = module.loop
        self.index = index
        # compiled (or its machine code loaded) now, by a call that takes no step
        self.loop(0, 0, 0.0, self.bus, self.new, 0, np.zeros(1), np.zeros((1, 1)), np.zeros(0, np.int64), *self.args)

    def advance(self, k0: int, k1: int, h: float, log: TimeSeries) -> int:
        """Steps k0 .. k1 - 1 (from t = k0 h), logged into rows k0 + 1 .. of ``log``; returns
        the first step not taken (k1, or the step handed back to Python)."""
        log_idx = np.array([self.index[s] for s in log.signals], dtype=np.int64)
        k = int(self.loop(k0, k1, h, self.bus, self.new, self.n_checked, log.t, log.data, log_idx, *self.args))
        log.rows = k + 1
        return k

    def hand_back(self) -> dict[str, float]:
        """Every component's state written back (its plain step goes on from it) and the bus
        as a dict (integers where the t0 bus had them)."""
        for kernel in self.kernels:
            kernel.load_state(kernel.state)
        return {n: (int(v) if n in self.ints else float(v)) for n, v in zip(self.names, self.bus.tolist())}


def prepare(components: Sequence[Any], bus: dict[str, float], n_nan: int) -> FastRun | None:
    """The fast run of ``components`` from the t0 ``bus`` (in :func:`cosim.outputs.nan_last`
    order, its last ``n_nan`` left out of the finite test), or None where one of them has no
    kernel (said once per component class) or the bus holds a value that is not a number."""
    global last_path
    last_path = "python"
    if MODE == "python":
        return None
    key = components_key(components)
    kernels = []
    for c in components:
        try:
            kernel = kernel_of(c)
        except Exception as exc:  # a kernel that cannot be built (no numba, say): the run still runs
            _say_fallback(c, f"could not build its compiled kernel ({type(exc).__name__}: {exc})")
            _NO_LOOP.add(key)
            return None
        if kernel is None:
            _say_fallback(c, "has no compiled step kernel")
            _NO_LOOP.add(key)
            return None
        if set(kernel.outputs) != set(c.outputs):
            _say_fallback(c, "has a kernel whose outputs are not its ports")
            _NO_LOOP.add(key)
            return None
        kernels.append(kernel)
    if not all(isinstance(v, (int, float)) for v in bus.values()):
        return None
    try:
        run = FastRun(components, kernels, bus, n_nan)
        last_path = "compiled"
        _HELD.add(key)
        return run
    except Exception as exc:  # a loop that does not compile: the run still runs, in Python
        LOG.warning("the fast path failed to start (%s: %s): this run steps in Python", type(exc).__name__, exc)
        _NO_LOOP.add(key)  # nor will it compile for the next run of these components ("auto")
        return None
