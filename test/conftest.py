"""Test-wide settings. DDS discovery stays on loopback for every rclpy process a test starts,
and each ROS test group gets its own ROS domain.

Markers: ``ros`` — the test starts rclpy nodes (DDS traffic, shared-memory files). They run in
xdist groups, each one test after another on one worker and on its own ROS domain
(:func:`domain_of`): ``ros-faults`` holds every test that kills nodes or checks for orphans and
stale shared-memory files (so those checks never see another fault test's dying processes),
``ros``, ``ros-b`` and ``ros-c`` all the others (see :func:`xdist_group_of`). ``check`` — the
quick tier (``make check``): every layer touched in under two minutes.

mujoco, numba, rclpy and dask are dependencies (``pip install .[ros,test]``): a missing one fails the
session at once with what to install, never a silent skip.
"""

import glob
import importlib.util
import os
import sys

import pytest

import tractor_sim_ros.process_defaults  # noqa: F401  (the tests' processes as the programs': before numpy loads)

os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
_worker = os.environ.get("PYTEST_XDIST_WORKER", "")
_worker_index = int(_worker[2:]) if _worker.startswith("gw") and _worker[2:].isdigit() else 0
#: the ROS xdist groups (xdist_group_of), each on a ROS domain of its own: the session's block
#: base + its index here, whichever worker runs it and whatever ran there before
ROS_GROUPS = ("ros", "ros-b", "ros-c", "ros-faults")
DOMAIN_BLOCK = 8  # ROS domains per test session: one per ROS group, then one per worker for the others
_LOCK_CHUNK = 4  # the domains one lock file covers: a block locks each of its chunks (see below)
_DOMAIN_BLOCKS = range(20, 60, DOMAIN_BLOCK)


def _claim_domain_block() -> int:
    """The first block of ROS domains no other test session on this machine holds: an exclusive
    lock per chunk of four domains of the block, held until this session ends. Two suites at
    once (a `make check` beside a `make test`) would otherwise share domains, and the second run
    on a domain is refused. Chunks of four, as the sessions of blocks of four before took them
    (a lock file per block of four from 20): a session of either kind never shares a domain with
    one of the other (a clone of an older commit beside this one)."""
    import fcntl
    import tempfile

    for base in _DOMAIN_BLOCKS:
        held = []
        for chunk in range(base, base + DOMAIN_BLOCK, _LOCK_CHUNK):
            fh = open(os.path.join(tempfile.gettempdir(), f"tractor_sim_ros_test_domains_{chunk}.lock"), "w")
            try:
                fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                fh.close()
                break
            held.append(fh)
        else:
            globals()["_DOMAIN_LOCKS"] = held  # held while this process lives
            return base
        for fh in held:  # part of the block is someone else's: the next block
            fh.close()
    raise RuntimeError(
        f"every block of test ROS domains {_DOMAIN_BLOCKS.start}..{_DOMAIN_BLOCKS.stop - 1} is held "
        "by another test session on this machine"
    )


# the session (the xdist controller, or a plain pytest) claims a block and its workers inherit
# it. Ranges: sessions 20..59, a study's launched runs 100..199, the --domain-id test 200..229.
if "TRACTOR_SIM_TEST_DOMAIN_BASE" not in os.environ:
    os.environ["TRACTOR_SIM_TEST_DOMAIN_BASE"] = str(_claim_domain_block())
_base = int(os.environ["TRACTOR_SIM_TEST_DOMAIN_BASE"])


def domain_of(group: str) -> int:
    """The ROS domain of the tests of xdist group ``group``: a ROS group's own (ROS_GROUPS), so
    that two groups never share one, on one worker one after the other or on two at once; any
    other test's (none of them is meant to start DDS) one per worker, after the ROS groups'."""
    if group in ROS_GROUPS:
        return _base + ROS_GROUPS.index(group)
    return _base + len(ROS_GROUPS) + _worker_index % (DOMAIN_BLOCK - len(ROS_GROUPS))


