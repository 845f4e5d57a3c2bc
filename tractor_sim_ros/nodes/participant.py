"""The generic lockstep participant: hosts one component and holds no physics.

Tick k: once the relayed bus of t_k has arrived (wire.BUS_TOPIC: one message from the
conductor, which holds every state stamped t_k before it releases t_k, carrying the outputs of
this participant's sources as they sent them; for k = 0 the bus valid at t0, which every
participant computes itself from the scenario, exactly as the in-process runner does), it calls
``step(k * H, H, bus)``, publishes its outputs stamped t_k+1 on /tractor/<name>/state; that
state message is its acknowledgement of t_k+1 (the conductor subscribes to every state topic
anyway, to record the run and relay it, so a separate ack message would only double the
publishes per tick). It reads neither /clock nor a state topic: a tick costs one delivery to it
and one of its state, to the conductor (an external participant reads /clock and the states). The ack topic
/tractor/lockstep/ack/<name> carries the start-up handshake ("ready" = ack of t0); an external
participant may also acknowledge each tick there, which the conductor accepts but does not need.

Before t0 it waits until its subscriptions see their publishers and its publishers see their
subscribers (the conductor and every external participant consuming its outputs), then acknowledges t0
("ready"), and again every READY_REPEAT_S until the first tick (a lost acknowledgement costs no
more than that).
"""

from __future__ import annotations

import operator
import os
import time

from ..cosim.errors import ComponentError, SimulationError
from ..cosim.outputs import output_error, own_guard
from . import codecs, profile
from .census import BUSY_MARK, other_run_message
from .kernel_step import CheckedOutputs
from .loop import Actor, SimClock, check_signals, raw_publisher

#: Fault injection for the loss-recovery tests, comma-separated: "NODE:K" makes NODE skip the
#: first sending of its state stamped tick K, "NODE:ready" its first t0 acknowledgement (NODE a
#: participant, or "recorder": a recorder of its own), "conductor:bus0" the conductor its first
#: t0 bus, as if DDS had dropped them (a sample is lost on a full shared-memory port;
#: best-effort streams are never repaired).
DROP_STATE_ENV = "TRACTOR_SIM_DROP_STATE"
#: A participant waits this much longer than the conductor before t0 (the conductor names the missing one).
STARTUP_GRACE_S = 5.0
#: Its t0 acknowledgement ("ready") is sent again this often until the first tick: a lost one
#: then costs this, not the reliable writer's repair at its next heartbeat (seconds in Fast DDS);
#: the conductor takes a repeated one as the first (its handshake is idempotent).
READY_REPEAT_S = 0.5


def drops(name: str) -> set[str]:
    """What ``name`` skips the first sending of (DROP_STATE_ENV): ``"ready"``, ``"bus0"``, tick indices."""
    out = set()
    for spec in os.environ.get(DROP_STATE_ENV, "").split(","):
        node, _, what = spec.strip().partition(":")
        if node == name and what:
            out.add(what)
    return out


class ReadyAck:
    """The t0 acknowledgement ("ready") of the lockstep node ``who`` on its ack ``publisher``:
    sent when :meth:`due` is first called, then again every READY_REPEAT_S as long as it is
    called (by the node's ``poll``, until its first tick). DROP_STATE_ENV ``who:ready`` skips
    the first sending. Shared by the participants and a recorder of its own (an observer)."""

    def __init__(self, publisher, who: str):
        self.publisher = publisher
        self.drop = "ready" in drops(who)
        self.sent = False
        self.next_s = 0.0  # when it is sent again [s, the poll's monotonic clock]

    def due(self, now: float) -> float:
        """Send it if due (at ``now`` [s]); returns when it is due next [s]."""
        if now >= self.next_s:
            if self.sent or not self.drop:  # (fault injection: as if the first one were lost)
                self.publisher.publish(codecs.encode_clock(0, 0))
            self.sent = True
            self.next_s = now + READY_REPEAT_S
        return self.next_s


