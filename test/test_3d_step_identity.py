"""The 3-D plough's numbers stay what they were while its step gets cheaper (issue 31, "3-D <=
250 units per step"): a 20 s ``plough_3d`` run, every logged signal and every result, bit for
bit against a stored copy, on the compiled path (cosim.fast with the 3-D kernels of
models.kernels_3d) and on the plain Python path (the reference the kernels follow); a compiled
run handed back to Python mid-way (MuJoCo's data of t_k copied back, models.kernels_3d's doc);
``NUMBA_DISABLE_JIT=1`` (the loop and kernels as Python) over the first 0.5 s.

The stored copy is a REGRESSION GUARD of this model's own output (not an outside expectation):
taken before the 3-D step's overhead work (at commit 3ee0879), by ``run_cosimulation`` of
``config/scenarios/plough_3d.yaml`` with ``duration_s=20``: the series in
``test/data/plough_3d_20s_series.npz``, the results in ``test/data/plough_3d_20s_results.json``
(floats as ``float.hex`` so they round-trip exactly). Regenerate them only in the commit of a
deliberate model change, and say so.
"""

import json
import os
import subprocess
import sys

import numba
import numpy as np
import pytest
from conftest import ROOT, SCENARIOS

from tractor_sim_ros.cosim import fast
from tractor_sim_ros.models import kernels_1d
from tractor_sim_ros.tractor import load_scenario, run_cosimulation

DATA = os.path.join(ROOT, "test", "data")


def _decode(x):
    if isinstance(x, dict):
        if set(x) == {"float"}:
            return float.fromhex(x["float"])
        return {k: _decode(v) for k, v in x.items()}
    if isinstance(x, list):
        return [_decode(v) for v in x]
    return x


def _plain(x):
    """A result as the stored copy holds it (numpy scalars as Python numbers, tuples as lists)."""
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, np.floating):
        return float(x)
    if isinstance(x, np.integer):
        return int(x)
    return x


def _same(a, b) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (a != a and b != b)  # bit for bit; NaN where the copy has NaN
    if isinstance(a, dict) and isinstance(b, dict):
        return set(a) == set(b) and all(_same(a[k], b[k]) for k in a)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    return a == b


PLOUGH_3D = os.path.join(SCENARIOS, "plough_3d.yaml")


def _assert_series_equal_the_copy(series, rows=None):
    stored = np.load(os.path.join(DATA, "plough_3d_20s_series.npz"))
    assert sorted(stored.files) == sorted(series), "the logged signals changed"
    differ = [
        name
        for name in stored.files
        if not np.array_equal(stored[name][:rows], np.asarray(series[name], dtype=float), equal_nan=True)
    ]
    assert not differ, f"signals with other values: {differ}"


def _run(compiled: bool, duration_s: float = 20.0):
    previous, fast.MODE = fast.MODE, "compiled" if compiled else "python"
    try:
        co = run_cosimulation(load_scenario(PLOUGH_3D, duration_s=duration_s))
        return co, fast.last_path
    finally:
        fast.MODE = previous


@pytest.mark.parametrize("compiled", [True, False], ids=["compiled", "python"])
def test_the_20s_3d_plough_equals_the_stored_copy(compiled):
    co, path = _run(compiled)
    assert path == ("compiled" if compiled else "python")
    _assert_series_equal_the_copy(co.series)
    with open(os.path.join(DATA, "plough_3d_20s_results.json"), encoding="utf-8") as fh:
        results = _decode(json.load(fh))
    now = {k: _plain(v) for k, v in co.results.items() if k not in ("wall_s", "real_time_factor")}
    assert set(now) == set(results), "the results' keys changed"
    differ = [k for k in results if not _same(now[k], results[k])]
    assert not differ, f"results with other values: {differ}"


@numba.njit
def _load_that_stops_once(t, h, bus, new, inp, out, st, p, tb):
    """The drawbar cycle's kernel (stepped after the body), but at t >= tb[-1][0] it says, once,
    that its step would stop the run: the loop hands that step (the body already advanced in
    it) back to the Python components, which go on to the end."""
    trigger = tb[-1]
    if trigger[1] == 0.0 and t >= trigger[0]:
        trigger[1] = 1.0
        return 1
    return kernels_1d.drawbar_cycle_step(t, h, bus, new, inp, out, st, p, tb[:-1])


def test_a_compiled_3d_run_handed_back_mid_way_gives_the_same_bits(monkeypatch):
    """The hand-back at t = 10 s: every state to t_k (the body's MuJoCo data from its copy of
    t_k), the Python steps from there: the stored copy's bits."""
    from tractor_sim_ros.tractor.load import DrawbarLoadComponent

    made = DrawbarLoadComponent.fast_kernel

    def fast_kernel(self):
        kernel = made(self)
        kernel.step = _load_that_stops_once
        kernel.tables = tuple(kernel.tables) + (np.array([10.0, 0.0]),)
        return kernel

    monkeypatch.setattr(DrawbarLoadComponent, "fast_kernel", fast_kernel)
    taken = []
    advance = fast.FastRun.advance
    monkeypatch.setattr(fast.FastRun, "advance", lambda *a: taken.append(advance(*a)) or taken[-1])
    co, path = _run(True)
    assert path == "compiled" and taken == [1000], taken  # handed back at step 1000 (t = 10 s)
    _assert_series_equal_the_copy(co.series)


SERIES_SCRIPT = """
import sys
import numpy as np
from tractor_sim_ros.cosim import fast
from tractor_sim_ros.tractor import load_scenario, run_cosimulation
fast.MODE = "compiled"  # a 0.5 s run would step in Python on the default path
co = run_cosimulation(load_scenario(sys.argv[1], duration_s=0.5))
assert fast.last_path == "compiled", fast.last_path
np.savez(sys.argv[2], **{k: np.asarray(v, dtype=float) for k, v in co.series.items()})
"""


def test_numba_disable_jit_runs_the_3d_kernels_as_python_with_the_same_bits(tmp_path):
    env = dict(os.environ, NUMBA_DISABLE_JIT="1", ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    path = tmp_path / "nojit.npz"
    done = subprocess.run(
        [sys.executable, "-c", SERIES_SCRIPT, PLOUGH_3D, str(path)],
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
        cwd=ROOT,
    )
    assert done.returncode == 0, done.stderr
    series = np.load(path)
    _assert_series_equal_the_copy({k: series[k] for k in series.files}, rows=51)
