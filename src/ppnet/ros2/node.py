"""The ROS 2 node ``ppnet_planner`` (``ppnet ros2``): rclpy around :class:`ppnet.ros2.planning.MapPlanner`.

Subscribes ``/map`` (``nav_msgs/OccupancyGrid``; reliable, transient local, as map_server
publishes it), ``/initialpose`` (``geometry_msgs/PoseWithCovarianceStamped``) and ``/goal_pose``
(``geometry_msgs/PoseStamped``); serves ``/ppnet_planner/make_plan`` (``nav_msgs/srv/GetPlan``);
publishes every answer on ``/plan`` (``nav_msgs/Path``, the map's frame, one pose per vertex facing
along the path; empty when there is no path) and its figures on ``/ppnet_planner/info``
(``std_msgs/String``, JSON). Parameters: the fields of :class:`ppnet.ros2.planning.NodeSettings`.

This is the only module of ppnet that imports rclpy; it runs everything on one executor thread.
"""

from __future__ import annotations

import array
import time

import numpy as np

from ppnet.planners.base import NO_PATH
from ppnet.ros2.convert import GridMessage, float32_decimal, path_poses, quaternion_from_yaw
from ppnet.ros2.planning import MapPlanner, NodeSettings

NODE_NAME = "ppnet_planner"
DEFAULT_FRAME = "map"  # the frame of a map message whose header names none
PARAMETERS = tuple(NodeSettings.__dataclass_fields__)  # clearance, planner, model, time_limit, occupied_thresh


def require_ros() -> None:
    """ValueError (one line) when rclpy or the message packages are missing."""
    try:
        import rclpy  # noqa: F401
        from geometry_msgs.msg import PoseStamped  # noqa: F401
        from nav_msgs.srv import GetPlan  # noqa: F401
        from std_msgs.msg import String  # noqa: F401
    except ImportError as e:
        raise ValueError(f"the ROS 2 Python packages are not installed (cannot import {e.name or e}); "
                         f"install them with: pip install 'ppnet[ros2]'") from None


def _param_value(name: str, value):
    """A parameter's value as the settings field takes it (ValueError for a wrong type)."""
    if name in ("clearance", "time_limit"):
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise ValueError(f"parameter {name!r} must be a number, got {value!r}")
        return float(value)
    if name == "occupied_thresh":
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(f"parameter {name!r} must be an integer, got {value!r}")
        return value
    if not isinstance(value, str):
        raise ValueError(f"parameter {name!r} must be a string, got {value!r}")
    return value


def grid_message(msg) -> GridMessage:
    """The :class:`GridMessage` of a ``nav_msgs/OccupancyGrid`` (no copy of its cells)."""
    info, o = msg.info, msg.info.origin
    data = np.frombuffer(msg.data, dtype=np.int8) if isinstance(msg.data, array.array) else np.asarray(msg.data)
    return GridMessage(msg.header.frame_id or DEFAULT_FRAME, float32_decimal(info.resolution),
                       (o.position.x, o.position.y), (o.orientation.x, o.orientation.y, o.orientation.z,
                                                      o.orientation.w),
                       int(info.width), int(info.height), data)


def occupancy_grid(gm: GridMessage, stamp=None):
    """A ``nav_msgs/OccupancyGrid`` of a :class:`GridMessage` (tests, the benchmark, scripts)."""
    from nav_msgs.msg import OccupancyGrid

    msg = OccupancyGrid()
    msg.header.frame_id = gm.frame_id
    if stamp is not None:
        msg.header.stamp = stamp
    msg.info.resolution = float(gm.resolution)
    msg.info.width, msg.info.height = int(gm.width), int(gm.height)
    msg.info.origin.position.x, msg.info.origin.position.y = (float(v) for v in gm.origin_xy)
    q = msg.info.origin.orientation
    q.x, q.y, q.z, q.w = (float(v) for v in gm.origin_quaternion)
    msg.data = array.array("b", np.asarray(gm.data, dtype=np.int8).tobytes())
    return msg


def path_message(xy, frame_id: str, stamp):
    """A ``nav_msgs/Path`` through the (k, 2) map-frame vertices ``xy``, each pose facing along the path."""
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Path

    msg = Path()
    msg.header.frame_id = frame_id
    msg.header.stamp = stamp
    poses = []
    for x, y, yaw in path_poses(xy):
        ps = PoseStamped()
        ps.header = msg.header
        ps.pose.position.x, ps.pose.position.y = float(x), float(y)
        q = ps.pose.orientation
        q.x, q.y, q.z, q.w = quaternion_from_yaw(float(yaw))
        poses.append(ps)
    msg.poses = poses
    return msg


