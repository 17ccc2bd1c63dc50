"""ROS message contents <-> ppnet's grids, frames and paths, in plain numpy (no rclpy here, so that
every conversion is tested without the middleware).

``nav_msgs/OccupancyGrid``: ``data`` is row-major, cell (0, 0) at ``info.origin`` (the grid's
lower-left corner in the map frame), rows going up (+y of the grid, turned by the origin's yaw);
values 0..100 are occupancy in percent, -1 is unknown. ppnet's grids have row 0 at the top (an
image), so a grid is the message's rows upside down. :class:`ppnet.maps.MapFrame` then converts
metres in the map frame to ppnet's world and back, exactly as for a ``map_server`` YAML.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ppnet.maps import MapFrame

OCCUPIED_THRESH = 65  # OccupancyGrid values >= this are blocked (nav2's costmap reading of map_server's 0.65)


def yaw_from_quaternion(x: float, y: float, z: float, w: float) -> float:
    """The rotation about z (rad) of a quaternion (its roll and pitch are ignored, as a 2D map's)."""
    return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def quaternion_from_yaw(yaw: float) -> tuple[float, float, float, float]:
    """(x, y, z, w) of a rotation by ``yaw`` (rad) about z."""
    return (0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0))


def float32_decimal(x: float) -> float:
    """A float32 message field (``OccupancyGrid.info.resolution``) as the shortest decimal that
    gives that float32: 0.05, not 0.05000000074505806, the number the map's YAML said (map_server
    reads it as a double and sends a float32), so that the node and ``ppnet plan`` on the same
    YAML see the same metres."""
    return float(str(np.float32(x)))


def blocked_from_occupancy(data, width: int, height: int, occupied_thresh: int = OCCUPIED_THRESH) -> np.ndarray:
    """(H, W) bool, True = blocked, row 0 at the top (ppnet's image order), from an
    ``OccupancyGrid``'s ``data``: cells >= ``occupied_thresh`` and unknown cells (-1, or any
    negative value) are blocked. ValueError for an empty grid or a size mismatch."""
    if not (isinstance(width, (int, np.integer)) and isinstance(height, (int, np.integer))):
        raise ValueError(f"grid size must be integers, got {width!r} x {height!r}")
    if width <= 0 or height <= 0:
        raise ValueError(f"the grid is empty ({width} x {height} cells)")
    if not 1 <= int(occupied_thresh) <= 100:
        raise ValueError(f"occupied_thresh must be in 1..100, got {occupied_thresh!r}")
    a = np.frombuffer(data, dtype=np.int8) if isinstance(data, (bytes, bytearray, memoryview)) else np.asarray(data)
    if a.dtype.kind not in "iu":
        raise ValueError(f"grid cells must be integers (int8 occupancy), got dtype {a.dtype}")
    if a.size != width * height:
        raise ValueError(f"the grid has {a.size} cells, its info says {width} x {height} = {width * height}")
    a = a.reshape(height, width)
    return np.ascontiguousarray(((a >= occupied_thresh) | (a < 0))[::-1])


def occupancy_from_blocked(blocked: np.ndarray) -> np.ndarray:
    """The ``OccupancyGrid.data`` (flat int8: 100 blocked, 0 free, row 0 at the bottom) of an
    (H, W) blocked grid in image order: the inverse of :func:`blocked_from_occupancy`."""
    g = np.asarray(blocked, dtype=bool)
    if g.ndim != 2 or 0 in g.shape:
        raise ValueError(f"expected a non-empty (H, W) grid, got shape {g.shape}")
    return np.ascontiguousarray(np.where(g[::-1], 100, 0).astype(np.int8).ravel())


def frame_from_info(resolution: float, origin_xy, origin_quaternion, width: int, height: int) -> MapFrame:
    """The :class:`MapFrame` of an ``OccupancyGrid``'s ``info`` (resolution, origin position and
    orientation, width, height). ValueError naming the bad field."""
    if not (isinstance(resolution, (int, float)) and math.isfinite(resolution) and resolution > 0):
        raise ValueError(f"map resolution must be a finite number > 0, got {resolution!r}")
    ox, oy = (float(v) for v in origin_xy)
    q = [float(v) for v in origin_quaternion]
    if not all(math.isfinite(v) for v in (ox, oy, *q)):
        raise ValueError(f"map origin must be finite, got position {[ox, oy]} orientation {q}")
    if sum(v * v for v in q) < 1e-12:
        raise ValueError(f"map origin orientation is a zero quaternion {q}")
    if width <= 0 or height <= 0:
        raise ValueError(f"the grid is empty ({width} x {height} cells)")
    return MapFrame(float(resolution), (ox, oy), yaw_from_quaternion(*q), int(width), int(height))


def path_poses(xy) -> np.ndarray:
    """(k, 3) x, y, yaw of the poses of a ``nav_msgs/Path`` along a (k, 2) polyline in the map
    frame: each vertex faces along its outgoing segment, the last one along the incoming one
    (zero-length segments take the heading before them; a path with no length faces yaw 0)."""
    P = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
    out = np.zeros((len(P), 3))
    out[:, :2] = P
    if len(P) < 2:
        return out
    d = np.diff(P, axis=0)
    heading = np.arctan2(d[:, 1], d[:, 0])
    moving = np.hypot(d[:, 0], d[:, 1]) > 0
    yaw = 0.0
    first = np.flatnonzero(moving)
    if len(first):
        yaw = float(heading[first[0]])
    for i in range(len(d)):
        if moving[i]:
            yaw = float(heading[i])
        out[i, 2] = yaw
    out[-1, 2] = yaw
    return out


@dataclass(frozen=True)
class GridMessage:
    """What a ``nav_msgs/OccupancyGrid`` says, without rclpy: for building one (tests, benchmark)
    or reading one (:func:`grid_and_frame`)."""

    frame_id: str
    resolution: float
    origin_xy: tuple[float, float]
    origin_quaternion: tuple[float, float, float, float]
    width: int
    height: int
    data: np.ndarray  # flat int8, row 0 at the bottom

    @classmethod
    def from_blocked(cls, blocked: np.ndarray, resolution: float, origin=(0.0, 0.0, 0.0),
                     frame_id: str = "map") -> "GridMessage":
        """The message of an (H, W) blocked grid in image order at ``origin`` = (x, y, yaw)."""
        g = np.asarray(blocked, dtype=bool)
        return cls(frame_id, float(resolution), (float(origin[0]), float(origin[1])),
                   quaternion_from_yaw(float(origin[2])), int(g.shape[1]), int(g.shape[0]),
                   occupancy_from_blocked(g))


def grid_and_frame(msg: GridMessage, occupied_thresh: int = OCCUPIED_THRESH) -> tuple[np.ndarray, MapFrame]:
    """((H, W) blocked grid in image order, its MapFrame) of a grid message; ValueError when unusable."""
    frame = frame_from_info(msg.resolution, msg.origin_xy, msg.origin_quaternion, msg.width, msg.height)
    return blocked_from_occupancy(msg.data, msg.width, msg.height, occupied_thresh), frame
