"""The suite's own arrangement (test/conftest.py): every ROS test group on a ROS domain of its own,
the modules that observe one shared launch in one group, the study modules in one group, and a
session's block of domains never overlapping another session's, of this layout or of the blocks
of four that sessions took before (a clone of an older commit running beside this one)."""

import ast
import os
import subprocess
import sys

import conftest
import pytest

pytestmark = pytest.mark.check

HERE = os.path.dirname(os.path.abspath(__file__))
#: the session fixtures that hand one launched run to several modules (conftest, shared_launches)
SHARED_LAUNCHES = ("paced_plough_run", "composed_3d_run", "views_every_4_ticks_bag_run")


def _modules_using(fixture: str) -> set[str]:
    """The test modules with a test or fixture function that takes ``fixture`` as an argument."""
    found = set()
    for name in os.listdir(HERE):
        if not (name.startswith("test_") and name.endswith(".py")):
            continue
        tree = ast.parse(open(os.path.join(HERE, name), encoding="utf-8").read())
        for node in ast.walk(tree):
            if isinstance(node, ast.FunctionDef) and fixture in {a.arg for a in node.args.args}:
                found.add(name[:-3])
    return found


def test_every_ros_group_has_a_domain_of_its_own_inside_the_sessions_block():
    domains = [conftest.domain_of(group) for group in conftest.ROS_GROUPS]
    assert len(set(domains)) == len(conftest.ROS_GROUPS) == 4  # ros, ros-b, ros-c, ros-faults
    base = int(os.environ["TRACTOR_SIM_TEST_DOMAIN_BASE"])
    others = conftest.domain_of("test_units")  # an in-process module's group
    assert others not in domains
    assert all(base <= d < base + conftest.DOMAIN_BLOCK for d in domains + [others])
    # below the fault campaign's default domain 80 (bench/fault_campaign.py) and a study's 100..199
    assert conftest._DOMAIN_BLOCKS.stop <= 80


def test_a_tests_domain_is_its_groups():
    # pytest_runtest_setup set this test's: it is in its module's group, an in-process one
    assert os.environ["ROS_DOMAIN_ID"] == str(conftest.domain_of("test_suite_groups"))


@pytest.mark.parametrize("fixture", SHARED_LAUNCHES)
def test_the_modules_of_one_shared_launch_are_in_one_group(fixture):
    modules = _modules_using(fixture)
    assert len(modules) >= 2, (fixture, modules)  # shared, else it need not be
    assert len({conftest.ros_group_of(m) for m in modules}) == 1, {m: conftest.ros_group_of(m) for m in modules}


def test_the_study_modules_are_in_one_group():
    assert {conftest.ros_group_of(m) for m in conftest.STUDY_MODULES} == {"ros-b"}


def test_every_ros_split_module_exists_and_every_group_has_seconds():
    split = set().union(*conftest.ROS_SPLIT.values())
    assert {f"{m}.py" for m in split} <= set(os.listdir(HERE))
    assert set(conftest.ROS_SPLIT) | {"ros", "ros-faults"} == set(conftest.ROS_GROUPS)
    assert set(conftest.ROS_GROUPS) <= set(conftest.GROUP_SECONDS)


def test_a_block_with_a_chunk_held_by_a_session_of_blocks_of_four_is_passed_over(tmp_path):
    """A session of the blocks of four before holds 24..27 (its lock file ..._24.lock): the block
    20..27 is not free, the next one, 28..35, is claimed (both its lock files, 28 and 32)."""
    import fcntl

    held = open(tmp_path / "tractor_sim_ros_test_domains_24.lock", "w")
    fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)
    env = {k: v for k, v in os.environ.items() if k not in ("TRACTOR_SIM_TEST_DOMAIN_BASE", "PYTEST_XDIST_WORKER")}
    env["TMPDIR"] = str(tmp_path)
    claim = (
        "import fcntl, os, conftest\n"
        "print(os.environ['TRACTOR_SIM_TEST_DOMAIN_BASE'], os.environ['ROS_DOMAIN_ID'])\n"
        "for chunk in (20, 28, 32):\n"
        "    fh = open(os.path.join(os.environ['TMPDIR'], f'tractor_sim_ros_test_domains_{chunk}.lock'), 'w')\n"
        "    try:\n"
        "        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB); print(chunk, 'free')\n"
        "    except OSError:\n"
        "        print(chunk, 'held')\n"
    )
    # flock locks belong to the open file: a second open in the claiming process itself conflicts
    p = subprocess.run([sys.executable, "-c", claim], cwd=HERE, env=env, capture_output=True, text=True, timeout=60)
    held.close()
    assert p.returncode == 0, p.stderr
    # block 28: base 28, the ROS_DOMAIN_ID of a test outside any group the first after the four ROS groups'
    assert p.stdout.split("\n")[:4] == ["28 32", "20 free", "28 held", "32 held"], p.stdout


class _Worker:
    """A stand-in for xdist's WorkerController: what the scheduler sends it, kept."""

    def __init__(self, name: str):
        self.gateway = type("Gateway", (), {"id": name})()
        self.queue: list[int] = []  # indexes into the collection, in the order sent
        self.ran: list[int] = []
        self.shutting_down = False

    def send_runtest_some(self, indexes):
        self.queue += list(indexes)

    def shutdown(self):
        self.shutting_down = True


