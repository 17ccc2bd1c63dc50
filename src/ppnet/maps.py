"""Loading occupancy maps: PNG images, MovingAI ``.map`` files and ROS ``map_server`` maps.

PNG: white is free, black is blocked; colour and gray images are thresholded at half
intensity (luminance < 128 is blocked), alpha is ignored. MovingAI: ``.``, ``G`` and ``S`` are
passable, every other character (``T @ O W`` ...) is blocked. The N x N grid covers the whole
world [0, S]^2, row 0 at the top (y = 0). A W x H map that is not square is padded with blocked
cells on the right or at the bottom to N = max(W, H): pixel (0, 0) stays at the world's origin,
the map keeps its aspect ratio and S is the world length of its longer side.

ROS ``map_server`` maps (a YAML file naming an image, :func:`load_ros_map`) come with a frame:
:class:`MapFrame` converts between the map frame (metres, x right, y up, ``origin`` = the pose of
the image's lower-left corner) and ppnet's world (S = N x resolution, so a length in metres is the
same length in world units). Cells are free or blocked as ``map_server`` reads them
(:func:`ros_free`); its "unknown" cells are blocked here.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

MOVINGAI_PASSABLE = (".", "G", "S")  # every other character of a MovingAI map is blocked
ROS_SUFFIXES = (".yaml", ".yml")


class MapError(ValueError):
    """An unreadable or unusable map file."""


def read_grid(path: str | os.PathLike) -> np.ndarray:
    """(H, W) bool occupancy grid of a map file as it is, True = blocked (not padded)."""
    path = Path(path)
    if not path.is_file():
        raise MapError(f"map file not found: {path}")
    if path.suffix.lower() in ROS_SUFFIXES:
        return _read_ros(path)[0]
    if path.suffix.lower() == ".map":
        grid = _load_movingai(path)
    else:
        grid = _load_image(path)
    if grid.ndim != 2 or 0 in grid.shape:
        raise MapError(f"map {path} is empty ({grid.shape[1] if grid.ndim == 2 else 0} x "
                       f"{grid.shape[0]} cells)")
    return grid


def load_map(path: str | os.PathLike) -> np.ndarray:
    """(N, N) bool occupancy grid, True = blocked (non-square maps padded, blocked). A ROS YAML
    gives its grid alone here (world units); :func:`load_ros_map` gives its frame too."""
    return pad_square(read_grid(path))


def pad_square(grid: np.ndarray) -> np.ndarray:
    """A (H, W) grid padded with blocked cells (right / bottom) to max(H, W) square."""
    h, w = grid.shape
    if h == w:
        return grid
    n = max(h, w)
    out = np.ones((n, n), dtype=bool)
    out[:h, :w] = grid
    return out


def _load_image(path: Path) -> np.ndarray:
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as im:
            gray = np.asarray(im.convert("L"), dtype=np.uint8)
    except (UnidentifiedImageError, OSError) as e:
        raise MapError(f"cannot read map image {path}: {e}") from None
    return gray < 128


def _load_movingai(path: Path) -> np.ndarray:
    try:
        lines = path.read_text().splitlines()
    except (OSError, UnicodeDecodeError) as e:
        raise MapError(f"cannot read MovingAI map {path}: {e}") from None
    header = {}
    i = 0
    while i < len(lines) and lines[i].strip().lower() != "map":
        parts = lines[i].split()
        if len(parts) == 2:
            header[parts[0].lower()] = parts[1]
        i += 1
    try:
        h, w = int(header["height"]), int(header["width"])
    except (KeyError, ValueError):
        raise MapError(f"MovingAI map {path}: missing or bad 'height'/'width' header") from None
    rows = lines[i + 1:i + 1 + h]
    if len(rows) != h or any(len(r) < w for r in rows):
        raise MapError(f"MovingAI map {path}: expected {h} rows of {w} characters")
    arr = np.array([list(r[:w]) for r in rows])
    return ~np.isin(arr, MOVINGAI_PASSABLE)


def save_map_png(path: str | os.PathLike, grid: np.ndarray) -> None:
    """Write an occupancy grid as a black/white PNG (atomic)."""
    from ppnet.io import save_png

    save_png(path, ~np.asarray(grid, dtype=bool))


# ----------------------------------------------------------------------------- ROS map_server


@dataclass(frozen=True)
class MapFrame:
    """Where an occupancy image lies in a ROS map frame, and the conversions to ppnet's world.

    Map frame: metres, x right, y up. The image (``width`` x ``height`` cells of ``resolution``
    metres) has its lower-left corner at ``origin`` and is turned by ``yaw`` (radians,
    counter-clockwise) about that corner: the origin pose of a ``nav_msgs/OccupancyGrid``. World:
    the padded square [0, S]^2 with S = max(width, height) x resolution, x along the image's
    columns, y down its rows, the image's top-left corner at (0, 0). Both are in metres, so
    lengths, clearances and path costs are the same numbers in either frame.
    """

    resolution: float  # metres per cell (> 0)
    origin: tuple[float, float]  # map-frame xy (m) of the image's lower-left corner
    yaw: float  # rotation of the image about ``origin`` (rad, counter-clockwise)
    width: int  # image columns W
    height: int  # image rows H

    @property
    def world_size(self) -> float:
        """S: the padded square's side in metres."""
        return max(self.width, self.height) * self.resolution

    def to_world(self, xy) -> np.ndarray:
        """(k, 2) map-frame xy (m) -> (k, 2) world xy."""
        d = np.asarray(xy, dtype=np.float64).reshape(-1, 2) - np.asarray(self.origin, dtype=np.float64)
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        u = c * d[:, 0] + s * d[:, 1]  # along the image's columns (R(-yaw) d)
        v = -s * d[:, 0] + c * d[:, 1]  # up the image's rows, from its bottom edge
        return np.stack([u, self.height * self.resolution - v], axis=1)

    def to_map(self, xy) -> np.ndarray:
        """(k, 2) world xy -> (k, 2) map-frame xy (m)."""
        w = np.asarray(xy, dtype=np.float64).reshape(-1, 2)
        u, v = w[:, 0], self.height * self.resolution - w[:, 1]
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return np.stack([self.origin[0] + c * u - s * v, self.origin[1] + s * u + c * v], axis=1)

    def in_image(self, world_xy) -> np.ndarray:
        """(k,) bool: world points on the image itself (not on its padding), borders included."""
        w = np.asarray(world_xy, dtype=np.float64).reshape(-1, 2)
        tol = 1e-9 * self.world_size  # a point given on the border survives the round trip
        return ((w[:, 0] >= -tol) & (w[:, 0] <= self.width * self.resolution + tol)
                & (w[:, 1] >= -tol) & (w[:, 1] <= self.height * self.resolution + tol))

    def to_dict(self) -> dict:
        return {"resolution": self.resolution, "origin": [float(v) for v in self.origin], "yaw": self.yaw,
                "width": self.width, "height": self.height}

    @classmethod
    def from_dict(cls, d: dict) -> "MapFrame":
        try:
            return cls(float(d["resolution"]), (float(d["origin"][0]), float(d["origin"][1])), float(d["yaw"]),
                       int(d["width"]), int(d["height"]))
        except (KeyError, TypeError, ValueError, IndexError) as e:
            raise ValueError(f"bad map frame {d!r}: {e}") from None


