"""The hosted components of a composed process stepped through their compiled kernels
(nodes/kernel_step.py): the same bits as their plain ``step()``, which stays the reference.

Expected values come from the plain Python steps of the same components from the same t0 bus,
the two-phase macro step of ``cosim.master`` written out here (every component reads the bus of
t_k, the outputs merged afterwards): every value of the bus equal (``==``, NaN where the plain
one is NaN) at every step of 60 s of the plough cycle; and a run the tractor cannot hold (a
pull of 250 kN, ``test_fast_path.py``'s case): the kernel hands the step back to the plain step
from the state of t_k, which raises the same line at the same step.
"""

import math
import os

import pytest

from tractor_sim_ros.cosim.errors import SimulationError
from tractor_sim_ros.cosim.params import parse_set_options
from tractor_sim_ros.cosim.start import start
from tractor_sim_ros.nodes.kernel_step import KernelStep, compile_steps
from tractor_sim_ros.tractor import load_scenario

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
PLOUGH = os.path.join(ROOT, "config", "scenarios", "plough_1d.yaml")
COMPONENTS = {"engine", "tcu", "cvt", "body", "tyre_soil", "load"}


def _steps(scenario, compiled: bool, n: int):
    """The bus after every step (a list of dicts) and the error that stopped the run (or None)."""
    components, bus = start(scenario)
    if compiled:
        assert set(compile_steps({c.name: c for c in components}, bus)) == COMPONENTS
        assert all(isinstance(vars(c).get("step"), KernelStep) for c in components)
    h = scenario.step_s
    buses = []
    for k in range(n):
        try:
            new = [c.step(k * h, h, bus) for c in components]
        except SimulationError as exc:
            return buses, (k, str(exc)), components
        for out in new:
            bus.update(out)
        buses.append(dict(bus))
    return buses, None, components


def _same(a: float, b: float) -> bool:
    return (math.isnan(a) and math.isnan(b)) or a == b


def test_kernel_steps_equal_the_plain_steps_to_the_bit():
    scenario = load_scenario(PLOUGH, duration_s=60.0)
    n = round(60.0 / scenario.step_s)
    plain, error_p, _ = _steps(scenario, False, n)
    compiled, error_c, components = _steps(scenario, True, n)
    assert error_p is None and error_c is None and len(plain) == len(compiled) == n
    for k, (a, b) in enumerate(zip(plain, compiled)):
        assert set(a) == set(b)
        different = [s for s in a if not _same(float(a[s]), float(b[s]))]
        assert not different, f"step {k}: {different[:5]}"
    # no step was handed back: every component still steps through its kernel
    assert all(isinstance(vars(c).get("step"), KernelStep) for c in components)


@pytest.mark.parametrize("peak_pull_kn", [250])
def test_a_step_the_kernel_hands_back_stops_with_the_plain_steps_line(peak_pull_kn):
    scenario = load_scenario(PLOUGH, parse_set_options([f"cycle.peak_pull_kn={peak_pull_kn}"]), duration_s=60.0)
    n = round(60.0 / scenario.step_s)
    plain, error_p, _ = _steps(scenario, False, n)
    compiled, error_c, components = _steps(scenario, True, n)
    assert error_p is not None and error_p[1].startswith("the tractor cannot hold the drawbar pull")
    assert error_c == error_p  # the same step, the same line
    assert len(plain) == len(compiled)
    assert all(_same(float(plain[-1][s]), float(compiled[-1][s])) for s in plain[-1])
    body = next(c for c in components if c.name == "body")
    assert "step" not in vars(body)  # handed back: the body steps in Python from then on


def test_the_shortest_compiled_run_is_read_from_the_environment():
    """nodes.kernel_step.kernel_min_ticks: KERNEL_MIN_TICKS unless TRACTOR_SIM_KERNEL_MIN_TICKS
    gives a whole number of ticks (0: every run); anything else is refused naming the variable."""
    from tractor_sim_ros.cosim.errors import ConfigError
    from tractor_sim_ros.nodes.kernel_step import KERNEL_MIN_TICKS, kernel_min_ticks

    assert kernel_min_ticks({}) == KERNEL_MIN_TICKS == 5000
    assert kernel_min_ticks({"TRACTOR_SIM_KERNEL_MIN_TICKS": "0"}) == 0
    assert kernel_min_ticks({"TRACTOR_SIM_KERNEL_MIN_TICKS": "12000"}) == 12000
    for bad in ("-1", "1e4", "many"):
        with pytest.raises(
            ConfigError, match=f"TRACTOR_SIM_KERNEL_MIN_TICKS: expected a whole number of ticks >= 0, got '{bad}'"
        ):
            kernel_min_ticks({"TRACTOR_SIM_KERNEL_MIN_TICKS": bad})
