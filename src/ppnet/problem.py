"""The problem model shared by every planner, dataset and benchmark.

World: the square [0, S]^2 with S = ``world_size``. ``x`` runs along image columns,
``y`` along image rows (downwards); the origin is the top-left corner of the map image.
An N x N map image covers the whole world, so pixel (row r, col c) is the square
[c*S/N, (c+1)*S/N) x [r*S/N, (r+1)*S/N).

Obstacles are either circles ``(x, y, r)`` in world units, or an occupancy grid loaded
from a PNG / MovingAI ``.map`` file (``grid[r, c] == True`` means blocked).

A path (polyline of ``xy`` vertices) is *valid* iff it starts at ``start``, ends at
``goal``, stays inside the world and every point of it is at distance >= ``clearance``
from every obstacle (see :mod:`ppnet.geometry.validity`).

``problems.jsonl`` holds one JSON object per line::

    {"id": "...", "world_size": 50.0, "start": [x, y], "goal": [x, y],
     "clearance": 1.0, "circles": [[x, y, r], ...]}

or ``"map": "maps/foo.png"`` (relative to the .jsonl file) instead of ``"circles"``, or the
grid inline (``"grid_shape": [H, W], "grid_bits": base64 of np.packbits``; ``"map"`` is then
only a name): :meth:`Problem.to_dict` with ``inline_grid=True``, the form worker processes
receive, with no file to read.
Any other keys (``path``, ``cost``, ``files``, ``optimal_cost`` ...) are kept in
``Problem.extra`` and written back unchanged. One of them has a meaning for benchmarks:
``map_kind``, the family a problem was drawn from (maze, bugtrap, ...; written by the map
suite and the "maps" datasets), read as :attr:`Problem.family`; summaries report success
per family. A MovingAI scenario's problems (:mod:`ppnet.scenario`) have a ``bucket`` instead,
and that is their family. ``map_frame`` (a :class:`ppnet.maps.MapFrame` as a dict, set for ROS
``map_server`` maps by :func:`map_problem`) says how the world relates to the map's own frame, in
metres: :attr:`Problem.frame`.
"""

from __future__ import annotations

import base64
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterable

import numpy as np

from ppnet.io import atomic_write_text

try:  # a fast JSON parser for problems.jsonl (ProblemFile); the standard library's without it
    import orjson as _orjson
except ImportError:  # pragma: no cover - orjson is a dependency
    _orjson = None

REQUIRED = ("id", "world_size", "start", "goal", "clearance")
OBSTACLE_KEYS = ("circles", "map")
INLINE_GRID_KEYS = ("grid_shape", "grid_bits")  # a map's grid carried in the record itself
FAMILY_KEY = "map_kind"  # extra key naming the family a problem was drawn from
BUCKET_KEY = "bucket"  # extra key of a MovingAI scenario query's bucket (its family when no map_kind)
FRAME_KEY = "map_frame"  # extra key: the ROS map frame of the world (MapFrame.to_dict())


class ProblemError(ValueError):
    """Bad problem input. The message names the problem id and the offending field."""

    def __init__(self, problem_id: Any, field_name: str, message: str):
        self.problem_id = problem_id
        self.field_name = field_name
        self.message = message
        super().__init__(f"problem {problem_id!r}: field {field_name!r}: {message}")

    def __reduce__(self):  # pickled from a worker process with its three fields
        return type(self), (self.problem_id, self.field_name, self.message)


