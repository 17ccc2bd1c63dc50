"""The page's request handlers as plain functions: JSON-like dicts in, dicts out.

Every handler raises ``ValueError`` (``ProblemError``, ``MapError`` ...) with one line for bad
input; :mod:`ppnet.serve.app` turns it into ``{"error": message}`` with status 400, and the page
shows the message. Problems travel as ``problems.jsonl`` records (:meth:`ppnet.problem.Problem.to_dict`
with ``inline_grid=True`` for maps: ``grid_shape`` + ``grid_bits``), results as the records
``ppnet plan`` prints (:func:`ppnet.bench.export.result_record`), so that a case saved from the
page is a problems.jsonl line (its results under the extra key ``results``) that ``ppnet plan
--problem`` and ``ppnet bench`` read as it is.

Limits (:class:`ServeConfig`): the request body, the map side, the number of circles, the run time
of one planner run; a run past its limit is stopped (:mod:`ppnet.serve.pool`).
"""

from __future__ import annotations

import io
import math
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ppnet.problem import Problem, ProblemError, problem_from_dict

PAGE_PLANNERS = ("ppnet", "ppnet_astar", "astar", "bitstar", "mpnet", "optimum")  # what the page offers
LEARNED = ("ppnet", "ppnet_astar")  # planners whose predicted maps the page can overlay
OMPL_PAGE = ("bitstar",)  # planners with a time budget (OMPL): the page's "OMPL time limit"
IMAGE_SUFFIXES = (".png", ".pgm", ".bmp", ".gif", ".jpg", ".jpeg", ".tif", ".tiff", ".ppm", ".webp")


@dataclass
class ServeConfig:
    host: str = "127.0.0.1"  # address the server listens on (local only by default)
    port: int = 8000  # its port
    workers: int = 2  # planner worker processes (runs at once); each holds its planners warm
    run_timeout_s: float = 30.0  # wall-clock limit of one planner run; past it the run is stopped
    ompl_time_limit_s: float = 1.0  # default OMPL budget per run (the page may ask for up to run_timeout_s / 2)
    max_request_bytes: int = 8 * 2**20  # request body limit (uploads, problems), bytes
    max_map_side: int = 1024  # longest side of an uploaded or drawn map, cells
    max_circles: int = 5000  # circles of a circle world
    preload: tuple = ("ppnet", "astar")  # planners every worker builds and warms at start
    planners: tuple = PAGE_PLANNERS  # the planners the page may run (names of ppnet.planners.PLANNERS)
    planner_options: dict = field(default_factory=dict)  # {planner: options} for every run (e.g. backend)

    def limits(self) -> dict:
        return {"max_request_bytes": self.max_request_bytes, "max_map_side": self.max_map_side,
                "max_circles": self.max_circles, "run_timeout_s": self.run_timeout_s,
                "ompl_time_limit_s": self.ompl_time_limit_s}


# ----------------------------------------------------------------------------- small checks


def _number(body: dict, key: str, default=None, low: float | None = None, high: float | None = None) -> float:
    v = body.get(key, default)
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
        raise ValueError(f"{key!r} must be a finite number, got {v!r}")
    if (low is not None and v < low) or (high is not None and v > high):
        raise ValueError(f"{key!r} must be in [{low}, {high}], got {v!r}")
    return float(v)


def _int(body: dict, key: str, default=None, low: int = 0, high: int = 2**31 - 1) -> int:
    v = body.get(key, default)
    if isinstance(v, bool) or not isinstance(v, int) or not low <= v <= high:
        raise ValueError(f"{key!r} must be an integer in [{low}, {high}], got {v!r}")
    return int(v)


def _object(body, what: str) -> dict:
    if not isinstance(body, dict):
        raise ValueError(f"{what} must be a JSON object, got {type(body).__name__}")
    return body


def _map_side_ok(h: int, w: int, cfg: ServeConfig, what: str) -> None:
    if max(h, w) > cfg.max_map_side:
        raise ValueError(f"{what} is {w} x {h} cells: larger than the limit of {cfg.max_map_side} cells per side")


