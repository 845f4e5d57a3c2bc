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


def test_every_ros_split_module_exists_and_every_chain_has_seconds():
    split = set().union(*conftest.ROS_SPLIT.values())
    assert {f"{m}.py" for m in split} <= set(os.listdir(HERE))
    assert set(conftest.ROS_SPLIT) | {"ros", "ros-faults"} == set(conftest.ROS_GROUPS)
    assert set(conftest.ROS_CHAINS) <= set(conftest.GROUP_SECONDS)


def test_two_chains_hold_every_ros_group_once_and_are_handed_out_first():
    """Two chains, so never more than two ROS tests at once; handed out before any other group
    (longest first by GROUP_SECONDS: a ROS chain gets a worker that has run nothing yet), so a
    worker lowered for in-process tests never gets a ROS test."""
    chained = [g for groups in conftest.ROS_CHAINS.values() for g in groups]
    assert len(conftest.ROS_CHAINS) == 2 and sorted(chained) == sorted(conftest.ROS_GROUPS)
    assert {conftest.ros_chain_of(g) for g in conftest.ROS_GROUPS} == set(conftest.ROS_CHAINS)
    others = [g for g in conftest.GROUP_SECONDS if g not in conftest.ROS_CHAINS]
    slowest_other = max(conftest.group_seconds(g, 1) for g in others)
    # and a group GROUP_SECONDS does not list: an in-process module of 500 tests (the largest has 90)
    assert min(conftest.GROUP_SECONDS[c] for c in conftest.ROS_CHAINS) > max(
        slowest_other, conftest.group_seconds("test_a_new_module", 500)
    )


@pytest.mark.parametrize(
    "first, then, expected",
    [
        ("False", "False", "lowered 19 ok 19"),  # an in-process worker: lowered once, stays so
        ("True", "False", "kept 0 ok 0"),  # a ROS chain's worker: its in-process tests after it too
        ("True", "True", "kept 0 ok 0"),
        ("False", "True", "lowered 19 failed 19"),  # a ROS test on a lowered worker: fails at once
    ],
)
def test_a_worker_is_lowered_only_if_its_first_test_is_not_a_ros_chains(first, then, expected):
    code = (
        "import os, sys, conftest, _pytest.outcomes as o\n"
        f"print('lowered' if conftest.lower_priority_unless_ros({first}) else 'kept', os.nice(0), end=' ')\n"
        "try:\n"
        f"    conftest.lower_priority_unless_ros({then}); print('ok', os.nice(0))\n"
        "except o.Failed:\n"
        "    print('failed', os.nice(0))\n"
    )
    env = dict(os.environ, PYTEST_XDIST_WORKER="gw2")
    p = subprocess.run([sys.executable, "-c", code], cwd=HERE, env=env, capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    # niceness relative to this test's process (a lowered worker running this test: already 19)
    base = os.nice(0)
    want = " ".join(str(min(19, int(w) + base)) if w.isdigit() else w for w in expected.split())
    assert p.stdout.strip() == want, p.stdout


def test_a_plain_pytest_keeps_its_priority():
    code = "import os, conftest\nprint(conftest.lower_priority_unless_ros(False), os.nice(0))"
    env = {k: v for k, v in os.environ.items() if k != "PYTEST_XDIST_WORKER"}
    p = subprocess.run([sys.executable, "-c", code], cwd=HERE, env=env, capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    assert p.stdout.split() == ["False", str(os.nice(0))], p.stdout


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