@dataclass
class Problem:
    """One planning problem. Coordinates are ``xy`` in world units."""

    id: Any  # str or int, written back as given
    world_size: float  # side S of the square world [0, S]^2
    start: tuple[float, float]  # xy
    goal: tuple[float, float]  # xy
    clearance: float  # required distance c > 0 between path and obstacles
    circles: np.ndarray | None = None  # (n, 3) float64: x, y, r; None for map problems
    map_path: str | None = None  # as written in the jsonl (relative to its folder)
    grid: np.ndarray | None = None  # (N, N) bool, True = obstacle; set for map problems
    extra: dict = field(default_factory=dict)  # every other key of the record

    @property
    def kind(self) -> str:
        return "circles" if self.circles is not None else "map"

    @property
    def family(self) -> str | None:
        """The family the problem was drawn from: ``extra["map_kind"]``, else a scenario query's
        ``"bucket K"``; None when unnamed."""
        v = self.extra.get(FAMILY_KEY)
        if v is None and self.extra.get(BUCKET_KEY) is not None:
            return f"bucket {self.extra[BUCKET_KEY]}"
        return None if v is None else str(v)

    @property
    def frame(self):
        """The :class:`ppnet.maps.MapFrame` of a ROS map problem (world <-> map frame, metres),
        None for every other problem."""
        d = self.extra.get(FRAME_KEY)
        if d is None:
            return None
        from ppnet.maps import MapFrame

        return MapFrame.from_dict(d)

    def to_dict(self, inline_grid: bool = False) -> dict:
        """The problems.jsonl record. ``inline_grid``: a map problem carries its grid in the
        record (``grid_shape``, ``grid_bits``) instead of relying on its file."""
        d: dict[str, Any] = {
            "id": self.id,
            "world_size": float(self.world_size),
            "start": [float(v) for v in self.start],
            "goal": [float(v) for v in self.goal],
            "clearance": float(self.clearance),
        }
        if self.circles is not None:
            d["circles"] = np.asarray(self.circles, dtype=np.float64).tolist()  # floats, one C pass
        else:
            d["map"] = self.map_path
            if inline_grid:
                g = np.asarray(self.grid, dtype=bool)
                d["grid_shape"] = [int(v) for v in g.shape]
                d["grid_bits"] = base64.b64encode(np.packbits(g.ravel()).tobytes()).decode()
        for k, v in self.extra.items():
            d[k] = v
        return d

    def occupancy(self, n: int) -> np.ndarray:
        """The obstacle grid at n x n pixels (True = blocked)."""
        from ppnet.render import circles_grid, resample_grid

        if self.circles is not None:
            return circles_grid(self.circles, self.world_size, n)
        return resample_grid(self.grid, n)