def _config(workers: int):
    """A stand-in for the pytest config a scheduler reads: ``workers`` workers, no reordering."""
    config = type("Config", (), {})()
    config.getvalue = lambda name: {"tx": [f"{workers}*popen"]}[name]
    config.option = type("Option", (), {"loadscopereorder": False})()
    return config


def _quiet():
    from xdist.remote import Producer

    return Producer("sched", enabled=False)


def _hand_out(workers: int, units: list[tuple[str, int]]):
    """xdist_schedule.RosWorkersScheduling over ``workers`` stand-in workers and the work units
    ``units`` (group, number of tests), in that order; each worker runs one test per round, in
    the order it was sent them, and tells the scheduler as xdist's session does. Returns the
    workers and the groups whose tests ran at the same time as each round's."""
    import xdist_schedule

    sched = xdist_schedule.RosWorkersScheduling(
        _config(workers), _quiet(), ros_groups=conftest.ROS_GROUPS, ros_workers=2
    )
    collection = [f"test/test_{g}.py::test_{i}@{g}" for g, n in units for i in range(n)]
    nodes = [_Worker(f"gw{i}") for i in range(workers)]
    for node in nodes:
        sched.add_node(node)
        sched.add_node_collection(node, collection)
    sched.schedule()
    rounds = []
    while any(len(n.ran) < len(n.queue) for n in nodes):
        running = []
        for node in nodes:
            # a worker runs a test once it has the next one, or has been told no more come
            if len(node.ran) < len(node.queue) and (len(node.queue) - len(node.ran) >= 2 or node.shutting_down):
                index = node.queue[len(node.ran)]
                node.ran.append(index)
                running.append(collection[index].rsplit("@", 1)[1])
                sched.mark_test_complete(node, index)
        assert running, "no worker could run a test: the hand-out is stuck"
        rounds.append(running)
    assert sched.tests_finished
    assert sorted(i for n in nodes for i in n.ran) == list(range(len(collection)))  # each test once
    return nodes, collection, rounds


@pytest.mark.parametrize(
    "modules",
    [
        [(f"mod{i}", 4 - i % 3) for i in range(12)],  # the third worker busy to the end
        [("mod0", 2), ("mod1", 1)],  # it runs out while ROS groups are left: it is told to stop
    ],
)
def test_a_third_worker_runs_no_ros_group_and_never_more_than_two_ros_tests_run_at_once(modules):
    units = [("ros-faults", 9), ("ros-c", 7), ("ros-b", 6), ("ros", 6)] + modules
    nodes, collection, rounds = _hand_out(3, units)
    third = {collection[i].rsplit("@", 1)[1] for i in nodes[2].ran}
    assert third and not third & set(conftest.ROS_GROUPS), third
    assert max(sum(g in conftest.ROS_GROUPS for g in r) for r in rounds) == 2
    ran_on = {collection[i].rsplit("@", 1)[1]: set() for n in nodes for i in n.ran}
    for node in nodes:
        for i in node.ran:
            ran_on[collection[i].rsplit("@", 1)[1]].add(node.gateway.id)
    assert all(len(workers) == 1 for workers in ran_on.values()), ran_on  # a group on one worker, whole
    assert all(n.shutting_down for n in nodes)
    # the first worker free takes the first unit it may run, in the collection's order
    assert [collection[nodes[2].ran[0]].rsplit("@", 1)[1]] == ["mod0"]


def test_with_two_workers_the_hand_out_is_xdists_loadgroup():
    from xdist.scheduler import LoadGroupScheduling

    units = [("ros-faults", 5), ("mod0", 3), ("ros", 4), ("mod1", 2), ("mod2", 6)]
    nodes, collection, _rounds = _hand_out(2, units)
    # xdist's own over the same stand-ins
    plain = LoadGroupScheduling(_config(2), _quiet())
    others = [_Worker(f"gw{i}") for i in range(2)]
    for node in others:
        plain.add_node(node)
        plain.add_node_collection(node, collection)
    plain.schedule()
    while any(len(n.ran) < len(n.queue) for n in others):
        for node in others:
            if len(node.ran) < len(node.queue) and (len(node.queue) - len(node.ran) >= 2 or node.shutting_down):
                index = node.queue[len(node.ran)]
                node.ran.append(index)
                plain.mark_test_complete(node, index)
    assert [n.ran for n in nodes] == [n.ran for n in others]


def test_the_ros_groups_still_run_when_no_ros_worker_is_left():
    """A crashed worker's replacement gets a new name (gw3): with gw0 and gw1 gone, it runs them."""
    import xdist_schedule

    sched = xdist_schedule.RosWorkersScheduling(_config(1), _quiet(), ros_groups=conftest.ROS_GROUPS, ros_workers=2)
    node = _Worker("gw3")
    sched.add_node(node)
    sched.add_node_collection(node, ["test/test_a.py::test_0@ros", "test/test_a.py::test_1@ros"])
    sched.schedule()
    assert node.queue == [0, 1]  # (and told no more come: that was all)


def test_every_ros_test_is_in_a_ros_group(request):
    """The scheduler tells a ROS test by its group's name (xdist_schedule: ROS groups on the ROS
    workers only): every test marked ``ros`` in this session is in one of ROS_GROUPS."""
    outside = [
        item.nodeid
        for item in request.session.items
        if item.get_closest_marker("ros") is not None and conftest._group_of(item) not in conftest.ROS_GROUPS
    ]
    assert not outside, outside
