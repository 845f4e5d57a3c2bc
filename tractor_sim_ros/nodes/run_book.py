"""The conductor's bookkeeping: what it counts during a run, and the results of the run.

Kept apart from the protocol (:mod:`nodes.conductor`: ticks, acknowledgements, readiness) and
the record (:mod:`nodes.run_record`: the bus log, the recorders in the process): the counts of
the free-running participants (deadline policy ``hold``), a paced run's figures (how late each
tick went out, each participant's response time, its late ticks), the ``rtf`` changes and the
ticks re-announced to recover a lost message; at the end, the results dict of a finished or a
failed run. Nothing here publishes or decides when a tick goes out.
"""

from __future__ import annotations

from .. import __version__
from ..cosim.master import identified_results


class RunBook:
    """Counts of one run over ``participants`` (``free``: the indices of the free-running ones),
    step ``h`` [s]."""

    def __init__(self, participants: tuple[str, ...], free: tuple[int, ...], h: float, deadline_policy: str):
        npart = len(participants)
        self.participants, self.free, self.h = participants, free, h
        self.deadline_policy = deadline_policy
        # free-running participants: commands taken, ticks held (no fresh command at the
        # deadline: a miss), the current and the longest run of held ticks
        self.commands = [0] * npart
        self.held_ticks = [0] * npart
        self.hold_run, self.longest_hold = [0] * npart, [0] * npart
        self.last_command_wall = [0.0] * npart  # [s, monotonic]
        # the newest command's own stamp (the sender's simulated time) and the plant's tick at its arrival
        self.last_command_t: list[float | None] = [None] * npart
        self.last_command_k = [0] * npart
        # paced runs: publish time of t_k - its wall time [s]; each participant's response time
        # to a tick (its state's arrival after /clock t_k went out: its own compute and
        # transport, not the backlog of ticks before it) and the ticks it answered later than
        # the tick's wall budget H / rtf
        self.pacing_errors: list[float] = []
        self.response_worst = [0.0] * npart
        self.late_ticks = [0] * npart
        # every change during the run: [{t_s, rtf, wall_s, anchor_wall_s}] (nodes/conductor.py set_rtf)
        self.rtf_changes: list[dict] = []
        self.reannounced = 0  # ticks re-published to recover a lost best-effort message

    def command(self, i: int, t_s: float, k: int, wall_s: float) -> None:
        """A command of free-running participant ``i``, stamped ``t_s`` [s], arrived at wall
        time ``wall_s`` [s, monotonic] while the plant was at tick ``k``."""
        self.commands[i] += 1
        self.last_command_wall[i] = wall_s
        self.last_command_t[i] = t_s
        self.last_command_k[i] = k

    def held(self, i: int, fresh: bool) -> None:
        """At a tick's deadline: participant ``i`` sent a command since the last tick (``fresh``),
        or the plant runs on its held one (a miss)."""
        if fresh:
            self.hold_run[i] = 0
        else:
            self.held_ticks[i] += 1
            self.hold_run[i] += 1
            self.longest_hold[i] = max(self.longest_hold[i], self.hold_run[i])

    def response(self, i: int, response_s: float, budget_s: float) -> None:
        """Participant ``i`` answered a paced tick ``response_s`` [s] after it went out; late
        when over the tick's wall budget ``budget_s`` = H / rtf [s]."""
        if response_s > self.response_worst[i]:
            self.response_worst[i] = response_s
        if response_s > budget_s:
            self.late_ticks[i] += 1

    def silent_message(
        self, i: int, silent_s: float, timeout_s: float, k: int, stalled: tuple[list[str], float] | None = None
    ) -> str:
        """The one line for a free-running participant gone silent for ``silent_s`` [s] of wall
        time: who, its last command's simulated time (its stamp, and the plant's time when it
        arrived), how long the plant then ran on held commands (ticks with no fresh command
        since: ``hold_run``), and where it stopped (tick ``k``). ``stalled``: the lockstep
        participants that have not answered tick ``k`` and how long it has waited [s] - a plant
        that stopped too (then it ran on the held command for less than the timeout)."""
        stamp = self.last_command_t[i]
        held_s = self.hold_run[i] * self.h
        sent = f"stamped t = {stamp:.6g} s, " if stamp is not None else ""
        line = (
            f"{self.participants[i]} sent no command for {silent_s:.3g} s of wall time "
            f"(timeout {timeout_s:g} s, deadline policy hold): its last command ({sent}reached the plant "
            f"at t = {self.last_command_k[i] * self.h:.6g} s); the plant ran {held_s:.6g} s ({self.hold_run[i]} "
            f"ticks) on its held command, to t = {max(k, 0) * self.h:.6g} s"
        )
        if stalled is not None and stalled[0]:
            missing, waited_s = stalled
            line += (
                f"; the plant stalled there too: no state of t = {(max(k, 0) + 1) * self.h:.6g} s for "
                f"{waited_s:.3g} s from: {', '.join(missing)}"
            )
        return line

    def held_report(self, k: int) -> dict:
        """Per free-running participant, up to tick ``k``: commands received, ticks run on a
        held command (no fresh one at the tick's deadline: a miss) and the longest such stretch."""
        ticks = max(k, 0)
        return {
            self.participants[i]: {
                "commands": self.commands[i],
                "ticks": ticks,
                "held_ticks": self.held_ticks[i],
                "longest_hold_ticks": self.longest_hold[i],
                "longest_hold_s": self.longest_hold[i] * self.h,
                "last_command_t_s": self.last_command_t[i],
                "last_command_plant_t_s": self.last_command_k[i] * self.h,
                "held_at_end_ticks": self.hold_run[i],
                "held_at_end_s": self.hold_run[i] * self.h,
            }
            for i in self.free
        }

    def run_results(self, out, scenario, ticks: int) -> dict:
        """The results of a run (``out``: cosim.master.finish_run's) with what every run says
        about itself: mode, scenario, step, variants, version, ticks, participants, rtf."""
        results = identified_results(out, scenario, __version__)
        results["ticks"] = ticks
        return results

    def pacing_figures(self, results: dict, k_end: int, budget_s: float, end_error_s: float) -> None:
        """The deadline policy, the held counts and the pacing figures into ``results``: a run's
        up to its end tick ``k_end`` (a finished one's ``n``, a failed one's last tick);
        ``end_error_s`` [s]: the run's end against the wall time t_k_end was due at."""
        results["deadline_policy"] = self.deadline_policy
        if self.free:
            results["held"] = self.held_report(k_end)
        if self.pacing_errors:
            errs = self.pacing_errors
            results["pacing_error_max_s"] = max(abs(e) for e in errs)
            results["pacing_error_mean_s"] = sum(errs) / len(errs)
            results["pacing_error_end_s"] = end_error_s
            late = sorted(max(e, 0.0) for e in errs)  # tick lateness: how late each t_k went out
            results["tick_lateness_mean_s"] = sum(late) / len(late)
            results["tick_lateness_p99_s"] = late[min(len(late) - 1, int(0.99 * len(late)))]
            results["tick_lateness_max_s"] = late[-1]
            # who answered later than the tick's budget, how often, and its worst response time
            results["late_participants"] = {
                p: {"late_ticks": n, "worst_s": worst}
                for p, n, worst in sorted(zip(self.participants, self.late_ticks, self.response_worst))
                if n
            }
            results["response_time_worst_s"] = {
                p: w for j, (p, w) in enumerate(zip(self.participants, self.response_worst)) if j not in self.free
            }
            results["tick_budget_s"] = budget_s
