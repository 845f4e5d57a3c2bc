"""Message codecs: the CDR of the lockstep's messages and the message objects of its control
topics (the names, types and QoS are the wire contract's, ``tractor_sim_ros.wire``).

The hot path encodes and decodes the CDR (little-endian, XCDR1) of JointState and Clock with
``struct`` directly; any message that is not in the canonical layout (e.g. another
publisher's signal order) falls back to ``rclpy.serialization.deserialize_message``. Doubles
go through CDR unchanged, so a distributed run equals the in-process one to the last bit.
"""

from __future__ import annotations

import struct

from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from rclpy.serialization import deserialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from .. import wire
from ..wire import BUS_TOPIC as BUS_TOPIC
from ..wire import CLOCK_TOPIC as CLOCK_TOPIC  # the wire contract, re-exported for the nodes (explicit `as` re-exports)
from ..wire import INITIAL_TOPIC as INITIAL_TOPIC
from ..wire import NAMESPACE as NAMESPACE
from ..wire import NS_PER_S as NS_PER_S
from ..wire import STATUS_DONE as STATUS_DONE
from ..wire import STATUS_ERROR as STATUS_ERROR
from ..wire import STATUS_TOPIC as STATUS_TOPIC
from ..wire import WIRING_TOPIC as WIRING_TOPIC
from ..wire import TickTime as TickTime
from ..wire import ack_topic as ack_topic
from ..wire import held_topic as held_topic
from ..wire import state_topic as state_topic

#: The message classes of the lockstep topics.
STATE_TYPE = JointState
CLOCK_TYPE = Clock
ACK_TYPE = Clock
STATUS_TYPE = DiagnosticStatus

LOCKSTEP_QOS = wire.qos(wire.LOCKSTEP)
ACK_QOS = wire.qos(wire.ACK)
INITIAL_QOS = wire.qos(wire.LATCHED)
STATUS_QOS = wire.qos(wire.STATUS)


def stream_writer_qos():
    """A fresh reliable profile for a state or /clock writer (overrides mutate profiles in place,
    and composed nodes share this module)."""
    return wire.qos(wire.STREAM_WRITER)


def stream_publisher(node, msg_type, topic: str):
    """A state or /clock publisher (wire.STREAM_WRITER) that honours ``qos_overrides``."""
    from rclpy.qos_overriding_options import QoSOverridingOptions

    return node.create_publisher(
        msg_type, topic, stream_writer_qos(), qos_overriding_options=QoSOverridingOptions.with_default_policies()
    )


_CDR_LE = b"\x00\x01\x00\x00"
_STAMP = struct.Struct("<iI")


def _align(pos: int, n: int) -> int:
    return (pos + n - 1) // n * n


def _joint_state_middle(names: tuple[str, ...], frame_id: str = "") -> tuple[bytes, list[tuple[int, int]]]:
    """CDR of JointState after the stamp up to the first position double (``frame_id``, empty
    for a state), and the (start, end) spans of it that are not padding (offsets in the whole
    message)."""
    out = bytearray()
    pos = 8  # body offset after header.stamp (sec, nanosec)
    spans: list[tuple[int, int]] = []

    def put(b: bytes) -> None:
        nonlocal pos
        if spans and spans[-1][1] == pos + 4:
            spans[-1] = (spans[-1][0], pos + 4 + len(b))
        else:
            spans.append((pos + 4, pos + 4 + len(b)))
        out.extend(b)
        pos += len(b)

    def pad(n: int) -> None:
        nonlocal pos
        k = _align(pos, n) - pos
        out.extend(b"\x00" * k)  # padding: any value on the wire
        pos += k

    frame = frame_id.encode("utf-8") + b"\x00"
    put(struct.pack("<I", len(frame)) + frame)  # frame_id
    pad(4)
    put(struct.pack("<I", len(names)))
    for name in names:
        raw = name.encode("utf-8") + b"\x00"
        pad(4)
        put(struct.pack("<I", len(raw)) + raw)
    pad(4)
    put(struct.pack("<I", len(names)))  # position count
    if names:
        pad(8)
    return bytes(out), spans


