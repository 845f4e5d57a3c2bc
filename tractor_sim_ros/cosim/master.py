"""The in-process master: the two-phase macro-step co-simulation, exactly as the ROS lockstep
runs it, and the end of every run (results from the logged series and the declared metrics).

Scheme (Jacobi, two-phase): at t_k every component reads the signal bus of t_k, then all
advance to t_k + H; nobody sees another's t_k+1 values during the step. The ROS lockstep runs
exactly this, so the in-process runner and the distributed run are the same computation. Where
every component has a compiled kernel, the steps run in one compiled loop (:mod:`cosim.fast`:
the same scheme, the same bits) from the step where it pays (by default after a timed probe in
Python: the fast path's tier-up), which hands a step it cannot take back to the Python loop.

A component that raises stops the run with one line naming it, its class and the simulated
time (:class:`cosim.errors.ComponentError`); so does one whose step leaves out a declared
output, returns an undeclared one or a value that is not finite (:mod:`cosim.outputs`, checked
right after the step, before any component reads it); a physical stop (:class:`SimulationError`) says
what and when. Either exception carries ``output``: the run up to the last completed step
(its series and results, ``status: failed``), so that every tick before the failure can still
be written (CSV, JSON, bag).
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np

from .component import Component, ReferenceRunner
from .errors import ComponentError, ConfigError, SimulationError
from .io import UnitSeries
from .metrics import Constants, TimeSeries, add_columns, evaluate, signal_means
from .outputs import Guard, first_error, nan_last
from .scenario import Scenario, step_count
from .start import start

LOG = logging.getLogger(__name__)

ProgressCallback = Callable[[float, float], None]  # (simulated time, total) -> None


@dataclass
class RunOutput:
    """A run's time series (signal -> array, SI, ``t_s`` first), its results (metric key ->
    value, plus ``wall_s``, ``real_time_factor``, ``status``) and how it ran (``mode``)."""

    series: dict[str, np.ndarray]
    results: dict[str, Any]
    mode: str


def finish_run(
    scenario: Scenario,
    log: TimeSeries,
    wall: float,
    mode: str,
    constants: dict[str, Constants] | None = None,
    failure: str | None = None,
) -> RunOutput:
    """Time series, declared results, wall time and real-time factor of a finished run (every
    runner, in-process or ROS, ends here, so their results are computed identically).
    ``failure``: the one-line reason of a run that stopped early (``status: failed``)."""
    owners = scenario.metric_owners()
    constants = scenario.metric_constants() if constants is None else constants
    units = getattr(scenario.graph, "unit", None) or {}
    series = UnitSeries(add_columns(log.as_dict(), owners, constants), units)
    if len(series["t_s"]) >= 2:
        res = evaluate(series, owners, constants)
        res["signal_means"] = signal_means(series)
    else:
        res = {"duration_s": 0.0}
    res["wall_s"] = wall
    res["real_time_factor"] = res["duration_s"] / wall if wall > 0 else math.inf
    res["status"] = "ok" if failure is None else "failed"
    if failure is not None:
        res["reason"] = failure
    return RunOutput(series, res, mode)


def identified_results(out: RunOutput, scenario: Scenario, version: str) -> dict[str, Any]:
    """The results of a run (:func:`finish_run`'s) followed by what identifies it: its mode, the
    scenario's name, step H [s] and variants, and ``version`` (the caller's package version; the
    kernel knows none) - the head of every runner's JSON."""
    results = dict(out.results)
    results.update(
        {
            "mode": out.mode,
            "scenario": scenario.name,
            "step_s": scenario.step_s,
            "variants": scenario.variants,
            "version": version,
        }
    )
    return results


def failing_component(exc: BaseException, components: Iterable[Component]) -> Component | None:
    """The component whose method raised ``exc``: the outermost frame of the traceback whose
    ``self`` is one of ``components`` (no cost on the hot path)."""
    ids = {id(c): c for c in components}
    tb = exc.__traceback__
    while tb is not None:
        owner = tb.tb_frame.f_locals.get("self")
        if owner is not None and id(owner) in ids:
            return ids[id(owner)]
        tb = tb.tb_next
    return None


def _fast_steps(
    components: list[Component],
    bus: dict[str, float],
    n_nan: int,
    k0: int,
    n: int,
    h: float,
    log: TimeSeries,
    report_every: int,
    duration: float,
    progress: ProgressCallback | None,
) -> tuple[int, dict[str, float]] | None:
    """The steps from ``k0`` the fast path takes (cosim.fast, from every component's state and
    the bus of step ``k0``): (the first step it did not take, the bus of that step) with every
    component's state at it, or None when the run has no fast path. With ``progress`` it runs in
    chunks of ``report_every`` steps, reporting after each."""
    from . import fast  # here: a lockstep node (which imports this module) never steps the compiled loop

    run = fast.prepare(components, bus, n_nan)
    if run is None:
        return None
    chunk = report_every if progress is not None else n
    k = k0
    while k < n:
        end = min(n, k + chunk)
        k_next = run.advance(k, end, h, log)
        if k_next < end:  # handed back: the Python loop takes this step
            return k_next, run.hand_back()
        k = k_next
        if progress is not None:
            progress(k * h, duration)
    return n, run.hand_back()