def check_record(rec, cfg: ServeConfig) -> Problem:
    """A problem record from the page, size-checked before it is decoded, then read and checked
    like a problems.jsonl line (start and goal inside the world, clear of obstacles by the
    clearance: ``ProblemError`` naming the field otherwise)."""
    rec = _object(rec, "the problem")
    if "grid_shape" in rec and isinstance(rec["grid_shape"], list) and len(rec["grid_shape"]) == 2:
        h, w = rec["grid_shape"]
        if isinstance(h, int) and isinstance(w, int):
            _map_side_ok(h, w, cfg, "the map")
    elif "map" in rec and "grid_bits" not in rec:
        raise ProblemError(rec.get("id"), "map", f"names the file {rec['map']!r}: the page needs the map itself "
                           f"(grid_shape + grid_bits, as the page saves it); upload the map file instead")
    if isinstance(rec.get("circles"), list) and len(rec["circles"]) > cfg.max_circles:
        raise ProblemError(rec.get("id"), "circles", f"{len(rec['circles'])} circles: more than the limit of "
                           f"{cfg.max_circles}")
    return problem_from_dict(rec)


def _page_record(p: Problem) -> dict:
    """The record the page holds: inline grid for maps, no dataset label (path, files, cost)."""
    d = p.to_dict(inline_grid=p.grid is not None)
    for k in ("path", "files", "cost"):
        d.pop(k, None)
    return d


# ----------------------------------------------------------------------------- info and worlds


def info(cfg: ServeConfig) -> dict:
    """What the page needs to build its controls: planners, families, limits."""
    from ppnet.data.mapsuites import SUITE_KINDS

    return {"planners": list(cfg.planners), "learned": list(LEARNED),
            "ompl": list(OMPL_PAGE), "families": list(SUITE_KINDS), "limits": cfg.limits()}


def random_world(body: dict, cfg: ServeConfig) -> dict:
    """``{"seed", "clearance"}`` -> ``{"problem"}``: EDaGe-PP sample 0 of dataset ``seed`` (the
    generator of ``ppnet generate``: a circle world with its start and goal)."""
    from ppnet.data.edage import EdageConfig
    from ppnet.data.registry import generate_sample

    body = _object(body, "the request")
    seed = _int(body, "seed", 0)
    c = _number(body, "clearance", 1.0, 0.05, 10.0)
    p = generate_sample(seed, 0, EdageConfig(clearance=c)).problem
    p.id = f"edage_s{seed}_c{c:g}"
    p.extra = {"source": f"EDaGe-PP seed {seed}"}
    return {"problem": _page_record(p)}


def family_world(body: dict, cfg: ServeConfig) -> dict:
    """``{"family", "seed", "clearance"}`` -> ``{"problem"}``: a map of that map-suite family
    (:func:`ppnet.data.mapsuites.suite_map`; 256 px over 50 units, the large ones 1024 px over 200)
    with a start and a goal at least 0.4 x the side apart, both clear by the clearance (not
    checked for a path: the page is where one finds out)."""
    from ppnet.data.mapmakers import draw_ends
    from ppnet.data.mapsuites import SUITE_KINDS, suite_map

    body = _object(body, "the request")
    kind = body.get("family")
    if kind not in SUITE_KINDS:
        raise ValueError(f"unknown map family {kind!r}; valid: {', '.join(SUITE_KINDS)}")
    seed = _int(body, "seed", 0)
    c = _number(body, "clearance", 1.0, 0.05, 10.0)
    rng = np.random.default_rng([seed, SUITE_KINDS.index(kind)])
    for _ in range(50):
        grid, hint, side, S = suite_map(kind, rng, 256, c, 50.0)
        ends = draw_ends(rng, grid, S, c, hint=hint)  # hint: the bug trap's inside
        if ends is None:
            continue
        s, g = ends
        p = Problem(f"{kind}_s{seed}", S, (float(s[0]), float(s[1])), (float(g[0]), float(g[1])), c, grid=grid,
                    map_path=f"{kind}_s{seed}.png", extra={"map_kind": kind, "source": f"map suite {kind} seed {seed}"})
        return {"problem": _page_record(p)}
    raise ValueError(f"no {kind} map with two points clear by {c:g} in 50 draws; try a smaller clearance")


