"""The fast 1-D path (issue 31 item 1, cosim.fast): the 1-D tractor's compiled loop gives the
results of the plain Python steps, which stay the reference.

Expected values come from the plain Python path of the same run (``cosim.fast.MODE =
"python"``): every logged signal and every result equal to 1e-12 relative (NaN where the Python run
has NaN). Checked: the full 320 s plough cycle on the compiled path (and two tyre/body variants),
the branches of the variants (80 s each); the implement scenario and
two plug-ins without a kernel (the lockstep floor's, the example fuel-optimal TCU), which run in
Python and say so once, naming the component; a run the body stops (dragged backwards) and a
compiled kernel whose output turns NaN: the fast path hands the step to the Python components,
which stop the run with the same line at the same step; ``NUMBA_DISABLE_JIT=1`` (the loop and
the kernels as Python) gives the same bits.
"""

import hashlib
import logging
import math
import os
import subprocess
import sys

import numpy as np
import pytest

from tractor_sim_ros.cosim import fast
from tractor_sim_ros.cosim.errors import OutputError, SimulationError
from tractor_sim_ros.cosim.params import parse_set_options
from tractor_sim_ros.tractor import load_scenario, run_cosimulation

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
SCENARIOS = os.path.join(ROOT, "config", "scenarios")
PLOUGH = os.path.join(SCENARIOS, "plough_1d.yaml")
REL = 1e-12


def _run(path, compiled, **kwargs):
    """(output or the error it raised, the path it took)."""
    previous, fast.MODE = fast.MODE, "compiled" if compiled else "python"
    try:
        try:
            out = run_cosimulation(load_scenario(path, **kwargs))
        except (SimulationError, OutputError) as exc:
            out = exc
        return out, fast.last_path
    finally:
        fast.MODE = previous


def _close(a, b) -> bool:
    if isinstance(a, dict):
        return set(a) == set(b) and all(_close(a[k], b[k]) for k in a)
    if isinstance(a, float) and isinstance(b, float):
        if math.isnan(a) or math.isnan(b):
            return math.isnan(a) and math.isnan(b)
        return a == b or abs(a - b) <= REL * max(abs(a), abs(b))
    return a == b


def assert_same_run(a, b):
    """Every series and every result (but the wall time) of two runs, to 1e-12 relative."""
    assert list(a.series) == list(b.series)
    for name in b.series:
        x, y = np.asarray(a.series[name], float), np.asarray(b.series[name], float)
        assert x.shape == y.shape, name
        assert np.array_equal(np.isnan(x), np.isnan(y)), name
        ok = ~np.isnan(y)
        assert np.all(np.abs(x[ok] - y[ok]) <= REL * np.maximum(np.abs(x[ok]), np.abs(y[ok]))), name
    skip = {"wall_s", "real_time_factor"}
    assert set(a.results) == set(b.results)
    for key in set(b.results) - skip:
        assert _close(a.results[key], b.results[key]), key


@pytest.mark.check
@pytest.mark.parametrize(
    "name, duration", [("plough_1d", 320.0), ("plough_1d_brixius", 80.0), ("plough_1d_load_transfer", 80.0)]
)
def test_the_1d_plough_cycle_compiled_equals_the_python_steps(name, duration):
    """The full 320 s cycle (32,000 macro steps): every logged signal, every metric, the energy
    audit; the Brixius tyres and the load-transfer body over its first 80 s (the 100 % peak)."""
    path = os.path.join(SCENARIOS, f"{name}.yaml")
    compiled, taken = _run(path, True, duration_s=duration)
    assert taken == "compiled"
    python, taken = _run(path, False, duration_s=duration)
    assert taken == "python"
    assert compiled.results["status"] == "ok" and len(compiled.series["t_s"]) == round(duration / 0.01) + 1
    assert_same_run(compiled, python)


def test_a_run_the_body_stops_is_handed_back_and_stops_with_the_same_line():
    """A pull the tyres cannot hold: the compiled body's kernel returns 1 at the step where the
    plain step raises; the Python components take that step from the states of t_k."""
    kwargs = dict(overrides=parse_set_options(["cycle.peak_pull_kn=250"]), duration_s=60.0)
    compiled, path = _run(PLOUGH, True, **kwargs)
    assert path == "compiled"
    python, _ = _run(PLOUGH, False, **kwargs)
    assert isinstance(compiled, SimulationError) and str(compiled) == str(python)
    assert str(python).startswith("the tractor cannot hold the drawbar pull")
    assert_same_run(compiled.output, python.output)


