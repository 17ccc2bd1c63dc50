"""What the ROS 2 node does, without rclpy: hold one map, answer planning requests in its frame.

:class:`MapPlanner` takes a map (:class:`ppnet.ros2.convert.GridMessage`) and requests (start and
goal in metres, each with the frame it is given in) and returns an :class:`Answer`: a path in the
map frame, or no path and the one-line reason. Everything derived from a map is built once, when
the map arrives: the padded, frozen grid (so that :func:`ppnet.geometry.validity.make_checker`
gives every planner the same checker, feature transform and distance fields for every request on
it) and the map frame. The planner object is built once per setting and kept, so that a learned
planner's models stay loaded.

Bad input never raises out of :meth:`MapPlanner.plan`: no map, a frame other than the map's, a
non-finite position, a start or goal off the map, in an obstacle or closer than the clearance; a
planner that fails or raises; a path that fails the exact re-check (never sent). Each is an
Answer without a path and with its reason.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass, field, replace

import numpy as np

from ppnet.maps import MapFrame, pad_square
from ppnet.planners import DEFAULT_PLANNER
from ppnet.problem import FRAME_KEY, Problem
from ppnet.ros2.convert import OCCUPIED_THRESH, GridMessage, grid_and_frame


@dataclass(frozen=True)
class NodeSettings:
    """The node's settings: its ROS parameters fill them (``-p NAME:=VALUE``, ``ros2 param set``)."""

    clearance: float = 0.3  # metres the path keeps from every blocked cell
    planner: str = DEFAULT_PLANNER  # any ppnet planner that runs in this interpreter (ppnet plan --list-planners)
    model: str = ""  # learned planners: model folder or shipped name ("": the shipped model of the nearest clearance)
    time_limit: float = 1.0  # seconds per request for planners with a budget (OMPL), as ppnet plan --time-limit
    occupied_thresh: int = OCCUPIED_THRESH  # OccupancyGrid cells >= this are blocked (unknown -1 always is)

    def __post_init__(self):
        if not (isinstance(self.clearance, (int, float)) and math.isfinite(self.clearance) and self.clearance > 0):
            raise ValueError(f"clearance must be a finite number of metres > 0, got {self.clearance!r}")
        if not (isinstance(self.time_limit, (int, float)) and math.isfinite(self.time_limit) and self.time_limit > 0):
            raise ValueError(f"time_limit must be a finite number of seconds > 0, got {self.time_limit!r}")
        if isinstance(self.occupied_thresh, bool) or not isinstance(self.occupied_thresh, int) \
                or not 1 <= self.occupied_thresh <= 100:
            raise ValueError(f"occupied_thresh must be an integer in 1..100, got {self.occupied_thresh!r}")
        if not isinstance(self.planner, str) or not self.planner:
            raise ValueError(f"planner must be a planner name, got {self.planner!r}")
        if not isinstance(self.model, str):
            raise ValueError(f"model must be a string, got {self.model!r}")


def build_planner(settings: NodeSettings):
    """The planner of ``settings``, with the options ``ppnet plan`` would give it (ValueError for an
    unknown planner, a bad model, or a planner that runs only in another venv)."""
    from ppnet.bench.settings import RunConfig, planner_options
    from ppnet.planners import PPNET_PLANNERS, get_spec, make_planner_local

    name = settings.planner
    if ":" not in name and get_spec(name).env != "main":
        raise ValueError(f"planner {name!r} runs only in its own venv's worker processes; the node plans "
                         f"in-process (choose a planner of this interpreter: ppnet plan --list-planners)")
    options_for = {k: {"model": settings.model} for k in PPNET_PLANNERS} if settings.model else {}
    opts = planner_options(name, RunConfig(time_limit=settings.time_limit, options_for=options_for))
    return make_planner_local(name, **opts)


@dataclass(frozen=True)
class PreparedMap:
    """One map, ready for requests: built once when it arrives."""

    frame_id: str  # the map's frame (requests in another frame are refused)
    frame: MapFrame  # map frame (m) <-> ppnet world
    grid: np.ndarray  # (N, N) padded blocked grid, frozen (read-only: shared checkers)
    blocked_fraction: float
    prepare_ms: float  # time to build it (conversion, grid, checker, distance field)
    number: int  # maps received so far, this one included

    def problem(self, pid, start_world, goal_world, clearance: float) -> Problem:
        return Problem(pid, self.frame.world_size, tuple(start_world), tuple(goal_world), clearance, None, None,
                       self.grid, {FRAME_KEY: self.frame.to_dict()})

    def describe(self) -> str:
        f = self.frame
        return (f"{f.width} x {f.height} cells of {f.resolution:g} m, origin ({f.origin[0]:g}, {f.origin[1]:g}), "
                f"yaw {f.yaw:g} in frame {self.frame_id!r}")