# until a test sets its group's (pytest_runtest_setup): the process's own, as for the others
os.environ["ROS_DOMAIN_ID"] = str(domain_of(""))
# MuJoCo picks its offscreen GL backend when first imported: Mesa's EGL works without a screen
os.environ.setdefault("MUJOCO_GL", "egl")

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
CONFIG = os.path.join(ROOT, "config")
SCENARIOS = os.path.join(CONFIG, "scenarios")
if ROOT not in sys.path:
    sys.path.insert(0, ROOT)

REQUIRED = {
    "mujoco": "mujoco",
    "numba": "numba",
    "rclpy": "ros-jazzy-rclpy (the [ros] extra)",
    "distributed": "dask[distributed]",
}


def pytest_configure(config):
    # the markers (ros, check) are registered in pyproject.toml's [tool.pytest.ini_options]
    # found, not imported: importing them cost each worker and the controller distributed's 0.7 s
    # of CPU at start, which only the Dask tests' worker needs (the test modules import the other
    # three at collection); a module found that fails to import fails the first test that imports
    # it, with its own error
    missing = [
        f"{module} ({package})" for module, package in REQUIRED.items() if importlib.util.find_spec(module) is None
    ]
    if missing:
        pytest.exit("missing test dependencies - install them (`make test` does): " + "; ".join(missing), returncode=4)
    if not _worker:
        _compile_once(loops=bool(getattr(config.option, "numprocesses", None)))
        if hasattr(config.option, "loadscopereorder"):
            # the workers' collection order (pytest_collection_modifyitems) is the order in which
            # the groups are handed out, not xdist's largest-count-first
            config.option.loadscopereorder = False


def _compile_once(loops: bool = False) -> None:
    """Compile the package's numba code here, once, before any test process needs it (in the
    session's own process: a plain pytest, or the xdist controller before its workers start):
    the 3-D body's and tyre's functions, and with ``loops`` (an xdist session) the compiled loop
    of every shipped scenario (``cosim.fast``: one for each combination of components, five for
    today's config/scenarios), the 1-D ones in a second process beside this one (test/compile_loops.py).

    On a machine whose cache (models.jit) does not hold them yet, as on CI, the process that first
    runs a scenario in process compiles its loop (the first 14-15 s of CPU with the kernels, each
    further one 2-5 s), several processes at once, and in the ROS chains' in-process reference
    runs on the suite's critical path. Made here, the five took 26 s of wall on two cores, and a
    suite with an empty cache 5:46 in all (its tests 578 s of CPU) where it had taken 7:07 (747
    s), 2026-12-25; the variants only tests make (12 loops in all) are still compiled where they
    are first run. Nothing to do when the cache is there."""
    import subprocess

    from tractor_sim_ros.models import jit

    if os.path.isdir(jit.cache_dir()):
        return
    from compile_loops import compile_loops

    from tractor_sim_ros.cosim.start import start
    from tractor_sim_ros.models.field import make_field
    from tractor_sim_ros.tractor import load_scenario

    shipped = sorted(glob.glob(os.path.join(SCENARIOS, "**", "*.yaml"), recursive=True))
    plough_3d = os.path.join(SCENARIOS, "plough_3d.yaml")
    three_d = [plough_3d] + [f for f in shipped if "3d" in os.path.basename(f) and f != plough_3d]
    one_d = (
        subprocess.Popen(
            [sys.executable, os.path.join(ROOT, "test", "compile_loops.py"), *[f for f in shipped if f not in three_d]],
            cwd=ROOT,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            text=True,
        )
        if loops
        else None
    )
    components, _ = start(load_scenario(plough_3d, duration_s=0.01))
    # and what tests call from Python besides a run: the wheel states, the rear damper, a grid field
    body = next(c for c in components if c.name == "body").tractor
    body.wheel_state()
    body.rear_damper_force(0.0, 0.0)
    make_field({"profile": "iso8608", "road_class": "B", "seed": 1, "length_m": 10.0}, 1.95).height(1.0, 0.0)
    if one_d is None:
        return
    compile_loops(three_d)  # one loop for all of them, compiled by the first
    try:
        _, err = one_d.communicate(timeout=600)
    except subprocess.TimeoutExpired:
        one_d.kill()
        _, err = one_d.communicate()
    if one_d.returncode != 0:  # the tests that run those scenarios compile them, and fail there if they must
        tail = (err or "").strip().splitlines()[-1:] or ["no output"]
        sys.stderr.write(f"conftest: compiling the 1-D loops ahead failed (exit {one_d.returncode}): {tail[0]}\n")


