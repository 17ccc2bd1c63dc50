"""One training sample: its type, how a labelled problem becomes one, and its files on disk.

Every generator (EDaGe-PP, the map-kind generator, planner-labelled data) ends in
:func:`labelled_sample`: a problem, an obstacle raster and a label path give the three
images the networks learn from. :func:`write_sample` is the one writer of a sample's files
and :func:`sample_record` its ``problems.jsonl`` record; :func:`load_sample_arrays` reads the
images back. Files of sample i (paths relative to the dataset folder)::

    samples/0000/0000042_problem.png     I_Prob, RGB (palette PNG: white, black, red)
    samples/0000/0000042_space.png       I_S, 1-bit
    samples/0000/0000042_waypoints.png   I_P, 1-bit
    samples/0000/0000042_map.png         map problems only: the obstacle raster outside the tube
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ppnet.io import atomic_write_bytes, load_png, png_bytes
from ppnet.problem import Problem
from ppnet.render import problem_image, tube_mask, waypoint_mask

PALETTE = [255, 255, 255, 0, 0, 0, 255, 0, 0]  # white free, black obstacle, red marker


@dataclass
class Sample:
    index: int
    problem: Problem  # circle world, or a map (grid) problem for "mixed" / "maps"; extra = {"path", "cost", ...}
    image: np.ndarray  # (N, N, 3) uint8 RGB, I_Prob
    space: np.ndarray  # (N, N) bool, I_S
    waypoints: np.ndarray  # (N, N) bool, I_P
    path: np.ndarray  # (k, 2) float64 xy, the label path
    stats: dict = field(default_factory=dict)  # generation diagnostics


def labelled_sample(index: int, path: np.ndarray, grid: np.ndarray, cfg, circles: np.ndarray | None = None,
                    ends: tuple | None = None, extra: dict | None = None, stats: dict | None = None) -> Sample:
    """The Sample of a labelled problem: ``grid`` (N x N, True = blocked) is the obstacle raster
    at the image resolution, ``path`` the label, ``cfg`` the generator's settings (an
    :class:`~ppnet.data.edage.EdageConfig`: its clearance, world size and marker). I_S is the
    label's clearance tube, I_P its pixel line, I_Prob the obstacles outside the tube with
    start / goal markers (``ends`` = (start, goal), default the path's ends). Circle worlds keep
    ``circles``; otherwise the problem is a map whose grid is the raster outside the tube.
    extra = {"path", "cost", **extra}."""
    S, c, N, marker = cfg.world_size, cfg.clearance, grid.shape[0], cfg.marker
    start, goal = (path[0], path[-1]) if ends is None else ends
    space = tube_mask(path, c, S, N)
    image = problem_image(grid & ~space, start, goal, S, marker)
    wp = waypoint_mask(path, S, N)
    cost = float(np.sum(np.hypot(*np.diff(path, axis=0).T)))
    problem = Problem(
        id=int(index), world_size=S, start=(float(start[0]), float(start[1])),
        goal=(float(goal[0]), float(goal[1])), clearance=c, circles=circles,
        grid=grid & ~space if circles is None else None,
        extra={"path": path.tolist(), "cost": cost, **(extra or {})})
    return Sample(int(index), problem, image, space, wp, path, stats or {})


def sample_files(index: int, with_map: bool = False) -> dict[str, str]:
    """The files of sample ``index``, relative to the dataset folder (``map`` for map problems)."""
    d = f"samples/{index // 1000:04d}"
    keys = ("problem", "space", "waypoints") + (("map",) if with_map else ())
    return {k: f"{d}/{index:07d}_{k}.png" for k in keys}


def problem_png(img: np.ndarray) -> bytes:
    """The RGB problem image as a lossless 3-colour palette PNG (decodes to the same RGB)."""
    from PIL import Image
    import io

    idx = np.zeros(img.shape[:2], dtype=np.uint8)
    idx[(img[..., 0] == 0)] = 1
    idx[(img[..., 0] == 255) & (img[..., 1] == 0)] = 2
    im = Image.fromarray(idx, mode="P")
    im.putpalette(PALETTE)
    buf = io.BytesIO()
    im.save(buf, format="PNG", compress_level=1)
    return buf.getvalue()


def sample_record(s: Sample) -> dict:
    """The problems.jsonl record of a sample: the problem (schema of :mod:`ppnet.problem`) plus
    ``path``, ``cost``, the generator's extras and ``files``. Map problems (mixed and maps
    obstacles) name the sample's own obstacle PNG as their map (``files["map"]``)."""
    files = sample_files(s.index, with_map=s.problem.circles is None)
    d = s.problem.to_dict()
    if "map" in files:
        d["map"] = files["map"]  # replaces the null map path, keeping the key order
    d["files"] = files
    return d


def sample_bytes(s: Sample) -> tuple[dict, dict[str, bytes]]:
    """(record, {file relative to the dataset folder: its PNG bytes}) of a sample: what
    :func:`write_sample` writes (a Ray worker returns this, the driver writes it)."""
    files = sample_files(s.index, with_map=s.problem.circles is None)
    data = {"problem": problem_png(s.image), "space": png_bytes(s.space), "waypoints": png_bytes(s.waypoints)}
    if "map" in files:
        data["map"] = png_bytes(~s.problem.grid)
    return sample_record(s), {files[k]: b for k, b in data.items()}


def write_files(root: str | os.PathLike, data: dict[str, bytes], atomic: bool = True) -> None:
    """Write {relative path: bytes} under ``root`` (folders made by the caller). ``atomic=False``
    writes in place: for chunked generation, where the chunk record written last (atomically)
    is what marks the images complete."""
    root = Path(root)
    for rel, b in data.items():
        if atomic:
            atomic_write_bytes(root / rel, b)
        else:
            with open(root / rel, "wb") as f:
                f.write(b)


def write_sample(root: str | os.PathLike, s: Sample, atomic: bool = True) -> dict:
    """Write the PNGs of a sample and return its record (``atomic``: :func:`write_files`)."""
    rec, data = sample_bytes(s)
    write_files(root, data, atomic)
    return rec


def load_sample_arrays(root: str | os.PathLike, rec: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(image RGB uint8, space bool, waypoints bool) of one record of a dataset."""
    root = Path(root)
    f = rec["files"]
    return (load_png(root / f["problem"]), load_png(root / f["space"]).astype(bool),
            load_png(root / f["waypoints"]).astype(bool))