def prepare_map(msg: GridMessage, occupied_thresh: int, clearance: float, number: int = 1) -> PreparedMap:
    """The :class:`PreparedMap` of a grid message (ValueError when the map is unusable): the frozen
    grid and, for the current clearance, the checker and its distance field at the map's side."""
    from ppnet.geometry.validity import freeze_grid, make_checker

    t0 = time.perf_counter()
    blocked, frame = grid_and_frame(msg, occupied_thresh)
    grid = freeze_grid(pad_square(blocked))
    pm = PreparedMap(msg.frame_id, frame, grid, float(blocked.mean()), 0.0, number)
    make_checker(pm.problem("prepare", (0.0, 0.0), (0.0, 0.0), clearance)).centre_clearance(grid.shape[0])
    return replace(pm, prepare_ms=(time.perf_counter() - t0) * 1e3)


@dataclass
class Answer:
    """The node's answer to one request."""

    request: int  # requests answered so far, this one included
    source: str  # "make_plan" (the service) or "goal_pose" (RViz)
    path: np.ndarray  # (k, 2) map-frame metres; (0, 2) when there is no path
    reason: str = ""  # why there is no path ("" with a path); "no path exists" is the proof
    cost: float = float("inf")  # path length (m)
    time_ms: float = float("nan")  # the planner's own time
    total_ms: float = float("nan")  # the whole request in the node (checks, planning, re-check)
    extras: dict = field(default_factory=dict)  # the planner's result extras
    message_ms: float = float("nan")  # the node: building the reply's nav_msgs/Path after total_ms

    @property
    def success(self) -> bool:
        return len(self.path) > 0

    def info(self, planner: str, map_number: int | None) -> str:
        """The JSON published on ``/ppnet_planner/info``."""
        d = {"event": "plan", "request": self.request, "source": self.source, "success": self.success, "reason": self.reason,
             "cost": self.cost if math.isfinite(self.cost) else None,
             "time_ms": self.time_ms if math.isfinite(self.time_ms) else None,
             "total_ms": self.total_ms if math.isfinite(self.total_ms) else None,
             "message_ms": self.message_ms if math.isfinite(self.message_ms) else None,
             "vertices": int(len(self.path)), "planner": planner, "map": map_number, "extras": self.extras}
        return json.dumps(jsonable(d), allow_nan=False)


