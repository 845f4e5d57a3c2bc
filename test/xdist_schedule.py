"""The suite's xdist scheduler (``--dist loadgroup``, test/conftest.py's
``pytest_xdist_make_scheduler``): pytest-xdist's LoadGroupScheduling (a group goes to one worker,
whole, in the order the workers collected them: longest first, conftest) with one rule more: the
ROS groups go to the first ``ros_workers`` workers only (gw0, gw1), so that never more than two
ROS tests run at once whatever ``-n`` is. A further worker (``make test``'s ``-n 3``: gw2) runs
in-process groups only, on the CPU that the ROS tests leave idle while they wait in real time
(start-up timeouts, paced runs, hold tests, discovery). With ``-n 2`` every worker is a ROS
worker and the hand-out is LoadGroupScheduling's own."""

from __future__ import annotations

from xdist.scheduler import LoadGroupScheduling


def worker_index(node) -> int | None:
    """The index of an xdist worker (``gw<N>`` -> N), None for another name."""
    name = str(node.gateway.id)
    return int(name[2:]) if name.startswith("gw") and name[2:].isdigit() else None


class RosWorkersScheduling(LoadGroupScheduling):
    """LoadGroupScheduling where a work unit whose scope is one of ``ros_groups`` (the ROS xdist
    groups' names) is handed to a ROS worker only: one whose index is below ``ros_workers``, or
    any worker once none of those is alive (a crashed worker's replacement gets a new, higher
    index: its ROS groups must still run). A worker that may run none of the units left is shut
    down (what is left is for the ROS workers); the others take the first unit they may run, in
    the queue's order."""

    def __init__(self, config, log=None, *, ros_groups, ros_workers: int = 2):
        super().__init__(config, log)
        self.ros_groups = frozenset(ros_groups)
        self.ros_workers = ros_workers

    def _is_ros_worker(self, node) -> bool:
        def ros(n) -> bool:
            index = worker_index(n)
            return index is not None and index < self.ros_workers

        return ros(node) or not any(ros(n) for n in self.nodes)

    def _may_run(self, node, scope: str) -> bool:
        return scope not in self.ros_groups or self._is_ros_worker(node)

    def _assign_work_unit(self, node) -> None:
        scope = next((s for s in self.workqueue if self._may_run(node, s)), None)
        if scope is None:  # only ROS groups are left: they are the ROS workers'
            if not node.shutting_down:
                node.shutdown()
            return
        self.workqueue.move_to_end(scope, last=False)  # the base class hands out the first unit
        super()._assign_work_unit(node)
