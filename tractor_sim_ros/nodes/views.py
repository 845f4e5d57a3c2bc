"""Standard views of the run for the usual ROS tools (RViz, PlotJuggler, Foxglove, rqt), published
by the conductor from the bus it already holds, every ``every_ticks`` ticks (the ``views_rate_hz``
run parameter on whole ticks, cosim.views.views_every_ticks; 0: none). What they show is declared
by the plant (cosim.views: ``Plant(views=...)`` and ``Component.views``); nothing here knows it:

* ``/tractor/odom`` — nav_msgs/Odometry of the declared :class:`cosim.views.OdometryView`;
* ``/tractor/joint_states`` — sensor_msgs/JointState with the declared moving joints
  (:class:`cosim.views.JointView`: position [m or rad], velocity, effort; NaN where a joint has
  no velocity or effort) — what robot_state_publisher takes;
* ``/tractor/wrench/<name>`` — geometry_msgs/WrenchStamped of each declared
  :class:`cosim.views.WrenchView`, in its frame, about the frame's origin;
* ``/diagnostics`` — diagnostic_msgs/DiagnosticArray: the declared statuses, then the lockstep's
  health (late ticks);
* the robot topics (wire.robot): ``/robot_description``, ``/tf_static``, ``/tf``,
  ``/tractor/markers`` and the declared IMUs. ``/tf`` and ``/tf_static`` are published live
  where ``tf2_msgs`` is importable (a ROS workspace; the PyPI wheels lack it) and recorded in
  every bag regardless (the recorder gets the same bytes).

The joint states and wrenches need the robot's frames: without a robot model (``Views.robot``
None) only the odometry and the diagnostics go out. The lockstep's own state topics stay the fast
path; these are extra (reliable) publishers.
"""

from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import WrenchStamped
from nav_msgs.msg import Odometry
from rclpy.serialization import serialize_message
from sensor_msgs.msg import Imu, JointState
from std_msgs.msg import String
from visualization_msgs.msg import MarkerArray

from .. import wire
from ..cosim.views import Views, conjugate, declared_views, rotate
from ..wire import robot
from ..wire.robot import RobotViews
from .rcl_fast import raw_publisher

VIEW_QOS = wire.qos(wire.VIEWS)
#: The message class of each view type (the publishers here, the recorder's subscriptions).
VIEW_TYPES = {
    wire.ODOM_TYPE: Odometry,
    wire.STATE_TYPE: JointState,
    wire.DIAGNOSTICS_TYPE: DiagnosticArray,
    wire.WRENCH_TYPE: WrenchStamped,
}


def _tf_message_class():
    try:
        from tf2_msgs.msg import TFMessage

        return TFMessage
    except ImportError:  # the PyPI wheels have no tf2_msgs: the bag still gets /tf
        return None


