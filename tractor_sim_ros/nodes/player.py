"""``tractor-sim play BAG [--rate X] [--topics T ...] [--wait-for-subscribers N]``: republish a
recorded bag on its topics, with /clock, so a controller can be tested against recorded data
(what ``ros2 bag play --clock`` does in a ROS install).

* One node, ``/tractor/player``; one publisher per recorded topic with the recorded message type.
* Every message goes out as the CDR bytes stored in the bag (no re-serialisation), in log-time
  order. Log time is simulated time in the bags of this project.
* ``/clock`` (rosgraph_msgs/Clock): the bag's own recorded /clock messages if it has that topic,
  else one generated Clock carrying the log time whenever the log time advances (published
  before the messages logged at that time, as the lockstep conductor does).
* QoS: /clock and ``/tractor/<subsystem>/state`` are published RELIABLE keep-last 10 like the live
  run's (``wire.STREAM_WRITER``: any subscriber matches); every other topic is
  RELIABLE keep-last 100.
* Pacing with ``time.monotonic``: log time / rate follows wall time (rate 0: as fast as possible;
  a subscriber that cannot keep up with a burst may miss messages: keep-last history).
* ``--wait-for-subscribers N``: before the first message, wait (at most ``--wait-timeout``, default
  5 s) until every publisher has N matched subscriptions. After the last message the node stays
  for 0.5 s so subscribers can take what was sent, then reliable topics wait for acknowledgements.
* DDS discovery follows the environment (ROS_DOMAIN_ID, ROS_AUTOMATIC_DISCOVERY_RANGE), so the
  controller under test must run with the same settings.

Exit codes: 0 played, 2 bad input (not a bag, damaged bag, unknown topic or type; one line),
130/143 stopped by SIGINT/SIGTERM (node destroyed, rclpy shut down). The summary line comes
before the middleware's teardown, which runs under nodes.teardown's guards: should Fast DDS hang
deleting the participant, the process ends with its code after 3 s, or (a hang that holds the
GIL) with exit 1 after 6 s and every thread's stack, where it would otherwise spin for ever.

rclpy is imported inside :func:`cmd_play` only, so building the CLI parser needs no ROS.
"""

from __future__ import annotations

import argparse
import importlib
import math
import os
import re
import signal
import sys
import time

from ..cosim.errors import ConfigError
from ..wire import CLOCK_TOPIC, NAMESPACE, NS_PER_S
from .entry import EXIT_BAD_INPUT, EXIT_FAILED, EXIT_OK
from .teardown import guarded_teardown

NODE_NAME, NODE_NAMESPACE = "player", NAMESPACE
_LOCKSTEP_TOPIC = re.compile(r"^(/clock|/tractor/[^/]+/state)$")
_TIME_LIMIT_NS = (2**31 - 1) * NS_PER_S  # builtin_interfaces/Time: int32 seconds
_SLEEP_SLICE_S = 0.05  # signals are seen at least this often while pacing
_SETTLE_S = 0.2  # after matching: let the subscribers match us back
#: After the last message, before the node (and its shared-memory segment) goes: best-effort
#: writers have no acknowledgement to wait for, and messages a subscriber has not yet taken out
#: of the writer's segment are lost when it is destroyed (measured: 0 to 50 of a 100-message
#: burst lost without it, none with 0.1 s).
_LINGER_S = 0.5
_ACK_TIMEOUT_S = 1.0  # reliable topics: wait for acknowledgements at the end


# ----------------------------------------------------------------------------- command line
def add_play_parser(subparsers) -> argparse.ArgumentParser:
    """Add the ``play`` subcommand to ``subparsers`` (from ``ArgumentParser.add_subparsers``)."""
    play = subparsers.add_parser(
        "play",
        help="republish a recorded bag on its topics, with /clock",
        description="Republish the messages of a rosbag2 bag (MCAP or SQLite3) on their recorded topics, as the "
        "recorded bytes, in log-time order, so a controller can be tested against recorded data. /clock "
        "is published too: the bag's own /clock messages if it has that topic, else the log time "
        "whenever it advances. Every topic is published reliable (any subscriber matches). DDS discovery "
        "follows ROS_DOMAIN_ID / ROS_AUTOMATIC_DISCOVERY_RANGE of the environment.",
    )
    play.add_argument(
        "bag",
        metavar="BAG",
        help="rosbag2 bag directory (with metadata.yaml), e.g. one written by `tractor-sim run --bag`",
    )
    play.add_argument(
        "--rate",
        type=float,
        default=1.0,
        metavar="X",
        help="playback speed: 1.0 = recorded (simulated) time paced to the wall clock, 2.0 = twice "
        "as fast, 0.5 = half speed, 0 = as fast as possible (default 1.0). A subscriber "
        "that cannot keep up with a burst (thousands of messages at rate 0) may miss some: the "
        "publishers keep the last 10 per topic",
    )
    play.add_argument(
        "--topics",
        nargs="+",
        action="extend",
        metavar="TOPIC",
        help="play only these recorded topics (repeatable; default: all). /clock is always "
        "published: recorded if the bag has it, else generated from the log time",
    )
    play.add_argument(
        "--wait-for-subscribers",
        type=int,
        default=0,
        metavar="N",
        help="before the first message, wait until every played topic (and /clock) has at least N "
        "matched subscribers, for at most --wait-timeout seconds, then play anyway "
        "(default 0: start at once)",
    )
    play.add_argument(
        "--network",
        action="store_true",
        help="leave ROS_AUTOMATIC_DISCOVERY_RANGE as it is (default: LOCALHOST, DDS stays on this machine)",
    )
    play.add_argument(
        "--wait-timeout",
        type=float,
        default=5.0,
        metavar="S",
        help="longest wait for --wait-for-subscribers, in seconds (default 5; DDS discovery of a "
        "new process takes up to ~3 s)",
    )
    play.set_defaults(func=cmd_play)
    return play