#: The conductor's claim (nodes.conductor.CLAIM_S, exposed as TRACTOR_SIM_CLAIM_S): before t0 it
#: listens that long to its domain for another run, unless this machine shows nobody on the domain
#: but the run's own processes (nodes.census). A test's own external node (a TCU it starts
#: beside the launch) is somebody, so each such start waited the 3.5 s out in full. The test's
#: domain is its xdist group's alone, one test after another (conftest.domain_of), and the run
#: before has ended: no other run can answer there, so these launches claim it at once (the claim
#: itself is test_census' subject, by hand, and every other launch's, with the default)
PRIVATE_DOMAIN_CLAIM = {"TRACTOR_SIM_CLAIM_S": "0"}


#: the modules whose tests kill nodes or check for orphans and stale shared-memory files
FAULT_MODULES = {"test_ros_lockstep", "test_ros_bag", "test_bag_recovery", "test_fault_campaign"}
#: ROS modules in ``ros-faults`` for the balance of the two workers alone: test_ros_isolation_paths'
#: one test is a run paced at real time for 85 s (the starts it refuses happen during it), 89-91 s
#: of wall whatever the load, a sixth of the then one ``ros`` group, which was the critical path
#: (515 s on one worker, 412 s on the other: ``make test`` of 2026-12-24 06:06 UTC, load 5-8); paced
#: until its last start only since, about 36 s. One test after another in ``ros-faults``, on its domain
BALANCE_MODULES = {"test_ros_isolation_paths"}
#: the modules whose ROS tests launch a study's runs, each on domain 100 + (pid + i) % 100
#: (analysis/study.py launch_domain_id: sweep, calibrate and predict --launch; analysis/powermix.py):
#: two such tests at once, one per worker, could pick the same domain, where the second launch is
#: refused; they are in one group (``ros-b``), one at a time (kept named for that reason)
STUDY_MODULES = {"test_study", "test_powermix", "test_powermix_3d", "test_calibrate_launch"}
#: the ROS modules of ``ros-b`` and ``ros-c``; every other ROS module (and a new one) is in
#: ``ros``. Three groups of about the same seconds (GROUP_SECONDS): one ``ros`` group, one test
#: after another, was the suite's critical path (about 414 s of 822 s of tests, a stuck test's
#: 90 s not counted: `make test` of 2026-12-24 08:07 UTC, load 4-6), and in three the hand-out
#: (longest first) ends the two workers together. The modules that observe one shared launch
#: (test/shared_launches.py) are in one group, so that no worker waits for another's:
#: test_ros_claims, test_ros_qos, test_ros_runs_apart and test_ros_views in ``ros``,
#: test_ros_launch_files and test_ros_tf in ``ros-c``; the STUDY_MODULES in ``ros-b``
#: (test_suite_groups checks both)
ROS_SPLIT = {
    # test_ros_hold_failure here, not in ``ros``, for the balance alone: the two ROS workers' pairs
    # of groups (ros-faults + ros, ros-c + ros-b) 362 and 338 s with it in ``ros``, 351 and 350
    # here (the durations below)
    "ros-b": STUDY_MODULES
    | {"test_ros_external", "test_ros_hold", "test_ros_hold_failure", "test_variant_combinations", "test_ros_play"},
    "ros-c": {
        "test_ros_launch_files",
        "test_ros_tf",
        "test_outputs_checked",
        "test_ros_stranger",
        "test_node_teardown",
        "test_3d_tractor",
        "test_ros_example_tcu",
        "test_ros_parameters",
        "test_ros_lockstep_losses",
        "test_ros_install",
        "test_user_subsystem",
        "test_equal_work",
    },
}