def _finite_number(pid, name, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ProblemError(pid, name, f"expected a number, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise ProblemError(pid, name, f"expected a finite number, got {value!r}")
    return v


def _clearance(pid, value) -> float:
    c = _finite_number(pid, "clearance", value)
    if c <= 0:
        raise ProblemError(pid, "clearance", f"must be > 0, got {c}")
    return c


def _point(pid, name, value) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise ProblemError(pid, name, f"expected [x, y], got {value!r}")
    return (_finite_number(pid, name, value[0]), _finite_number(pid, name, value[1]))


def problem_from_dict(d: Any, base_dir: str | os.PathLike | None = None,
                      check: bool = True, _no_bools: bool = False) -> Problem:
    """Build and (by default) validate a Problem from a parsed JSON record (``_no_bools``: its
    JSON text held no ``true`` / ``false``; :func:`read_problems` says so, for speed)."""
    if not isinstance(d, dict):
        raise ProblemError(None, "<record>", f"expected a JSON object, got {type(d).__name__}")
    pid = d.get("id")
    for k in REQUIRED:
        if k not in d:
            raise ProblemError(pid, k, "missing")
    if not isinstance(pid, (str, int)) or isinstance(pid, bool):
        raise ProblemError(pid, "id", f"expected a string or integer, got {pid!r}")
    S = _finite_number(pid, "world_size", d["world_size"])
    if S <= 0:
        raise ProblemError(pid, "world_size", f"must be > 0, got {S}")
    c = _clearance(pid, d["clearance"])
    start = _point(pid, "start", d["start"])
    goal = _point(pid, "goal", d["goal"])
    inline = "grid_bits" in d  # the grid in the record ("map", if any, is then only its name)
    has = [k for k in ("circles", "grid_bits" if inline else "map") if k in d]
    if len(has) != 1:
        raise ProblemError(pid, "circles/map", f"exactly one of 'circles' or 'map' required, got {has}")
    circles = map_path = grid = None
    if has[0] == "circles":
        raw = d["circles"]
        if not isinstance(raw, list):
            raise ProblemError(pid, "circles", f"expected a list of [x, y, r], got {raw!r}")
        circles = _circles_fast(raw, _no_bools)
        if circles is None:
            circles = _circles_checked(pid, raw)
    elif inline:
        grid = _inline_grid(pid, d)
        map_path = d.get("map")
    else:
        map_path = d["map"]
        if not isinstance(map_path, str) or not map_path:
            raise ProblemError(pid, "map", f"expected a file path, got {map_path!r}")
        from ppnet.maps import MapError, load_map

        full = Path(base_dir or ".") / map_path
        try:
            grid = load_map(full)
        except MapError as e:
            raise ProblemError(pid, "map", str(e)) from None
    extra = {k: v for k, v in d.items() if k not in REQUIRED + OBSTACLE_KEYS + INLINE_GRID_KEYS}
    p = Problem(pid, S, start, goal, c, circles, map_path, grid, extra)
    if check:
        validate_problem(p)
    return p


def _circles_fast(raw: list, no_bools: bool = False) -> np.ndarray | None:
    """(k, 3) circles when every entry is a well-formed [x, y, r] of numbers (finite, r >= 0), else
    None (then :func:`_circles_checked` finds and names the bad one). ``no_bools``: the record's
    JSON text holds no ``true`` / ``false`` (:func:`read_problems` looks), so numpy's own dtype says
    whether every value is a number, and no value is looked at in Python."""
    if no_bools and raw:
        try:
            a = np.array(raw)  # strings, None or ragged rows give a non-number dtype (or an error)
        except (ValueError, TypeError):
            return None
        if a.dtype.kind not in "fi" or a.ndim != 2 or a.shape[1] != 3:
            return None
        a = a.astype(np.float64, copy=False)
    else:
        if not all(type(item) in (list, tuple) and len(item) == 3 for item in raw):
            return None
        if not {type(v) for item in raw for v in item} <= {int, float}:
            return None
        a = np.array(raw, dtype=np.float64).reshape(-1, 3)
    if not (np.isfinite(a).all() and (a[:, 2] >= 0).all()):
        return None
    return a


def _circles_checked(pid, raw: list) -> np.ndarray:
    """(k, 3) circles, entry by entry: a ProblemError names the first bad entry."""
    rows = []
    for i, item in enumerate(raw):
        if not isinstance(item, (list, tuple)) or len(item) != 3:
            raise ProblemError(pid, f"circles[{i}]", f"expected [x, y, r], got {item!r}")
        x, y, r = (_finite_number(pid, f"circles[{i}]", v) for v in item)
        if r < 0:
            raise ProblemError(pid, f"circles[{i}]", f"radius must be >= 0, got {r}")
        rows.append((x, y, r))
    return np.array(rows, dtype=np.float64).reshape(-1, 3)


def _inline_grid(pid, d: dict) -> np.ndarray:
    shape = d.get("grid_shape")
    if (not isinstance(shape, list) or len(shape) != 2
            or not all(isinstance(v, int) and not isinstance(v, bool) and v > 0 for v in shape)):
        raise ProblemError(pid, "grid_shape", f"expected [rows, cols] > 0, got {shape!r}")
    try:
        bits = np.frombuffer(base64.b64decode(d["grid_bits"], validate=True), dtype=np.uint8)
    except (TypeError, ValueError) as e:
        raise ProblemError(pid, "grid_bits", f"not base64: {e}") from None
    h, w = shape
    if len(bits) * 8 < h * w:
        raise ProblemError(pid, "grid_bits", f"{len(bits) * 8} bits for a {h} x {w} grid")
    return np.unpackbits(bits)[: h * w].astype(bool).reshape(h, w)


def validate_problem(p: Problem) -> None:
    """Raise ProblemError unless start and goal are inside the world and clear by c."""
    ends = np.array([p.start, p.goal], dtype=np.float64)  # both in one call
    if p.circles is not None:  # what the circle checker's point_clearance calls, without building a checker
        from ppnet.geometry.distance import circle_points_clearance

        d = circle_points_clearance(ends, p.circles)
    else:
        from ppnet.geometry.validity import make_checker

        d = make_checker(p).point_clearance(ends)
    for k, (name, pt) in enumerate((("start", p.start), ("goal", p.goal))):
        x, y = pt
        inside = 0.0 <= x <= p.world_size and 0.0 <= y <= p.world_size
        if inside and d[k] >= p.clearance:
            continue
        frame = p.frame
        shown = f"{list(pt)}" if frame is None else "[{:.6g}, {:.6g}] (map frame, m)".format(*frame.to_map([pt])[0])
        if not inside:
            raise ProblemError(p.id, name, f"{shown} is outside the world [0, {p.world_size}]^2")
        raise ProblemError(p.id, name, f"{shown} is {float(d[k]):.3f} from an obstacle, "
                           f"closer than the clearance {p.clearance}")


_DIGITS_ONLY = bytes(48 if 48 <= b <= 57 else 32 for b in range(256))  # bytes.translate: digits kept, the rest blanked
_LONG_RUN = b"0" * 19  # an integer literal that may not fit in 64 bits has 19 digits or more


def _loads(line: str) -> Any:
    """``json.loads`` of one record, by orjson when it is installed (a dependency: 6 x faster on
    these records, the same values). What orjson refuses (``NaN`` literals, malformed text) and a
    line holding a run of 19 digits or more (where orjson may have read an integer past 64 bits as
    a float; floats as Python writes them have at most 17 significant digits, so such runs are
    rare: leading zeros of a small fraction) go to ``json.loads``, so the values and the error
    messages are the standard library's."""
    if _orjson is not None and _LONG_RUN not in line.encode().translate(_DIGITS_ONLY):
        try:
            return _orjson.loads(line)
        except _orjson.JSONDecodeError:
            pass
    return json.loads(line)


class ProblemFile:
    """The records of a problems.jsonl, each parsed when it is asked for (``file[k]``, in order by
    iteration): the forked workers of ``ppnet plan --workers W`` (:mod:`ppnet.bench.forked`) each
    parse the problems they plan, so the reading is shared by the cores instead of done in the
    parent before any planning starts. The same checks and error messages as :func:`read_problems`
    (a record's error names its line)."""

    def __init__(self, path: str | os.PathLike, check: bool = True):
        self.path, self.check = Path(path), check
        self._base = self.path.parent  # map paths are relative to the file's folder
        try:
            text = self.path.read_text()
        except OSError as e:
            raise ProblemError(None, "<file>", f"cannot read {self.path}: {e.strerror}") from None
        self.lines = [(n, ln) for n, ln in enumerate(text.splitlines(), 1) if ln.strip()]

    def __len__(self) -> int:
        return len(self.lines)

    def __getitem__(self, k: int) -> Problem:
        lineno, line = self.lines[k]
        try:
            d = _loads(line)
        except json.JSONDecodeError as e:
            raise ProblemError(None, "<json>", f"{self.path}:{lineno}: malformed JSON ({e.msg})") from None
        return problem_from_dict(d, base_dir=self._base, check=self.check,
                                 _no_bools="true" not in line and "false" not in line)

    def __iter__(self):
        return (self[k] for k in range(len(self)))


def read_problems(path: str | os.PathLike, check: bool = True) -> list[Problem]:
    """Read a problems.jsonl file. Errors name the line, problem id and field."""
    return list(ProblemFile(path, check))


def read_problem(path: str | os.PathLike) -> Problem:
    """One problem: a .json record, or a .jsonl file holding a single line (map paths
    relative to its folder)."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as e:
        raise ValueError(f"cannot read {path}: {e.strerror}") from None
    lines = [ln for ln in text.splitlines() if ln.strip()]
    try:
        rec = json.loads(text) if len(lines) != 1 else json.loads(lines[0])
    except json.JSONDecodeError as e:
        raise ValueError(f"{path}: not a JSON problem record ({e.msg}); "
                         f"for a file of problems use --problems") from None
    return problem_from_dict(rec, base_dir=path.parent)


def map_problem(map_file: str | os.PathLike, start, goal, clearance: float,
                world_size: float | None = None) -> Problem:
    """One problem on a map file; its id is the file's stem.

    An image or MovingAI ``.map`` covers [0, world_size]^2 (default 50); start, goal and clearance
    are world units. A ROS ``map_server`` YAML sets the world itself (S = N x resolution, no
    ``world_size``): start, goal and clearance are metres in the map frame, converted through its
    :class:`ppnet.maps.MapFrame` (kept in ``extra["map_frame"]``: :attr:`Problem.frame`); a start
    or goal off the map image is a ProblemError."""
    from ppnet.maps import ROS_SUFFIXES, load_ros_map

    map_file = Path(map_file)
    if map_file.suffix.lower() not in ROS_SUFFIXES:
        rec = {"id": map_file.stem, "world_size": 50.0 if world_size is None else world_size,
               "start": list(start), "goal": list(goal), "clearance": clearance, "map": str(map_file.resolve())}
        return problem_from_dict(rec)
    pid = map_file.stem
    if world_size is not None:
        raise ProblemError(pid, "world_size", f"a ROS map ({map_file}) sets its own size "
                           f"(cells x resolution); world_size is for images and .map files")
    grid, frame = load_ros_map(map_file)
    return framed_problem(pid, grid, frame, start, goal, clearance, str(map_file.resolve()))


def framed_problem(pid, grid: np.ndarray, frame, start, goal, clearance: float,
                   map_path: str | None = None) -> Problem:
    """A problem on a blocked ``grid`` (padded square, True = blocked, image rows: row 0 at the
    top) placed in a map frame by ``frame`` (a :class:`ppnet.maps.MapFrame`): start, goal and
    clearance in metres in that frame, as a ROS map gives them; a start or goal off the map is a
    ProblemError naming the map's extent."""
    c = _clearance(pid, clearance)
    where = map_path or "the grid"
    pts = []
    for name, value in (("start", start), ("goal", goal)):
        xy = _point(pid, name, value.tolist() if isinstance(value, np.ndarray) else value)
        w = frame.to_world([xy])
        if not frame.in_image(w)[0]:
            (x0, y0), (x1, y1) = frame.origin, frame.to_map([[frame.width * frame.resolution, 0.0]])[0]
            raise ProblemError(pid, name, f"{list(xy)} (map frame, m) is outside the map {where}: "
                               f"{frame.width} x {frame.height} cells of {frame.resolution:g} m, lower-left "
                               f"corner ({x0:g}, {y0:g}), upper-right ({x1:g}, {y1:g}), yaw {frame.yaw:g}")
        pts.append((float(w[0, 0]), float(w[0, 1])))
    p = Problem(pid, frame.world_size, pts[0], pts[1], c, None, map_path, grid, {FRAME_KEY: frame.to_dict()})
    validate_problem(p)
    return p


def iter_records(path: str | os.PathLike) -> Iterable[dict]:
    """Raw JSON records of a jsonl file (no validation)."""
    with open(path) as f:
        for line in f:
            if line.strip():
                yield json.loads(line)


def dumps_record(d: dict) -> str:
    """One canonical jsonl line (deterministic bytes)."""
    return json.dumps(d, separators=(", ", ": "))


def write_problems(path: str | os.PathLike, problems: Iterable[Problem | dict]) -> None:
    """Write problems (or raw records) to a jsonl file atomically."""
    lines = [dumps_record(p.to_dict() if isinstance(p, Problem) else p) for p in problems]
    atomic_write_text(path, "".join(line + "\n" for line in lines))
