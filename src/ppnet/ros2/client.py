"""A client of the node ``ppnet_planner`` from Python (rclpy): what ``ros2 service call``, ``ros2
topic pub`` and ``ros2 param set`` do, for a set-up without the ``ros2`` command line (it is not on
PyPI). The tests and ``benchmarks/bench_ros2.py`` use it; so can a script::

    from ppnet.ros2.client import PlanClient
    with PlanClient() as c:                       # rclpy.init() and a node of its own
        c.wait_for_node()
        c.publish_map(GridMessage.from_blocked(blocked, 0.05, (x0, y0, yaw)))   # or map_server's /map
        path, info, msg = c.make_plan((1.0, 2.0), (8.5, 3.0))   # (k, 2) metres, the node's JSON, nav_msgs/Path

rclpy must be importable (``pip install 'ppnet[ros2]'``); the client spins its own executor and
waits with ``spin_once`` (rclpy's ``spin_until_future_complete`` adds milliseconds per call).
"""

from __future__ import annotations

import json
import time

import numpy as np

from ppnet.ros2.convert import GridMessage
from ppnet.ros2.node import NODE_NAME, occupancy_grid, path_xy, require_ros


class PlanClient:
    """Publishers, subscribers and service clients of everything the planner node offers."""

    def __init__(self, name: str = "ppnet_plan_client", node: str = NODE_NAME, plans: bool = True):
        """``plans``: subscribe /plan too (into :attr:`plans`)."""
        require_ros()
        import rclpy
        from geometry_msgs.msg import PoseStamped, PoseWithCovarianceStamped
        from nav_msgs.msg import OccupancyGrid, Path
        from nav_msgs.srv import GetPlan
        from rcl_interfaces.srv import GetParameters, SetParameters
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
        from std_msgs.msg import String

        self._own_init = not rclpy.ok()
        if self._own_init:
            rclpy.init()
        self.node = rclpy.create_node(name)
        self.ex = SingleThreadedExecutor()
        self.ex.add_node(self.node)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.map_pub = self.node.create_publisher(OccupancyGrid, "/map", latched)
        self.initial_pub = self.node.create_publisher(PoseWithCovarianceStamped, "/initialpose", 10)
        self.goal_pub = self.node.create_publisher(PoseStamped, "/goal_pose", 10)
        self.infos: list[dict] = []  # every /<node>/info message, parsed
        self.plans: list = []  # every /plan message
        self.node.create_subscription(String, f"/{node}/info", lambda m: self.infos.append(json.loads(m.data)), 1000)
        if plans:
            self.node.create_subscription(Path, "/plan", self.plans.append, latched)
        self.plan_cli = self.node.create_client(GetPlan, f"/{node}/make_plan")
        self.set_cli = self.node.create_client(SetParameters, f"/{node}/set_parameters")
        self.get_cli = self.node.create_client(GetParameters, f"/{node}/get_parameters")
        self.last_call_s = float("nan")
        self._GetPlan, self._PoseStamped, self._PoseWithCov = GetPlan, PoseStamped, PoseWithCovarianceStamped

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def close(self) -> None:
        import rclpy

        self.node.destroy_node()
        if self._own_init:
            rclpy.try_shutdown()

    # -------------------------------------------------------------- waiting

    def spin_until(self, cond, timeout: float = 30.0) -> None:
        end = time.monotonic() + timeout
        while not cond():
            if time.monotonic() > end:
                raise TimeoutError(f"no answer from the node in {timeout:g} s")
            self.ex.spin_once(timeout_sec=min(0.1, max(end - time.monotonic(), 0.0)))

    def wait_for_node(self, timeout: float = 120.0) -> None:
        """Until the node's service and parameter services are offered."""
        for cli in (self.plan_cli, self.set_cli, self.get_cli):
            if not cli.wait_for_service(timeout_sec=timeout):
                raise TimeoutError(f"service {cli.srv_name} not offered within {timeout:g} s")

    def call(self, cli, req, timeout: float = 60.0):
        fut = cli.call_async(req)
        self.spin_until(fut.done, timeout)
        return fut.result()

    def info_after(self, k: int, event: str, timeout: float = 30.0) -> dict:
        """The first info message of ``event`` ("map" or "plan") after the first ``k`` infos."""
        self.spin_until(lambda: any(d.get("event") == event for d in self.infos[k:]), timeout)
        return next(d for d in self.infos[k:] if d.get("event") == event)

    # -------------------------------------------------------------- what the node offers

    def publish_map(self, gm: GridMessage, wait: bool = True) -> dict | None:
        """Publish a map on /map; with ``wait``, the node's map info (accepted, reason, prepare_ms)."""
        k = len(self.infos)
        self.map_pub.publish(occupancy_grid(gm))
        return self.info_after(k, "map") if wait else None

    def make_plan(self, start, goal, start_frame: str = "map", goal_frame: str = "map",
                  info: bool = True) -> tuple[np.ndarray, dict | None, object]:
        """Call /ppnet_planner/make_plan: ((k, 2) path in metres, the answer's info or None, the Path)."""
        req = self._GetPlan.Request()
        req.start.header.frame_id, req.goal.header.frame_id = start_frame, goal_frame
        req.start.pose.position.x, req.start.pose.position.y = (float(v) for v in start)
        req.goal.pose.position.x, req.goal.pose.position.y = (float(v) for v in goal)
        req.start.pose.orientation.w = req.goal.pose.orientation.w = 1.0
        k = len(self.infos)
        t0 = time.perf_counter()
        plan = self.call(self.plan_cli, req).plan
        self.last_call_s = time.perf_counter() - t0  # the service round trip, request to response
        return path_xy(plan), (self.info_after(k, "plan") if info else None), plan

    def send_initial_pose(self, xy, frame: str = "map") -> None:
        msg = self._PoseWithCov()
        msg.header.frame_id = frame
        msg.pose.pose.position.x, msg.pose.pose.position.y = (float(v) for v in xy)
        msg.pose.pose.orientation.w = 1.0
        self.initial_pub.publish(msg)

    def send_goal_pose(self, xy, frame: str = "map") -> None:
        msg = self._PoseStamped()
        msg.header.frame_id = frame
        msg.pose.position.x, msg.pose.position.y = (float(v) for v in xy)
        msg.pose.orientation.w = 1.0
        self.goal_pub.publish(msg)

    def set_params(self, **values) -> list:
        """``ros2 param set``: one rcl_interfaces SetParametersResult per value (successful, reason)."""
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter

        req = SetParameters.Request()
        req.parameters = [Parameter(k, value=v).to_parameter_msg() for k, v in values.items()]
        return list(self.call(self.set_cli, req).results)

    def get_param(self, name: str):
        from rcl_interfaces.srv import GetParameters
        from rclpy.parameter import parameter_value_to_python

        req = GetParameters.Request()
        req.names = [name]
        return parameter_value_to_python(self.call(self.get_cli, req).values[0])