def values_in_order(names: tuple[str, ...]):
    """``get(mapping)``: the values of ``names`` in ``mapping``, a tuple in their order (KeyError
    for one missing)."""
    if len(names) >= 2:
        return operator.itemgetter(*names)
    return lambda mapping: tuple(mapping[n] for n in names)


def _getter_at(indices: tuple[int, ...]):
    """``get(values)``: the items of ``values`` at ``indices``, a tuple in their order."""
    if len(indices) >= 2:
        return operator.itemgetter(*indices)
    return lambda values: tuple(values[i] for i in indices)


def _drop_tick(name: str) -> int:
    ticks = [int(w) for w in drops(name) if w.isdigit()]
    return ticks[0] if ticks else -1


class RunFailure(RuntimeError):
    """The run cannot go on; the message names who and why (one line)."""


class RunRefused(RunFailure):
    """Another run holds this ROS domain (the message names it and the way out)."""


#: How long a node that got a t0 bus of other parameters waits for a /clock tick before it says
#: so: a tick means the domain's run is already under way, which is the message then.
DIGEST_GRACE_S = 1.5
#: A node that took another run's tick does nothing more and says so once that run's wiring has
#: come (it names the run), at most this much later.
WIRING_WAIT_S = 0.5
#: The warning of a run under way that sees a stranger (another run's tick or wiring) on its domain.
STRANGER_MARK = "a stranger appeared on ROS domain"


def _domain() -> str:
    return os.environ.get("ROS_DOMAIN_ID", "0") or "0"


def busy_message(who: str, others: dict, clock_t: float | None) -> str:
    """The refusal of ``who`` on a /clock tick (at ``clock_t`` s) of a run it is not part of:
    the oldest other run's wiring seen (run id -> key -> value), or the tick alone."""
    domain = _domain()
    if others:
        oldest = min(others.values(), key=lambda kv: (kv.get("started_unix_s", ""), kv.get("run_id", "")))
        return other_run_message(oldest, domain)
    suggestion = (int(domain) + 1) % 233 if domain.isdigit() else 1
    return (
        f"{BUSY_MARK} {domain}: its /clock is at t = {clock_t or 0.0:.6g} s while {who} has not joined it "
        f"(its wiring not seen yet); give this run a domain of its own: tractor-sim launch --domain-id "
        f"{suggestion} (or ROS_DOMAIN_ID={suggestion})"
    )


class ForeignTick:
    """Another run's /clock tick, taken: the node acts on nothing from then on and is refused
    (:meth:`due`) once the other run's wiring has come, or after WIRING_WAIT_S. ``watch`` is what
    holds the other runs' wirings seen (``.others``: run id -> key -> value): a :class:`DomainWatch`,
    or the conductor itself; ``prefix`` starts the line (default: ``who`` and a colon)."""

    def __init__(self, who: str, watch, t: float, prefix: str | None = None):
        self.who, self.watch, self.t = who, watch, t
        self.prefix = f"{who}: " if prefix is None else prefix
        self.refuse_at = time.monotonic() + WIRING_WAIT_S
        self.looked = False

    def due(self, now: float) -> float:
        """Raise RunRefused when it is time; else the wall time to look again. At WIRING_WAIT_S,
        one more look first (due now: the loop takes what has come without waiting): a process
        busy in its start-up may not have spun for longer than that, the wiring waiting in its
        reader."""
        if not self.watch.others and now >= self.refuse_at and not self.looked:
            self.looked = True
            return now
        if self.watch.others or now >= self.refuse_at:
            raise RunRefused(f"{self.prefix}{busy_message(self.who, self.watch.others, self.t)}")
        return min(self.refuse_at, now + 0.02)