#: the two chains of ROS groups, each one xdist group (one worker, one test after another): never
#: more than two ROS tests at once however many workers, and the chains are handed out first
#: (GROUP_SECONDS), one to each of two workers. A quarter of the ROS tests' wall is real time
#: (paced runs, windows, timeouts: 607 s of wall, 441 s of CPU in `make test` of 2026-12-24
#: 16:10 UTC), which on two workers left a quarter of both cores idle for the 320 s the chains
#: ran, before the 120 s of in-process tests. ``make test`` runs one worker per usable core and
#: one more (Makefile TEST_WORKERS); a worker whose first test is an in-process one lowers its
#: priority (:func:`lower_priority_unless_ros`), so it takes the CPU the ROS tests leave idle and
#: the ROS tests see the load they saw with two workers. (Three workers at one priority failed
#: two timed ROS assertions in one suite of three: a refusal 5.25 s after its start against 5 s,
#: a paced plant stalled.) A test's ROS domain stays its ROS group's (pytest_runtest_setup). The
#: pairs are the ones longest-first handed out to two workers before.
ROS_CHAINS = {"ros-1": ("ros-faults", "ros"), "ros-2": ("ros-c", "ros-b")}
#: the niceness of a worker that runs in-process tests only (the lowest)
IN_PROCESS_NICENESS = 19


def ros_chain_of(group: str) -> str:
    """The chain (ROS_CHAINS) of ROS group ``group``: the xdist group its tests run in."""
    return next(chain for chain, groups in ROS_CHAINS.items() if group in groups)


def xdist_group_of(item) -> str:
    """The xdist group of a test without one of its own (``--dist loadgroup`` sends a group to one
    worker, whole). ROS tests: ``ros-faults`` (FAULT_MODULES, BALANCE_MODULES) beside ``ros``,
    ``ros-b`` and ``ros-c`` (ROS_SPLIT: every other ROS test, one after another in its group),
    each group on its own ROS domain (:func:`domain_of`). With two workers, never more than two
    ROS tests at once, as with the two groups before. (A group per ROS module, ``ros:<module>``,
    failed discovery and 5 s acknowledgements in 8-11 tests a suite when two suites ran at once,
    ``taskset -c 0 make test`` beside another, 2026-12-24, three clean-clone suites.) In-process
    tests: ``<module>``, so that a module's (and a class's) fixtures run once in the session, not
    once on each worker that gets one of its tests; those on a Dask cluster ``dask``, so that one
    cluster serves them (:func:`dask_scheduler`)."""
    module = item.module.__name__
    if item.get_closest_marker("ros") is None:
        # the tests on a Dask cluster share one worker's (dask_scheduler), whatever their module
        return "dask" if "dask_cluster" in item.fixturenames else module
    return ros_chain_of(ros_group_of(module))


def ros_group_of(module: str) -> str:
    """The xdist group of the ROS tests of ``module`` (a test module's name) without a group of
    their own: ``ros-faults`` (FAULT_MODULES, BALANCE_MODULES), else ROS_SPLIT's, else ``ros``."""
    if module in FAULT_MODULES or module in BALANCE_MODULES:
        return "ros-faults"
    return next((group for group, modules in ROS_SPLIT.items() if module in modules), "ros")


def _group_of(item) -> str:
    return "_".join(sorted({str(m.args[0]) for m in item.iter_markers("xdist_group")}))


_first_test: list[bool] = []  # this process's first test: a ROS chain's (True) or not


def lower_priority_unless_ros(ros: bool) -> bool:
    """At each test of an xdist worker: if the worker's first test is not a ROS chain's, lower the
    worker's priority once (nice IN_PROCESS_NICENESS; the tests' own processes inherit it), so that
    it runs on the CPU the two ROS chains leave idle (ROS_CHAINS). The chains are the first two
    groups handed out, so a worker that starts with an in-process test never gets a ROS one; if one
    came all the same it fails at once rather than run at the lowest priority. A plain pytest (no
    workers) keeps its priority. True if this call lowered it."""
    if not _worker:
        return False
    if not _first_test:
        _first_test.append(ros)
        if not ros:
            os.nice(IN_PROCESS_NICENESS)
            return True
    elif ros and not _first_test[0]:
        pytest.fail(
            "a ROS test on a worker lowered for in-process tests: the ROS chains must be handed out first "
            "(test/conftest.py GROUP_SECONDS, ROS_CHAINS)",
            pytrace=False,
        )
    return False