class StandardViews:
    """The publishers and the message building (module doc). ``sink(topic, msgtype, t_ns, cdr)``
    also receives every robot-topic message (a recorder in this process)."""

    def __init__(self, node, scenario, every_ticks: int, step_s: float, bus0=None, views: Views | None = None):
        """``views``: the run's declared views (cosim.views.declared_views of ``scenario`` if None;
        the declarations say what each view needs); every ``every_ticks`` ticks of ``step_s`` [s]."""
        if views is None:
            views = declared_views(scenario)
        self.every = every_ticks
        self.h = step_s
        self.declared = views
        self.sinks = []
        self.pubs = {}
        self.types = view_topics(views)
        for topic, msgtype in self.types.items():
            self.pubs[topic] = node.create_publisher(VIEW_TYPES[msgtype], topic, VIEW_QOS)
        self.robot = None
        self.robot_error = ""
        if views.robot is not None:
            self.robot = RobotViews(views, every_ticks, step_s)
        else:  # a plant without a robot model
            self.robot_error = views.robot_note or "the plant declares no robot model"
            node.get_logger().warning(f"views without /tf and /robot_description ({self.robot_error})")
        self.robot_pubs = {}
        self.robot_publishers = {}  # the rclpy publishers behind robot_pubs (their subscription counts)
        self.latched_messages = []
        if self.robot is not None:
            classes = {
                robot.STRING_TYPE: String,
                robot.IMU_TYPE: Imu,
                robot.MARKERS_TYPE: MarkerArray,
                robot.TF_TYPE: _tf_message_class(),
            }
            for topic, msgtype in self.robot.topics.items():
                cls = classes[msgtype]
                if cls is None:
                    if topic == robot.TF_TOPIC:  # said, never silently missing (issue 30 item 8)
                        node.get_logger().info(
                            "no live /tf and /tf_static: tf2_msgs is not importable (the PyPI wheels lack it); "
                            "they are in the bag (--bag). For live /tf, source a ROS 2 Jazzy installation "
                            "(apt: ros-jazzy-tf2-msgs) before starting; docs/how-to/ros.md"
                        )
                    continue
                qos = wire.qos(wire.LATCHED) if topic in robot.LATCHED_TOPICS else VIEW_QOS
                if topic == robot.TF_TOPIC:
                    qos = wire.qos(wire.TF)
                pub = node.create_publisher(cls, topic, qos)
                self.robot_pubs[topic] = raw_publisher(pub)
                self.robot_publishers[topic] = pub
            self.latched_messages = self.robot.latched(bus0 or {})
            self._send(self.latched_messages)
        self.unpublished = frozenset(t for t in (self.robot.topics if self.robot else ()) if t not in self.robot_pubs)
        #: the topics a views tick may send (the latched robot topics go out once, at the start)
        self.tick_topics = frozenset(self.pubs).union(
            t for t in (self.robot.topics if self.robot else ()) if t not in robot.LATCHED_TOPICS
        )

    def attach(self, sink) -> None:
        """A recorder in this process: the latched robot messages now, every later view and robot
        message as it goes out."""
        for m in self.latched_messages:
            sink(*m)
        self.sinks.append(sink)

    def _send(self, messages) -> None:
        for topic, msgtype, t_ns, data in messages:
            pub = self.robot_pubs.get(topic)
            if pub is not None:
                pub(data)
            for sink in self.sinks:
                sink(topic, msgtype, t_ns, data)

    def _put(self, topic: str, msg, t_ns: int) -> None:
        """Publish a view; a recorder in this process gets its bytes at once (CDR normalised by
        rosbags, as the bag stores every message it writes itself)."""
        self.pubs[topic].publish(msg)
        if self.sinks:
            from ..wire.typestore import TYPESTORE  # here: only where a recorder shares the process

            msgtype = self.types[topic]
            data = bytes(TYPESTORE.serialize_cdr(TYPESTORE.deserialize_cdr(serialize_message(msg), msgtype), msgtype))
            for sink in self.sinks:
                sink(topic, msgtype, t_ns, data)

    @staticmethod
    def _stamp(msg, t_ns: int, frame: str) -> None:
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(t_ns, 1_000_000_000)
        msg.header.frame_id = frame

    def publish(self, k: int, t_ns: int, bus: dict[str, float], late_ticks: int) -> None:
        """The views of tick k (stamped t_ns), when k is on the views' rate."""
        if self.every <= 0 or k % self.every:
            return
        declared = self.declared
        idle = self._idle()
        if self.tick_topics <= idle:  # nobody takes a view: nothing built, the spin angles advance
            if self.robot is not None and k > 0:
                self.robot.advance(bus)  # (what robot.at does first)
            return
        if declared.odometry is not None and wire.ODOM_TOPIC not in idle:
            self._put(wire.ODOM_TOPIC, self._odometry(declared.odometry, bus, t_ns), t_ns)
        if self.robot is None:
            if wire.DIAGNOSTICS_TOPIC not in idle:
                self._put(wire.DIAGNOSTICS_TOPIC, self._diagnostics(bus, t_ns, k, late_ticks), t_ns)
            return
        # the spin angles advance at every views tick, whoever listens; a message nobody takes is not built
        robot_messages = self.robot.at(k, t_ns, bus, skip=idle)
        poses = self.robot.last_poses  # the tree at() composed, for this bus and these angles
        if wire.JOINTS_TOPIC not in idle:
            self._put(wire.JOINTS_TOPIC, self._joints(bus, t_ns), t_ns)
        for w in declared.wrenches:
            topic = wire.wrench_topic(w.name)
            if topic not in idle:
                self._put(topic, self._wrench(w.frame, poses, *w.wrench(bus, poses), t_ns), t_ns)
        if wire.DIAGNOSTICS_TOPIC not in idle:
            self._put(wire.DIAGNOSTICS_TOPIC, self._diagnostics(bus, t_ns, k, late_ticks), t_ns)
        self._send(robot_messages)

    def _idle(self) -> frozenset[str]:
        """The view and robot topics nobody takes now: none with a recorder in this process (it
        takes every one); else each without a live publisher (/tf without tf2_msgs) or without a
        subscription (a publisher's count of matched subscriptions, asked at every views tick, so a
        tool that joins gets the next views tick)."""
        if self.sinks:
            return frozenset()
        idle = [t for t, p in self.pubs.items() if not p.get_subscription_count()]
        idle += [t for t, p in self.robot_publishers.items() if not p.get_subscription_count()]
        return self.unpublished.union(idle)

    def _odometry(self, view, bus, t_ns: int) -> Odometry:
        """The declared pose of ``view.child`` in ``view.frame`` and its twist in ``view.child``."""
        odom = Odometry()
        self._stamp(odom, t_ns, view.frame)
        odom.child_frame_id = view.child
        (px, py, pz), (qw, qx, qy, qz) = view.pose(bus)
        (vx, vy, vz), (wx, wy, wz) = view.twist(bus)
        p, q = odom.pose.pose.position, odom.pose.pose.orientation
        p.x, p.y, p.z = px, py, pz
        q.w, q.x, q.y, q.z = qw, qx, qy, qz
        v, a = odom.twist.twist.linear, odom.twist.twist.angular
        v.x, v.y, v.z = vx, vy, vz
        a.x, a.y, a.z = wx, wy, wz
        return odom

    def _joints(self, bus, t_ns: int) -> JointState:
        """The declared moving joints: positions, and velocity and effort where the bus has them."""
        q = self.robot.joint_positions(bus)
        vel, eff = self.robot.joint_rates(bus)
        joints = JointState()
        self._stamp(joints, t_ns, "")
        joints.name = list(q)
        joints.position = list(q.values())
        joints.velocity = vel
        joints.effort = eff
        return joints

    def _wrench(self, frame, poses, force, torque, t_ns: int) -> WrenchStamped:
        """A force [N] and moment [N m] given in the root's axes, turned into ``frame``'s."""
        inverse = conjugate(poses[frame][1])
        w = WrenchStamped()
        self._stamp(w, t_ns, frame)
        f, t = w.wrench.force, w.wrench.torque
        f.x, f.y, f.z = rotate(inverse, force)
        t.x, t.y, t.z = rotate(inverse, torque)
        return w

    def _diagnostics(self, bus, t_ns: int, k: int, late_ticks: int) -> DiagnosticArray:
        """The declared statuses (cosim.views.DiagnosticView), then the lockstep's."""
        arr = DiagnosticArray()
        self._stamp(arr, t_ns, "")
        prefix = self.declared.name or "plant"

        def status(name, level, message, values):
            s = DiagnosticStatus(
                level=bytes([level]), name=f"{prefix}: {name}", message=message, hardware_id="tractor_sim_ros"
            )
            s.values = [
                KeyValue(key=key, value=f"{value:.6g}" if isinstance(value, float) else str(value))
                for key, value in values
            ]
            return s

        out = [status(d.name, *d.status(bus)) for d in self.declared.diagnostics]
        out.append(
            status(
                "lockstep",
                1 if late_ticks else 0,  # WARN, OK
                f"{late_ticks} late ticks" if late_ticks else "ok",
                [("tick", k), ("sim_time_s", k * self.h)],
            )
        )
        arr.status = out
        return arr


def view_topics(views: Views) -> dict[str, str]:
    """The view topics of a run with these declared views, with their message types: the
    odometry, the joint states, the diagnostics, then each wrench."""
    out = {}
    if views.odometry is not None:
        out[wire.ODOM_TOPIC] = wire.ODOM_TYPE
    out[wire.JOINTS_TOPIC] = wire.STATE_TYPE
    out[wire.DIAGNOSTICS_TOPIC] = wire.DIAGNOSTICS_TYPE
    for w in views.wrenches:
        out[wire.wrench_topic(w.name)] = wire.WRENCH_TYPE
    return out
