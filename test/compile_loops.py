"""Compile the fast path's loops of scenario files (cosim.fast: one loop for each combination of
components, its machine code cached), by running each briefly in process: what
``conftest._compile_once`` does before an xdist session's workers start, in its own process for
the 3-D scenarios and, run as a script (``python test/compile_loops.py FILE...``), in a second one
for the 1-D scenarios. A scenario that does not run in process (an external participant's) has
no loop to make."""

import sys

from tractor_sim_ros.cosim import fast
from tractor_sim_ros.tractor import load_scenario, run_cosimulation


def compile_loops(paths) -> None:
    """Run each scenario file of ``paths`` for 0.05 s in process on the compiled path (its loop
    compiled or loaded; a run this short would step in Python on the default path)."""
    previous, fast.MODE = fast.MODE, "compiled"
    try:
        for path in paths:
            scenario = load_scenario(path, duration_s=0.05)
            if not any(e.external for e in scenario.entries):
                run_cosimulation(scenario)
    finally:
        fast.MODE = previous


if __name__ == "__main__":
    compile_loops(sys.argv[1:])