#: On a machine with one usable core (``taskset -c 0 make test``), a test marked ``paced`` (a run
#: at RTF 1 whose assertions need the plant to keep the wall clock) runs while no other ROS test
#: of the session does: it takes this lock exclusively, every other ROS test shared, for its
#: setup, call and teardown. Measured: a hold-mode plant at RTF 1 beside an external TCU kept
#: 3 ms of tick lateness alone on the core, 20 ms beside two CPU-bound loops, and lost 0.3-0.8 s
#: beside a loop of other launches (3 runs of 8 under their load failed
#: test_ros_hold_failure's timeout stretch; one `taskset -c 0 make test` of 2026-12-25 too): each
#: publish to the TCU's process wakes its listener thread (a semaphore post), which takes the one
#: core at once, and the plant's thread then waits its turn behind every runnable start-up of the
#: other launches (py-spy: the publish time in sem_post). Only an order: no assertion changes, and
#: with two cores or more nothing is locked.
PACED_LOCK_FILE = f"tractor_sim_ros_test_paced_{_base}.lock"


def _usable_cores() -> int:
    return len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else (os.cpu_count() or 1)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    lock = None
    if _worker and _usable_cores() == 1 and item.get_closest_marker("ros") is not None:
        import fcntl
        import tempfile

        lock = open(os.path.join(tempfile.gettempdir(), PACED_LOCK_FILE), "w")
        paced = item.get_closest_marker("paced") is not None
        fcntl.flock(lock, fcntl.LOCK_EX if paced else fcntl.LOCK_SH)
    try:
        yield
    finally:
        if lock is not None:
            lock.close()  # (releases the lock)


@pytest.hookimpl(tryfirst=True)
def pytest_runtest_setup(item):
    # before the test's fixtures (a shared launch, a module's run): its group's ROS domain (a ROS
    # test's: its ROS group's, not its chain's)
    group = _group_of(item)
    lower_priority_unless_ros(group in ROS_CHAINS)
    os.environ["ROS_DOMAIN_ID"] = str(domain_of(ros_group_of(item.module.__name__) if group in ROS_CHAINS else group))


#: rough wall seconds per test, for a group GROUP_SECONDS does not list (the suite of 2026-12-24 on
#: 2 loaded cores: the 103 tests of the then one 'ros' group about 410 s, about 950 in-process
#: tests about 300 s; a test's own group — the 3-D full cycles, the PowerMix set — shares longer runs)
SECONDS_PER_TEST = {"ros": 4.0, "own": 1.0, "module": 0.3}

#: measured seconds of the groups that took 2 s or more: the sum of their tests' wall (setup and
#: teardown included: a per-test timeline of each worker) in `make test` of 2026-12-24 10:30 UTC in a
#: clean clone on the shared 2-core VM at load 4-8 (1,451 tests, 916 s in all, 470 s of wall on two
#: workers), the ROS groups as split here (ROS_SPLIT: ``ros-b`` with test_ros_hold_failure's 11.7 s,
#: ``ros`` without). The order in which the groups are handed out is longest first by these, the
#: others by their count; a count alone handed the 48 s of test_fit_compare (7 tests) out among the
#: last, to the worker that had just finished the ``ros`` group. Only an order: a stale figure costs
#: balance, never a test.
GROUP_SECONDS = {
    "ros-1": 224.7 + 125.6,  # ros-faults, ros
    "ros-2": 194.7 + 154.5,  # ros-c, ros-b
    "test_fast_path": 20.3,
    "test_fit_compare": 15.1,
    "test_cosim_vs_reference": 11.5,
    "test_coupling_stress": 10.0,
    "test_doc_pages": 9.7,
    "test_3d_tractor": 9.5,
    "test_import_budget": 8.6,
    "test_powermix": 8.0,
    "test_load_transfer": 8.0,
    "test_refusals": 6.8,
    "test_3d_step_identity": 5.7,
    "dask": 5.7,
    "test_cli": 5.0,
    "test_multibody_forces": 4.6,
    "test_variant_combinations": 4.5,
    "test_predict": 4.3,
    "test_bench_breakdown": 4.3,
    "test_report": 3.8,
    "test_study": 3.7,
    "test_calibrate_honest": 3.5,
    "test_implement": 3.5,
    "test_pto": 3.4,
    "test_suite_groups": 3.3,
    "test_reference_study": 3.3,
    "3d_full_cycles": 3.2,
    "test_equal_work": 3.1,
    "test_engine_governor": 3.0,
    "test_plugins": 3.0,
    "test_kernel_step": 2.9,
    "test_energy": 2.4,
    "test_calibrate": 2.1,
    "test_package_xml": 2.1,
    "test_animate": 2.0,
}