# ----------------------------------------------------------------------------- uploads


def _image_side(data: bytes, name: str) -> tuple[int, int]:
    """(height, width) of an image from its header, before decoding it (no decompression bombs)."""
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(io.BytesIO(data)) as im:
            w, h = im.size
    except UnidentifiedImageError:
        raise ValueError(f"cannot read map image {name!r}: not an image format Pillow knows") from None
    except OSError as e:
        raise ValueError(f"cannot read map image {name!r}: {e}") from None
    return h, w


def _safe_name(name: str) -> str:
    base = Path(str(name).replace("\\", "/")).name
    if not base or base in (".", ".."):
        raise ValueError(f"bad file name {name!r}")
    return base


def upload_map(files: list[tuple[str, bytes]], cfg: ServeConfig, world_size: float = 50.0) -> dict:
    """Uploaded map files -> ``{"map"}``: ``{"id", "world_size", "grid_shape", "grid_bits", "map",
    ["map_frame"]}`` (a problem record without start, goal and clearance; the page adds them).

    One file: an image (PNG, PGM ...; white free, black blocked) or a MovingAI ``.map``, covering
    [0, world_size]^2. Two files: a ROS ``map_server`` YAML and its image (the world is then the
    map's, in metres: S = side x resolution, and the record keeps the map frame)."""
    from ppnet.maps import ROS_SUFFIXES, MapError, load_map, load_ros_map

    if not files:
        raise ValueError("no file uploaded")
    if len(files) > 2:
        raise ValueError(f"upload one map file, or a ROS YAML with its image; got {len(files)} files")
    total = sum(len(d) for _, d in files)
    if total > cfg.max_request_bytes:
        raise ValueError(f"upload of {total} bytes: larger than the limit of {cfg.max_request_bytes} bytes")
    named = [(_safe_name(n), d) for n, d in files]
    yamls = [(n, d) for n, d in named if Path(n).suffix.lower() in ROS_SUFFIXES]
    others = [(n, d) for n, d in named if Path(n).suffix.lower() not in ROS_SUFFIXES]
    for n, d in others:
        suffix = Path(n).suffix.lower()
        if suffix not in IMAGE_SUFFIXES + (".map",):
            raise ValueError(f"{n!r}: not a map file (an image: {', '.join(IMAGE_SUFFIXES)}; a MovingAI .map; "
                             f"or a ROS .yaml with its image)")
        if not d:
            raise ValueError(f"{n!r} is empty")
        if suffix != ".map":
            _map_side_ok(*_image_side(d, n), cfg, f"map image {n!r}")
    frame = None
    with tempfile.TemporaryDirectory(prefix="ppnet-serve-") as tmp:
        tmp = Path(tmp)
        try:
            if yamls:
                if len(yamls) != 1 or len(others) != 1:
                    raise ValueError("a ROS map is two files: its .yaml and the image it names")
                yname, ydata = yamls[0]
                iname, idata = others[0]
                ydata, image = _ros_yaml_for_upload(ydata, yname)
                (tmp / yname).write_bytes(ydata)
                (tmp / image).write_bytes(idata)  # the second file is the image, whatever its name
                grid, frame = load_ros_map(tmp / yname)
                name, S = yname, frame.world_size
            else:
                if len(others) != 1:
                    raise ValueError("upload one map file (or a ROS .yaml with its image)")
                name, data = others[0]
                S = _number({"world_size": world_size}, "world_size", 50.0, 1e-3, 1e6)
                (tmp / name).write_bytes(data)
                grid = load_map(tmp / name)
        except MapError as e:
            raise ValueError(str(e).replace(str(tmp) + "/", "")) from None
    _map_side_ok(*grid.shape, cfg, f"map {name!r}")
    if grid.all():
        raise ValueError(f"map {name!r} has no free cell (white = free, black = blocked)")
    p = Problem(Path(name).stem, float(S), (0.0, 0.0), (0.0, 0.0), 1.0, grid=grid, map_path=name,
                extra={} if frame is None else {"map_frame": frame.to_dict()})
    d = p.to_dict(inline_grid=True)
    for k in ("start", "goal", "clearance"):
        d.pop(k)
    return {"map": d}


