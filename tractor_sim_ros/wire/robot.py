"""The robot as robot tools see it, from the views the plant declares (:mod:`cosim.views`): its
URDF, its TF tree, its IMUs and a marker model, as CDR messages (``rosbags``' serializer, so no
rclpy is needed: the bag writer uses the same bytes the conductor publishes live). Nothing here
knows the plant: a plug-in plant that declares a :class:`cosim.views.RobotDescription` gets the
same topics.

Topics (standard types; docs/reference/topics.md, docs/how-to/ros.md "Standard views"):

* ``/robot_description`` — std_msgs/String, latched: the URDF;
* ``/tf_static`` — tf2_msgs/TFMessage, latched: the fixed joints, stamped t0;
* ``/tf`` — tf2_msgs/TFMessage at the views rate: every transform of the tree that is not fixed;
* ``/<ns>/<name>/imu`` — sensor_msgs/Imu, one per declared :class:`cosim.views.ImuView`: the
  specific force in the IMU's frame [m/s^2] and its orientation in the root; angular velocity not
  measured (covariance[0] = -1, REP 145);
* ``/<ns>/markers`` — visualization_msgs/MarkerArray in the root: the declared visuals where TF
  puts them, for a 3-D panel without TF.

Joint positions declared as integrals (spins: wheels, shafts) are integrated from the speeds on the
bus at the views rate (``every_ticks * H``, rectangle rule): for display, like the joint states.
"""

from __future__ import annotations

from ..cosim.views import Views, compose, placed_visuals
from . import NAMESPACE

TF_TOPIC, TF_STATIC_TOPIC = "/tf", "/tf_static"
DESCRIPTION_TOPIC = "/robot_description"
MARKERS_TOPIC = f"{NAMESPACE}/markers"
TF_TYPE = "tf2_msgs/msg/TFMessage"
STRING_TYPE = "std_msgs/msg/String"
IMU_TYPE = "sensor_msgs/msg/Imu"
MARKERS_TYPE = "visualization_msgs/msg/MarkerArray"
#: The latched topics (transient-local: a tool that starts late still gets them).
LATCHED_TOPICS = (DESCRIPTION_TOPIC, TF_STATIC_TOPIC)
_NAN = float("nan")


def imu_topic(name: str) -> str:
    """The topic of the IMU ``name`` (``/tractor/cabin/imu``)."""
    return f"{NAMESPACE}/{name}/imu"


def robot_topics(views: Views) -> dict[str, str]:
    """The robot topics of a run with these views, with their message types (none without a robot)."""
    if views.robot is None:
        return {}
    out = {DESCRIPTION_TOPIC: STRING_TYPE, TF_STATIC_TOPIC: TF_TYPE, TF_TOPIC: TF_TYPE, MARKERS_TOPIC: MARKERS_TYPE}
    for imu in views.imus:
        out[imu_topic(imu.name)] = IMU_TYPE
    return out


