"""The fault campaign, short (issue 33, item 6; the long one is ``bench/fault_campaign.py``): one
seeded run per fault kind of a short lockstep of the 1-D plough, each checked to end as
documented — the named error, the exit code, a readable bag with every tick before the fault,
the JSON and CSV kept, no process of the run left once the command has returned.

The expected outcomes are the documentation's (``docs/how-to/errors.md``, ``docs/how-to/ros.md``,
``docs/explanation/lockstep.md``, ``doc/controllers.md``), written out in the campaign's
``check``: the lines of errors.md for a bad ``--set``, the component, port and step of a NaN or a
missing output, the silent node named within ``--timeout``, the in-process run's numbers to the
bit after a delayed or a lost message. The process faults are run against the conductor and
against a participant drawn by the seed.

Every launch runs on this test session's ROS domain (conftest) with LOCALHOST discovery; the
tests kill and stop nodes and look for orphans, so they run in the ``ros-faults`` group, one
after another with the other fault tests.
"""

import os
import sys

import pytest
from conftest import ROOT

pytestmark = pytest.mark.ros

sys.path.insert(0, os.path.join(ROOT, "bench"))
import fault_campaign as fc  # noqa: E402

SEED = 33


def _plan(kind: str, victim: str | None = None) -> "fc.Plan":
    """The first seeded plan of ``kind`` (with ``victim`` for the process faults)."""
    for i in range(400):
        plan = fc.plan_runs(i + 1, SEED, (kind,))[i]
        if victim is None or (plan.victim == "conductor") == (victim == "conductor"):
            return plan
    raise AssertionError(f"no seeded plan of {kind} with {victim}")


CASES = [
    ("sigkill", "participant"),
    ("sigkill", "conductor"),
    ("sigstop", "participant"),
    ("sigstop", "conductor"),
    ("delay", None),
    ("drop", None),
    ("nan", None),
    ("missing_output", None),
    ("bad_parameter", None),
    ("disk_full", None),
]


@pytest.fixture(scope="module")
def references(tmp_path_factory):
    root = str(tmp_path_factory.mktemp("fault_reference"))
    return {d: fc.reference_series(root, d) for d in (fc.DURATION_S, fc.DURATION_PACED_S)}


@pytest.mark.parametrize("kind, victim", CASES, ids=[f"{k}-{v}" if v else k for k, v in CASES])
def test_a_fault_ends_as_documented(kind, victim, references, tmp_path):
    plan = _plan(kind, victim)
    record = fc.run_one(plan, str(tmp_path / "run"), int(os.environ["ROS_DOMAIN_ID"]), references[plan.duration_s])
    assert record.as_documented, (
        f"{kind} {plan}: expected {fc.expectations(plan)}; not as documented: {record.failures}; "
        f"exit {record.rc}, last line {record.last_line!r}"
    )