class StateCodec:
    """Encode/decode one subsystem's output vector as a JointState in canonical layout."""

    def __init__(self, names: tuple[str, ...] | list[str], sender: str = "", optional: tuple[str, ...] = ()):
        self.names = tuple(names)
        self.sender = sender  # the producer, named in errors
        self.optional = frozenset(optional)  # signals a message may leave out (diagnostics)
        n = len(self.names)
        self._middle, spans = _joint_state_middle(self.names)
        middle = _CDR_LE + b"\x00" * 8 + self._middle
        self._spans = [(a, b, middle[a:b]) for a, b in spans]
        self._offset = 4 + 8 + len(self._middle)
        self._values = struct.Struct(f"<{n}d")
        self._tail = b"\x00" * 8  # velocity count 0, effort count 0
        self._size = self._offset + 8 * n + 8
        # the last message decoded and what it gave: the readers of one topic in one process
        # share one take and this codec (reader_codec), so each message is decoded once there
        self._last_data: bytes | None = None
        self._last: tuple = ()

    def encode(self, sec: int, nanosec: int, values) -> bytes:
        return b"".join((_CDR_LE, _STAMP.pack(sec, nanosec), self._middle, self._values.pack(*values), self._tail))

    def decode(self, data: bytes) -> tuple[int, int, tuple[str, ...], tuple[float, ...]]:
        """(sec, nanosec, names, values) of a serialized JointState (the same object for the
        same bytes object as the last call's: its parts are immutable)."""
        if data is self._last_data:  # (the reference held: the identity is that message's)
            return self._last
        self._last = out = self._decode(data)
        self._last_data = data
        return out

    def _decode(self, data: bytes) -> tuple[int, int, tuple[str, ...], tuple[float, ...]]:
        off = self._offset
        if data[:4] == _CDR_LE and len(data) >= self._size and data[12:off] == self._middle:
            sec, nanosec = _STAMP.unpack_from(data, 4)
            return sec, nanosec, self.names, self._values.unpack_from(data, off)
        if data[:4] == _CDR_LE and len(data) >= self._size and all(data[a:b] == ref for a, b, ref in self._spans):
            # the same layout with other padding bytes (e.g. from rclpy's own serializer)
            sec, nanosec = _STAMP.unpack_from(data, 4)
            return sec, nanosec, self.names, self._values.unpack_from(data, off)
        msg = deserialize_message(data, JointState)
        if len(msg.position) != len(msg.name):
            raise ValueError(f"JointState with {len(msg.name)} names but {len(msg.position)} positions")
        missing = [n for n in self.names if n not in msg.name and n not in self.optional]
        if missing:  # e.g. a user's node that forgot or misspelt a signal: never run on stale values
            who = f" of {self.sender} on {state_topic(self.sender)}" if self.sender else ""
            raise ValueError(f"state message{who} without the signals {', '.join(missing)}")
        return msg.header.stamp.sec, msg.header.stamp.nanosec, tuple(msg.name), tuple(msg.position)


def relay_names(graph, participants) -> tuple[str, ...]:
    """The signals of the relayed bus (wire.BUS_TOPIC): the outputs of every participant that a
    participant reads, in the order of ``participants``, each once: what each participant of the
    package would read from its sources' state topics. (Whoever is external: a node of the
    package run by hand in an external one's place reads the same bus as every other.)"""
    read = {s for q in participants for s in graph.sources_of[q]}
    names: list[str] = []
    seen: set[str] = set()
    for p in participants:
        if p in read:
            for n in graph.outputs_of[p]:
                if n not in seen:
                    seen.add(n)
                    names.append(n)
    return tuple(names)


def bus_readers(node) -> set[str]:
    """The names of the nodes under NAMESPACE that subscribe to the relayed bus, as ``node`` sees
    the ROS graph: a participant declared external that reads it (the package's node, run by
    hand in its place) needs no state topic."""
    prefix = NAMESPACE.strip("/")
    return {
        info.node_name
        for info in node.get_subscriptions_info_by_topic(BUS_TOPIC)
        if info.node_namespace.strip("/") == prefix
    }


