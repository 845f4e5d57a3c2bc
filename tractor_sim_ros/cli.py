"""``tractor-sim``: the command line of the virtual tractor.

    tractor-sim run SCENARIO [--set KEY=VALUE ...] [--duration S] [--step S] [--reference]
                             [--json PATH] [--timeseries PATH.csv] [--quiet]

Bad input (unknown variant or key, wrong type or range, broken CSV, missing file) prints one
line naming the file, key and value, and exits with code 2.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

from . import __version__
from .core.errors import ConfigError

EXIT_BAD_INPUT = 2


class Progress:
    """A one-line progress bar on stderr, shown only once a run has taken ~2 s of wall time."""

    def __init__(self, label: str, enabled: bool = True, delay_s: float = 2.0):
        self.label = label
        self.enabled = enabled
        self.start = time.perf_counter()
        self.delay_s = delay_s
        self.shown = False
        self.last = 0.0

    def __call__(self, t_sim: float, total: float) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        if now - self.start < self.delay_s or now - self.last < 0.25:
            return
        self.last = now
        self.shown = True
        frac = min(max(t_sim / total, 0.0), 1.0) if total > 0 else 1.0
        width = 30
        bar = "#" * int(frac * width) + "-" * (width - int(frac * width))
        sys.stderr.write(f"\r{self.label} [{bar}] {100 * frac:5.1f} %  t = {t_sim:7.1f} / {total:.0f} s")
        sys.stderr.flush()

    def close(self) -> None:
        if self.shown:
            sys.stderr.write("\n")
            sys.stderr.flush()


def _add_common(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", metavar="SCENARIO",
                   help="scenario YAML file naming the variant of every subsystem, the parameter file "
                        "and the step (e.g. config/scenarios/plough_1d.yaml)")
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                   help="override a parameter by its dotted key, e.g. --set vehicle.front_ballast_kg=1500 "
                        "(repeatable; the value is read as YAML, so lists work: --set 'a.b=[1, 2]')")
    p.add_argument("--duration", type=float, metavar="S",
                   help="simulated time in seconds (default: the scenario's, else cycle.duration_s)")
    p.add_argument("--json", metavar="PATH", help="write the results (fuel_l_per_h, driveline_efficiency, "
                   "distance_m, slip_front_mean, slip_rear_mean, duration_s, wall_s, real_time_factor, ...) as JSON")
    p.add_argument("--timeseries", metavar="PATH.csv",
                   help="write every logged signal at every macro step as CSV (SI units in the column names)")
    p.add_argument("--plots", metavar="DIR", help="write the report plots (PNG) of the run into DIR")
    p.add_argument("--quiet", action="store_true", help="no progress bar and no results table")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="tractor-sim",
        description="Virtual agricultural tractor: engine, power-split CVT, body, tyre-soil and drawbar load.")
    parser.add_argument("--version", action="version", version=f"%(prog)s {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    run = sub.add_parser(
        "run", help="run a scenario in one process (no ROS)",
        description="Run a scenario in one process: the six subsystems exchange their port signals at the "
                    "macro step with the same two-phase scheme the ROS lockstep uses. With --reference, run "
                    "the tightly coupled reference of the same equations instead (all states in one RK4 "
                    "integrator at reference_step_s).")
    _add_common(run)
    run.add_argument("--step", type=float, metavar="S", help="macro step H in seconds (default: the scenario's step_s)")
    run.add_argument("--reference", action="store_true",
                     help="run the tightly coupled reference instead of the co-simulation")
    return parser


def _write_outputs(args, out, scenario) -> None:
    from .core.results import write_json, write_timeseries_csv
    results = dict(out.results)
    results.update({"mode": out.mode, "scenario": scenario.name, "step_s": scenario.step_s,
                    "variants": scenario.variants, "version": __version__})
    if args.json:
        write_json(args.json, results)
    if args.timeseries:
        write_timeseries_csv(args.timeseries, out.series)
    if args.plots:
        from .analysis.plots import write_all
        write_all([(scenario.name, out.series)], args.plots)


def _check_output_path(path: str | None, option: str) -> None:
    if path:
        parent = os.path.dirname(os.path.abspath(path))
        if not os.path.isdir(parent):
            raise ConfigError(f"directory {parent} does not exist", file=option, key=path)


def cmd_run(args) -> int:
    from .core.params import parse_set_options
    from .core.results import format_table
    from .core.runner import run_cosimulation, run_reference
    from .core.scenario import load_scenario

    for path, option in ((args.json, "--json"), (args.timeseries, "--timeseries")):
        _check_output_path(path, option)
    scenario = load_scenario(args.scenario, parse_set_options(args.overrides), args.duration, args.step)
    progress = Progress("reference" if args.reference else "co-simulation", enabled=not args.quiet)
    try:
        out = (run_reference if args.reference else run_cosimulation)(scenario, progress)
    finally:
        progress.close()
    _write_outputs(args, out, scenario)
    if not args.quiet:
        title = f"{scenario.name} ({out.mode}{'' if args.reference else f', H = {scenario.step_s * 1e3:g} ms'})"
        print(format_table(out.results, title))
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return {"run": cmd_run}[args.command](args)
    except ConfigError as exc:
        print(f"tractor-sim: error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("tractor-sim: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