def jsonable(v):
    """``v`` with every value JSON can carry: numpy scalars and arrays as numbers and lists, non-finite
    floats as None, anything else unknown as its str."""
    if isinstance(v, dict):
        return {str(k): jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [jsonable(x) for x in v]
    if isinstance(v, np.ndarray):
        return jsonable(v.tolist())
    if isinstance(v, np.generic):
        v = v.item()
    if isinstance(v, float):
        return v if math.isfinite(v) else None
    if v is None or isinstance(v, (bool, int, str)):
        return v
    return str(v)


def _fmt(xy) -> str:
    return f"({xy[0]:.3f}, {xy[1]:.3f})"


class MapPlanner:
    """One map and one planner; :meth:`plan` answers requests. Not thread-safe (the node calls it
    from one executor thread)."""

    def __init__(self, settings: NodeSettings | None = None):
        self.settings = settings or NodeSettings()
        self.planner = build_planner(self.settings)
        self.map: PreparedMap | None = None
        self.map_error: str | None = None  # why the last map was refused (then there is no map)
        self.maps_received = 0
        self.requests = 0
        self._last_msg: GridMessage | None = None

    # ------------------------------------------------------------------ settings and map

    def update(self, **changes) -> None:
        """New settings (ValueError, nothing changed, when they are bad): a new planner when its
        name, model or budget changed; the map again from its message when occupied_thresh did."""
        unknown = sorted(set(changes) - set(NodeSettings.__dataclass_fields__))
        if unknown:
            raise ValueError(f"unknown setting(s) {unknown}; known: {', '.join(NodeSettings.__dataclass_fields__)}")
        old, new = self.settings, replace(self.settings, **changes)
        planner = self.planner
        if (new.planner, new.model, new.time_limit) != (old.planner, old.model, old.time_limit):
            planner = build_planner(new)
        self.settings, self.planner = new, planner
        if new.occupied_thresh != old.occupied_thresh and self._last_msg is not None:
            try:
                self._prepare(self._last_msg)
            except ValueError:
                pass  # map_error says why; requests are refused until a good map arrives

    def set_map(self, msg: GridMessage) -> PreparedMap:
        """Replace the map (ValueError when it is unusable: then there is no map until a good one)."""
        self.maps_received += 1
        self._last_msg = msg
        return self._prepare(msg)

    def _prepare(self, msg: GridMessage) -> PreparedMap:
        try:
            self.map = prepare_map(msg, self.settings.occupied_thresh, self.settings.clearance, self.maps_received)
        except ValueError as e:
            self.map, self.map_error = None, str(e)
            raise
        self.map_error = None
        return self.map

    # ------------------------------------------------------------------ requests

    def plan(self, start, goal, start_frame: str = "", goal_frame: str = "", source: str = "make_plan") -> Answer:
        """Plan from ``start`` to ``goal`` (x, y in metres; frames "" or the map's). Never raises."""
        self.requests += 1
        t0 = time.perf_counter()
        ans = Answer(self.requests, source, np.zeros((0, 2)))
        try:
            self._plan(ans, start, goal, start_frame, goal_frame)
        except Exception as e:  # noqa: BLE001 - a planner's bug must not take the node down
            ans.path, ans.cost = np.zeros((0, 2)), float("inf")
            ans.reason = f"planner error: {type(e).__name__}: {e}"
        ans.total_ms = (time.perf_counter() - t0) * 1e3
        return ans

    def _plan(self, ans: Answer, start, goal, start_frame: str, goal_frame: str) -> None:
        from ppnet.geometry.validity import check_path, make_checker

        m = self.map
        if m is None:
            ans.reason = ("no map: nothing received on /map yet" if self.map_error is None
                          else f"no map: the last map on /map was refused ({self.map_error})")
            return
        if start is None:
            ans.reason = "no start: nothing received on /initialpose yet (RViz: 2D Pose Estimate)"
            return
        clearance = self.settings.clearance
        ends = []
        for name, xy, fid in (("start", start, start_frame), ("goal", goal, goal_frame)):
            if fid not in ("", m.frame_id):
                ans.reason = (f"{name} is in frame {fid!r}, the map in {m.frame_id!r} "
                              f"(the node does not transform between frames)")
                return
            try:
                xy = (float(xy[0]), float(xy[1]))
            except (TypeError, ValueError, IndexError):
                ans.reason = f"{name} {xy!r} is not an x, y position"
                return
            if not (math.isfinite(xy[0]) and math.isfinite(xy[1])):
                ans.reason = f"{name} ({xy[0]}, {xy[1]}) is not a finite position"
                return
            w = m.frame.to_world([xy])
            if not m.frame.in_image(w)[0]:
                ans.reason = f"{name} {_fmt(xy)} is off the map ({m.describe()})"
                return
            ends.append((xy, (float(w[0, 0]), float(w[0, 1]))))
        problem = m.problem(f"request-{ans.request}", ends[0][1], ends[1][1], clearance)
        checker = make_checker(problem)
        d = checker.point_clearance(np.array([ends[0][1], ends[1][1]]))
        for (name, (xy, _)), dist in zip((("start", ends[0]), ("goal", ends[1])), d):
            if dist <= 0:
                ans.reason = f"{name} {_fmt(xy)} is inside an obstacle"
                return
            if dist < clearance:
                ans.reason = (f"{name} {_fmt(xy)} is {dist:.3f} m from an obstacle, closer than the "
                              f"clearance {clearance:g} m")
                return
        res = self.planner.plan(problem)
        ans.time_ms, ans.extras = float(res.time_ms), dict(res.extras)
        if not res.success:
            ans.reason = res.reason or "no path found"
            return
        # the path as it is sent: the map frame, the exact requested ends; re-checked exactly
        path = m.frame.to_map(res.path)
        path[0], path[-1] = ends[0][0], ends[1][0]
        chk = check_path(problem, m.frame.to_world(path), checker)
        if not chk.valid:
            ans.reason = f"the planner's path failed the exact re-check in the map frame ({chk.reason}); not sent"
            return
        ans.path, ans.cost = path, float(chk.cost)
