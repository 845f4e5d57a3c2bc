"""Benchmark: the full 320 s plough cycle in one process (co-simulation at H = 10 ms) and the
tightly coupled reference (RK4 at 1 ms; for the 3-D tractor, tractor.reference3d), with the
co-simulation error against the reference. ``--scenario config/scenarios/plough_3d.yaml`` for 3-D.
``--breakdown`` times where a macro step goes instead: each component's step, the master's bus
merge and log, and for the 3-D body its compiled sub-steps and MuJoCo's own stepping (on the
plain Python path, whose steps can be timed; the compiled 1-D loop's figure follows).

Which path ran is printed: "compiled" (cosim.fast: every component has a kernel, one compiled
loop) or "python". ``--python`` forces the plain Python path. ``--calib PATH`` runs the
machine-speed yardstick PATH (a script that prints microseconds per calibration unit) right
before and after the runs and gives the cost per macro step in those units too.

Prints real-time factor = simulated time / wall time. Run: `make bench` or
`.venv/bin/python bench/bench_inprocess.py [--repeat N] [--scenario PATH]`.
"""

import argparse
import contextlib
import os
import platform
import subprocess
import sys
import time

import numpy as np

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
sys.path.insert(0, ROOT)

from tractor_sim_ros.cosim import fast  # noqa: E402
from tractor_sim_ros.cosim.params import parse_set_options  # noqa: E402
from tractor_sim_ros.tractor import (  # noqa: E402
    load_scenario,  # noqa: E402
    run_cosimulation,
    run_reference,
)


@contextlib.contextmanager
def timed(cls, method: str, totals: dict, key: str, instances: dict | None = None, when=None):
    """Wrap ``cls.method`` for the block: its wall time [s] summed into ``totals[key]`` (and the
    last instance that ran it in ``instances[key]``), for the calls where ``when(self)`` holds
    (all without it). The wrapper costs about 0.1 us per call."""
    original = getattr(cls, method)
    clock = time.perf_counter
    totals.setdefault(key, 0.0)

    def wrapper(self, *args, **kwargs):
        began = clock()
        try:
            return original(self, *args, **kwargs)
        finally:
            if when is None or when(self):
                totals[key] += clock() - began
            if instances is not None:
                instances[key] = self

    setattr(cls, method, wrapper)
    try:
        yield
    finally:
        setattr(cls, method, original)


def mujoco_stepping_us(tractor, macro_steps: int = 1000) -> float:
    """MuJoCo's own cost of a macro step [us]: the body's sub-steps (``mj_step2`` + ``mj_step1``
    each, as MultibodyTractor.advance runs them) on a copy of its final state, forces held."""
    import mujoco

    m = tractor.model
    d = mujoco.MjData(m)
    mujoco.mj_copyData(d, m, tractor.data)
    n = max(1, int(round(0.01 / tractor.substep_s)))
    began = time.perf_counter()
    for _ in range(macro_steps):
        for _ in range(n):
            mujoco.mj_step2(m, d)
            mujoco.mj_step1(m, d)
    return (time.perf_counter() - began) / macro_steps * 1e6


def breakdown(scenario) -> None:
    """Print where a macro step goes [us per macro step]: each component's ``step``, the rest
    of the master loop (bus merge, log), and for a 3-D body its compiled sub-steps (forces and
    MuJoCo, models.multibody_forces.advance) and MuJoCo's stepping alone; with what the run's
    real-time factor would be with a body that cost only MuJoCo's stepping."""
    totals: dict[str, float] = {}
    instances: dict[str, object] = {}
    mode, fast.MODE = fast.MODE, "python"  # the Python path: its steps can be timed
    with contextlib.ExitStack() as stack:
        for e in scenario.entries:
            stack.enter_context(timed(e.cls, "step", totals, e.name, instances))
        try:
            from tractor_sim_ros.models.multibody import MultibodyTractor

            # the run's sub-steps, not the settling at the start (outside every step)
            stack.enter_context(
                timed(MultibodyTractor, "_call_advance", totals, "sub_steps", when=lambda body: not body._settling)
            )
        except ImportError:  # no MuJoCo: a 1-D scenario still runs
            pass
        try:
            co = run_cosimulation(scenario)
        finally:
            fast.MODE = mode
    steps = int(round(scenario.duration_s / scenario.step_s))
    wall = co.results["wall_s"]
    per_step = lambda seconds: seconds / steps * 1e6  # noqa: E731
    rtf = lambda us: scenario.duration_s / (us * steps * 1e-6)  # noqa: E731
    components = sum(totals[e.name] for e in scenario.entries)
    print(
        f"breakdown over {steps} macro steps: {per_step(wall):.1f} us per step, "
        f"real-time factor {scenario.duration_s / wall:.1f}x (the plain Python path)"
    )
    for e in scenario.entries:
        print(f"  {e.name:14s} {per_step(totals[e.name]):7.1f} us  {totals[e.name] / wall:5.1%}")
    print(
        f"  {'master loop':14s} {per_step(wall - components):7.1f} us  {(wall - components) / wall:5.1%}"
        "   (bus merge, log, timing wrappers)"
    )
    tractor = getattr(instances.get("body"), "tractor", None)
    if totals.get("sub_steps") and tractor is not None:
        sub_steps = per_step(totals["sub_steps"])
        stepping = mujoco_stepping_us(tractor)
        print(
            f"  of the body: its compiled sub-steps (forces and MuJoCo) {sub_steps:.1f} us, "
            f"MuJoCo's stepping alone {stepping:.1f} us"
        )
        bare = per_step(wall - totals["body"]) + stepping
        print(f"  with a body that costs only MuJoCo's stepping, {bare:.1f} us ({rtf(bare):.0f}x)")
    if mode != "python":
        fast.MODE = "compiled"  # every step of the run on it, however short
        try:
            run_cosimulation(scenario)  # the compiled loop's machine code loaded
            if fast.last_path == "compiled":
                compiled = per_step(run_cosimulation(scenario).results["wall_s"])
                print(
                    f"the compiled path (cosim.fast): {compiled:.1f} us per step, real-time factor {rtf(compiled):.0f}x"
                )
        finally:
            fast.MODE = mode