class BusCodec:
    """The relayed bus of a run (wire.BUS_TOPIC) as a JointState in canonical layout, its
    ``header.frame_id`` ``run_id=<id>``; :meth:`decode` tells this run's message from another's."""

    def __init__(self, names, run_id: str = ""):
        self.names = tuple(names)
        self.run_id = run_id
        self._layout(f"run_id={run_id}" if run_id else "")
        self._last_data: bytes | None = None
        self._last: tuple = ()

    def _layout(self, frame_id: str) -> None:
        self.frame_id = frame_id
        self._middle, _spans = _joint_state_middle(self.names, frame_id)
        n = len(self.names)
        self._offset = 4 + 8 + len(self._middle)
        self._values = struct.Struct(f"<{n}d")
        self._size = self._offset + 8 * n + 8

    def encode(self, sec: int, nanosec: int, values) -> bytes:
        return b"".join((_CDR_LE, _STAMP.pack(sec, nanosec), self._middle, self._values.pack(*values), b"\x00" * 8))

    def decode(self, data: bytes) -> tuple[int, int, tuple[float, ...] | None]:
        """(sec, nanosec, the values in :attr:`names`' order) of a relayed bus; values None for
        another run's bus (its run id, or signals this run's bus does not have). The same object
        for the same bytes object as the last call's (the nodes of a process share one take)."""
        if data is self._last_data:
            return self._last
        off = self._offset
        if data[:4] == _CDR_LE and len(data) >= self._size and data[12:off] == self._middle:
            sec, nanosec = _STAMP.unpack_from(data, 4)
            out: tuple = (sec, nanosec, self._values.unpack_from(data, off))
        else:
            out = self._decode_any(data)
        self._last, self._last_data = out, data
        return out

    def _decode_any(self, data: bytes) -> tuple[int, int, tuple[float, ...] | None]:
        msg = deserialize_message(data, JointState)
        sec, nanosec = msg.header.stamp.sec, msg.header.stamp.nanosec
        meta = dict(item.split("=", 1) for item in msg.header.frame_id.split(";") if "=" in item)
        if foreign(self.run_id, meta.get("run_id", "")) or len(msg.position) != len(msg.name):
            return sec, nanosec, None
        values = dict(zip(msg.name, msg.position))
        if any(n not in values for n in self.names):
            return sec, nanosec, None
        if not self.run_id and tuple(msg.name) == self.names:  # a node of any run: its run's layout
            self._layout(msg.header.frame_id)
        return sec, nanosec, tuple(values[n] for n in self.names)


_BUS_CODECS: dict[tuple, BusCodec] = {}


def bus_codec(names, run_id: str = "") -> BusCodec:
    """The :class:`BusCodec` every reader of the relayed bus in this process decodes with (a
    message taken once for them all is decoded once)."""
    key = (tuple(names), run_id)
    codec = _BUS_CODECS.get(key)
    if codec is None:
        codec = _BUS_CODECS[key] = BusCodec(*key)
    return codec


class SharedTickTime(TickTime):
    """:class:`wire.TickTime` that remembers the last stamp it indexed: the nodes of one process
    share one (:func:`tick_time`) and index each message's stamp in turn (a tick's /clock by every
    participant, a state by the conductor and its consumers)."""

    def __init__(self, step_s: float):
        super().__init__(step_s)
        self._last: tuple[int, int, int] = (-1, -1, -1)  # (sec, nanosec, its index)

    def index(self, sec: int, nanosec: int) -> int:
        """The tick of a stamp; -1 if the stamp is not a tick (``TickTime.index``)."""
        last = self._last
        if last[1] == nanosec and last[0] == sec:
            return last[2]
        k, rest = divmod(sec * NS_PER_S + nanosec, self.step_ns)
        if rest:
            k = -1
        self._last = (sec, nanosec, k)
        return k


_TICK_TIMES: dict[float, SharedTickTime] = {}


def tick_time(step_s: float) -> SharedTickTime:
    """The :class:`SharedTickTime` of step ``step_s`` [s] for every node of this process."""
    tick = _TICK_TIMES.get(step_s)
    if tick is None:
        tick = _TICK_TIMES[step_s] = SharedTickTime(step_s)
    return tick


_READER_CODECS: dict[tuple, StateCodec] = {}


def reader_codec(names, sender: str = "", optional=()) -> StateCodec:
    """The :class:`StateCodec` that every reader of ``sender``'s state in this process decodes
    with (one instance per names, sender and optional signals): a message taken once for them
    all (nodes.rcl_fast) is then decoded once."""
    key = (tuple(names), sender, tuple(optional))
    codec = _READER_CODECS.get(key)
    if codec is None:
        codec = _READER_CODECS[key] = StateCodec(*key)
    return codec