class DomainWatch:
    """The wirings of the runs on this domain (transient-local: a live conductor's reaches a new
    reader at once) as a node sees them: its own run's and the others'. A node whose run id is
    set gives way to an older run as its conductor does (``(started_unix_s, run_id)``, the
    earlier wins); without a run id it joins a run and cannot tell the others apart (it keeps every
    wiring as another's, to name the run if it is refused)."""

    def __init__(self, node, loop, run_id: str, who: str):
        self.run_id, self.who = run_id, who
        self.own: dict | None = None
        self.others: dict[str, dict] = {}
        self.sub = loop.subscribe(
            node, codecs.STATUS_TYPE, codecs.WIRING_TOPIC, codecs.INITIAL_QOS, self._on_wiring, raw=False
        )

    def _on_wiring(self, msg) -> None:
        kv = {v.key: v.value for v in msg.values}
        other = kv.get("run_id", "")
        if other == self.run_id:
            self.own = kv
        else:  # (without a run id of its own: every run's, for the message if it is refused)
            self.others[other] = kv
        if self.run_id:
            self._check()

    def _check(self) -> None:
        if self.own is None or not self.others:
            return
        mine = (_float(self.own.get("started_unix_s")), self.run_id)
        older = [kv for kv in self.others.values() if (_float(kv.get("started_unix_s")), kv.get("run_id", "")) < mine]
        if older:
            raise RunRefused(other_run_message(min(older, key=lambda kv: _float(kv.get("started_unix_s"))), _domain()))


class DomainProbe:
    """A conductor's look at its domain while it solves the start (a second or so, which DDS
    discovery spends in its own threads): a /clock tick taken then is another run's, under way,
    and so is the claim of a run whose conductor started before this probe (on this machine,
    ``nodes.census.older_claim``, read every CLAIM_LOOK_S without discovery); either refuses this
    run before it announces anything (:meth:`solve`)."""

    #: [s] how often the claims of the domain are read during the solve (a directory listing)
    CLAIM_LOOK_S = 0.05

    def __init__(self, node, loop, run_id: str):
        self.node, self.loop = node, loop
        self.run_id = run_id
        self.began_unix_s = time.time()
        self.clock_t: float | None = None
        self.clock_sub = loop.subscribe(
            node, codecs.CLOCK_TYPE, codecs.CLOCK_TOPIC, codecs.LOCKSTEP_QOS, self._on_clock
        )
        self.watch = DomainWatch(node, loop, run_id, node.get_name())

    def _on_clock(self, data: bytes) -> None:
        sec, nanosec = codecs.decode_clock(data)
        self.clock_t = sec + nanosec * 1e-9

    def solve(self, work):
        """``work()`` (the start's solve) in a thread while this one takes what arrives: another
        run's tick refuses this run at once (RunRefused), not once the solve is done; then the
        probe ends. ``work``'s result, or what it raised."""
        import threading

        out: dict = {}

        def run() -> None:
            try:
                out["value"] = work()
            except BaseException as exc:  # re-raised in the caller's thread
                out["error"] = exc

        from .census import older_claim

        domain = _domain()
        next_claim_look = time.monotonic()
        thread = threading.Thread(target=run, name="start-solve", daemon=True)
        thread.start()
        try:
            while True:
                check_signals()  # SIGINT/SIGTERM: StopRequested, as the loop raises it
                alive = thread.is_alive()
                if domain.isdigit() and time.monotonic() >= next_claim_look:
                    next_claim_look = time.monotonic() + self.CLAIM_LOOK_S
                    claim = older_claim(int(domain), self.run_id, self.began_unix_s)
                    if claim is not None:
                        raise RunRefused(other_run_message(claim, domain))
                self.loop.spin_once(0.02 if alive else 0.0)
                if self.clock_t is not None:
                    raise RunRefused(busy_message("this run", self.watch.others, self.clock_t))
                if not alive:
                    break
        finally:
            for sub in (self.clock_sub, self.watch.sub):
                self.loop.unsubscribe(self.node, sub)
        if "error" in out:
            raise out["error"]
        return out["value"]