def _check_args(args) -> float:
    rate = args.rate
    if not (rate >= 0.0) or math.isinf(rate) or 0.0 < rate < 1e-6:
        raise ConfigError(f"expected a number >= 1e-6 (or 0 = as fast as possible), got {rate!r}", file="--rate")
    if args.wait_for_subscribers < 0:
        raise ConfigError(f"expected a count >= 0, got {args.wait_for_subscribers}", file="--wait-for-subscribers")
    if not (args.wait_timeout >= 0.0) or math.isinf(args.wait_timeout):
        raise ConfigError(f"expected a number of seconds >= 0, got {args.wait_timeout!r}", file="--wait-timeout")
    return rate


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split()) or type(exc).__name__
    return text if len(text) < 300 else text[:300] + " ..."


# ----------------------------------------------------------------------------- the bag
def message_class(msgtype: str):
    """The rclpy message class of a type name such as ``sensor_msgs/msg/JointState``."""
    try:
        from rosidl_runtime_py.utilities import get_message
    except ImportError:
        get_message = None
    if get_message is not None:
        return get_message(msgtype)
    parts = msgtype.split("/")
    if len(parts) == 2:  # "pkg/Name"
        parts = [parts[0], "msg", parts[1]]
    if len(parts) != 3 or not all(parts):
        raise ValueError(f"malformed message type name {msgtype!r} (expected pkg/msg/Name)")
    module = importlib.import_module(f"{parts[0]}.{parts[1]}")
    cls = getattr(module, parts[2])
    if not hasattr(type(cls), "_TYPE_SUPPORT") and not hasattr(cls, "_TYPE_SUPPORT"):
        raise ValueError(f"{msgtype} is not a ROS message class")
    return cls


class _Plan:
    """What to play: topics with their type name and class, the bag connections to read."""

    def __init__(self, reader, path: str, selected: list[str] | None):
        by_topic: dict[str, list] = {}
        for conn in reader.connections:
            by_topic.setdefault(conn.topic, []).append(conn)
        for topic, conns in by_topic.items():
            types = sorted({c.msgtype for c in conns})
            if len(types) > 1:
                raise ConfigError(
                    f"recorded with several message types ({', '.join(types)}); cannot play it", file=path, key=topic
                )
        if selected:
            unknown = [t for t in dict.fromkeys(selected) if t not in by_topic]
            if unknown:
                recorded = ", ".join(sorted(by_topic)) or "none"
                raise ConfigError(
                    f"topic {unknown[0]} is not in the bag (recorded: {recorded})", file=path, key="--topics"
                )
            names = [t for t in by_topic if t in set(selected) or t == CLOCK_TOPIC]
        else:
            names = list(by_topic)
        self.has_clock = CLOCK_TOPIC in by_topic
        self.types: dict[str, str] = {}
        self.classes: dict[str, object] = {}
        for topic in names:
            msgtype = by_topic[topic][0].msgtype
            try:
                self.classes[topic] = message_class(msgtype)
            except Exception as exc:
                raise ConfigError(
                    f"message type {msgtype} is not available in Python ({_one_line(exc)}); "
                    f"install its package or leave the topic out with --topics",
                    file=path,
                    key=topic,
                ) from None
            self.types[topic] = msgtype
        self.connections = [c for t in names for c in by_topic[t]]
        self.message_count = sum(getattr(c, "msgcount", 0) for c in self.connections)