def _ros_yaml_for_upload(ydata: bytes, yname: str) -> tuple[bytes, str]:
    """(the YAML with its ``image`` pointing at the uploaded image beside it, that image's file
    name): the image keeps the base name the YAML gives it (a folder or an absolute path dropped)."""
    import yaml

    try:
        info = yaml.safe_load(ydata.decode("utf-8"))
    except (UnicodeDecodeError, yaml.YAMLError) as e:
        raise ValueError(f"ROS map {yname!r}: not a YAML file ({type(e).__name__})") from None
    if not isinstance(info, dict) or not isinstance(info.get("image"), str) or not info["image"]:
        raise ValueError(f"ROS map {yname!r}: field 'image' (the image file's name) missing")
    image = _safe_name(info["image"])
    if image == yname:
        raise ValueError(f"ROS map {yname!r}: its image has the YAML's own name")
    info["image"] = image
    return yaml.safe_dump(info).encode(), image


# ----------------------------------------------------------------------------- planning


def plan(body: dict, cfg: ServeConfig, pool) -> dict:
    """``{"problem", "planner", ["time_limit"], ["overlays"]}`` -> ``{"result", "overlays"}``.

    ``result``: the record ``ppnet plan`` prints (:func:`ppnet.bench.export.result_record`) plus
    ``verified`` (the path passed the exact checker again, here), ``server_ms`` (this handler's wall
    time, the run included) and ``error`` (a run that timed
    out, crashed or raised: a failure with that reason). ``overlays``: a learned planner's predicted
    path space and waypoint probability map as PNG data URLs (:func:`ppnet.serve.pool.overlay_pngs`)."""
    from ppnet.bench.export import result_record
    from ppnet.bench.rows import BenchRow, failure
    from ppnet.bench.workers import HIDDEN_KEYS
    from ppnet.geometry.validity import check_path

    t0 = time.perf_counter()
    body = _object(body, "the request")
    name = body.get("planner")
    if name not in cfg.planners:
        raise ValueError(f"unknown planner {name!r}; the page runs: {', '.join(cfg.planners)}")
    problem = check_record(body.get("problem"), cfg)
    options = {}
    if name in OMPL_PAGE:
        options["time_limit"] = _number(body, "time_limit", cfg.ompl_time_limit_s, 0.01, cfg.run_timeout_s / 2)
    record = problem.to_dict(inline_grid=problem.grid is not None)
    for k in HIDDEN_KEYS + ("results",):
        record.pop(k, None)
    want = bool(body.get("overlays", True)) and name in LEARNED
    answer = pool.run(name, options, record, want, cfg.run_timeout_s)
    res = answer.result if answer.result is not None else failure(problem, answer.error or "no answer")
    row = BenchRow.from_dict({"planner": name, **res})
    out = result_record(problem, row)
    out["verified"] = bool(row.success and check_path(problem, np.asarray(row.path, dtype=np.float64)).valid)
    if answer.error:
        out["error"] = answer.error
        out["timed_out"] = answer.timed_out
    out["server_ms"] = (time.perf_counter() - t0) * 1e3  # this handler, the planner's run included
    return {"result": out, "overlays": answer.overlays}


# ----------------------------------------------------------------------------- saved cases


def load_case(body, cfg: ServeConfig) -> dict:
    """A case saved from the page (a problems.jsonl record, its results under ``results``), or any
    problems.jsonl record with its map inline / its circles -> ``{"problem", "results"}``, checked
    like a problem the page sends (results: their rows as saved; a ROS map's paths in its frame,
    ``path_world`` in world units, as ``ppnet plan`` writes them)."""
    body = _object(body, "the file")
    results = body.get("results", [])
    if not isinstance(results, list) or not all(isinstance(r, dict) for r in results):
        raise ValueError("'results' must be a list of result records")
    p = check_record({k: v for k, v in body.items() if k != "results"}, cfg)
    for r in results:
        if not isinstance(r.get("planner"), str) or not isinstance(r.get("path", []), list):
            raise ValueError("each result record needs 'planner' and a 'path' list")
    return {"problem": _page_record(p), "results": results}