def calibration_us(script: str) -> float:
    """One run of the yardstick ``script``: microseconds per calibration unit (what it prints)."""
    out = subprocess.run([sys.executable, script], capture_output=True, text=True, check=True, timeout=300)
    return float(out.stdout.split()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--scenario", default=os.path.join(ROOT, "config", "scenarios", "plough_1d.yaml"))
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-reference", action="store_true")
    ap.add_argument("--breakdown", action="store_true", help="time where a macro step goes (one run)")
    ap.add_argument("--python", action="store_true", help="the plain Python path, not the compiled loop")
    ap.add_argument(
        "--calib", metavar="PATH", help="a yardstick script printing us per calibration unit, run before and after"
    )
    ap.add_argument("--duration", type=float, default=None, help="simulated time [s] (default: the scenario's)")
    ap.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="a parameter override, as `tractor-sim run --set` (repeatable), e.g. multibody.substep_s=0.005",
    )
    args = ap.parse_args()
    scenario = load_scenario(args.scenario, overrides=parse_set_options(args.set), duration_s=args.duration)
    print(
        f"machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, "
        f"{platform.processor() or platform.platform()}"
    )
    print(f"scenario: {scenario.name}, {scenario.duration_s:g} s, H = {scenario.step_s * 1e3:g} ms")
    if args.breakdown:
        breakdown(scenario)
        return
    fast.MODE = "python" if args.python else "compiled"
    before = calibration_us(args.calib) if args.calib else None
    walls = []
    for _ in range(args.repeat):
        co = run_cosimulation(scenario)
        walls.append(co.results["wall_s"])
    after = calibration_us(args.calib) if args.calib else None
    best = min(walls)
    steps = int(round(scenario.duration_s / scenario.step_s))
    us = best / steps * 1e6
    print(
        f"co-simulation (in-process, {fast.last_path} path): best wall {best:.3f} s of {args.repeat} "
        f"(the first {walls[0]:.3f} s), real-time factor {scenario.duration_s / best:.0f}x, {us:.1f} us per macro step"
    )
    if before is not None and after is not None:
        unit = 0.5 * (before + after)
        print(
            f"calibration unit {before:.4f} us before, {after:.4f} us after: "
            f"{us / unit:.0f} units per macro step ({us / before:.0f}-{us / after:.0f})"
        )
    if args.no_reference:
        return
    ref = run_reference(scenario)
    print(
        f"reference (RK4 at {scenario.reference_step_s * 1e3:g} ms): wall {ref.results['wall_s']:.2f} s, "
        f"real-time factor {ref.results['real_time_factor']:.1f}x"
    )
    print("results            co-simulation    reference    rel. difference")
    for key in ("fuel_l_per_h", "driveline_efficiency", "distance_m", "slip_front_mean", "slip_rear_mean"):
        a, b = co.results[key], ref.results[key]
        print(f"  {key:22s} {a:12.6g} {b:12.6g}   {abs(a - b) / abs(b):.2e}")
    for key in ("engine_speed_rad_s", "vehicle_speed_m_s", "fz_fl_n", "fz_rl_n"):
        if key not in ref.series:  # per-wheel loads: the 3-D tractor
            continue
        a, b = co.series[key], ref.series[key]
        rms = np.sqrt(np.mean((a - b) ** 2)) / (b.max() - b.min())
        print(f"  {key:22s} RMS error {rms:.3%} of the reference's range, max |error| {np.max(np.abs(a - b)):.3g}")


if __name__ == "__main__":
    main()
