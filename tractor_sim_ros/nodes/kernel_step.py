"""The hosted components of a composed process stepped through their compiled kernels.

A component with a step kernel (``cosim.fast.kernel_of``: the kernels of the in-process fast
path, ``tractor/kernels.py``) gets, as its instance's ``step``, a :class:`KernelStep`: the same
``step(t, h, bus) -> outputs`` made of one call of the compiled kernel, which does the plain
``step()``'s arithmetic in its order (``cosim.fast``; ``tractor-sim run`` steps the same kernels,
and ``test_ros_lockstep.py -k last_bit`` asks every series of a launch to equal the run's to the
bit). The bus is the participant's dict: the kernel's inputs are copied into a small float64 array
(as ``cosim.fast.FastRun`` copies the whole bus), its outputs read back as Python floats.

A step the kernel hands back (it returns 1: a stalled engine, a tractor dragged backwards) or
whose outputs are not all finite goes back to the component's plain ``step()`` from the state of
t_k, which raises the same error at the same step; from then on the component steps in Python
(the kernel's state and the component's are one again only at a hand-back).

Only where a process hosts several components (``--composed``), and only for a run long enough
to pay back (:data:`KERNEL_MIN_TICKS`): the compiled kernels' machine code (cached on disk by the
fast path) costs a node process numba's import and load at start, and in a process of its own a
component's step is a small part of a tick (docs/reference/speed.md).
``TRACTOR_SIM_FAST_PATH=0`` leaves every step in Python.
"""

from __future__ import annotations

import logging
import operator
import os
from typing import Any

LOG = logging.getLogger(__name__)

#: The shortest run [ticks] whose composed process steps its components through their kernels.
#: Loading them (numba's import and the cached machine code) costs the process about 0.5 s of CPU
#: at start, and a kernel step saves about 60 us a tick over the six plain steps of plough_1d:
#: composed launches with the fast path on against off (TRACTOR_SIM_FAST_PATH), 3 s of the cycle
#: 3.1-3.5 against 2.6-2.9 s of CPU, 60 s 4.62-4.67 against 4.48-4.52 s (two or three each), so it
#: pays back after about 8,000 ticks. A shorter run steps in Python, which gives the same bits
#: (test_kernel_step); 5,000 keeps every run of a minute or more at plough_1d's 10 ms (the lockstep
#: benchmarks' 60 s) compiled. ``TRACTOR_SIM_KERNEL_MIN_TICKS`` sets it (0: every run).
KERNEL_MIN_TICKS = 5000
KERNEL_MIN_TICKS_ENV = "TRACTOR_SIM_KERNEL_MIN_TICKS"


def kernel_min_ticks(environ: Any = os.environ) -> int:
    """:data:`KERNEL_MIN_TICKS`, or the whole number of ticks >= 0 that ``TRACTOR_SIM_KERNEL_MIN_TICKS``
    gives (a ConfigError naming the variable and its value otherwise)."""
    text = environ.get(KERNEL_MIN_TICKS_ENV, "")
    if text == "":
        return KERNEL_MIN_TICKS
    if not text.strip().isdigit():
        from ..cosim.errors import ConfigError

        raise ConfigError(f"{KERNEL_MIN_TICKS_ENV}: expected a whole number of ticks >= 0, got {text!r}")
    return int(text)


class CheckedOutputs(dict):
    """The outputs of a kernel step, already through the participant's finite test (the same
    ``own_guard``): the participant does not test them again."""

    __slots__ = ()


class KernelStep:
    """``step(t, h, bus)`` of ``component`` through its compiled ``kernel`` (module doc)."""

    def __init__(self, component: Any, kernel: Any, guard: Any):
        import numpy as np

        self.component = component
        self.kernel = kernel
        self.guard = guard  # cosim.outputs.own_guard(component): the participant's finite test
        self.names = tuple(n for n in kernel.inputs if isinstance(n, str))
        names = self.names
        # the inputs' values off the bus in one call (a tuple, into the float64 array)
        self.get = operator.itemgetter(*names) if len(names) >= 2 else (lambda bus: [bus[n] for n in names])
        local = {n: i for i, n in enumerate(self.names)}
        self.inp = np.array([local[n] if isinstance(n, str) else n for n in kernel.inputs], dtype=np.int64)
        self.out = np.arange(len(kernel.outputs), dtype=np.int64)
        self.outputs = tuple(kernel.outputs)
        self.values = np.zeros(max(1, len(self.names)), dtype=np.float64)
        self.new = np.zeros(max(1, len(self.outputs)), dtype=np.float64)
        self.previous = kernel.state.copy()
        self.args = (self.inp, self.out, kernel.state, kernel.params, kernel.tables)

    def __call__(self, t: float, h: float, bus: dict) -> dict:
        """The outputs of t_k+1 from the bus of t_k (``t`` [s], ``h`` [s]): one kernel call."""
        if self.names:
            self.values[: len(self.names)] = self.get(bus)
        state = self.kernel.state
        self.previous[:] = state
        inp, out, _, params, tables = self.args
        code = self.kernel.step(t, h, self.values, self.new, inp, out, state, params, tables)
        if code == 0:
            outputs = CheckedOutputs(zip(self.outputs, self.new.tolist()))
            if self.guard(outputs):
                return outputs
        return self.hand_back(t, h, bus)

    def hand_back(self, t: float, h: float, bus: dict) -> dict:
        """The step from t_k by the plain ``step()`` (the kernel's state of t_k written back into
        the component), and every later one."""
        state = self.kernel.state
        state[:] = self.previous
        self.kernel.load_state(state)
        del self.component.step  # the class's own step again
        return self.component.step(t, h, bus)


def compile_steps(components: dict[str, Any], bus0: dict[str, float]) -> list[str]:
    """Give every component of ``components`` (name -> component, the t0 bus ``bus0``) that has
    a kernel a :class:`KernelStep`; the names of those that got one. A component without a
    kernel, or whose kernel cannot be built or loaded, steps in Python as before."""
    from ..cosim import fast
    from ..cosim.outputs import own_guard

    if fast.MODE == "python":
        return []
    compiled = []
    for name, component in components.items():
        try:
            kernel = fast.kernel_of(component)
            if kernel is None or set(kernel.outputs) != set(component.outputs):
                continue
            inputs = [n for n in kernel.inputs if isinstance(n, str)]
            if not all(isinstance(bus0.get(n), (int, float)) and not isinstance(bus0.get(n), bool) for n in inputs):
                continue
            step = KernelStep(component, kernel, own_guard(component))
            # compiled (or its cached machine code loaded) now, without a call: a kernel's state
            # may live outside its array too (the 3-D body's MuJoCo data)
            import numba

            args = (0.0, 0.0, step.values, step.new, *step.args)
            kernel.step.compile(tuple(numba.typeof(a) for a in args))
        except Exception as exc:  # the run still runs, this component in Python
            LOG.info("%s steps in Python (its kernel: %s: %s)", name, type(exc).__name__, exc)
            continue
        component.step = step
        compiled.append(name)
    return compiled