def encode_bus(bus: dict[str, float], run_id: str = "", digest: str = "") -> bytes:
    """The t0 bus as a JointState stamped 0 (names = signals, position = values), its
    ``header.frame_id`` naming the run and the digest of its parameters: ``run_id=..;params=..``."""
    from rclpy.serialization import serialize_message

    msg = JointState(name=list(bus), position=[float(v) for v in bus.values()])
    msg.header.frame_id = f"run_id={run_id};params={digest}"
    return serialize_message(msg)


def decode_bus(data: bytes) -> tuple[dict[str, float], dict[str, str]]:
    """The signal bus a JointState carries (any layout), and what its frame_id says
    (``run_id``, ``params``)."""
    msg = deserialize_message(data, JointState)
    if len(msg.position) != len(msg.name):
        raise ValueError(f"JointState with {len(msg.name)} names but {len(msg.position)} positions")
    meta = dict(item.split("=", 1) for item in msg.header.frame_id.split(";") if "=" in item)
    return dict(zip(msg.name, msg.position)), meta


def encode_clock(sec: int, nanosec: int) -> bytes:
    return _CDR_LE + _STAMP.pack(sec, nanosec)


def decode_clock(data: bytes) -> tuple[int, int]:
    if data[:4] == _CDR_LE and len(data) >= 12:
        return _STAMP.unpack_from(data, 4)
    msg = deserialize_message(data, Clock)
    return msg.clock.sec, msg.clock.nanosec


# ----------------------------------------------------------------------------- run status
def status_message(event: str, node: str, message: str, run_id: str = "", **values) -> DiagnosticStatus:
    level = DiagnosticStatus.OK if event == STATUS_DONE else DiagnosticStatus.ERROR
    kv = [KeyValue(key="event", value=event), KeyValue(key="node", value=node)]
    if run_id:
        kv.append(KeyValue(key="run_id", value=run_id))
    kv += [KeyValue(key=str(k), value=str(v)) for k, v in values.items()]
    return DiagnosticStatus(
        level=level, name=f"{NAMESPACE}/{node}", message=message, hardware_id="tractor_sim_ros", values=kv
    )


def wiring_message(
    outputs_of: dict, inputs_of: dict, step_s: float, ticks: int, optional_of: dict | None = None, **run
) -> DiagnosticStatus:
    """The run's wiring (wire module doc), published once by the conductor; ``run``: what
    identifies the run (``run_id``, ``scenario``, ``conductor_pid``, ``host``, ``started_unix_s``,
    ``params_digest``) and how it is driven (``deadline_policy``, ``free_running``)."""
    kv = [
        KeyValue(key="protocol", value=wire.PROTOCOL_VERSION),
        KeyValue(key="step_s", value=repr(step_s)),
        KeyValue(key="ticks", value=str(ticks)),
    ]
    kv += [KeyValue(key=str(k), value=str(v)) for k, v in run.items()]
    for name, outputs in outputs_of.items():
        kv.append(KeyValue(key=f"{name}.outputs", value=",".join(outputs)))
        if name in inputs_of:
            kv.append(KeyValue(key=f"{name}.inputs", value=",".join(inputs_of[name])))
        if optional_of and optional_of.get(name):
            kv.append(KeyValue(key=f"{name}.optional", value=",".join(optional_of[name])))
    return DiagnosticStatus(
        level=DiagnosticStatus.OK,
        name=f"{NAMESPACE}/lockstep/wiring",
        message="wiring",
        hardware_id="tractor_sim_ros",
        values=kv,
    )


def read_status(msg: DiagnosticStatus) -> tuple[str, str, str, str]:
    """(event, node, message, run_id) of a status message (run_id "" when it names none)."""
    kv = {v.key: v.value for v in msg.values}
    return kv.get("event", ""), kv.get("node", msg.name), msg.message, kv.get("run_id", "")


def foreign(run_id: str, other: str) -> bool:
    """Whether a message of run ``other`` belongs to another run than ``run_id`` (a node or a
    message without a run id belongs to any)."""
    return bool(run_id and other and run_id != other)
