"""Where a launch's start-up goes, phase by phase, for any checkout (not a test).

    python bench/bench_startup_phases.py [--repeat 5] ROOT [ROOT ...]

Runs each checkout's launcher (``tractor_sim_ros.launcher.Launcher``, a 0.1 s cycle of
plough_1d, separate processes then composed), the checkouts alternating run by run, with every
node process started through a wrapper around ``nodes.executables`` that notes when it got
through each phase: the package imported, rclpy initialised, its nodes made and parameters read
(``_configure``), the t0 bus and components (``_hosted_components``), its actors (``_actors``);
and the first tick (the run's ``startup_s``). The same wrapper for every checkout, so a checkout
older than ``startup_phases_s`` (``bench_startup.py`` prints those) is measured the same way.
Prints, per checkout and layout, the median time of each phase from the nodes' start for the
conductor's process and for the last of the others, with the load average.
"""

import argparse
import glob
import json
import os
import statistics
import subprocess
import sys
import tempfile
import textwrap

#: the wrapper every node process runs instead of ``-m tractor_sim_ros.nodes.executables``
NODE_WRAPPER = textwrap.dedent(
    """
    import json, os, sys, time
    marks = {}
    import tractor_sim_ros.nodes.executables as X
    marks["imported"] = time.monotonic()
    def wrap(name, key):
        f = getattr(X, name)
        def g(*a, **k):
            r = f(*a, **k)
            marks[key] = time.monotonic()
            return r
        setattr(X, name, g)
    wrap("_configure", "configured")
    wrap("_hosted_components", "bus")
    wrap("_actors", "actors")
    import rclpy
    init = rclpy.init
    def traced_init(*a, **k):
        r = init(*a, **k)
        marks["rclpy"] = time.monotonic()
        return r
    rclpy.init = traced_init
    def dump():
        # the roles of this process: its own argv (a node forked by a node host has its role's)
        names = sys.argv[1 : sys.argv.index("--ros-args")]
        with open(os.path.join(os.environ["PHASES_DIR"], "+".join(names) + ".json"), "w") as fh:
            json.dump(marks, fh)
    exit_now = os._exit
    def traced_exit(code):
        dump()
        exit_now(code)
    os._exit = traced_exit
    if sys.argv[1:2] == ["--host"]:
        # a checkout whose launcher forks its separate nodes from a node host (nodes.node_host):
        # this is the host; its nodes run the functions wrapped here ("imported": the host's)
        from tractor_sim_ros.nodes import node_host
        exit_now(node_host.main(["host"] + sys.argv[1:]))
    names = sys.argv[1 : sys.argv.index("--ros-args")]
    X.run_nodes(names, ["node"] + sys.argv[sys.argv.index("--ros-args") :])
    dump()
    """
)

#: run in a fresh interpreter per launch, with the checkout first on sys.path
LAUNCH = textwrap.dedent(
    """
    import json, os, sys
    from tractor_sim_ros.launcher import Launcher
    scenario, composed, python = sys.argv[1], sys.argv[2] == "1", sys.argv[3]
    try:
        from tractor_sim_ros.nodes.launch_plan import RunRequest
    except ImportError:  # a checkout before the run request
        RunRequest = None
    if RunRequest is not None:
        launcher = Launcher(RunRequest(scenario, duration_s=0.1, composed=composed), python=python, quiet=True)
    else:
        from tractor_sim_ros.tractor import load_scenario
        subsystems = load_scenario(scenario, {}, 0.1).subsystems
        launcher = Launcher(scenario, subsystems, duration_s=0.1, composed=composed, python=python, quiet=True)
    out = launcher.run()
    if out.code != 0:
        sys.exit(f"launch failed: {out.message}")
    where = os.path.dirname(os.path.dirname(os.path.abspath(sys.modules["tractor_sim_ros"].__file__)))
    print(json.dumps({"launched": launcher.launched, "startup_s": out.results["startup_s"], "root": where}))
    """
)

PHASES = ("imported", "rclpy", "configured", "bus", "actors", "t0")


