"""Settings of the environment that every tractor-sim program applies before numpy loads.

Imported first by the programs' packages (``tractor_sim_ros.cli``: ``tractor-sim``;
``tractor_sim_ros.nodes``: ``tractor_sim_node``, the node host and its forks), so that the
values hold in the program and in every process it starts (nodes, sweep jobs). A value the user
has set is kept. Importing the physics, the kernel, the plant or the analysis (a notebook, a
plug-in's tests) changes nothing; importing the ROS host or the command line applies them.

``OPENBLAS_NUM_THREADS=1``: numpy's and scipy's wheels each bundle OpenBLAS, which starts a pool
of threads at load, one per core but one, that spin before they sleep. On the 2-core development
machine that was ~0.35 s of CPU per process that imports scipy (numpy then scipy.linalg,
scipy.optimize, scipy.interpolate: 0.70-0.79 s of CPU, against 0.37-0.43 s with one thread), and
it grows with the cores. Nothing here gains from the pool: the matrices are small (a steady
start's Jacobian, a calibration's few parameters; the 3-D body's dynamics are MuJoCo's own), and
tractor-sim parallelises by processes (the lockstep's nodes, ``--jobs``, Dask workers, whose
nanny sets the same variable for them). docs/reference/speed.md, the start-up section.
"""

from __future__ import annotations

import os

#: name -> value, each applied where the environment has no value of its own
DEFAULTS = {"OPENBLAS_NUM_THREADS": "1"}


def apply(environ=os.environ) -> None:
    """Give ``environ`` each of :data:`DEFAULTS` it does not have."""
    for name, value in DEFAULTS.items():
        environ.setdefault(name, value)


apply()