def _float(text) -> float:
    try:
        return float(text)
    except (TypeError, ValueError):
        return 0.0


class InitialBusWaiter(Actor):
    """Before a node builds its subsystem: wait for the t0 bus the conductor publishes on
    /tractor/lockstep/initial (transient-local, so it arrives whenever this node starts). A bus
    of another run is ignored (``run_id``); one built from other parameters than this node
    loaded (``digest``) is refused, naming the way out."""

    def __init__(self, node, loop, startup_timeout_s: float, run_id: str = "", digest: str = ""):
        self.node, self.loop = node, loop
        self.who = node.get_name()
        self.run_id, self.digest = run_id, digest
        self.sub = loop.subscribe(node, codecs.STATE_TYPE, codecs.INITIAL_TOPIC, codecs.INITIAL_QOS, self._on_bus)
        # No run's /clock ticks before every one of its nodes is ready: a tick now is another
        # run's, under way on this domain, and this node refuses before it does anything
        self.clock_sub = loop.subscribe(
            node, codecs.CLOCK_TYPE, codecs.CLOCK_TOPIC, codecs.LOCKSTEP_QOS, self._on_clock
        )
        self.watch = DomainWatch(node, loop, run_id, self.who)
        self.startup_timeout_s = startup_timeout_s
        self.started = time.monotonic()
        self.bus: dict[str, float] | None = None
        self.ignored: set[str] = set()
        self.mismatch: tuple[float, str] | None = None  # (when, the message) of a bus of other parameters
        self.foreign: ForeignTick | None = None

    def _on_clock(self, data: bytes) -> None:
        if self.foreign is None:
            sec, nanosec = codecs.decode_clock(data)
            self.foreign = ForeignTick(self.who, self.watch, sec + nanosec * 1e-9)

    def _on_bus(self, data: bytes) -> None:
        if self.bus is not None or self.mismatch is not None or self.foreign is not None:
            return
        bus, meta = codecs.decode_bus(data)
        if codecs.foreign(self.run_id, meta.get("run_id", "")):
            self.ignored.add(meta["run_id"])
            return
        if self.digest and meta.get("params") and meta["params"] != self.digest:
            # said after DIGEST_GRACE_S, unless a /clock tick shows the run under way first
            self.mismatch = (
                time.monotonic(),
                f"{self.who}: the conductor's parameters differ from this node's (digest "
                f"{meta['params']} vs {self.digest}): give every node the same scenario, duration, "
                "step and physics parameters (the params file's /** block)",
            )
            return
        self.bus = bus
        self.finished = True
        self.close()

    def close(self) -> None:
        """The start-up's subscriptions go (the participant has its own)."""
        for sub in (self.clock_sub, self.watch.sub):
            self.loop.unsubscribe(self.node, sub)

    def poll(self, now: float):
        if self.foreign is not None:
            return self.foreign.due(now)
        if self.mismatch is not None:
            if now - self.mismatch[0] > DIGEST_GRACE_S:
                raise RunFailure(self.mismatch[1])
            return self.mismatch[0] + DIGEST_GRACE_S
        if self.startup_timeout_s > 0 and now - self.started > self.startup_timeout_s:
            other = f"; ignored the t0 bus of other run(s) {', '.join(sorted(self.ignored))}" if self.ignored else ""
            raise RunFailure(
                f"{self.who}: no t0 bus of run {self.run_id or '(any)'} on {codecs.INITIAL_TOPIC} after "
                f"{self.startup_timeout_s:g} s (is the conductor running, in this ROS domain?){other}"
            )
        return None


