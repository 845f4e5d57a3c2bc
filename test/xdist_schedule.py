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


#: the spare worker's CPU priority while a ROS test runs (the nice of its own autogroup; 0 when
#: none runs): with the kernel's autogroups (CONFIG_SCHED_AUTOGROUP, on by default) CPU is shared
#: out between sessions first - a launch started in a session of its own has as much as the
#: whole session of the suite - so the spare worker takes a session of its own (spare_session)
#: and that session's nice, where a process's own nice would only weigh against the suite's own
#: processes. At nice 10 a session weighs about a tenth of one at 0: the spare worker runs on
#: what the ROS tests leave idle, and their timeouts keep the margins they had on two workers.
SPARE_NICE = 10


class RosTestsRunning:
    """A lock file of the test session (``path``): a ROS test holds it shared from its setup to
    its teardown (:meth:`hold`, :meth:`release`), and :meth:`any` tells whether one does."""

    def __init__(self, path: str):
        self.path = path
        self._held = None

    def hold(self) -> None:
        import fcntl

        fh = open(self.path, "a")  # noqa: SIM115  (held until release)
        fcntl.flock(fh, fcntl.LOCK_SH)
        self._held = fh

    def release(self) -> None:
        if self._held is not None:
            self._held.close()  # closing the file releases the lock
            self._held = None

    def any(self) -> bool:
        import fcntl

        with open(self.path, "a") as fh:
            try:
                fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                return True
            return False


def spare_session() -> bool:
    """This process (the spare worker) in a session of its own (``os.setsid``), so that its CPU
    share against the launches' sessions can be set (:func:`set_session_nice`). False where the
    kernel shares out CPU without autogroups (``/proc/sys/kernel/sched_autogroup_enabled`` not 1,
    or missing): then the spare worker stays where it is, at the ROS workers' priority."""
    import os

    try:
        with open("/proc/sys/kernel/sched_autogroup_enabled") as fh:
            if fh.read().strip() != "1":
                return False
        os.setsid()
    except OSError:
        return False
    return True


def set_session_nice(nice: int) -> bool:
    """The nice of this process's autogroup (its session's share of CPU, ``/proc/self/autogroup``;
    0..19 needs no privilege, in either direction). False if the kernel refused (it takes one
    change per 0.1 s on the whole machine: the next test tries again)."""
    try:
        with open("/proc/self/autogroup", "w") as fh:
            fh.write(str(nice))
    except OSError:
        return False
    return True
