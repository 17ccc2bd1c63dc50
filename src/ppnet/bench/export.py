"""One problem's result as files a user takes elsewhere: JSON and CSV, in the problem's own units.

:func:`result_record` is the JSON object ``ppnet plan`` prints and ``--out path.json`` writes: the
result row (planner, id, success, reason, cost, time_ms and the planner's stage flags such as
``solved_by``, ``fallback_used``, ``no_path``) with the path in the problem's frame: for a ROS map
problem (:attr:`ppnet.problem.Problem.frame`) the map frame in metres (``"frame": "map"``; the
world-unit path stays in ``path_world``), otherwise world units (``"frame": "world"``). The cost
is the same number in both (the frames differ by a rotation and a translation). ``--csv`` writes
that path as ``x,y`` rows. Both writes are atomic.
"""

from __future__ import annotations

import numpy as np

from ppnet.bench.rows import BenchRow
from ppnet.io import atomic_write_text
from ppnet.problem import Problem


def result_record(problem: Problem, row: BenchRow) -> dict:
    """The result of ``row`` for ``problem`` with its path (and start, goal) in the problem's frame."""
    d = row.to_dict(ratios=False)
    frame = problem.frame
    if frame is None:
        d.update(frame="world", units="world", start=[float(v) for v in problem.start],
                 goal=[float(v) for v in problem.goal], clearance=float(problem.clearance))
        return d
    world = np.asarray(row.path or [], dtype=np.float64).reshape(-1, 2)
    d["path"] = frame.to_map(world).tolist() if len(world) else []
    ends = frame.to_map([problem.start, problem.goal])
    d.update(frame="map", units="m", start=ends[0].tolist(), goal=ends[1].tolist(),
             clearance=float(problem.clearance), path_world=world.tolist(), map_frame=frame.to_dict())
    return d


def write_json(path, record: dict) -> None:
    import json

    atomic_write_text(path, json.dumps(record) + "\n")  # one line: a .json file and a one-line .jsonl


def write_csv(path, record: dict) -> None:
    """The record's path as ``x,y`` rows under a header (only the header when there is no path)."""
    rows = "".join(f"{x!r},{y!r}\n" for x, y in record.get("path") or [])
    atomic_write_text(path, "x,y\n" + rows)