def path_xy(msg) -> np.ndarray:
    """(k, 2) positions of a ``nav_msgs/Path``'s poses."""
    return np.array([[p.pose.position.x, p.pose.position.y] for p in msg.poses], dtype=np.float64).reshape(-1, 2)


def _guarded(method):
    """A callback that logs an unexpected exception as one error line instead of ending the node."""
    import functools

    @functools.wraps(method)
    def run(self, *args):
        try:
            return method(self, *args)
        except Exception as e:  # noqa: BLE001 - the node keeps serving
            self.get_logger().error(f"{method.__name__}: {type(e).__name__}: {e}")
            return args[-1] if method.__name__ == "_on_make_plan" else None  # the (empty) service response

    return run


def make_node():
    """The node (rclpy must be initialised). ValueError for bad parameters given at start."""
    from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
    from nav_msgs.msg import OccupancyGrid, Path
    from nav_msgs.srv import GetPlan
    from rcl_interfaces.msg import ParameterDescriptor, SetParametersResult
    from rclpy.node import Node
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import String

    class PlannerNode(Node):
        def __init__(self):
            super().__init__(NODE_NAME)
            defaults = NodeSettings()
            docs = {"clearance": "metres the path keeps from every blocked cell",
                    "planner": "ppnet planner name (ppnet plan --list-planners)",
                    "model": "learned planners: model folder or shipped name ('' = shipped, nearest clearance)",
                    "time_limit": "seconds per request for planners with a budget (OMPL)",
                    "occupied_thresh": "OccupancyGrid cells >= this are blocked (unknown -1 always is)"}
            for name in PARAMETERS:
                self.declare_parameter(name, getattr(defaults, name),
                                       ParameterDescriptor(description=docs[name], dynamic_typing=True))
            given = {n: _param_value(n, self.get_parameter(n).value) for n in PARAMETERS}
            self.core = MapPlanner(NodeSettings(**given))
            self._warm_up()
            self._start = None  # (x, y, frame) from /initialpose
            self.add_on_set_parameters_callback(self._on_parameters)
            latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                                 durability=DurabilityPolicy.TRANSIENT_LOCAL)
            self.plan_pub = self.create_publisher(Path, "/plan", latched)
            self.info_pub = self.create_publisher(String, "~/info", 100)
            self.create_subscription(OccupancyGrid, "/map", self._on_map, latched)
            self.create_subscription(PoseWithCovarianceStamped, "/initialpose", self._on_initial_pose, 10)
            self.create_subscription(PoseStamped, "/goal_pose", self._on_goal_pose, 10)
            self._pending = []  # (Path, info) of answers not yet published
            self._publish_guard = self.create_guard_condition(self._publish_pending)
            self.create_service(GetPlan, "~/make_plan", self._on_make_plan)
            s = self.core.settings
            self.get_logger().info(f"ready: planner {s.planner}, clearance {s.clearance:g} m; waiting for /map")

        def _warm_up(self):
            """One untimed plan on a small world, so that compiled kernels (and a learned planner's
            model) are loaded before the service is offered."""
            from ppnet.bench.inprocess import warmup_problem

            try:
                self.core.planner.plan(warmup_problem())
            except Exception as e:  # noqa: BLE001 - a planner that cannot warm up still serves maps
                self.get_logger().warning(f"warm-up plan failed: {type(e).__name__}: {e}")

        # -------------------------------------------------------------- parameters and map

        def _on_parameters(self, params):
            changes = {}
            try:
                for p in params:
                    if p.name in PARAMETERS:
                        changes[p.name] = _param_value(p.name, p.value)
                if changes:
                    self.core.update(**changes)
            except Exception as e:  # noqa: BLE001 - ValueError for bad values; a planner failing to build too
                self.get_logger().warning(f"parameters {sorted(changes) or [p.name for p in params]} refused: {e}")
                return SetParametersResult(successful=False, reason=str(e))
            if changes:
                self.get_logger().info(f"parameters set: {changes}")
            return SetParametersResult(successful=True)

        @_guarded
        def _on_map(self, msg):
            try:
                gm = grid_message(msg)
                m = self.core.set_map(gm)
            except ValueError as e:
                self.get_logger().warning(f"map refused: {e}; requests are refused until a usable map arrives")
                self._publish_info({"event": "map", "map": self.core.maps_received, "accepted": False,
                                    "reason": str(e)})
                return
            self.get_logger().info(f"map {m.number}: {m.describe()}, {100 * m.blocked_fraction:.1f} % blocked, "
                                   f"prepared in {m.prepare_ms:.1f} ms")
            self._publish_info({"event": "map", "map": m.number, "accepted": True, "reason": "",
                                "frame_id": m.frame_id, "frame": m.frame.to_dict(), "prepare_ms": m.prepare_ms})

        def _publish_info(self, d: dict):
            import json

            from ppnet.ros2.planning import jsonable

            self.info_pub.publish(String(data=json.dumps(jsonable(d), allow_nan=False)))

        # -------------------------------------------------------------- requests

        def _frame_id(self) -> str:
            return self.core.map.frame_id if self.core.map is not None else DEFAULT_FRAME

        def _answer(self, ans, t0: float, deferred: bool = False):
            """The Path of an answer; published on /plan with its info (after the service's response is
            sent, when ``deferred``: the guard condition's callback runs once this callback returned)."""
            path = path_message(ans.path, self._frame_id(), self.get_clock().now().to_msg())
            ans.message_ms = (time.perf_counter() - t0) * 1e3 - ans.total_ms  # building the Path
            s = self.core.settings
            info = String(data=ans.info(s.planner, None if self.core.map is None else self.core.map.number))
            self._pending.append((path, info))
            if deferred:
                self._publish_guard.trigger()
            else:
                self._publish_pending()
            log = self.get_logger()
            if ans.success:
                stage = ans.extras.get("solved_by") or ans.extras.get("decoder_used") or s.planner
                log.debug(f"request {ans.request} ({ans.source}): {len(ans.path)} vertices, cost {ans.cost:.3f} m, "
                          f"stage {stage}, planner {ans.time_ms:.2f} ms, node {ans.total_ms:.2f} ms")
            elif ans.reason == NO_PATH:
                log.warning(f"request {ans.request} ({ans.source}): no path exists (proven: start and goal are not "
                            f"connected at clearance {s.clearance:g} m)")
            else:
                log.warning(f"request {ans.request} ({ans.source}): no path: {ans.reason}")
            return path

        @_guarded
        def _on_make_plan(self, request, response):
            t0 = time.perf_counter()
            st, gl = request.start, request.goal
            ans = self.core.plan((st.pose.position.x, st.pose.position.y), (gl.pose.position.x, gl.pose.position.y),
                                 st.header.frame_id, gl.header.frame_id, source="make_plan")
            response.plan = self._answer(ans, t0, deferred=True)
            return response

        def _publish_pending(self):
            while self._pending:
                path, info = self._pending.pop(0)
                self.plan_pub.publish(path)
                self.info_pub.publish(info)

        @_guarded
        def _on_initial_pose(self, msg):
            p = msg.pose.pose.position
            self._start = (p.x, p.y, msg.header.frame_id)
            self.get_logger().debug(f"start from /initialpose: ({p.x:.3f}, {p.y:.3f}) in {msg.header.frame_id!r}")

        @_guarded
        def _on_goal_pose(self, msg):
            p = msg.pose.position
            start = None if self._start is None else self._start[:2]
            t0 = time.perf_counter()
            ans = self.core.plan(start, (p.x, p.y), "" if self._start is None else self._start[2],
                                 msg.header.frame_id, source="goal_pose")
            self._answer(ans, t0)

    return PlannerNode()