class RobotViews:
    """The robot topics' messages of one run (module doc) and the joints' state. ``every_ticks``
    (> 0) and ``step_s`` set the views rate; :meth:`latched` gives the t0 messages, :meth:`at` those
    of a views tick. ValueError for views without a robot (:func:`robot_views_or_none`)."""

    def __init__(self, views: Views, every_ticks: int, step_s: float):
        from .typestore import TYPESTORE  # not .bag: the bag reader and writer are a recorder's

        if views.robot is None:
            raise ValueError(views.robot_note or "the plant declares no robot")
        self.views = views
        self.description = views.robot
        self.types = TYPESTORE.types
        self.serialize = TYPESTORE.serialize_cdr
        self.every = every_ticks
        self.dt = every_ticks * step_s
        self.urdf = self.description.urdf
        self.topics = robot_topics(views)
        self.joints = views.joints
        #: the integrated joints' positions [m or rad] (spins)
        self.angles = {j.name: 0.0 for j in self.joints if j.integrate}
        self._integrated = tuple((j.name, j.velocity) for j in self.joints if j.integrate and j.velocity)
        self.fixed = self.description.fixed
        self._marker_parts = None  # the markers' constant parts (_markers)
        self.last_poses: dict = {}  # every frame's pose at the last views tick (at)

    # ------------------------------------------------------------------ state
    def advance(self, bus: dict) -> None:
        """One views step of the integrated joints (rectangle rule at the views rate)."""
        g = bus.get
        for name, signal in self._integrated:
            self.angles[name] += g(signal, 0.0) * self.dt

    def joint_positions(self, bus: dict) -> dict[str, float]:
        """Every moving joint's position [m or rad] (the /joint_states names, in order): its bus
        signal (0 where the bus lacks it) or its integrated angle."""
        g = bus.get
        angles = self.angles
        return {
            j.name: float(angles[j.name]) if j.integrate else float(g(j.position, 0.0)) if j.position else 0.0
            for j in self.joints
        }

    def joint_rates(self, bus: dict) -> tuple[list[float], list[float]]:
        """Every moving joint's velocity and effort (NaN where it has none), in the order of
        :meth:`joint_positions`."""
        g = bus.get
        vel = [float(g(j.velocity, _NAN)) if j.velocity else _NAN for j in self.joints]
        eff = [float(j.effort(bus)) if j.effort is not None else _NAN for j in self.joints]
        return vel, eff

    def tree(self, bus: dict):
        """Every transform of the TF tree at ``bus`` (cosim.views.Transform tuples)."""
        return self.description.transforms(bus, self.joint_positions(bus))

    def poses(self, tree) -> dict:
        """Every frame's pose in the root (cosim.views.compose)."""
        return compose(tree, self.description.root)

    # ------------------------------------------------------------------ messages
    def _stamp(self, t_ns: int, frame: str):
        t = self.types
        sec, nanosec = divmod(int(t_ns), 1_000_000_000)
        return t["std_msgs/msg/Header"](
            stamp=t["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec), frame_id=frame
        )

    def _tf(self, transforms, t_ns: int) -> bytes:
        t = self.types
        out = []
        for parent, child, p, q in transforms:
            out.append(
                t["geometry_msgs/msg/TransformStamped"](
                    header=self._stamp(t_ns, parent),
                    child_frame_id=child,
                    transform=t["geometry_msgs/msg/Transform"](
                        translation=t["geometry_msgs/msg/Vector3"](x=p[0], y=p[1], z=p[2]),
                        rotation=t["geometry_msgs/msg/Quaternion"](x=q[1], y=q[2], z=q[3], w=q[0]),
                    ),
                )
            )
        return bytes(self.serialize(t[TF_TYPE](transforms=out), TF_TYPE))

    def latched(self, bus0: dict) -> list[tuple[str, str, int, bytes]]:
        """(topic, type, log time [ns], CDR) of the URDF and the static transforms, at t0."""
        static = [tr for tr in self.tree(bus0) if tr[1] in self.fixed]
        return [
            (
                DESCRIPTION_TOPIC,
                STRING_TYPE,
                0,
                bytes(self.serialize(self.types[STRING_TYPE](data=self.urdf), STRING_TYPE)),
            ),
            (TF_STATIC_TOPIC, TF_TYPE, 0, self._tf(static, 0)),
        ]

    def at(
        self, k: int, t_ns: int, bus: dict, advance: bool = True, skip: frozenset[str] = frozenset()
    ) -> list[tuple[str, str, int, bytes]]:
        """(topic, type, log time [ns], CDR) of tick k's /tf, markers and IMUs (empty off the views
        rate). ``advance``: integrate the spin angles first (once per views tick); ``skip``: topics
        nobody takes (not built: /tf without tf2_msgs and without a bag costs about a quarter of a
        views tick). The frames' poses stay in ``last_poses``."""
        if self.every <= 0 or k % self.every:
            return []
        if advance and k > 0:
            self.advance(bus)
        tree = self.tree(bus)
        poses = self.last_poses = self.poses(tree)
        out = []
        if TF_TOPIC not in skip:
            dynamic = [tr for tr in tree if tr[1] not in self.fixed]
            out.append((TF_TOPIC, TF_TYPE, t_ns, self._tf(dynamic, t_ns)))
        if MARKERS_TOPIC not in skip:
            out.append((MARKERS_TOPIC, MARKERS_TYPE, t_ns, self._markers(poses, t_ns)))
        for imu in self.views.imus:
            topic = imu_topic(imu.name)
            if topic not in skip:
                out.append((topic, IMU_TYPE, t_ns, self._imu(imu, bus, poses, t_ns)))
        return out

    def _markers(self, poses, t_ns: int) -> bytes:
        t = self.types
        marker_t = t["visualization_msgs/msg/Marker"]
        markers = []
        # one header for every marker of the tick, and the constant empty parts built once (the
        # serialiser only reads them): the markers were most of a views tick's cost
        header = self._stamp(t_ns, self.description.root)
        if self._marker_parts is None:
            self._marker_parts = (
                t["builtin_interfaces/msg/Duration"](sec=0, nanosec=0),
                t["sensor_msgs/msg/CompressedImage"](header=self._stamp(0, ""), format="", data=_empty_bytes()),
                t["visualization_msgs/msg/MeshFile"](filename="", data=_empty_bytes()),
            )
        lifetime, texture, mesh_file = self._marker_parts
        for i, (v, p, q) in enumerate(placed_visuals(self.description.visuals, poses)):
            box = v.shape == "box"
            size = v.size
            scale = size if box else (2.0 * size[0], 2.0 * size[0], size[1])
            rgba = v.rgba
            markers.append(
                marker_t(
                    header=header,
                    ns=self.views.name,
                    id=i,
                    type=marker_t.CUBE if box else marker_t.CYLINDER,
                    action=marker_t.ADD,
                    pose=t["geometry_msgs/msg/Pose"](
                        position=t["geometry_msgs/msg/Point"](x=p[0], y=p[1], z=p[2]),
                        orientation=t["geometry_msgs/msg/Quaternion"](x=q[1], y=q[2], z=q[3], w=q[0]),
                    ),
                    scale=t["geometry_msgs/msg/Vector3"](x=scale[0], y=scale[1], z=scale[2]),
                    color=t["std_msgs/msg/ColorRGBA"](r=rgba[0], g=rgba[1], b=rgba[2], a=rgba[3]),
                    lifetime=lifetime,
                    frame_locked=False,
                    points=[],
                    colors=[],
                    texture_resource="",
                    texture=texture,
                    uv_coordinates=[],
                    text="",
                    mesh_resource="",
                    mesh_file=mesh_file,
                    mesh_use_embedded_materials=False,
                )
            )
        return bytes(self.serialize(t[MARKERS_TYPE](markers=markers), MARKERS_TYPE))

    def _imu(self, imu, bus: dict, poses, t_ns: int) -> bytes:
        """A declared IMU's reading (cosim.views.ImuView) as sensor_msgs/Imu."""
        import numpy as np

        t = self.types
        q, a = imu.reading(bus, poses)
        unknown = np.zeros(9)
        unknown[0] = -1.0
        msg = t[IMU_TYPE](
            header=self._stamp(t_ns, imu.frame),
            orientation=t["geometry_msgs/msg/Quaternion"](x=q[1], y=q[2], z=q[3], w=q[0]),
            orientation_covariance=np.zeros(9),
            angular_velocity=t["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0),
            angular_velocity_covariance=unknown,
            linear_acceleration=t["geometry_msgs/msg/Vector3"](x=a[0], y=a[1], z=a[2]),
            linear_acceleration_covariance=np.zeros(9),
        )
        return bytes(self.serialize(msg, IMU_TYPE))


def robot_views_or_none(views: Views, every_ticks: int, step_s: float) -> RobotViews | None:
    """The run's robot views at ``every_ticks``, or None for views without a robot model (a plant
    that declares none, a parameter file without its layout) or without a rate (0)."""
    if views.robot is None or every_ticks <= 0:
        return None
    return RobotViews(views, every_ticks, step_s)


def run_robot_views(scenario, every_ticks: int) -> RobotViews | None:
    """:func:`robot_views_or_none` of a scenario's declared views (cosim.views.declared_views)."""
    from ..cosim.views import declared_views

    return robot_views_or_none(declared_views(scenario), every_ticks, scenario.step_s)


def _empty_bytes():
    import numpy as np

    return np.zeros(0, dtype=np.uint8)