def run_cosimulation(scenario: Scenario, progress: ProgressCallback | None = None) -> RunOutput:
    """Two-phase macro-step co-simulation of the scenario's components at H = ``scenario.step_s``."""
    external = [e.name for e in scenario.entries if e.external]
    if external:
        raise ConfigError(
            f"{', '.join(external)}: external participant(s), whose node is the user's: run the "
            "scenario with `tractor-sim launch`",
            file=scenario.path,
            key=f"variants.{external[0]}",
        )
    components, bus = start(scenario)
    h = scenario.step_s
    n = step_count(scenario.duration_s, h)
    LOG.debug(
        "co-simulation of %s: %d steps of %g s, components %s",
        scenario.name,
        n,
        h,
        ", ".join(f"{c.name} ({getattr(c, 'spec', '?')})" for c in components),
    )
    log = TimeSeries(n, scenario.logged_signals())
    report_every = max(1, int(round(1.0 / h)))
    constants = scenario.metric_constants()
    began = time.perf_counter()
    log.record(0.0, bus)
    steppers = [c.step for c in components]
    # every declared output, every step, finite (cosim.outputs): one cheap test per step, the
    # detailed search only when it fails
    bus, n_nan = nan_last(bus, components)
    guard = Guard(components, len(bus), n_nan).ok
    from . import fast

    k = 0
    python_s = 0.0  # the wall of this run's Python steps (the fast path's tier-up counts it)
    # the fast path (cosim.fast): the same steps compiled into one loop, where every component
    # has a kernel, tried once at k_try (the first step, the end of the probe, or never), from
    # the state of that step; it hands a step that fails back to the Python loop
    k_try = fast.first_try_step(components, n)
    try:
        while k < n:
            if k == k_try:
                k_try = -1
                if fast.worth_compiling(components, python_s, k, n - k):
                    k_fast = _fast_steps(
                        components, bus, n_nan, k, n, h, log, report_every, scenario.duration_s, progress
                    )
                    if k_fast is not None:
                        LOG.debug("steps %d to %d of %d compiled (cosim.fast)", k, k_fast[0], n)
                        k, bus = k_fast
                        continue
            k_to = k_try if k < k_try else n
            k_from, began_python = k, time.perf_counter()
            for k in range(k_from, k_to):
                t = k * h
                # Phase 1 + 2: everyone reads the bus of t_k, everyone advances; merge afterwards.
                new = [step(t, h, bus) for step in steppers]
                for out in new:
                    bus.update(out)
                if not guard(new, bus):
                    error = first_error(components, new, t)
                    if error is not None:
                        raise error
                log.record((k + 1) * h, bus)
                if progress is not None and k % report_every == 0:
                    progress((k + 1) * h, scenario.duration_s)
            k = k_to
            python_s += time.perf_counter() - began_python
    except (SimulationError, ComponentError) as exc:
        exc.output = finish_run(scenario, log, time.perf_counter() - began, "in-process", constants, str(exc))
        raise
    except Exception as exc:
        who = failing_component(exc, components)
        # its own name: not the OutputError | None of the loop's `error`
        failed = ComponentError(getattr(who, "name", "?"), getattr(who, "spec", "?"), k * h, exc)
        failed.output = finish_run(scenario, log, time.perf_counter() - began, "in-process", constants, str(failed))
        raise failed from exc
    finally:
        fast.pay_rent(components, python_s)
    wall = time.perf_counter() - began
    LOG.debug("co-simulation of %s: %d steps in %.3f s of wall", scenario.name, n, wall)
    return finish_run(scenario, log, wall, "in-process", constants)


def run_reference(scenario: Scenario, progress: ProgressCallback | None = None) -> RunOutput:
    """The tightly coupled reference of the run: the ``reference_runner`` a component of the
    scenario declares (exactly one must)."""
    declared = (getattr(e.cls, "reference_runner", None) for e in scenario.entries)
    runners: set[ReferenceRunner] = {r for r in declared if r is not None}
    if not runners:
        raise ConfigError(
            "no component of this scenario declares a tightly coupled reference", file=scenario.path, key="variants"
        )
    if len(runners) > 1:
        raise ConfigError("several components declare a tightly coupled reference", file=scenario.path, key="variants")
    return runners.pop()(scenario, progress)