ROS_MODES = ("trinary", "scale", "raw")


@dataclass(frozen=True)
class RosMapYaml:
    """The fields of a ``map_server`` YAML: the file only fills them, unknown keys raise."""

    image: str  # the occupancy image (PGM, PNG, ...), relative to the YAML's folder or absolute
    resolution: float  # metres per cell, > 0
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)  # x, y (m) and yaw (rad) of the image's lower-left corner
    negate: bool = False  # True: white is occupied, black free (the thresholds keep their meaning)
    occupied_thresh: float = 0.65  # occupancy p above this: occupied (map_saver's default)
    free_thresh: float = 0.25  # p below this: free (map_saver's default); in between: unknown, blocked here
    mode: str = "trinary"  # map_server's reading of the pixels: trinary, scale or raw (see ros_free)


def _yaml_error(path, field_name: str, message: str) -> MapError:
    return MapError(f"map {path}: field {field_name!r}: {message}")


def _yaml_number(path, name: str, value, low: float | None = None, high: float | None = None,
                 positive: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise _yaml_error(path, name, f"expected a finite number, got {value!r}")
    v = float(value)
    if positive and not v > 0:
        raise _yaml_error(path, name, f"must be > 0, got {value!r}")
    if (low is not None and v < low) or (high is not None and v > high):
        raise _yaml_error(path, name, f"must be in [{low:g}, {high:g}], got {value!r}")
    return v


def read_ros_yaml(path: str | os.PathLike) -> RosMapYaml:
    """The checked fields of a ``map_server`` YAML; MapError naming the file and the field."""
    import yaml

    path = Path(path)
    try:
        doc = yaml.safe_load(path.read_text())
    except (OSError, UnicodeDecodeError) as e:
        raise MapError(f"cannot read map YAML {path}: {e}") from None
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
        what = getattr(e, "problem", None) or type(e).__name__
        raise MapError(f"map {path}: malformed YAML{where}: {what}") from None
    if not isinstance(doc, dict):
        raise MapError(f"map {path}: expected a YAML mapping of map_server fields (image, resolution, "
                       f"origin, ...), got {type(doc).__name__}")
    known = RosMapYaml.__dataclass_fields__
    unknown = sorted(str(k) for k in doc if k not in known)
    if unknown:
        raise MapError(f"map {path}: unknown field(s) {unknown}; known: {', '.join(known)}")
    for name in ("image", "resolution"):
        if name not in doc:
            raise _yaml_error(path, name, "missing")
    image = doc["image"]
    if not isinstance(image, str) or not image.strip():
        raise _yaml_error(path, "image", f"expected an image file name, got {image!r}")
    kw: dict = {"image": image.strip(), "resolution": _yaml_number(path, "resolution", doc["resolution"], positive=True)}
    if "origin" in doc:
        o = doc["origin"]
        if not isinstance(o, (list, tuple)) or len(o) != 3:
            raise _yaml_error(path, "origin", f"expected [x, y, yaw], got {o!r}")
        kw["origin"] = tuple(_yaml_number(path, "origin", v) for v in o)
    if "negate" in doc:
        if doc["negate"] not in (0, 1):  # map_server takes 0 / 1 or a boolean
            raise _yaml_error(path, "negate", f"expected 0 or 1, got {doc['negate']!r}")
        kw["negate"] = bool(doc["negate"])
    for name in ("occupied_thresh", "free_thresh"):
        if name in doc:
            kw[name] = _yaml_number(path, name, doc[name], 0.0, 1.0)
    if "mode" in doc:
        mode = str(doc["mode"]).lower()
        if mode not in ROS_MODES:
            raise _yaml_error(path, "mode", f"expected one of {', '.join(ROS_MODES)}, got {doc['mode']!r}")
        kw["mode"] = mode
    return RosMapYaml(**kw)


def ros_free(pixels: np.ndarray, info: RosMapYaml) -> np.ndarray:
    """(H, W) bool: the cells ``map_server`` (nav2's map_io) reads as free from (H, W, 3) RGB or
    (H, W, 4) RGBA uint8 pixels; occupied and unknown cells are both False (blocked here).

    Shade = the mean of R, G, B (in trinary mode alpha too, when the image has it) / 255;
    occupancy p = 1 - shade, or shade when ``negate``. trinary: occupied if p > occupied_thresh,
    else free if p < free_thresh, else unknown. scale: the same, and a pixel that is not opaque is
    unknown. raw: the gray value v is the occupancy in percent (v > 100 unknown; ``negate``
    ignored, as map_server does), thresholded as p = v / 100.
    """
    px = np.asarray(pixels, dtype=np.float64)
    if px.ndim != 3 or px.shape[2] not in (3, 4):
        raise ValueError(f"expected (H, W, 3|4) pixels, got shape {px.shape}")
    alpha = px[..., 3] if px.shape[2] == 4 else None
    colour = px[..., :3].sum(axis=2)
    if info.mode == "raw":
        v = np.rint(colour / 3.0)
        p = v / 100.0
        known = v <= 100
    else:
        if info.mode == "trinary" and alpha is not None:
            shade = (colour + alpha) / (4 * 255.0)
        else:
            shade = colour / (3 * 255.0)
        p = shade if info.negate else 1.0 - shade
        known = np.ones(p.shape, dtype=bool) if info.mode == "trinary" or alpha is None else alpha == 255
    return known & ~(p > info.occupied_thresh) & (p < info.free_thresh)


def load_ros_map(path: str | os.PathLike) -> tuple[np.ndarray, MapFrame]:
    """A ``map_server`` map: ((N, N) bool grid, True = blocked, padded like every map; its
    :class:`MapFrame`). MapError naming the file and field for a bad YAML or image."""
    path = Path(path)
    if not path.is_file():
        raise MapError(f"map file not found: {path}")
    grid, frame = _read_ros(path)
    return pad_square(grid), frame


def _read_ros(path: Path) -> tuple[np.ndarray, MapFrame]:
    """((H, W) blocked grid, frame) of a ``map_server`` YAML and its image."""
    from PIL import Image, UnidentifiedImageError

    info = read_ros_yaml(path)
    img_path = Path(info.image).expanduser()
    if not img_path.is_absolute():
        img_path = path.parent / img_path
    if not img_path.is_file():
        raise _yaml_error(path, "image", f"image file not found: {img_path}")
    try:
        with Image.open(img_path) as im:
            if im.mode in ("1", "L", "RGB"):
                pixels = np.asarray(im.convert("RGB"))
            elif im.mode in ("LA", "La", "PA", "RGBA", "RGBa") or (im.mode == "P" and "transparency" in im.info):
                pixels = np.asarray(im.convert("RGBA"))
            elif im.mode == "P":
                pixels = np.asarray(im.convert("RGB"))
            else:
                raise _yaml_error(path, "image", f"{img_path}: pixel format {im.mode!r} is not supported "
                                  f"(8-bit gray, gray + alpha, RGB, RGBA or palette)")
    except (UnidentifiedImageError, OSError) as e:
        raise _yaml_error(path, "image", f"cannot read image {img_path}: {e}") from None
    h, w = pixels.shape[:2]
    if h == 0 or w == 0:
        raise _yaml_error(path, "image", f"image {img_path} is empty ({w} x {h} cells)")
    frame = MapFrame(info.resolution, (info.origin[0], info.origin[1]), info.origin[2], int(w), int(h))
    return ~ros_free(pixels, info), frame