def _plugin_scenario(tmp_path, family, spec, source=None, name="plugin"):
    import yaml

    if source is not None:
        (tmp_path / f"{spec.split(':')[0]}.py").write_text(source)
    with open(PLOUGH) as fh:
        raw = yaml.safe_load(fh)
    raw.update(name=name, parameters=os.path.join(ROOT, "config", "tractor_t7.yaml"))
    raw["variants"][family] = spec
    path = tmp_path / f"{name}.yaml"
    path.write_text(yaml.safe_dump(raw))
    return str(path)


NAN_PLUGIN = '''
import math

import numba
import numpy as np

from tractor_sim_ros.cosim.fast import Kernel
from tractor_sim_ros.tractor.load import DrawbarLoadComponent


@numba.njit
def nan_pull_step(t, h, bus, new, inp, out, st, p, tb):
    new[out[0]] = math.nan if t + h >= 0.5 - 1e-9 else p[0]
    return 0


class NanPull(DrawbarLoadComponent):
    """A 10 kN pull that turns NaN at t = 0.5 s; its compiled kernel does the same."""

    def step(self, t, h, bus):
        return {"pull_n": math.nan if t + h >= 0.5 - 1e-9 else 1e4}

    def fast_kernel(self):
        return Kernel(
            nan_pull_step, (), ("pull_n",), np.zeros(1), np.array([1e4]), (np.zeros(1),), lambda st: None, "VERSION"
        )
'''


def test_a_nan_output_on_the_compiled_path_stops_the_run_naming_the_component(tmp_path):
    """The output guard (issue 33) on the fast path: the loop's finite sum fails at the step, the
    step goes to the Python components and the guard names the component, port and time."""
    # the module named by its source's digest, its loop kept where every plug-in's is
    # (fast._cache_base): compiled once per machine and source (3.5 s of CPU), loaded from numba's
    # cache in later sessions, as a user's plug-in is; the guard and the hand-over under test are
    # the loop's code, the same compiled or loaded (a fresh module per run compiled it every time)
    module = f"nan_fast_{hashlib.sha256(NAN_PLUGIN.encode()).hexdigest()[:12]}"
    source = NAN_PLUGIN.replace('"VERSION"', repr(module))
    path = _plugin_scenario(tmp_path, "load", f"{module}:NanPull", source, name="nan_fast")
    compiled, taken = _run(path, True, duration_s=2.0)
    assert taken == "compiled"
    python, _ = _run(path, False, duration_s=2.0)
    line = f"load ({module}:NanPull) failed at t = 0.49 s: its step returned pull_n = nan [N] (not a finite number)"
    assert isinstance(compiled, OutputError) and str(compiled) == str(python) == line
    assert len(compiled.output.series["t_s"]) == 50  # t0 .. t = 0.49 s
    assert_same_run(compiled.output, python.output)


@pytest.mark.parametrize(
    "where, family, spec, component",
    [
        (os.path.join(ROOT, "examples"), "tcu", "fuel_optimal_tcu_plugin:FuelOptimalTcu", "tcu"),
        (os.path.join(ROOT, "bench"), "engine", "floor_plugins:NullEngine", "engine"),
    ],
)
def test_a_plugin_without_a_kernel_runs_in_python_and_says_so_once(tmp_path, caplog, where, family, spec, component):
    import shutil

    module = spec.split(":")[0]
    shutil.copy(os.path.join(where, f"{module}.py"), tmp_path)
    if module == "fuel_optimal_tcu_plugin":
        shutil.copy(os.path.join(where, "fuel_optimal_tcu.py"), tmp_path)
    path = _plugin_scenario(tmp_path, family, spec)
    fast._SAID.discard(f"{module}.{spec.split(':')[1]}")
    with caplog.at_level(logging.INFO, logger="tractor_sim_ros.cosim.fast"):  # a note (INFO)
        first, taken = _run(path, True, duration_s=5.0)
        assert taken == "python"
        again, _ = _run(path, True, duration_s=5.0)
    said = [r.getMessage() for r in caplog.records if r.name == "tractor_sim_ros.cosim.fast"]
    assert len(said) == 1 and said[0].startswith(f"{component} ({spec}) has no compiled step kernel")
    python, _ = _run(path, False, duration_s=5.0)
    assert_same_run(first, python)
    assert_same_run(again, python)


