"""The wire contract: every topic name, message type, QoS and the tick encoding, in one place.

Used by the nodes (participants, conductor, recorder, player, views), the controller helper
(``nodes.client``), the bag writer and reader (``wire.bag``) and the docs. It imports no rclpy:
QoS profiles are plain :class:`Qos` values turned into rclpy's by :func:`qos` where rclpy runs.

Topics (standard interfaces only, so every ROS tool reads them; doc/controllers.md):

* ``/clock`` — rosgraph_msgs/Clock: the tick t_k, published by the conductor;
* ``/tractor/<component>/state`` — sensor_msgs/JointState: a component's whole output vector;
  ``header.stamp`` = the simulated time the values are valid at, ``name`` = the signal names
  (SI units in the names), ``position`` = the float64 values (velocity and effort empty);
* ``/tractor/lockstep/bus`` — sensor_msgs/JointState: the bus of t_k the package's participants
  read, published by the conductor once it holds every state stamped t_k (their release of t_k:
  they read no /clock and no state topic); ``name`` = the outputs of every participant a package
  participant reads, ``header.frame_id`` = ``run_id=<id>``;
* ``/tractor/lockstep/ack/<participant>`` — rosgraph_msgs/Clock: t0 = "ready";
* ``/tractor/lockstep/initial`` — sensor_msgs/JointState, reliable + transient-local: the bus
  valid at t0, published once by the conductor; ``header.frame_id`` = ``run_id=<id>;params=<digest>``;
* ``/tractor/lockstep/wiring`` — diagnostic_msgs/DiagnosticStatus, reliable + transient-local:
  ``protocol``, ``step_s``, ``ticks``, the run (``run_id``, ``scenario``, ``conductor_pid``, ``host``,
  ``started_unix_s``, ``params_digest``), ``deadline_policy``, ``free_running`` and per participant
  ``<name>.outputs`` / ``<name>.inputs``;
* ``/tractor/lockstep/status`` — diagnostic_msgs/DiagnosticStatus: run events (``done``,
  ``error``) with the reporting node, the ``run_id`` and a one-line message;
* ``/tractor/lockstep/held/<participant>`` — sensor_msgs/JointState (deadline policy ``hold``):
  the command of a free-running participant the conductor holds over [t_k, t_k + H), stamped t_k;
* the standard views (``nodes.views``): ``/tractor/odom``, ``/tractor/joint_states``,
  ``/tractor/wrench/<place>``, ``/diagnostics``.

Simulated time is an integer tick count: t_k = k * H. Stamps carry k * H in integer nanoseconds
(``builtin_interfaces/Time``) and are mapped back to k, never compared as floats.
"""

from __future__ import annotations

from dataclasses import dataclass

#: Version of the lockstep protocol, in the wiring message (clients check it). 3: run ids, the
#: parameter digest, the deadline policy and the held topics.
PROTOCOL_VERSION = "3"

NS_PER_S = 1_000_000_000
NAMESPACE = "/tractor"
CLOCK_TOPIC = "/clock"
STATUS_TOPIC = f"{NAMESPACE}/lockstep/status"
INITIAL_TOPIC = f"{NAMESPACE}/lockstep/initial"
WIRING_TOPIC = f"{NAMESPACE}/lockstep/wiring"
#: The relayed bus (module doc): one message a tick from the conductor to the package's participants.
BUS_TOPIC = f"{NAMESPACE}/lockstep/bus"


def held_topic(participant: str) -> str:
    """Where the conductor publishes a free-running participant's held command (policy hold)."""
    return f"{NAMESPACE}/lockstep/held/{participant}"


STATE_TYPE = "sensor_msgs/msg/JointState"
CLOCK_TYPE = "rosgraph_msgs/msg/Clock"
ACK_TYPE = "rosgraph_msgs/msg/Clock"
STATUS_TYPE = "diagnostic_msgs/msg/DiagnosticStatus"
INITIAL_TYPE = STATE_TYPE
WIRING_TYPE = STATUS_TYPE