def _kind(group: str) -> str:
    return "ros" if group.startswith("ros") else "module" if group.startswith("test_") else "own"


def group_seconds(group: str, count: int) -> float:
    """The expected seconds of an xdist group of ``count`` tests: GROUP_SECONDS's measured figure,
    else ``count`` times SECONDS_PER_TEST of its kind."""
    return GROUP_SECONDS.get(group, count * SECONDS_PER_TEST[_kind(group)])


@pytest.hookimpl(trylast=True)
def pytest_collection_modifyitems(config, items):
    groups = []
    for item in items:
        if item.get_closest_marker("xdist_group") is None:  # a test's own group stays
            item.add_marker(pytest.mark.xdist_group(xdist_group_of(item)))
        groups.append(_group_of(item))
    if not _worker:
        return  # a plain pytest keeps the modules in their order
    # on the xdist workers (both sort alike): the longest groups first, so that the last ones
    # handed out are short and the two workers end together (longest processing time first)
    count: dict[str, int] = {}
    first: dict[str, int] = {}
    for i, group in enumerate(groups):
        count[group] = count.get(group, 0) + 1
        first.setdefault(group, i)
    order = sorted(range(len(items)), key=lambda i: (-group_seconds(groups[i], count[groups[i]]), first[groups[i]], i))
    items[:] = [items[i] for i in order]


