"""The conductor: owns /clock and the barrier, records the run.

Before t0 it publishes the t0 bus (again every ANNOUNCE_REPEAT_S until t0) and waits until every
listed participant has acknowledged t0 on its ack topic ("matched and ready", repeated by the
participant until its first tick), the relayed bus has a subscriber per participant of the
package and /clock one per external participant. Then, for k = 0 .. n-1: publish the relayed
bus of t_k (the states stamped t_k, merged: the release of t_k and the inputs of the package's
participants, wire.BUS_TOPIC) and /clock t_k, wait for every participant's state stamped
t_k+1 - that message is the participant's acknowledgement of t_k+1 - merge the states into the
bus and record it (exactly what ``run_cosimulation`` logs), publish t_k+1 (paced to the wall
clock if ``rtf`` > 0). After REANNOUNCE_S of silence it re-publishes the bus of t_k and t_k,
which makes every participant re-send its last states (recovery of a lost best-effort message).
A participant that stays silent for ``timeout_s`` is named and the run stops (status ``error``
on /tractor/lockstep/status); at the end the results are written and status ``done`` ends every
participant.
"""

from __future__ import annotations

import json
import math
import os
import socket
import time

from ..cosim.outputs import problem
from . import codecs, profile
from .census import BUSY_MARK, other_run_message
from .config import T0_FILE, check_rtf_set
from .launch_plan import new_run_id
from .loop import Actor, SimClock, raw_publisher
from .participant import (
    STRANGER_MARK,
    ForeignTick,
    RunFailure,
    RunRefused,
    drops,
    values_in_order,
)
from .run_book import RunBook
from .run_record import RunRecord

REANNOUNCE_S = 0.25  # silence after which the current tick is re-published (lost-message recovery)
ROLL_CALL_S = 0.5  # how long another run's conductor has to answer before this one announces itself
#: the t0 bus is published again this often until t0: a node that lost it (a sample dropped on a
#: full shared-memory port) has it again within this, not at the reliable writer's next heartbeat
#: (seconds in Fast DDS); a node takes the first bus of its run and ignores the others
ANNOUNCE_REPEAT_S = 0.5
#: how much longer the roll call waits while another /clock publisher is on the domain without
#: its wiring yet (a conductor's wiring reaches a new reader with its endpoints)
ROLL_CALL_WAIT_S = 3.0
#: The claim: t0 is not sent before the conductor has listened to its domain this long (from its
#: probe's start), whatever else is ready. Another run's tick or wiring, taken meanwhile, refuses
#: this run; one not yet delivered by discovery would let it tick on a busy domain. Fast DDS
#: discovery of a live run's wiring by a new participant on this machine: 0.26-3.07 s in 15
#: tries at load 6.4-8.6 (docs/how-to/ros.md, the isolation section); the launcher's roll call
#: window (launcher.ROLL_CALL_S). Not a bound at any load: a run under way keeps listening. A
#: conductor that this machine shows alone on its domain with its run's processes (nodes.census)
#: does not wait for it.
CLAIM_S = float(os.environ.get("TRACTOR_SIM_CLAIM_S", "3.5"))  # (the variable: tests' slow discovery)
#: How long past the claim a conductor waits for the wiring of another run when this machine shows
#: that run's launcher or conductor on its domain (nodes.census.rival_runs):
#: that run's wiring, however late discovery brings it, decides who gives way (a loaded core once
#: took longer than CLAIM_S, and a second run ticked beside the first). After it, as after CLAIM_S.
RIVAL_WAIT_S = 30.0


def _on(names, on_bus: set[str]) -> int:
    """How many of ``names`` read the relayed bus (``on_bus``, codecs.bus_readers)."""
    return sum(1 for q in names if q in on_bus)


def _has_external_consumers(conductor) -> bool:
    """Whether some participant of the run has external consumers (then the ROS graph is asked
    who reads the relayed bus)."""
    return any(conductor.external_consumers.values())