def state_topic(component: str) -> str:
    return f"{NAMESPACE}/{component}/state"


def ack_topic(participant: str) -> str:
    return f"{NAMESPACE}/lockstep/ack/{participant}"


@dataclass(frozen=True)
class Qos:
    """A QoS profile as data: ``reliability`` best_effort/reliable, ``durability``
    volatile/transient_local, keep-last ``depth``."""

    reliability: str
    durability: str = "volatile"
    depth: int = 10


#: State and /clock *readers* inside the lockstep: best effort, keep-last 10 (the sensor-data /
#: ClockQoS convention). Measured on 2 cores, separate processes: reliable 944 ticks/s, best
#: effort 1,267 ticks/s (the reliable protocol's heartbeat/ACKNACK traffic costs more CPU than the
#: data). A lost message is recovered, not ignored: after a silence the conductor re-publishes the
#: current tick and every participant answers a repeated tick by re-sending its last two states.
LOCKSTEP = Qos("best_effort")
#: What the state and /clock *writers* offer: reliable keep-last 10, so a default subscriber of
#: any tool (reliable) matches as well as a best-effort one. Overridable per topic with the
#: standard ``qos_overrides.<topic>.publisher.{reliability,depth,history}`` parameters.
STREAM_WRITER = Qos("reliable")
#: Acknowledgements (the t0 "ready" handshake; optional per-tick acks of external nodes).
ACK = Qos("reliable")
#: The t0 bus and the wiring: kept for nodes that start after the conductor published them.
LATCHED = Qos("reliable", "transient_local", depth=1)
#: Run events.
STATUS = Qos("reliable", depth=50)
#: The standard views (odometry, joints, wrenches, diagnostics, markers, IMU).
VIEWS = Qos("reliable")
#: /tf: what tf2's listener asks for (reliable, volatile, keep last 100).
TF = Qos("reliable", depth=100)


def qos(spec: Qos):
    """The rclpy QoSProfile of a spec (a fresh object each call: overrides mutate profiles)."""
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        depth=spec.depth,
        history=HistoryPolicy.KEEP_LAST,
        reliability=ReliabilityPolicy.RELIABLE if spec.reliability == "reliable" else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL
        if spec.durability == "transient_local"
        else DurabilityPolicy.VOLATILE,
    )


_TIME_LIMIT_NS = (2**31 - 1) * NS_PER_S


class TickTime:
    """Tick index k <-> stamp (sec, nanosec) of k * H, in integer nanoseconds."""

    def __init__(self, step_s: float):
        self.step_ns = int(round(step_s * NS_PER_S))
        if self.step_ns <= 0 or abs(self.step_ns - step_s * NS_PER_S) > 1e-3:
            raise ValueError(f"step {step_s!r} s is not a whole number of nanoseconds")

    def stamp(self, k: int) -> tuple[int, int]:
        ns = k * self.step_ns
        if not 0 <= ns < _TIME_LIMIT_NS:
            raise ValueError(f"tick {k} out of the range of builtin_interfaces/Time")
        return divmod(ns, NS_PER_S)

    def index(self, sec: int, nanosec: int) -> int:
        """The tick of a stamp; -1 if the stamp is not a tick (never a valid index)."""
        k, rest = divmod(sec * NS_PER_S + nanosec, self.step_ns)
        return k if rest == 0 else -1


# ----------------------------------------------------------------------------- run status
STATUS_DONE = "done"
STATUS_ERROR = "error"

# ----------------------------------------------------------------------------- the standard views
ODOM_TOPIC = f"{NAMESPACE}/odom"
JOINTS_TOPIC = f"{NAMESPACE}/joint_states"
DIAGNOSTICS_TOPIC = "/diagnostics"
ODOM_TYPE = "nav_msgs/msg/Odometry"
WRENCH_TYPE = "geometry_msgs/msg/WrenchStamped"
DIAGNOSTICS_TYPE = "diagnostic_msgs/msg/DiagnosticArray"


def wrench_topic(place: str) -> str:
    return f"{NAMESPACE}/wrench/{place}"