def main(ros_args: list[str]) -> int:
    """Run the node until interrupted (``ros_args``: ``--ros-args ...``, as ``ros2 run`` passes them)."""
    require_ros()
    import rclpy
    from rclpy.executors import ExternalShutdownException

    try:
        rclpy.init(args=["ppnet", *ros_args])
    except Exception as e:  # rclpy's RCLError for bad --ros-args
        raise ValueError(f"bad ROS arguments {ros_args}: {e}") from None
    node = None
    try:
        node = make_node()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except Exception:
        # SIGINT shuts the context down from rclpy's signal handler; arriving while the executor builds
        # its next wait set, that is an RCLError ("the given context is not valid") instead of
        # ExternalShutdownException (seen once, under load, in the suite's teardown): a clean stop
        if rclpy.ok():
            raise
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    return 0


def localhost_env(domain_id: int) -> dict[str, str]:
    """The environment that keeps a process's ROS 2 traffic on this machine, in its own domain
    (tests and the benchmark set it for themselves and the node they start)."""
    if not (isinstance(domain_id, int) and 0 <= domain_id <= 101):
        raise ValueError(f"ROS_DOMAIN_ID must be an integer in 0..101, got {domain_id!r}")
    return {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "ROS_DOMAIN_ID": str(domain_id)}