def launch_once(root: str, composed: bool, tmp: str) -> dict:
    """{process: {phase: s from the nodes' start}} of one launch of ``root``."""
    phases_dir = tempfile.mkdtemp(dir=tmp)
    python = os.path.join(tmp, "node.sh")
    env = dict(os.environ, PYTHONPATH=root, PHASES_DIR=phases_dir)
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"  # DDS stays on this machine
    env.setdefault("ROS_DOMAIN_ID", "69")
    scenario = os.path.join(root, "config", "scenarios", "plough_1d.yaml")
    cmd = [sys.executable, "-c", LAUNCH, scenario, "1" if composed else "0", python]
    # cwd: not a checkout (``-c`` puts the working directory first on sys.path)
    out = subprocess.run(cmd, cwd=tmp, env=env, capture_output=True, text=True, timeout=300)
    if out.returncode != 0:
        raise SystemExit(f"{root}: {out.stderr.strip() or out.stdout.strip()}")
    run = json.loads(out.stdout.strip().splitlines()[-1])
    if os.path.realpath(run["root"]) != os.path.realpath(root):
        raise SystemExit(f"{root}: the launcher ran the package of {run['root']}")
    got = {}
    for path in glob.glob(os.path.join(phases_dir, "*.json")):
        with open(path, encoding="utf-8") as fh:
            got[os.path.basename(path)[:-5]] = {k: v - run["launched"] for k, v in json.load(fh).items()}
    conductor = next(k for k in got if k.startswith("conductor"))
    got[conductor]["t0"] = run["startup_s"]
    return got


def summary(runs: list[dict]) -> list[str]:
    """One line per phase: the median over ``runs`` for the conductor's process and the last other."""

    def med(values):
        return f"{statistics.median(values):5.2f}" if values else "    -"

    lines = []
    for phase in PHASES:
        conductor = [v[phase] for r in runs for k, v in r.items() if k.startswith("conductor") and phase in v]
        others = [
            max(v[phase] for k, v in r.items() if not k.startswith("conductor") and phase in v)
            for r in runs
            if any(not k.startswith("conductor") and phase in v for k, v in r.items())
        ]
        lines.append(f"    {phase:<11} {med(conductor)}  {med(others)}")
    return lines


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("roots", nargs="+", metavar="ROOT", help="checkouts to measure, alternately")
    ap.add_argument("--repeat", type=int, default=5)
    args = ap.parse_args()
    roots = [os.path.abspath(r) for r in args.roots]
    print(f"{os.cpu_count()} cores; load average " + " ".join(f"{x:.1f}" for x in os.getloadavg()))
    with tempfile.TemporaryDirectory() as tmp:
        wrapper = os.path.join(tmp, "node_wrapper.py")
        with open(wrapper, "w", encoding="utf-8") as fh:
            fh.write(NODE_WRAPPER)
        with open(os.path.join(tmp, "node.sh"), "w", encoding="utf-8") as fh:
            # the launcher runs PYTHON -m tractor_sim_ros.nodes.executables ROLE... --ros-args ...
            fh.write(f'#!/bin/sh\nshift 2\nexec "{sys.executable}" "{wrapper}" "$@"\n')
        os.chmod(os.path.join(tmp, "node.sh"), 0o755)
        for composed in (False, True):
            runs: dict[str, list] = {r: [] for r in roots}
            for _ in range(args.repeat):
                for r in roots:
                    runs[r].append(launch_once(r, composed, tmp))
            for r in roots:
                t0 = statistics.median(v["t0"] for run in runs[r] for k, v in run.items() if k.startswith("conductor"))
                print(f"{r}: {'composed' if composed else 'separate processes'}, first tick median {t0:.2f} s")
                print("    phase      conductor  last other process [s from the nodes' start, median]")
                print("\n".join(summary(runs[r])))
    print("load average " + " ".join(f"{x:.1f}" for x in os.getloadavg()))
    return 0


if __name__ == "__main__":
    sys.exit(main())