class Participant(Actor):
    """Hosts ``component`` (already built from the t0 bus ``bus0``); ``graph`` is the run's
    wiring graph (whom it waits for), ``readers`` how many nodes must read its state before t0
    (the conductor and the participants that consume its outputs)."""

    def __init__(self, node, loop, cfg, component, bus0: dict[str, float], graph, readers: int):
        self.node = node
        self.name = component.name
        self.subsystem = component
        self.bus = dict(bus0)
        self.h = cfg.scenario.step_s
        self.steps = cfg.steps
        self.tick = codecs.tick_time(self.h)  # (shared in the process: it remembers the last stamp)
        self.timeout_s = cfg.timeout_s
        self.startup_timeout_s = cfg.startup_timeout_s
        self.run_id = cfg.run_id
        self.outputs = tuple(component.outputs)
        self.codec = codecs.StateCodec(self.outputs, self.name)
        self.output_values = values_in_order(self.outputs)  # out -> its values in the declared order
        self.prof = profile.phases()  # TRACTOR_SIM_PROFILE_TICKS: where each tick goes (nodes.profile)
        self.loop_prof = getattr(loop, "prof", None)
        # every declared output of every step, finite (cosim.outputs): one cheap test per step;
        # its own outputs only (an empty bus of the size it expects)
        self.guard = own_guard(component)
        qos = codecs.LOCKSTEP_QOS
        self.state_pub = codecs.stream_publisher(node, codecs.STATE_TYPE, codecs.state_topic(self.name))
        self.ack_pub = node.create_publisher(codecs.ACK_TYPE, codecs.ack_topic(self.name), codecs.ACK_QOS)
        self.status_pub = node.create_publisher(codecs.STATUS_TYPE, codecs.STATUS_TOPIC, codecs.STATUS_QOS)
        self.expected_subscribers = readers
        # the external consumers counted in ``readers``: one that reads the relayed bus (the
        # package's node run by hand in its place) does not read this state topic
        self.external_consumers = tuple(
            q
            for q in graph.readers_of[self.name]
            if q in cfg.participants and q not in cfg.free_running and q in cfg.external
        )

        sources = [p for p in graph.sources_of[self.name] if p in cfg.participants]
        self.sources = sources
        # Its inputs and its tick come in one message from the conductor, the bus of t_k (wire.BUS_TOPIC,
        # codecs.relay_names): the outputs of its sources (a free-running one's: the command held
        # for the tick), values as their sources sent them. It reads no state topic and no /clock.
        self.relay = codecs.bus_codec(codecs.relay_names(graph, cfg.participants), cfg.run_id)
        wanted = [n for p in sources for n in graph.outputs_of[p]]
        self.input_names = tuple(dict.fromkeys(wanted))  # (each once, in its sources' order)
        at = {n: i for i, n in enumerate(self.relay.names)}
        self.pick = _getter_at(tuple(at[n] for n in self.input_names))
        self.bus_sub = loop.subscribe(node, codecs.STATE_TYPE, codecs.BUS_TOPIC, qos, self._on_bus)
        self.watch = DomainWatch(node, loop, cfg.run_id, self.name)
        self.status_sub = loop.subscribe(
            node, codecs.STATUS_TYPE, codecs.STATUS_TOPIC, codecs.STATUS_QOS, self._on_status, raw=False
        )

        self.publish_state = raw_publisher(self.state_pub)
        self.sim_clock = SimClock(node, cfg.use_sim_time)
        self.n_inputs = len(self.input_names)
        self.k = 0  # next tick to step
        self.clock_k = -1  # latest tick released (the stamp of the latest relayed bus)
        self.inbox: tuple[float, ...] = ()  # the values of the relayed bus of clock_k
        self.recent: tuple[bytes, ...] = ()  # the last two published states, for loss recovery
        self.drop_tick = _drop_tick(self.name)
        self.ready_ack = ReadyAck(self.ack_pub, self.name)
        self.foreign: ForeignTick | None = None
        self.stranger_said = False  # a stranger's tick during the run: said once (_stranger)
        self.ready = False
        self.started = time.monotonic()
        self.last_activity = self.started
        self.next_check = 0.0
        self.exit_code = 0
        self.stop_reason = ""

    # ------------------------------------------------------------------ handlers (hot path)
    def _on_bus(self, data: bytes) -> None:
        """The relayed bus of t_k: the release of tick t_k and its inputs."""
        prof = self.prof
        if prof is not None:
            t0 = profile.clock()
        sec, nanosec, values = self.relay.decode(data)
        k = self.tick.index(sec, nanosec) if values is not None else -1
        if prof is not None:
            prof.add("decode", profile.clock() - t0)
        if values is None or k > self.k or not self.ready or self.foreign is not None:
            # Not this run's tick (another run's bus, or a tick this run cannot be at: its
            # conductor sends t_k only once every participant has sent its state stamped t_k, so
            # k <= self.k, and t0 only once every one is ready).
            if self.clock_k >= 0 and self.foreign is None:
                # This run is under way: the tick is a stranger's, a run that began on this domain
                # later (discovery under load showed it nothing; its conductor gives way to this
                # run's wiring, DomainWatch refuses this one if the stranger is the older). Said
                # once, ignored: a running run does not fail because a stranger appeared.
                self._stranger(sec + nanosec * 1e-9)
                return
            # Before its first tick: another run's tick on this domain; nothing more is done,
            # the node is refused (poll).
            if self.foreign is None:
                self.foreign = ForeignTick(self.name, self.watch, sec + nanosec * 1e-9)
            return
        if k > self.clock_k:
            if self.clock_k < 0:
                self.cpu_start = time.process_time()  # CPU statistics cover the run, not discovery
                if self.loop_prof is not None:  # so do the wait loop's phases
                    self.loop_prof.sums.clear()
            self.inbox = values
            self.clock_k = k
            self.sim_clock.set(sec * codecs.NS_PER_S + nanosec)
            self.last_activity = time.monotonic()
            self._advance()
        elif k == self.clock_k >= 0:
            # The conductor re-announces a tick when it has waited too long: some best-effort
            # message was lost. Re-send the states stamped t_k and t_k+1 (whichever the conductor
            # may be missing); it drops duplicates by stamp.
            self.last_activity = time.monotonic()
            for message in self.recent:
                self.publish_state(message)

    def _stranger(self, t: float) -> None:
        """A stranger's /clock tick (at ``t`` [s]) while this run is under way: one warning line."""
        if not self.stranger_said:
            self.stranger_said = True
            self.node.get_logger().warning(
                f"{STRANGER_MARK} {_domain()}: a /clock tick at t = {t:.6g} s while this run is at "
                f"t = {self.k * self.h:.6g} s; ignored, this run goes on (the later run gives way)"
            )

    def _advance(self) -> None:
        bus = self.bus
        prof, clock = self.prof, profile.clock
        if prof is not None:
            t0 = clock()
        while self.clock_k >= self.k:
            k = self.k
            if k > 0 and self.n_inputs:  # (tick 0 steps on the t0 bus)
                if k != self.clock_k:  # (its bus is the latest relayed: one tick at a time)
                    return
                bus.update(zip(self.input_names, self.pick(self.inbox)))
            if prof is not None:
                t1 = clock()
                prof.add("bookkeeping", t1 - t0)
            try:
                out = self.subsystem.step(k * self.h, self.h, bus)
            except SimulationError:
                raise
            except Exception as exc:  # one line naming the component, its class and the time
                raise ComponentError(self.name, getattr(self.subsystem, "spec", "?"), k * self.h, exc) from exc
            if prof is not None:
                t0 = clock()
                prof.add("step", t0 - t1)
            if type(out) is not CheckedOutputs and not self.guard(out):  # (a kernel step's: tested)
                self._check(out, k)
            bus.update(out)
            sec, nanosec = self.tick.stamp(k + 1)
            # The state stamped t_k+1 is also this participant's acknowledgement of t_k+1: a
            # second message per tick would cost a DDS publish (~85 us here) for no information.
            try:
                values = self.output_values(out)
            except KeyError:  # as many keys as declared, one of them not: the search names it
                self._check(out, k)
                raise
            if prof is not None:
                t1 = clock()
                prof.add("bookkeeping", t1 - t0)
            message = self.codec.encode(sec, nanosec, values)
            if prof is not None:
                t0 = clock()
                prof.add("encode", t0 - t1)
            if k + 1 != self.drop_tick:
                self.publish_state(message)
            if prof is not None:
                t1 = clock()
                prof.add("publish", t1 - t0)
                t0 = t1
            self.recent = (self.recent[-1], message) if self.recent else (message,)
            self.k = k + 1
        if prof is not None:
            prof.add("bookkeeping", clock() - t0)

    def _check(self, out, k: int) -> None:
        """Raise the OutputError naming the port, before anyone reads the value (a false alarm
        of the cheap test, a sum that overflowed, passes)."""
        error = output_error(self.subsystem, out, k * self.h)
        if error is not None:
            raise error

    def _on_status(self, msg) -> None:
        event, node, message, run_id = codecs.read_status(msg)
        if node == self.name or codecs.foreign(self.run_id, run_id):
            return
        if event == codecs.STATUS_DONE and node == "conductor":
            self.finished = True
        elif event == codecs.STATUS_ERROR:
            self.exit_code = 1
            self.stop_reason = f"stopped: {node}: {message}"
            self.finished = True

    @property
    def complete(self) -> bool:
        """Every tick of the run stepped and published (the conductor's `done` may still be on
        its way)."""
        return self.k >= self.steps

    # ------------------------------------------------------------------ start-up and timeouts
    def unmatched(self) -> list[str]:
        missing = []
        if self.bus_sub.get_publisher_count() < 1:
            missing.append(codecs.BUS_TOPIC + " (no conductor)")
        expected = self.expected_subscribers
        if self.external_consumers:
            on_bus = codecs.bus_readers(self.node)
            expected -= sum(1 for q in self.external_consumers if q in on_bus)
        if self.state_pub.get_subscription_count() < expected:
            missing.append(
                f"{codecs.state_topic(self.name)} ({self.state_pub.get_subscription_count()} of {expected} subscribers)"
            )
        if self.ack_pub.get_subscription_count() < 1:
            missing.append(codecs.ack_topic(self.name) + " (no conductor)")
        return missing

    def poll(self, now: float):
        if self.foreign is not None:
            return self.foreign.due(now)
        if not self.ready:
            if now < self.next_check:
                return self.next_check
            self.next_check = now + 0.005
            missing = self.unmatched()
            if not missing:
                self.ready = True
                self.last_activity = now
                return self.ready_ack.due(now)
            # a little longer than the conductor waits: it names who never appeared, not this node
            limit = self.startup_timeout_s + STARTUP_GRACE_S
            if self.startup_timeout_s > 0 and now - self.started > limit:
                raise RunFailure(f"{self.name}: not matched after {limit:g} s: {', '.join(missing)}")
            return self.next_check
        if self.clock_k < 0:  # ready, no tick yet: say it again when due
            self.ready_ack.due(now)
        # the conductor names a silent participant within timeout_s; we only guard against a
        # conductor that is gone (2 x timeout + 1 s), and before t0 against none turning up
        limit = (
            2.0 * self.timeout_s + 1.0
            if self.clock_k >= 0 and self.timeout_s > 0
            else (self.startup_timeout_s if self.clock_k < 0 else 0.0)
        )
        if limit > 0:
            if now - self.last_activity > limit:
                what = "no tick" if self.clock_k >= 0 else "no conductor started the run"
                raise RunFailure(f"{self.name}: {what} for {limit:g} s (waiting to step t = {self.k * self.h:.6g} s)")
        return self.ready_ack.next_s if self.clock_k < 0 else None

    def report_error(self, message: str) -> None:
        self.status_pub.publish(codecs.status_message(codecs.STATUS_ERROR, self.name, message, self.run_id))