# ----------------------------------------------------------------------------- signals
class _Signals:
    """SIGINT/SIGTERM set a flag that the play loop checks between messages and sleep slices."""

    def __init__(self):
        self.received: list[int] = []
        self._previous = {}

    def install(self) -> None:
        for sig in (signal.SIGINT, signal.SIGTERM):
            self._previous[sig] = signal.signal(sig, self._handler)

    def restore(self) -> None:
        for sig, handler in self._previous.items():
            signal.signal(sig, handler)
        self._previous.clear()

    def _handler(self, signum, _frame) -> None:
        self.received.append(signum)

    def check(self) -> None:
        if self.received:
            raise _Stopped(self.received[0])


class _Stopped(Exception):
    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


# ----------------------------------------------------------------------------- play
def cmd_play(args) -> int:
    """Play the bag ``args.bag``; returns the exit code (ConfigError for bad input)."""
    rate = _check_args(args)
    if not getattr(args, "network", False):  # DDS stays on this machine unless asked otherwise
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    from ..wire.bag import _open

    signals = _Signals()
    signals.install()  # before rclpy: a signal during start-up is not lost
    try:
        reader = _open(args.bag)
    except ConfigError as exc:  # some rosbags messages span several lines (YAML errors)
        text, prefix = str(exc), f"{exc.file}: " if exc.file else ""
        raise ConfigError(
            _one_line(text[len(prefix) :] if text.startswith(prefix) else text),
            file=exc.file if text.startswith(prefix) else None,
        ) from None
    try:
        plan = _Plan(reader, args.bag, args.topics)
        return _play(reader, plan, args, rate, signals)
    finally:
        reader.close()
        signals.restore()


def _qos_for(topic: str):
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    from . import codecs

    if _LOCKSTEP_TOPIC.match(topic):
        return codecs.stream_writer_qos()
    return QoSProfile(
        depth=100,
        reliability=ReliabilityPolicy.RELIABLE,
        history=HistoryPolicy.KEEP_LAST,
        durability=DurabilityPolicy.VOLATILE,
    )


def _play(reader, plan: _Plan, args, rate: float, signals: _Signals) -> int:
    import rclpy
    from rclpy.context import Context
    from rclpy.duration import Duration
    from rclpy.node import Node
    from rclpy.qos import ReliabilityPolicy
    from rclpy.signals import SignalHandlerOptions

    from . import codecs
    from .loop import raw_publisher

    stats = _Stats(rate)
    context = Context()
    try:
        rclpy.init(args=[], context=context, signal_handler_options=SignalHandlerOptions.NO)
    except Exception as exc:
        raise ConfigError(
            f"cannot start rclpy (check ROS_DOMAIN_ID, ROS_AUTOMATIC_DISCOVERY_RANGE): {_one_line(exc)}"
        ) from None
    node = None
    publishers = []
    code = 0
    try:
        node = Node(NODE_NAME, namespace=NODE_NAMESPACE, context=context)
        send = {}
        for topic, cls in plan.classes.items():
            try:
                pub = node.create_publisher(cls, topic, _qos_for(topic))
            except Exception as exc:
                raise ConfigError(
                    f"cannot publish this recorded topic: {_one_line(exc)}", file=args.bag, key=topic
                ) from None
            publishers.append(pub)
            send[topic] = raw_publisher(pub)
        clock_send = None
        if not plan.has_clock:
            pub = node.create_publisher(codecs.CLOCK_TYPE, CLOCK_TOPIC, _qos_for(CLOCK_TOPIC))
            publishers.append(pub)
            clock_send = raw_publisher(pub)
        signals.check()
        if args.wait_for_subscribers > 0:
            _wait_for_subscribers(publishers, args.wait_for_subscribers, args.wait_timeout, signals)
        _stream(reader, plan, args.bag, rate, send, clock_send, signals, stats)
        if stats.recorded and any(p.get_subscription_count() > 0 for p in publishers):
            _sleep(_LINGER_S, signals)
    except _Stopped as exc:
        code = 128 + exc.signum
        print(f"tractor-sim play: stopped by {exc}", file=sys.stderr)
    except ConfigError:
        code = EXIT_BAD_INPUT  # (raised on: the CLI says it in one line)
        raise
    except BaseException:
        code = EXIT_FAILED
        raise
    finally:
        # the playback is over and its code known: the middleware's teardown under the guards of
        # nodes.teardown (Fast DDS can hang deleting the participant: the process would spin for
        # ever); the summary of a playback goes out first, so a guard's exit does not lose it
        if code in (EXIT_OK, 128 + signal.SIGINT, 128 + signal.SIGTERM):
            print(stats.summary(args.bag, len(plan.classes)), flush=True)
        with guarded_teardown("tractor-sim play", code):
            if node is not None:
                for pub in publishers:  # reliable topics: let the subscribers have everything
                    if pub.qos_profile.reliability == ReliabilityPolicy.RELIABLE and not signals.received:
                        try:
                            pub.wait_for_all_acked(Duration(seconds=_ACK_TIMEOUT_S))
                        except Exception:
                            pass
                node.destroy_node()
            context.try_shutdown()
    return code