def once_per_session(tmp_path_factory, name: str, produce):
    """``produce()``'s value, made once in the test session however many xdist workers ask: the
    first under an exclusive lock stores it (pickled) in the session's directory shared by its
    workers (``getbasetemp().parent``, as pytest-xdist's docs do for session fixtures), the others
    wait for the lock and load it. A plain pytest (no workers) just produces it. A ``produce``
    that raises stores nothing: the next one to ask tries again (and fails the same way)."""
    import fcntl
    import pickle

    if not _worker:
        return produce()
    root = tmp_path_factory.getbasetemp().parent
    stored = root / f"{name}.pickle"
    with open(root / f"{name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # released when the file closes
        if stored.exists():
            return pickle.loads(stored.read_bytes())
        value = produce()
        partial = root / f"{name}.pickle.partial"
        partial.write_bytes(pickle.dumps(value))
        os.replace(partial, stored)
        return value


_SHARED_RUNS: dict[str, bytes] = {}


def shared_run(tmp_path_factory, path: str, overrides: dict | None = None, duration_s: float | None = None):
    """The in-process co-simulation of the scenario at ``path`` (``load_scenario(path, overrides,
    duration_s)``, then ``run_cosimulation``) made once in the test session for every module and
    xdist worker that asks for the same run (:func:`once_per_session`, keyed by the three
    arguments; in this process a pickled copy kept as well): several modules assert on the same
    whole cycle (the energy audit, the docs' results, the engine's ancillaries). Every caller gets
    its own copy, so a test that edits a series changes no other's. Only for runs on the default
    path (``cosim.fast.MODE`` as the session has it): a test that switches the path runs its
    own."""
    import hashlib
    import json
    import pickle

    key = json.dumps([os.path.relpath(os.path.abspath(path), ROOT), overrides or {}, duration_s], sort_keys=True)
    name = "run_" + hashlib.sha256(key.encode()).hexdigest()[:16]
    if name not in _SHARED_RUNS:

        def produce():
            from tractor_sim_ros.tractor import load_scenario, run_cosimulation

            return run_cosimulation(load_scenario(path, overrides, duration_s))

        _SHARED_RUNS[name] = pickle.dumps(once_per_session(tmp_path_factory, name, produce))
    return pickle.loads(_SHARED_RUNS[name])


@pytest.fixture(scope="session")
def installed_prefix(tmp_path_factory):
    """The package installed into a temporary prefix the way colcon's ament_python build does
    (`setup.py install`, which honours setup.cfg: console scripts to lib/<package>, data files to
    share/<package>, `tractor-sim` to bin/). Installed once in the session, the workers sharing
    it (:func:`once_per_session`): the ROS modules that use it may run on either worker."""
    return once_per_session(tmp_path_factory, "installed_prefix", lambda: _install(tmp_path_factory))


@pytest.fixture(scope="session")
def paced_plough_run(tmp_path_factory):
    """The one paced, composed plough_1d launch that test_ros_qos, test_ros_runs_apart and
    test_ros_claims observe, with each one's probe (test/shared_launches.py): launched once in the
    session (:func:`once_per_session`), where each test had launched its own."""
    import shared_launches

    return once_per_session(
        tmp_path_factory, "paced_plough_run", lambda: shared_launches.paced_plough_run(tmp_path_factory.mktemp("paced"))
    )


@pytest.fixture(scope="session")
def composed_3d_run(tmp_path_factory):
    """The one composed, recorded 1.5 s plough_3d launch whose bag test_ros_tf reads and whose
    time series test_ros_launch_files' 3-D launch file must equal (test/shared_launches.py)."""
    import shared_launches

    return once_per_session(
        tmp_path_factory, "composed_3d_run", lambda: shared_launches.composed_3d_run(tmp_path_factory.mktemp("run3d"))
    )


@pytest.fixture(scope="session")
def views_every_4_ticks_bag_run(tmp_path_factory):
    """The one composed 1 s plough_1d launch with ``--views 4`` and ``--bag`` without a path that
    test_ros_views and test_ros_claims read (test/shared_launches.py)."""
    import shared_launches

    return once_per_session(
        tmp_path_factory,
        "views_every_4_ticks_bag_run",
        lambda: shared_launches.views_every_4_ticks_bag_run(tmp_path_factory.mktemp("views4")),
    )


def _install(tmp_path_factory):
    import shutil
    import subprocess

    src = tmp_path_factory.mktemp("src")
    prefix = tmp_path_factory.mktemp("install")
    ignore = shutil.ignore_patterns(".venv", ".git", "*.egg-info", "__pycache__", "build", "out", ".pytest_cache")
    for item in os.listdir(ROOT):
        if item in (".venv", ".git", "build", "out", "bags") or item.endswith(".egg-info"):
            continue
        s = os.path.join(ROOT, item)
        (shutil.copytree(s, src / item, ignore=ignore) if os.path.isdir(s) else shutil.copy2(s, src / item))
    subprocess.run(
        [
            sys.executable,
            "setup.py",
            "-q",
            "egg_info",
            "--egg-base",
            str(src),
            "build",
            "--build-base",
            str(src / "build"),
            "install",
            "--prefix",
            str(prefix),
            "--record",
            str(src / "record.txt"),
            "--single-version-externally-managed",
        ],
        cwd=src,
        check=True,
        capture_output=True,
        timeout=120,
    )
    return prefix


def installed_env(prefix) -> dict:
    """The environment of a sourced workspace holding ``prefix``: its site-packages, its ament
    index and its bin/ on the paths, DDS on loopback."""
    env = dict(os.environ)
    site = os.path.join(prefix, "lib", f"python{sys.version_info[0]}.{sys.version_info[1]}", "site-packages")
    env["PYTHONPATH"] = site
    env["AMENT_PREFIX_PATH"] = str(prefix) + os.pathsep + env.get("AMENT_PREFIX_PATH", "")
    # `python3` on PATH is the one with the dependencies (in a ROS install: the system's; here: this venv's)
    env["PATH"] = os.pathsep.join([os.path.join(prefix, "bin"), os.path.dirname(sys.executable), env.get("PATH", "")])
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    return env


class DaskCluster:
    """A Dask scheduler and two workers, each a separate process on 127.0.0.1 (as a user starts
    them: ``dask scheduler``, ``dask worker``), started with this process's environment when a test
    first asks for :meth:`address`, and stopped by :meth:`stop`: after the session's last test
    that uses it (:func:`pytest_runtest_teardown`), not at the session's end. Idle, even with
    test_study's QUIET_DASK timers, its processes took 0.04 of a core, and the group of its tests
    ran mid-suite (127-134 s of a 307 s suite); stopped at the session's end, its stop was also
    the last thing its worker did, after every other worker had ended (3.9 s, 2026-12-25). A test
    that asks again after the stop gets a new cluster."""

    def __init__(self, tmp_path_factory):
        self.tmp_path_factory = tmp_path_factory
        self.procs: list = []
        self._address: str | None = None

    def address(self) -> str:
        if self._address is None:
            self._start()
        return self._address

    def _start(self) -> None:
        import json
        import subprocess
        import time

        tmp_path = self.tmp_path_factory.mktemp("dask")
        dask = os.path.join(os.path.dirname(sys.executable), "dask")
        sched_file = tmp_path / "scheduler.json"
        env = dict(os.environ, PYTHONPATH=ROOT + os.pathsep + os.environ.get("PYTHONPATH", ""))
        quiet = {"env": env, "stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL, "cwd": str(tmp_path)}
        scheduler = ["scheduler", "--host", "127.0.0.1", "--port", "0", "--no-dashboard", "--scheduler-file"]
        self.procs = [subprocess.Popen([dask, *scheduler, str(sched_file)], **quiet)]
        try:
            deadline = time.monotonic() + 120.0
            while not sched_file.exists() and time.monotonic() < deadline:
                time.sleep(0.1)
            assert sched_file.exists(), "the Dask scheduler did not start"
            time.sleep(0.2)
            worker = ["worker", "--scheduler-file", str(sched_file), "--nworkers", "1", "--nthreads", "1"]
            for _ in range(2):
                self.procs.append(subprocess.Popen([dask, *worker, "--host", "127.0.0.1", "--no-dashboard"], **quiet))
            from distributed import Client

            address = json.loads(sched_file.read_text())["address"]
            assert address.startswith("tcp://127.0.0.1:")  # loopback only
            with Client(address, timeout=60) as client:
                client.wait_for_workers(2, timeout=120)
        except BaseException:
            self.stop()
            raise
        self._address = address

    def stop(self) -> None:
        """The workers first, each waited for, then the scheduler: a worker outliving its
        scheduler retries to reconnect, which made a stop of all three at once take 8.3 s in 4 of
        8 tries, against 0.6-0.9 s in this order (2026-12-25)."""
        import subprocess

        workers, scheduler = self.procs[1:], self.procs[:1]
        for group in (workers, scheduler):
            for p in group:
                p.terminate()
            for p in group:
                try:
                    p.wait(timeout=10)
                except subprocess.TimeoutExpired:
                    p.kill()  # no DDS in these processes: nothing is left behind
                    p.wait(timeout=10)
        self.procs, self._address = [], None


@pytest.fixture(scope="session")
def dask_scheduler(tmp_path_factory):
    """The session's :class:`DaskCluster` (test_study's ``dask_cluster`` hands its address out;
    the tests using it are one xdist group): starting one took 8-17 s of a loaded machine, once
    for each such test before."""
    cluster = DaskCluster(tmp_path_factory)
    _dask_clusters.append(cluster)
    yield cluster
    cluster.stop()
    _dask_clusters.remove(cluster)


_dask_clusters: list[DaskCluster] = []  # this process's (dask_scheduler), for pytest_runtest_teardown
_last_dask_test: list = []  # the session's last test that uses the cluster, once looked up


@pytest.hookimpl(trylast=True)  # after the test's own fixtures are torn down
def pytest_runtest_teardown(item, nextitem):
    """Stop the Dask cluster after the session's last test that uses it (session.items' order is
    the run's: on an xdist worker the groups are contiguous, pytest_collection_modifyitems)."""
    if not _dask_clusters or "dask_cluster" not in item.fixturenames:
        return
    if not _last_dask_test:
        _last_dask_test.append([i for i in item.session.items if "dask_cluster" in i.fixturenames][-1])
    if item is _last_dask_test[0]:
        for cluster in _dask_clusters:
            cluster.stop()
