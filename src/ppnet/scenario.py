"""MovingAI scenario files (``.scen``) as problem sets: one :class:`ppnet.problem.Problem` per query.

Format (N. Sturtevant's grid pathfinding benchmarks): an optional ``version 1`` line, then one
query per line, tab-separated: bucket, map file, map width, map height, start x, start y, goal x,
goal y, optimal length; x is the column, y the row (0-based, top-left origin), the length is the
**octile** optimum (8-connected, diagonal sqrt 2, no corner cutting, a point agent). The map
file is found relative to the ``.scen`` file: as written, else by its name alone.

Each query becomes a problem in which

- one map cell is one world unit: the W x H map, padded to N = max(W, H) with blocked cells, is
  the world [0, N]^2 (S = N);
- start and goal are the centres of their cells, (x + 0.5, y + 0.5);
- the clearance is the one given, in cells; the default, :data:`DEFAULT_CLEARANCE` = 0.5, is the
  largest at which every query stays solvable: every octile path keeps at least 0.5 from the
  blocked cells (a straight move runs along a row or column of centres; a diagonal move between
  two free orthogonal neighbours passes the nearest blocked square at >= 0.5), so at c = 0.5 the
  file's octile length is an upper bound on the shortest path with clearance;
- ``id`` is the query's index in the file (0-based); ``extra`` holds ``bucket``,
  ``octile_optimum`` (the file's length, in cells = world units) and ``scenario`` (the file's
  name); ``map_path`` is the map column as written. The bucket is the problem's family
  (:attr:`ppnet.problem.Problem.family`: ``"bucket K"``), which benchmark summaries group by.
"""

from __future__ import annotations

import math
import os
from pathlib import Path

from ppnet.maps import MapError, pad_square, read_grid
from ppnet.problem import BUCKET_KEY, Problem, ProblemError, validate_problem

DEFAULT_CLEARANCE = 0.5  # cells: every query of a scenario is solvable at this clearance (see above)
OCTILE_KEY = "octile_optimum"  # extra key: the scenario's optimal octile length (world units)


def _find_map(scen: Path, name: str) -> Path | None:
    for cand in (scen.parent / name, scen.parent / Path(name).name):
        if cand.is_file():
            return cand
    return None


def read_scenario(path: str | os.PathLike, clearance: float = DEFAULT_CLEARANCE) -> list[Problem]:
    """The queries of a MovingAI ``.scen`` file as problems (see the module doc). Errors name the
    file, the line and the field (ProblemError, the problem id being ``FILE:LINE``)."""
    path = Path(path)
    try:
        lines = path.read_text().splitlines()
    except (OSError, UnicodeDecodeError) as e:
        raise ProblemError(None, "<file>", f"cannot read scenario {path}: {e}") from None
    if not (isinstance(clearance, (int, float)) and math.isfinite(clearance) and clearance > 0):
        raise ProblemError(None, "clearance", f"must be a number > 0, got {clearance!r}")
    maps: dict[Path, tuple] = {}  # map file -> ((H, W) as read, (N, N) padded grid shared by its queries)
    out = []
    for lineno, line in enumerate(lines, 1):
        if not line.strip() or (lineno == 1 and line.split()[0].lower() == "version"):
            continue
        where = f"{path.name}:{lineno}"
        fields = line.split("\t") if "\t" in line else line.split()
        if len(fields) != 9:
            raise ProblemError(where, "<line>", f"expected 9 fields (bucket, map, width, height, start x, "
                               f"start y, goal x, goal y, optimal length), got {len(fields)}")
        bucket, map_name = fields[0].strip(), fields[1].strip()
        try:
            bucket_v = int(bucket)
            w, h, sx, sy, gx, gy = (int(v) for v in fields[2:8])
            opt = float(fields[8])
        except ValueError as e:
            raise ProblemError(where, "<line>", f"not a number: {e}") from None
        map_file = _find_map(path, map_name)
        if map_file is None:
            raise ProblemError(where, "map", f"map {map_name!r} not found next to {path} "
                               f"(looked for {path.parent / map_name} and {path.parent / Path(map_name).name})")
        if map_file not in maps:
            try:
                raw = read_grid(map_file)
            except MapError as e:
                raise ProblemError(where, "map", str(e)) from None
            maps[map_file] = (raw.shape, pad_square(raw))
        shape, grid = maps[map_file]
        if shape != (h, w):
            raise ProblemError(where, "map", f"the scenario says {w} x {h} cells, {map_file} has "
                               f"{shape[1]} x {shape[0]}")
        for name, (x, y) in (("start", (sx, sy)), ("goal", (gx, gy))):
            if not (0 <= x < w and 0 <= y < h):
                raise ProblemError(where, name, f"cell ({x}, {y}) is outside the {w} x {h} map")
            if grid[y, x]:
                raise ProblemError(where, name, f"cell ({x}, {y}) is blocked in {map_file}")
        n = grid.shape[0]
        p = Problem(len(out), float(n), (sx + 0.5, sy + 0.5), (gx + 0.5, gy + 0.5), float(clearance),
                    None, map_name, grid, {BUCKET_KEY: bucket_v, OCTILE_KEY: opt, "scenario": path.name})
        try:
            validate_problem(p)
        except ProblemError as e:
            raise ProblemError(where, e.field_name, e.message) from None
        out.append(p)
    if not out:
        raise ProblemError(None, "<file>", f"scenario {path} has no queries")
    return out