def test_the_implement_scenario_falls_back_and_equals_the_python_steps():
    """load.implement_draft, the hitch and its controller have no kernel: the whole run steps in Python."""
    path = os.path.join(SCENARIOS, "plough_implement.yaml")
    a, taken = _run(path, True, duration_s=20.0)
    assert taken == "python"
    b, _ = _run(path, False, duration_s=20.0)
    assert a.results["status"] == "ok"
    assert_same_run(a, b)


SERIES_SCRIPT = """
import sys
import numpy as np
from tractor_sim_ros.cosim import fast
from tractor_sim_ros.tractor import load_scenario, run_cosimulation
fast.MODE = "compiled"  # a 1 s run would step in Python on the default path
out = run_cosimulation(load_scenario(sys.argv[1], duration_s=1.0))
assert fast.last_path == "compiled", fast.last_path
np.savez(sys.argv[2], **{k: np.asarray(v, float) for k, v in out.series.items()})
"""


def test_numba_disable_jit_runs_the_same_loop_as_python_with_the_same_bits(tmp_path):
    files = {}
    for flag in ("0", "1"):
        env = dict(os.environ, NUMBA_DISABLE_JIT=flag, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
        files[flag] = tmp_path / f"jit{flag}.npz"
        done = subprocess.run(
            [sys.executable, "-c", SERIES_SCRIPT, PLOUGH, str(files[flag])],
            env=env,
            capture_output=True,
            text=True,
            timeout=300,
            cwd=ROOT,
        )
        assert done.returncode == 0, done.stderr
    a, b = np.load(files["0"]), np.load(files["1"])
    assert sorted(a.files) == sorted(b.files)
    for name in a.files:
        assert np.array_equal(a[name], b[name], equal_nan=True), name


VARIANTS = {
    "crawl": ("coupling/crawl.yaml", [], "linearised"),
    "start_under_load": ("coupling/start_under_load.yaml", [], "linearised"),
    "stop_under_load held": ("coupling/stop_under_load.yaml", [], "held"),
    "travel-reduction slip": ("plough_1d.yaml", ["tyres.slip_definition=asae_travel_reduction"], "linearised"),
    "power harrow on the PTO": ("power_harrow.yaml", [], "linearised"),
    "PowerMix duty cycle": ("powermix_1d.yaml", [], "linearised"),
    "PowerMix transport, a braked trailer": (
        "powermix_1d.yaml",
        [
            "duty_cycle.file=cycles/transport_heavy.csv",
            "trailer.mass_kg=9450",
            "trailer.rolling_resistance=0.012",
            "cycle.target_speed_schedule.time_s=[0, 40, 60]",
            "cycle.target_speed_schedule.speed_kmh=[20, 40, 25]",
        ],
        "linearised",
    ),
    "Willans fuel, speed schedule": (
        "plough_1d.yaml",
        [
            "engine.fuel_model=willans_fit",
            "engine.engine_tests_file=engine_tests/dlg_pto_full_load.csv",
            "cycle.target_speed_schedule.time_s=[0, 30, 60]",
            "cycle.target_speed_schedule.speed_kmh=[7, 9, 5]",
        ],
        "linearised",
    ),
}


@pytest.mark.parametrize("case", list(VARIANTS))
def test_the_variants_branches_compiled_equal_the_python_steps(case):
    """The coupling stress cases (a crawl, a start and a stop under load; the naive held relay),
    the other slip definition, the PTO with the power harrow on it (three crankshaft loads, one
    on the PTO shaft), the PowerMix duty cycle (the PTO, the load-sensing pump, a trailer on the
    body's travel), the fitted Willans fuel map and a target-speed schedule: 80 s each."""
    import dataclasses

    name, sets, coupling = VARIANTS[case]
    scenario = load_scenario(os.path.join(SCENARIOS, name), overrides=parse_set_options(sets), duration_s=80.0)
    scenario = dataclasses.replace(scenario, coupling=coupling)
    runs = {}
    for compiled in (True, False):
        previous, fast.MODE = fast.MODE, "compiled" if compiled else "python"
        try:
            try:
                runs[compiled] = run_cosimulation(scenario)
            except (SimulationError, OutputError) as exc:  # the held relay may stop the run: the same way
                runs[compiled] = exc
            assert fast.last_path == ("compiled" if compiled else "python")
        finally:
            fast.MODE = previous
    a, b = runs[True], runs[False]
    if isinstance(b, Exception):
        assert type(a) is type(b) and str(a) == str(b)
        a, b = a.output, b.output
    assert_same_run(a, b)


def test_the_bench_breaks_down_the_python_steps_and_gives_the_compiled_figure():
    """bench_inprocess.py --breakdown times the plain steps (the timing wrappers would leave no
    kernel anyway) and then reports the compiled loop of the same run."""
    import re

    out = subprocess.run(
        [sys.executable, os.path.join(ROOT, "bench", "bench_inprocess.py"), "--breakdown", "--duration", "2"],
        capture_output=True,
        text=True,
        timeout=300,
        env=dict(os.environ, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST"),
    )
    assert out.returncode == 0, out.stderr
    assert "(the plain Python path)" in out.stdout
    assert re.search(r"^the compiled path \(cosim\.fast\): [\d.]+ us per step", out.stdout, re.M), out.stdout
    assert "has no compiled step kernel" not in out.stderr


# ---------------------------------------------------------------------------------------------
# The tier-up ("auto", the default: cosim.fast's module doc): Python first, the compiled loop
# from the step where it pays. Expected values: the Python path's bits, and the ski-rental rule's
# arithmetic by hand.


@pytest.fixture
def fresh_process(monkeypatch):
    """cosim.fast as in a process that holds no loop and has spent nothing in Python, in "auto"."""
    monkeypatch.setattr(fast, "MODE", "auto")
    monkeypatch.setattr(fast, "_HELD", set())
    monkeypatch.setattr(fast, "_RENT_S", {})
    monkeypatch.setattr(fast, "_NO_LOOP", set())


SWITCHED = [
    ("plough_1d.yaml", 20.0, 1237),  # mid-cycle: the TCU's ratio and range, the engine's injection, moving
    ("plough_1d_brixius.yaml", 20.0, 1237),
    ("plough_1d_load_transfer.yaml", 20.0, 1237),
    ("powermix_1d.yaml", 20.0, 1237),  # the duty cycle's PTO and pump, the trailer
    ("plough_3d.yaml", 2.0, 137),  # MuJoCo's state and the 3-D tyres'
]


@pytest.mark.parametrize("name, duration, at", SWITCHED, ids=[s[0].split(".")[0] for s in SWITCHED])
def test_a_run_that_takes_the_loop_mid_run_gives_the_bits_of_the_python_steps(
    fresh_process, monkeypatch, name, duration, at
):
    """The probe ends at step ``at`` and the loop costs nothing: the loop takes over from the
    Python components' state of that step; every logged value equals the all-Python run's bits."""
    path = os.path.join(SCENARIOS, name)
    monkeypatch.setattr(fast, "PROBE_STEPS", at)
    monkeypatch.setattr(fast, "LOOP_LOAD_S", 0.0)
    monkeypatch.setattr(fast, "NUMBA_IMPORT_S", 0.0)
    switched = run_cosimulation(load_scenario(path, duration_s=duration))
    assert fast.last_path == "compiled"
    python, taken = _run(path, False, duration_s=duration)
    assert taken == "python"
    assert switched.results["status"] == python.results["status"] == "ok"
    assert list(switched.series) == list(python.series)
    for signal in python.series:
        a, b = np.asarray(switched.series[signal], float), np.asarray(python.series[signal], float)
        assert np.array_equal(a, b, equal_nan=True), signal
    assert_same_run(switched, python)


def test_the_tier_up_follows_the_ski_rental_rule(fresh_process, monkeypatch):
    """By hand: the loop costs LOOP_LOAD_S = 0.1 s (numba imported); a probe of 100 steps in
    10 ms is 100 us a step. 4,000 steps left: 0.01 + 0.4 s >= 0.1: take it; 500 left: 0.01 + 0.05
    < 0.1: stay; the same 500 after 0.05 s spent in Python on earlier runs: 0.11 >= 0.1: take it.
    Held, it costs nothing: every run takes it from its first step."""
    import types

    monkeypatch.setattr(fast, "LOOP_LOAD_S", 0.1)
    monkeypatch.setitem(sys.modules, "numba", sys.modules.get("numba") or types.ModuleType("numba"))
    components = [types.SimpleNamespace()]
    key = fast.components_key(components)
    assert fast.cost_to_compile_s(key) == 0.1
    assert fast.first_try_step(components, 32000) == fast.PROBE_STEPS == 100
    assert fast.first_try_step(components, 40) == 40  # a run no longer than the probe: never asks
    assert fast.worth_compiling(components, 0.01, 100, 4000)
    assert not fast.worth_compiling(components, 0.01, 100, 500)
    fast.pay_rent(components, 0.05)
    assert fast._RENT_S[key] == 0.05
    assert fast.worth_compiling(components, 0.01, 100, 500)
    fast._HELD.add(key)
    assert fast.cost_to_compile_s(key) == 0.0 and fast.first_try_step(components, 32000) == 0
    monkeypatch.setattr(fast, "MODE", "python")
    assert fast.first_try_step(components, 32000) == -1 and not fast.worth_compiling(components, 1.0, 1, 10**6)
    monkeypatch.setattr(fast, "MODE", "compiled")
    assert fast.first_try_step(components, 32000) == 0 and fast.worth_compiling(components, 0.0, 0, 1)


def test_a_component_without_a_kernel_is_asked_once_per_process(fresh_process, monkeypatch, tmp_path):
    """The implement scenario (no kernel for load.implement_draft): the first run that reaches
    the loop learns it has none; later runs of the same components never ask again (-1)."""
    path = os.path.join(SCENARIOS, "plough_implement.yaml")
    monkeypatch.setattr(fast, "LOOP_LOAD_S", 0.0)
    monkeypatch.setattr(fast, "NUMBA_IMPORT_S", 0.0)
    run_cosimulation(load_scenario(path, duration_s=2.0))
    assert fast.last_path == "python" and len(fast._NO_LOOP) == 1
    scenario = load_scenario(path, duration_s=2.0)
    from tractor_sim_ros.cosim.start import start

    components, _ = start(scenario)
    assert fast.first_try_step(components, 200) == -1


def test_a_loop_that_fails_to_start_is_said_and_not_tried_again(fresh_process, monkeypatch, caplog):
    """A loop that cannot be built (here: FastRun raises) is one warning; the run steps in Python
    with the Python path's results, and the next run of the same components does not try it."""

    def broken(*args, **kwargs):
        raise RuntimeError("no machine code")

    monkeypatch.setattr(fast, "FastRun", broken)
    monkeypatch.setattr(fast, "LOOP_LOAD_S", 0.0)
    monkeypatch.setattr(fast, "NUMBA_IMPORT_S", 0.0)
    with caplog.at_level(logging.WARNING, logger="tractor_sim_ros.cosim.fast"):
        out = run_cosimulation(load_scenario(PLOUGH, duration_s=2.0))
    said = [r.getMessage() for r in caplog.records if r.name == "tractor_sim_ros.cosim.fast"]
    assert said == ["the fast path failed to start (RuntimeError: no machine code): this run steps in Python"]
    assert fast.last_path == "python"
    python, _ = _run(PLOUGH, False, duration_s=2.0)
    assert_same_run(out, python)
    from tractor_sim_ros.cosim.start import start

    components, _ = start(load_scenario(PLOUGH, duration_s=2.0))
    assert fast.first_try_step(components, 200) == -1


SHORT_RUN_SCRIPT = """
import sys
from tractor_sim_ros.cosim import fast
from tractor_sim_ros.tractor import load_scenario, run_cosimulation
out = run_cosimulation(load_scenario(sys.argv[1], duration_s=2.0))
assert out.results["status"] == "ok"
print(fast.MODE, fast.last_path, "numba" in sys.modules)
"""


def test_a_short_run_by_default_steps_in_python_without_importing_numba():
    """What a short run is spared: numba's import and the loop's load (~0.5-0.9 s of CPU). 200
    steps: the probe's 100 and 100 more at ~50 us, ~5 ms, far below the loop's price."""
    env = {k: v for k, v in os.environ.items() if k != "TRACTOR_SIM_FAST_PATH"}
    done = subprocess.run(
        [sys.executable, "-c", SHORT_RUN_SCRIPT, PLOUGH],
        env=dict(env, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST"),
        capture_output=True,
        text=True,
        timeout=300,
        cwd=ROOT,
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["auto", "python", "False"]
