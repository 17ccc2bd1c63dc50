"""A ROS map and a planned path drawn in the map frame from the messages' contents alone: the cells
where ``OccupancyGrid.info`` (origin position and yaw, resolution) puts them, the path's poses as
the ``nav_msgs/Path`` carries them. Nothing of ppnet's internal world is used, so the figure shows
what RViz would show."""

from __future__ import annotations

import math

import numpy as np

from ppnet.ros2.convert import GridMessage, yaw_from_quaternion


def cell_corners(gm: GridMessage) -> tuple[np.ndarray, np.ndarray]:
    """(H + 1, W + 1) map-frame x and y of the cell corners: origin + R(yaw) (j r, i r)."""
    yaw = yaw_from_quaternion(*gm.origin_quaternion)
    j, i = np.meshgrid(np.arange(gm.width + 1) * gm.resolution, np.arange(gm.height + 1) * gm.resolution)
    c, s = math.cos(yaw), math.sin(yaw)
    return gm.origin_xy[0] + c * j - s * i, gm.origin_xy[1] + s * j + c * i


def draw_map_path(out, gm: GridMessage, poses: np.ndarray, title: str = "") -> None:
    """Write a PNG: the grid (free white, blocked black, unknown gray) and the (k, 3) x, y, yaw poses."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    X, Y = cell_corners(gm)
    d = np.asarray(gm.data, dtype=np.int16).reshape(gm.height, gm.width)  # row 0 at the origin
    shade = np.where(d < 0, 0.6, 1.0 - np.clip(d, 0, 100) / 100.0)
    fig, ax = plt.subplots(figsize=(8, 7), dpi=110)
    ax.pcolormesh(X, Y, shade, cmap="gray", vmin=0, vmax=1, shading="flat")
    ax.plot(X[[0, 0, -1, -1, 0], [0, -1, -1, 0, 0]], Y[[0, 0, -1, -1, 0], [0, -1, -1, 0, 0]], color="0.5", lw=0.8)
    ax.plot([gm.origin_xy[0]], [gm.origin_xy[1]], "s", color="tab:orange", ms=6, label="grid origin (cell 0, 0)")
    P = np.asarray(poses, dtype=np.float64).reshape(-1, 3)
    if len(P):
        ax.plot(P[:, 0], P[:, 1], "-", color="tab:blue", lw=2, label=f"path ({len(P)} poses)")
        ax.quiver(P[:-1, 0], P[:-1, 1], np.cos(P[:-1, 2]), np.sin(P[:-1, 2]), color="tab:blue", width=0.004,
                  scale=14, headwidth=4, label="pose orientation (along the path)")
        ax.plot(*P[0, :2], "o", color="tab:green", ms=8, label="start")
        ax.plot(*P[-1, :2], "*", color="tab:red", ms=12, label="goal")
    ax.axhline(0, color="0.8", lw=0.5, zorder=0)
    ax.axvline(0, color="0.8", lw=0.5, zorder=0)
    ax.set_aspect("equal")
    ax.set_xlabel(f"x (m, frame {gm.frame_id!r})")
    ax.set_ylabel("y (m)")
    ax.set_title(title, fontsize=8)
    ax.legend(loc="upper left", fontsize=7, framealpha=0.9)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)