def _sleep(seconds: float, signals: _Signals) -> None:
    end = time.monotonic() + seconds
    while True:
        signals.check()
        left = end - time.monotonic()
        if left <= 0:
            return
        time.sleep(min(left, _SLEEP_SLICE_S))


def _wait_for_subscribers(publishers, count: int, timeout_s: float, signals: _Signals) -> None:
    deadline = time.monotonic() + timeout_s
    while True:
        short = [p for p in publishers if p.get_subscription_count() < count]
        if not short:
            _sleep(_SETTLE_S, signals)  # matching is per side: give the readers time to match us
            return
        if time.monotonic() >= deadline:
            names = ", ".join(f"{p.topic_name} ({p.get_subscription_count()})" for p in short[:5])
            print(
                f"tractor-sim play: warning: fewer than {count} subscriber(s) matched after {timeout_s:g} s on "
                f"{names}{' ...' if len(short) > 5 else ''}; playing anyway",
                file=sys.stderr,
            )
            return
        signals.check()
        time.sleep(0.01)


class _Stats:
    def __init__(self, rate: float):
        self.rate = rate
        self.recorded = 0
        self.generated_clock = 0
        self.first_ns = self.last_ns = None
        self.wall_first = self.wall_last = None

    def summary(self, path: str, topics: int) -> str:
        total = self.recorded + self.generated_clock
        requested = "as fast as possible" if self.rate == 0 else f"{self.rate:g}"
        parts = f"{self.recorded} recorded on {topics} topic{'s' if topics != 1 else ''}"
        if self.generated_clock:
            parts += f", {self.generated_clock} /clock generated"
        if total == 0 or self.first_ns is None:
            return f"tractor-sim play: {path}: published 0 messages (requested rate {requested})"
        span_s = (self.last_ns - self.first_ns) / NS_PER_S
        wall_s = self.wall_last - self.wall_first
        achieved = f"{span_s / wall_s:.3g}" if wall_s > 0 else "n/a"
        return (
            f"tractor-sim play: {path}: published {total} messages ({parts}) in {wall_s:.4g} s wall: "
            f"{span_s:.4g} s of recorded time, achieved rate {achieved} (requested {requested})"
        )


def _stream(
    reader, plan: _Plan, path: str, rate: float, send: dict, clock_send, signals: _Signals, stats: _Stats
) -> None:
    from . import codecs

    clock = time.monotonic
    sleep = time.sleep
    check = signals.check
    received = signals.received
    messages = reader.messages(connections=plan.connections)
    last_clock_ns = None
    first_ns = wall0 = None
    inv_rate = 1.0 / rate if rate > 0 else 0.0
    while True:
        try:
            conn, t_ns, data = next(messages)
        except StopIteration:
            break
        except Exception as exc:  # rosbags raises several types for damaged bags
            raise ConfigError(f"damaged bag: {_one_line(exc)}", file=path) from None
        if received:
            check()
        if first_ns is None:
            first_ns, wall0 = t_ns, clock()
            stats.first_ns, stats.wall_first = t_ns, wall0
        if inv_rate:
            target = wall0 + (t_ns - first_ns) / NS_PER_S * inv_rate
            while True:
                ahead = target - clock()
                if ahead <= 0:
                    break
                sleep(ahead if ahead < _SLEEP_SLICE_S else _SLEEP_SLICE_S)
                if received:
                    check()
        if clock_send is not None and (last_clock_ns is None or t_ns > last_clock_ns):
            if not 0 <= t_ns < _TIME_LIMIT_NS:
                raise ConfigError(f"log time {t_ns} ns out of the range of builtin_interfaces/Time", file=path)
            clock_send(codecs.encode_clock(*divmod(t_ns, NS_PER_S)))
            last_clock_ns = t_ns
            stats.generated_clock += 1
        send[conn.topic](data if type(data) is bytes else bytes(data))
        stats.recorded += 1
        if stats.last_ns is None or t_ns > stats.last_ns:
            stats.last_ns = t_ns
        stats.wall_last = clock()


# ----------------------------------------------------------------------------- stand-alone entry
def main(argv: list[str] | None = None) -> int:
    """``python -m tractor_sim_ros.nodes.player BAG [options]`` (the same as ``tractor-sim play``)."""
    parser = argparse.ArgumentParser(prog="tractor-sim")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    add_play_parser(sub)
    args = parser.parse_args(["play", *(sys.argv[1:] if argv is None else argv)])
    try:
        return cmd_play(args)
    except ConfigError as exc:
        print(f"tractor-sim: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