class Conductor(Actor):
    name = "conductor"

    def __init__(self, node, loop, cfg, bus0: dict[str, float]):
        self.node = node
        self.cfg = cfg
        graph = cfg.scenario.graph
        self.participants = tuple(cfg.participants)
        self.h = cfg.scenario.step_s
        self.n = cfg.steps
        self.tick = codecs.tick_time(self.h)  # (shared in the process: it remembers the last stamp)
        self.prof = profile.phases()  # TRACTOR_SIM_PROFILE_TICKS: where each tick goes (nodes.profile)
        self.loop_prof = getattr(loop, "prof", None)
        self.bus = dict(bus0)
        # the record (the bus log, the recorders in this process: nodes.run_record)
        self.run_record = RunRecord(cfg.scenario, self.n, self.bus)
        self.taps = self.run_record.taps  # (the same list: the hot path reads it directly)
        self.tapped = self.run_record.tapped
        qos = codecs.LOCKSTEP_QOS
        self.clock_pub = codecs.stream_publisher(node, codecs.CLOCK_TYPE, codecs.CLOCK_TOPIC)
        # the relayed bus (wire.BUS_TOPIC): the release of t_k for the package's participants,
        # carrying their inputs (the states of t_k as received, the held commands); /clock
        # goes on for the ROS world (external participants, use_sim_time nodes, a recorder)
        self.bus_pub = codecs.stream_publisher(node, codecs.STATE_TYPE, codecs.BUS_TOPIC)
        self.views = None
        if cfg.views_every_ticks > 0:  # the standard views for the usual tools (nodes.views)
            from .views import StandardViews

            self.views = StandardViews(node, cfg.scenario, cfg.views_every_ticks, self.h, bus0)
        self.status_pub = node.create_publisher(codecs.STATUS_TYPE, codecs.STATUS_TOPIC, codecs.STATUS_QOS)
        self.status_sub = loop.subscribe(
            node, codecs.STATUS_TYPE, codecs.STATUS_TOPIC, codecs.STATUS_QOS, self._on_status, raw=False
        )
        npart = len(self.participants)
        self.ack_subs, self.state_subs = [], []
        self.observers = tuple(cfg.observers)
        self.observer_acked = [0] * len(self.observers)  # newest tick each observer acknowledged
        self.observer_ready = [False] * len(self.observers)
        self.observer_subs = []
        for j, o in enumerate(self.observers):
            self.observer_subs.append(
                loop.subscribe(node, codecs.ACK_TYPE, codecs.ack_topic(o), codecs.ACK_QOS, self._observer_handler(j))
            )
        # deadline policy hold: the free-running participants' commands are taken as they come and
        # held over each tick (the barrier waits for the others only)
        self.free = tuple(i for i, p in enumerate(self.participants) if p in cfg.free_running)
        self.n_lockstep = npart - len(self.free)
        self.latest: list = [None] * npart  # newest command of each free-running participant
        self.fresh = [False] * npart  # a command arrived since the last tick went out
        # the bookkeeping (counts, pacing figures, results: nodes.run_book)
        self.book = RunBook(self.participants, self.free, self.h, cfg.deadline_policy)
        self.late_ticks = self.book.late_ticks  # (the same list: the views report its sum)
        self.held_pubs, self.held_codecs = {}, {}
        for i, p in enumerate(self.participants):
            codec = codecs.reader_codec(graph.outputs_of[p], p, graph.optional_of[p])
            self.ack_subs.append(
                loop.subscribe(node, codecs.ACK_TYPE, codecs.ack_topic(p), codecs.ACK_QOS, self._ack_handler(i))
            )
            # an external participant (a user's node) is checked here: every value finite (the
            # built-in participants check their own outputs before they publish, cosim.outputs)
            check = graph.entry(p).external
            handler = self._command_handler(i, codec, check) if i in self.free else self._state_handler(i, codec, check)
            self.state_subs.append(loop.subscribe(node, codecs.STATE_TYPE, codecs.state_topic(p), qos, handler))
            if i in self.free:
                self.held_pubs[i] = raw_publisher(
                    codecs.stream_publisher(node, codecs.STATE_TYPE, codecs.held_topic(p))
                )
                self.held_codecs[i] = codecs.StateCodec(graph.outputs_of[p], p)
        relayed = codecs.relay_names(graph, self.participants)  # (its codec once the run id is known)
        self.relay_values = values_in_order(relayed)
        self.last_relay = b""
        # the run's identity; first a roll call: another run's conductor on this domain answers
        # with its (transient-local) wiring within ROLL_CALL_S, and this run is refused before it
        # publishes anything that run's nodes could take for their own
        self.run_id = cfg.run_id or new_run_id()
        self.relay = codecs.bus_codec(relayed, self.run_id)
        self.started_unix_s = time.time()
        self.wiring_sub = loop.subscribe(
            node, codecs.STATUS_TYPE, codecs.WIRING_TOPIC, codecs.INITIAL_QOS, self._on_wiring, raw=False
        )
        self.others: dict[str, dict] = {}  # the wirings of other runs seen (run id -> key -> value)
        self.claim_file: str | None = None  # this run's claim of its domain (nodes.census.write_claim)
        self.claim_domain, self.claim_wiring = 0, {}  # (what it wrote: written again at t0)
        # until its t0 a /clock tick is another run's, under way on this domain (refused); during the
        # run one that is not its own is a stranger's (said once): no participant of the package
        # reads /clock, so this reader is the run's look at it
        self.loop = loop
        self.stranger_said = False
        self.foreign_tick: ForeignTick | None = None  # the first such tick before t0
        self.foreign_clock_sub = loop.subscribe(
            node, codecs.CLOCK_TYPE, codecs.CLOCK_TOPIC, qos, self._on_foreign_clock
        )
        self.announce_at = time.monotonic() + ROLL_CALL_S
        self.claim_until = time.monotonic() + CLAIM_S  # no t0 before (CLAIM_S) ...
        self.alone: bool | None = None  # ... unless alone on the domain (_claimed; None: not looked)
        self.strangers: set[str] = set()  # younger runs' ids seen (said once each)
        self.rivals: set[int] = set()  # another run's launcher/conductor processes on the domain (census)
        self.rival_said = False
        self.announced = False
        self.bus0 = dict(bus0)
        self.initial_pub = node.create_publisher(codecs.STATE_TYPE, codecs.INITIAL_TOPIC, codecs.INITIAL_QOS)
        self.wiring_pub = node.create_publisher(codecs.STATUS_TYPE, codecs.WIRING_TOPIC, codecs.INITIAL_QOS)
        # who must be subscribed to each state topic before t0 (checked here, from the ROS graph,
        # so a participant need not count its own subscribers)
        # (a free-running participant's subscriptions are its own business: not waited for)
        # (the package's participants read the relayed bus instead: the external ones only)
        # (one that reads the relayed bus, the package's node run by hand in its place: none)
        self.external_consumers = {
            p: tuple(
                q
                for q in graph.readers_of[p]
                if q in self.participants and q not in cfg.free_running and q in cfg.external
            )
            for p in self.participants
        }
        self.expected_readers = {
            p: 1 + (0 if i in self.free else len(self.external_consumers[p])) for i, p in enumerate(self.participants)
        }
        # a free-running participant's consumers read the command the conductor holds for them
        self.expected_held_readers = {
            self.participants[i]: len(self.external_consumers[self.participants[i]]) for i in self.free
        }
        self.publish_clock = raw_publisher(self.clock_pub)
        self.publish_bus = raw_publisher(self.bus_pub)
        self.sim_clock = SimClock(node, cfg.use_sim_time)
        self.ready = [False] * npart
        self.states: list = [None] * npart
        self.n_states = 0
        self.k = -1  # last tick published; -1 = not started
        self.running = False
        self.started = time.monotonic()
        self.next_check = 0.0
        self.next_announce = 0.0  # when the t0 bus is published again (until t0)
        self.due: float | None = None
        self.tick_wall = 0.0
        self.t_start = 0.0
        self.rtf = cfg.rtf  # may change during the run (set_rtf: `ros2 param set ... rtf`)
        self.budget_s = self.h / cfg.rtf if cfg.rtf > 0 else 0.0
        self.pace_k0, self.pace_t0 = 0, 0.0  # pacing anchor: t_k is due at pace_t0 + (k - pace_k0) H / rtf
        self.exit_code = 0
        self.output = None
        self._pending = 0
        self._last_reannounce = 0.0

    # ------------------------------------------------------------------ handlers (hot path)
    def _ack_handler(self, i: int):
        index = self.tick.index

        def on_ack(data: bytes) -> None:
            # Before t0: the "ready" handshake. During the run a participant's state stamped
            # t_k+1 is its acknowledgement; explicit per-tick acks are accepted and ignored.
            if not self.running and index(*codecs.decode_clock(data)) == 0:
                self.ready[i] = True

        return on_ack

    def _observer_handler(self, j: int):
        index = self.tick.index

        def on_ack(data: bytes) -> None:
            k = index(*codecs.decode_clock(data))
            if not self.running:
                if k == 0:
                    self.observer_ready[j] = True
            elif k > self.observer_acked[j]:
                self.observer_acked[j] = k
                if self.due is None and k == self.k + 1 and self.n_states == self.n_lockstep and self._observers_done():
                    self._complete()

        return on_ack

    def attach_tap(self, tap, observer: str) -> None:
        """A recorder hosted in this process: it gets every state this conductor takes and every
        tick it publishes, synchronously, so it needs no subscriptions and no acknowledgements
        of its own (it stops being an observer the barrier waits for)."""
        self.run_record.attach(tap, observer)
        if observer in self.observers:
            j = self.observers.index(observer)
            self.observer_ready[j] = True
            self.observer_acked[j] = 2**62

    def _observers_done(self) -> bool:
        k = self.k + 1
        return all(a >= k for a in self.observer_acked)

    def _finite_or_refuse(self, i: int, names, values, k: int) -> None:
        """An external participant's state of tick ``k`` (stamped t_k): every value a finite
        number, else the run stops naming it, the signal and the step (t_k-1, the step whose
        outputs the state carries), before any participant reads it."""
        try:
            if math.isfinite(sum(values)):
                return
        except TypeError:
            pass
        p = self.participants[i]
        found = problem(dict(zip(names, values)), tuple(names), "its state", self.cfg.scenario.graph.unit)
        if found is not None:
            raise RunFailure(f"{p} (external) failed at t = {max(k - 1, 0) * self.h:.2f} s: {found}")

    def _state_handler(self, i: int, codec: codecs.StateCodec, check: bool = False):
        decode, index = codec.decode, self.tick.index
        prof, clock = self.prof, profile.clock

        def on_state(data: bytes) -> None:
            if prof is not None:
                t0 = clock()
            sec, nanosec, names, values = decode(data)
            k = index(sec, nanosec)
            if check:
                self._finite_or_refuse(i, names, values, k)
            if k < 0:  # a stamp off the tick grid would never complete a tick: say so at once
                raise RunFailure(
                    f"{self.participants[i]} published a state stamped {sec + nanosec * 1e-9:.9g} s, "
                    f"off the tick grid of H = {self.h:g} s: stamp the state that answers /clock t_k "
                    "with t_k + H exactly (doc/controllers.md)"
                )
            # while a paced tick waits for its wall time (due set), states of the tick just
            # completed may be re-sent: they must not complete it twice
            if self.running and self.due is None and k == self.k + 1 and self.states[i] is None:
                self.states[i] = (names, values)
                self.n_states += 1
                if self.budget_s:
                    self.book.response(i, time.monotonic() - self.tick_wall, self.budget_s)
                if prof is not None:
                    t1 = clock()
                    prof.add("decode", t1 - t0)
                for tap in self.taps:
                    tap.store_state(self.participants[i], self.k + 1, data)
                if prof is not None:
                    prof.add("taps", clock() - t1)
                if self.n_states == self.n_lockstep and self._observers_done():
                    self._complete()
            elif prof is not None:
                prof.add("decode", clock() - t0)

        return on_state

    def _command_handler(self, i: int, codec: codecs.StateCodec, check: bool = False):
        """A free-running participant (deadline policy hold): its newest command, whatever its
        stamp; the first one is also its "ready"."""
        decode, topic = codec.decode, codecs.state_topic(self.participants[i])

        def on_command(data: bytes) -> None:
            sec, nanosec, names, values = decode(data)
            if check:
                self._finite_or_refuse(i, names, values, self.tick.index(sec, nanosec))
            self.latest[i] = (names, values)
            self.fresh[i] = True
            self.book.command(i, sec + nanosec * 1e-9, max(self.k, 0), time.monotonic())
            if not self.running:
                self.ready[i] = True
            for tap in self.taps:
                tap.store_raw(topic, sec * codecs.NS_PER_S + nanosec, data)

        return on_command

    def _hold(self, k: int) -> None:
        """At tick k's deadline: each free-running participant's newest command goes into the
        bus (held over [t_k, t_k + H)) and to its consumers on its held topic, stamped t_k; a
        participant with no fresh command since the last tick is held (a miss, counted)."""
        bus = self.bus
        sec, nanosec = self.tick.stamp(k)
        for i in self.free:
            self.book.held(i, self.fresh[i])
            if self.fresh[i]:
                names, values = self.latest[i]
                bus.update(zip(names, values))
                self.fresh[i] = False
            codec = self.held_codecs[i]
            data = codec.encode(sec, nanosec, [bus[n] for n in codec.names])
            self.held_pubs[i](data)
            for tap in self.taps:
                tap.store_held(self.participants[i], k, data)

    def _complete(self) -> None:
        """Every participant has acknowledged t_k+1 and published its state: record, advance."""
        k = self.k + 1
        states = self.states
        self.states = [None] * len(states)
        self.n_states = 0
        first = k < self.n and self.rtf <= 0 and not self.free and not self.observers and not self.taps
        bus = self.bus
        prof = self.prof
        if prof is not None:
            t0 = profile.clock()
        for state in states:  # (first: the relayed bus of t_k+1 carries them)
            if state is not None:
                bus.update(zip(*state))
        if prof is not None:
            prof.add("record", profile.clock() - t0)
        if first:
            # t_k+1 out first, then the bus's log and views (nothing else reads the bus before
            # every state of t_k+2 is in): the participants step meanwhile. (A recorder, in this
            # process or not, keeps the order it gets: views, then the tick.)
            self._publish(k)
            self._record(k)
            return
        if not self.free:  # (hold: recorded at the deadline, with the commands held there)
            self._record(k)
        if k == self.n and self.rtf <= 0:
            self._publish(k)
            return
        if self.rtf > 0:  # paced: t_k (and the end, t_n) not before its wall time
            due = self._due(k)
            if time.monotonic() < due:
                self.k = k - 1  # still waiting for acks of k (none pending): publish k when due
                self.due = due
                self._pending = k
                return
        self._publish(k)

    def _record(self, k: int) -> None:
        prof = self.prof
        if prof is not None:
            t0 = profile.clock()
        self.run_record.record(k * self.h, self.bus)
        if prof is not None:
            t1 = profile.clock()
            prof.add("record", t1 - t0)
        views = self.views
        if views is not None and views.every > 0 and not k % views.every:  # (its rate: views.publish)
            views.publish(k, k * self.tick.step_ns, self.bus, sum(self.late_ticks))
        if prof is not None:
            prof.add("views", profile.clock() - t1)

    def _publish(self, k: int) -> None:
        if self.free and k > 0:
            self._hold(k)
            self._record(k)
        if k == self.n:
            self.k = k
            self.due = None
            self._finish()
            return
        now = time.monotonic()
        if self.rtf > 0:
            self.book.pacing_errors.append(now - self._due(k))
        self.k = k
        self.due = None
        self.tick_wall = now
        prof = self.prof
        if prof is not None:
            t0 = profile.clock()
        sec, nanosec = self.tick.stamp(k)
        self.sim_clock.set(sec * codecs.NS_PER_S + nanosec)
        relay = self.last_relay = self.relay.encode(sec, nanosec, self.relay_values(self.bus))
        data = codecs.encode_clock(sec, nanosec)
        if prof is not None:
            t1 = profile.clock()
            prof.add("encode", t1 - t0)
        self.publish_bus(relay)  # (the participants' release first)
        self.publish_clock(data)
        if prof is not None:
            t0 = profile.clock()
            prof.add("publish", t0 - t1)
        for tap in self.taps:
            tap.store_clock(data)
        if prof is not None:
            prof.add("taps", profile.clock() - t0)

    def _on_status(self, msg) -> None:
        event, node, message, run_id = codecs.read_status(msg)
        if event == codecs.STATUS_ERROR and node != self.name and not codecs.foreign(self.run_id, run_id):
            if BUSY_MARK in message:  # a node of this run saw another run's ticks: this run is refused
                raise RunRefused(message)
            # a component that failed names itself ("<name> (<class>) failed at t = ..."): pass it on as it is
            raise RunFailure(message if message.startswith(f"{node} ") else f"participant {node} failed: {message}")

    # ------------------------------------------------------------------ start-up, pacing, timeouts
    def _announce(self) -> None:
        """The t0 bus for every other node (they build their subsystem from it) and the wiring:
        who publishes what, the step, the tick count and the run (an external node needs nothing else)."""
        graph, cfg = self.cfg.scenario.graph, self.cfg
        self.bus0_bytes = codecs.encode_bus(self.bus0, self.run_id, cfg.params_digest)
        self.publish_bus0 = raw_publisher(self.initial_pub)
        if "bus0" not in drops(self.name):  # (fault injection: as if the first one were lost)
            self.publish_bus0(self.bus0_bytes)
        self.next_announce = time.monotonic() + ANNOUNCE_REPEAT_S
        wiring = codecs.wiring_message(
            graph.outputs_of,
            {p: graph.inputs_of[p] for p in self.participants},
            self.h,
            self.n,
            graph.optional_of,
            run_id=self.run_id,
            scenario=cfg.scenario.name,
            conductor_pid=os.getpid(),
            host=socket.gethostname(),
            started_unix_s=repr(self.started_unix_s),
            params_digest=cfg.params_digest,
            deadline_policy=cfg.deadline_policy,
            free_running=",".join(cfg.free_running),
        )
        self.wiring_pub.publish(wiring)
        # the same wiring as this run's claim on this machine: a start on the domain reads it at
        # once, where discovery brings the published one seconds later (nodes.census.CLAIMS_DIR)
        domain = os.environ.get("ROS_DOMAIN_ID", "0") or "0"
        if domain.isdigit():
            from .census import write_claim

            self.claim_domain, self.claim_wiring = int(domain), {v.key: v.value for v in wiring.values}
            self.claim_file = write_claim(self.claim_domain, self.claim_wiring)
        self.announced = True

    def close(self) -> None:
        """The run has ended (or was refused): its claim of the domain goes first, before the
        middleware's teardown (executables._close), so that the next start is not refused."""
        from .census import remove_claim

        remove_claim(self.claim_file)
        self.claim_file = None

    def _on_foreign_clock(self, data: bytes) -> None:
        """A /clock tick before this run's t0: another run's (or a played bag's) on this domain,
        which refuses this run. During the run, a tick not its own: a stranger's, said once."""
        sec, nanosec = codecs.decode_clock(data)
        if not self.running:
            # refused once that run's wiring has come (the line names it), at most WIRING_WAIT_S
            # later (poll): its latched wiring comes through a reliable exchange a best-effort tick
            # does not wait for, and a start-up that takes the tick first must not say the run's
            # line without its name (test_ros_runs_apart, a loaded machine)
            if self.foreign_tick is None:
                self.foreign_tick = ForeignTick("this run", self, sec + nanosec * 1e-9, prefix="")
            return
        k = self.tick.index(sec, nanosec)
        if not self.stranger_said and (k < 0 or k > self.k):  # (its own ticks are t_0 .. t_k)
            self.stranger_said = True
            self.node.get_logger().warning(
                f"{STRANGER_MARK} {os.environ.get('ROS_DOMAIN_ID', '0') or '0'}: a /clock tick at t = "
                f"{sec + nanosec * 1e-9:.6g} s while this run is at t = {max(self.k, 0) * self.h:.6g} s; "
                "ignored, this run goes on (the later run gives way)"
            )

    def roll_call_began(self, since_s: float, wirings) -> None:
        """The roll call began before this conductor was built, at monotonic ``since_s`` [s] (the
        start's probe listened for wirings while the steady start was solved): announce
        ``ROLL_CALL_S`` after that, and judge the wirings (key -> value) it took as
        :meth:`_on_wiring` does."""
        self.announce_at = min(self.announce_at, since_s + ROLL_CALL_S)
        self.claim_until = min(self.claim_until, since_s + CLAIM_S)
        for kv in wirings:
            self._judge_wiring(kv)

    def _on_wiring(self, msg) -> None:
        """Another run's wiring: the later of two runs on one domain gives way, before t0 or during it."""
        self._judge_wiring({v.key: v.value for v in msg.values})

    def _judge_wiring(self, kv: dict) -> None:
        other = kv.get("run_id", "")
        if other == self.run_id:
            return
        self.others[other] = kv
        try:
            other_started = float(kv.get("started_unix_s", "0"))
        except ValueError:
            other_started = 0.0
        if (other_started, other) > (self.started_unix_s, self.run_id):
            # it started after this one: it gives way (its conductor refuses it on this wiring)
            if self.running and other not in self.strangers:
                self.strangers.add(other)
                self.node.get_logger().warning(
                    f"{STRANGER_MARK} {os.environ.get('ROS_DOMAIN_ID', '0') or '0'}: run {other or '(no id)'} "
                    f"(conductor pid {kv.get('conductor_pid', '?')}) started after this one, which goes on "
                    "(the later run gives way)"
                )
            return
        raise RunRefused(other_run_message(kv, os.environ.get("ROS_DOMAIN_ID", "0") or "0"))

    def _claimed(self, now: float) -> bool:
        """Whether this run may send t0 (at ``now`` [s], monotonic): after CLAIM_S of listening
        to its domain, or at once when this machine shows no participant on the domain but this
        run's (nodes.census: no discovery to wait for); while another /clock publisher is on the
        domain without its wiring yet, up to ROLL_CALL_WAIT_S longer (its wiring decides); while
        the census shows another run's launcher or conductor on the domain and no other run's
        wiring has come, up to RIVAL_WAIT_S longer (that wiring decides: discovery under load can
        take longer than CLAIM_S)."""
        if self.node.count_publishers(codecs.CLOCK_TOPIC) > 1 and now < self.claim_until + ROLL_CALL_WAIT_S:
            return False
        if self.alone is None:  # looked at once, when the run is otherwise ready
            from .census import alone_on_domain, rival_runs

            domain = os.environ.get("ROS_DOMAIN_ID", "0") or "0"
            self.alone = domain.isdigit() and alone_on_domain(int(domain))
            self.rivals = set() if self.alone or not domain.isdigit() else rival_runs(int(domain))
        if now < self.claim_until:
            return self.alone
        if self.rivals and not self.others and now < self.claim_until + RIVAL_WAIT_S:
            if not self.rival_said:
                self.rival_said = True
                self.node.get_logger().info(
                    f"another run's process is on this domain (pid {', '.join(map(str, sorted(self.rivals)))}): "
                    f"waiting up to {RIVAL_WAIT_S:g} s for its wiring before t0"
                )
            return False
        return True

    def unready(self) -> list[str]:
        return [p for p, r in zip(self.participants + self.observers, self.ready + self.observer_ready) if not r]

    def poll(self, now: float):
        if not self.running and self.foreign_tick is not None:
            return self.foreign_tick.due(now)
        if not self.running:
            if not self.announced:
                if now < self.announce_at:
                    return self.announce_at
                if self.node.count_publishers(codecs.CLOCK_TOPIC) > 1 and now < self.announce_at + ROLL_CALL_WAIT_S:
                    # another conductor (or a player) publishes /clock on this domain: its wiring,
                    # which discovery brings with it, decides who gives way (_on_wiring)
                    return now + 0.05
                self._announce()
            elif now >= self.next_announce:  # the same bytes again (idempotent: the run id is in them)
                self.publish_bus0(self.bus0_bytes)
                self.next_announce = now + ANNOUNCE_REPEAT_S
            if now < self.next_check:
                return self.next_check
            self.next_check = now + 0.005
            for i in self.free:  # a free-running node is ready once it publishes (it need not ack)
                if self.state_subs[i].get_publisher_count() >= 1:
                    self.ready[i] = True
            waiting = self.unready()
            clock_subs = self.clock_pub.get_subscription_count()
            unmatched_states = [p for p, s in zip(self.participants, self.state_subs) if s.get_publisher_count() < 1]
            readers = sum(1 for o in self.observers if o not in self.tapped)  # observers subscribing on their own
            on_bus = codecs.bus_readers(self.node) if _has_external_consumers(self) else set()
            expected = {
                p: n - (0 if self.participants.index(p) in self.free else _on(self.external_consumers[p], on_bus))
                for p, n in self.expected_readers.items()
            }
            held = {p: n - _on(self.external_consumers[p], on_bus) for p, n in self.expected_held_readers.items()}
            missing_readers = [
                f"{codecs.state_topic(p)} ({self.node.count_subscribers(codecs.state_topic(p))} of {n + readers})"
                for p, n in expected.items()
                if self.node.count_subscribers(codecs.state_topic(p)) < n + readers
            ]
            missing_readers += [
                f"{codecs.held_topic(p)} ({self.node.count_subscribers(codecs.held_topic(p))} of {n})"
                for p, n in held.items()
                if self.node.count_subscribers(codecs.held_topic(p)) < n
            ]
            # the tick's readers: the relayed bus the package's participants, /clock the external
            # lockstep participants (a free-running node need not read it), the observers and its
            # own reader of other runs' ticks (counted together: a user's node in a participant's
            # place not declared external reads /clock, as it did)
            bus_subs = self.bus_pub.get_subscription_count()
            tick_readers = self.n_lockstep + readers + 1
            # t0 once every node is ready and the domain is claimed (_claimed)
            ready = (
                not waiting
                and not unmatched_states
                and not missing_readers
                and clock_subs >= 1 + readers
                and clock_subs + bus_subs >= tick_readers
            )
            if ready and self._claimed(now):
                # the acks were for t0 (during the run a state is the ack; one sent anyway is
                # ignored): out of the wait set, which wakes several times a tick
                acks = self.loop.on_demand(self.ack_subs)
                if acks is not None:
                    acks.wait_for(False)
                self.running = True
                self.cpu_start = time.process_time()
                if self.loop_prof is not None:  # the wait loop's phases cover the run, not the start
                    self.loop_prof.sums.clear()
                self.t_start = self.pace_t0 = time.monotonic()
                for i in self.free:  # its silence is counted from t0 (its clock starts then)
                    self.book.last_command_wall[i] = max(self.book.last_command_wall[i], self.t_start)
                self._mark_started()
                self._publish(0)
                if self.views is not None:
                    self.views.publish(0, 0, self.bus, 0)
                return None
            if self.cfg.startup_timeout_s > 0 and now - self.started > self.cfg.startup_timeout_s:
                never = sorted(set(unmatched_states) & set(waiting))
                who = sorted((set(waiting) | set(unmatched_states)) - set(never))
                parts = []
                if never:
                    parts.append(
                        f"never appeared: {', '.join(never)} (no node publishes "
                        f"{', '.join(codecs.state_topic(p) for p in never)}; is it started, in this ROS "
                        "domain, with this node name?)"
                    )
                if who:
                    parts.append(f"no matched acknowledgement of t0 from: {', '.join(who)}")
                if missing_readers:
                    parts.append(f"state topics still missing readers: {', '.join(missing_readers)}")
                if not parts:
                    parts.append(f"/clock or {codecs.BUS_TOPIC} subscribers missing")
                raise RunFailure(f"not ready after {self.cfg.startup_timeout_s:g} s: {'; '.join(parts)}")
            return self.next_check
        if self.due is not None:
            if now >= self.due:
                self._publish(self._pending)
                return None
            return self.due
        silent = now - self.tick_wall
        for i in self.free:  # hold: the plant runs on, but a controller gone silent ends the run
            silent_s = now - self.book.last_command_wall[i]
            if self.cfg.timeout_s > 0 and silent_s > self.cfg.timeout_s:
                # a plant that stopped answering as well is said too (a tick waited past its
                # re-announcement): its stall, not the controller's silence, shortened the hold
                stalled = (self._missing(), silent) if silent > REANNOUNCE_S else None
                raise RunFailure(self.book.silent_message(i, silent_s, self.cfg.timeout_s, self.k, stalled))
        if self.cfg.timeout_s > 0 and silent > self.cfg.timeout_s:
            raise RunFailure(
                f"no acknowledgement of t = {(self.k + 1) * self.h:.6g} s within {self.cfg.timeout_s:g} s "
                f"from: {', '.join(self._missing())}"
            )
        if silent > REANNOUNCE_S and now - self._last_reannounce > REANNOUNCE_S:
            # idempotent: participants ignore a tick they have already stepped
            self._last_reannounce = now
            self.book.reannounced += 1
            self.bus_pub.publish(self.last_relay)
            self.clock_pub.publish(codecs.encode_clock(*self.tick.stamp(self.k)))
        return self.tick_wall + self.cfg.timeout_s if self.cfg.timeout_s > 0 else None

    def _missing(self) -> list[str]:
        """The lockstep participants and observers whose answer to the current tick t_k has not
        come (their state stamped t_k+1, an observer's acknowledgement)."""
        free = self.free
        missing = [p for j, (p, s) in enumerate(zip(self.participants, self.states)) if s is None and j not in free]
        return missing + [o for o, a in zip(self.observers, self.observer_acked) if a < self.k + 1]

    def _due(self, k: int) -> float:
        """The wall time [s, monotonic] tick k is due at (paced runs)."""
        return self.pace_t0 + (k - self.pace_k0) * self.h / self.rtf

    def set_rtf(self, rtf: float) -> None:
        """Change the pace during the run (``ros2 param set /tractor/conductor rtf X``): anchored
        at the last tick published (t_j, sent at wall time w_j), t_k is due at w_j + (k - j) H / rtf
        (0: as fast as possible). The time before the change is neither caught up nor owed. The
        change is recorded with the anchor, t_j (``t_s``) and w_j (``anchor_wall_s``, from t0), so
        that the pacing figures of the rest of the run can be checked against it, and the wall
        time it was asked at (``wall_s``, from t0)."""
        now = time.monotonic()
        if self.running:
            self.pace_k0, self.pace_t0 = self.k, self.tick_wall
            self.book.rtf_changes.append(
                {
                    "t_s": self.k * self.h,
                    "rtf": rtf,
                    "wall_s": now - self.t_start,
                    "anchor_wall_s": self.tick_wall - self.t_start,
                }
            )
        self.rtf = rtf
        self.budget_s = self.h / rtf if rtf > 0 else 0.0
        if self.running and self.due is not None:  # a tick waiting for its wall time: at the new pace
            self.due = now if rtf <= 0 else self._due(self._pending)

    def on_set_parameters(self, params):
        """``ros2 param set`` on the conductor: ``rtf`` takes effect at once; every other run
        parameter is read-only (refused by rclpy before this is called)."""
        from rcl_interfaces.msg import SetParametersResult

        refused = check_rtf_set(params)
        if not refused.successful:
            return refused
        for p in params:
            if p.name == "rtf":
                self.set_rtf(float(p.value))
                self.node.get_logger().info(f"rtf set to {float(p.value):g} at t = {max(self.k, 0) * self.h:.6g} s")
        return SetParametersResult(successful=True)

    def _mark_started(self) -> None:
        """Tell a watching launcher that t0 is out: from now on a dead node is a run failure that
        the timeout names, before it a start-up failure (file ``t0`` in ``stats_dir``, holding
        the monotonic time of t0, which is system-wide, so the launcher can compute start-up)."""
        if self.claim_file is not None:  # the claim says t0 is out: a node started from now is a stranger
            from .census import write_claim

            self.claim_file = write_claim(self.claim_domain, self.claim_wiring, t0_unix_s=time.time())
        if self.cfg.stats_dir:
            path = os.path.join(self.cfg.stats_dir, T0_FILE)
            with open(path + ".tmp", "w", encoding="utf-8") as fh:
                fh.write(repr(self.t_start))
            os.replace(path + ".tmp", path)

    # ------------------------------------------------------------------ end of the run
    def _finish(self) -> None:
        wall = time.monotonic() - self.t_start
        self.cpu_s = time.process_time() - self.cpu_start
        out = self.run_record.finish(wall, self.cfg.mode)
        results = self.book.run_results(out, self.cfg.scenario, self.n)
        results.update(
            {
                "ticks_per_s": self.n / wall if wall > 0 else 0.0,
                "participants": list(self.participants),
                "rtf_target": self.rtf,
                "rtf_changes": self.book.rtf_changes,
                "reannounced_ticks": self.book.reannounced,
                "t0_monotonic_s": self.t_start,
                "run_id": self.run_id,
            }
        )
        self._pacing_figures(results, wall, self.n)
        self.run_record.write(self.cfg, out, results)
        self.output = out
        self.results = results
        summary = {
            k: results[k] for k in ("wall_s", "real_time_factor", "ticks_per_s", "mode", "run_id") if k in results
        }
        self.report(
            codecs.STATUS_DONE, f"finished {self.n} ticks in {wall:.3f} s", results=json.dumps(summary, sort_keys=True)
        )
        self.finished = True

    def _pacing_figures(self, results: dict, wall: float, k_end: int) -> None:
        """The deadline policy, the held counts and the pacing figures of the run up to its end
        tick ``k_end`` into ``results`` (nodes.run_book). The end's error is against the wall
        time t_k_end was due at; a run set unpaced (``rtf`` 0) before its end has its end due when
        it comes, as every unpaced tick (:meth:`set_rtf`): 0."""
        paced_end = self.book.pacing_errors and self.rtf > 0
        end_error = (self.t_start + wall) - self._due(k_end) if paced_end else 0.0
        self.book.pacing_figures(results, k_end, self.budget_s, end_error)

    def held_report(self) -> dict:
        """Per free-running participant: commands received, ticks run on a held command (no
        fresh one at the tick's deadline: a miss) and the longest such stretch (nodes.run_book)."""
        return self.book.held_report(self.k)

    def write_partial(self, reason: str) -> None:
        """A run that failed or was stopped: its results (``status: failed``, the reason) and
        time series up to the last completed tick, where they were asked for (the bag has them)."""
        if self.finished or self.cfg.results_json == "" and not self.cfg.timeseries_csv:
            return
        wall = time.monotonic() - self.t_start if self.running else 0.0
        out = self.run_record.finish(wall, self.cfg.mode, failure=reason)
        results = self.book.run_results(out, self.cfg.scenario, max(self.k, 0))
        results.update(
            {
                "participants": list(self.participants),
                "rtf_target": self.rtf,
                "rtf_changes": self.book.rtf_changes,
                "run_id": self.run_id,
            }
        )
        if self.running:  # the held and miss counts, the pacing, up to the failure
            self._pacing_figures(results, wall, max(self.k, 0))
        self.run_record.write(self.cfg, out, results)
        self.finished = True

    def report(self, event: str, message: str, **values) -> None:
        msg = codecs.status_message(event, self.name, message, self.run_id, **values)
        for tap in self.taps:
            tap.store_status(msg)
        self.status_pub.publish(msg)
