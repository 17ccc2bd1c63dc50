"""Every knob of the learned planner, in one place: :class:`PPNetConfig` (with the extraction's
:class:`ExtractConfig` nested in it).

Each field has a type, a default (the planner's behaviour as shipped) and a one-line doc
(``field(metadata={"doc": ...})``). ``PPNetConfig.from_options(dict)`` is the door for options
from outside (``--option key=value`` of ``ppnet plan`` / ``ppnet bench``, keyword arguments of
``PPNetPlanner`` / ``AutoPPNetPlanner``): the extraction's knobs are named flat there
(``decoder=astar``, ``fine_corridors=[[0.1, 2]]``), unknown keys raise a ValueError listing the
valid ones, values are checked and coerced (str / int / float / bool / JSON lists) and a bad one
raises one ValueError naming the knob. ``ppnet plan --list-planners --verbose`` prints
:func:`knobs`.

This module imports nothing heavy (the command line lists the knobs without torch or numba).
"""

from __future__ import annotations

import json
import typing
from dataclasses import MISSING, dataclass, field, fields, replace

DECODERS = ("greedy", "astar", "hybrid", "bridge", "paper")
VIEWS = ("model", "auto")
FALLBACKS = ("astar",)
VIEW_STEP = 32  # a fact, not a knob: network input sides are multiples of this (the U-Nets halve the side 5 times)


def _doc(text: str, default=MISSING, factory=MISSING):
    if factory is not MISSING:
        return field(default_factory=factory, metadata={"doc": text})
    return field(default=default, metadata={"doc": text})


@dataclass(frozen=True)
class ExtractConfig:
    """From PPNet's maps to a checked world path (:func:`ppnet.planners.ppnet.extract.extract_path`)."""

    decoder: str = _doc("greedy (the paper's walk on M, with the stages below) | astar (corridor search in the "
                        "space) | hybrid (both, then fine, unrestricted, bridge) | bridge | paper (the paper's rule "
                        "alone: every knob below but goal_radius, walk_steps and paper_trail is ignored)", "hybrid")
    repair: bool = _doc("push vertices of an invalid raw path off the obstacles (undoes pixel snapping)", True)
    shortcut: bool = _doc("line-of-sight shortcut of the raw path", True)
    taut: bool = _doc("pull-taut after the shortcut (beyond the paper; needs shortcut)", True)
    goal_radius: float = _doc("pixels: the walk stops this close to the goal pixel", 1.5)
    walk_steps: int = _doc("the walk fails after this many x N steps (N: the view side)", 4)
    paper_trail: bool = _doc("paper: on leaving a pixel the walk also excludes its 8 neighbours, not only the "
                             "pixel (it cannot turn back along a parallel lane of M's ridge; the paper is silent)",
                             False)
    centre_weight: float = _doc("corridor search: extra cost of a step at the corridor's edge", 4.0)
    safe: bool = _doc("decoders step only on safe cells first (beyond the paper; see safe_cells)", True)
    safe_circles: bool = _doc("hybrid on circle worlds: the safe-cell stages first there too (false: the walk and the "
                              "corridor search start unrestricted and repair where needed, the bridge keeps to the safe "
                              "cells; on the 2,000 held-out problems faster and no longer, docs/speed.md; maps keep them)",
                              False)
    smooth_px: float = _doc("the walk runs on M blurred by a Gaussian of this sigma, px (0 = off; beyond the paper)",
                            1.0)
    walk_first: bool = _doc("hybrid, on the safe cells: the corridor search only where the walk on M gave no valid "
                            "path (false: both, the shorter valid path kept; the levers of benchmarks/bench_speed.py "
                            "compare the two)", True)
    bridge: bool = _doc("hybrid: the bridge decoder as the last stage (needs P(space); beyond the paper)", True)
    fine: int = _doc("hybrid, maps finer than the model: the corridor search again on the map's own grid, at most "
                     "this side (0 = off; beyond the paper)", 2048)
    fine_corridors: tuple = _doc("fine search: (P(space) threshold, dilation in model px) corridors tried in order, "
                                 "each only when its view pixels join start and goal",
                                 ((0.1, 2), (0.02, 6), (0.005, 12), (0.001, 24)))
    fine_seed_radius: float = _doc("fine search: cells within which start and goal join the fine grid", 2.5)
    fine_band: int = _doc("fine search: first only in a band of this many view px about the corridor's cheapest "
                          "view-pixel path, the whole corridor when that fails (0 = off)", 3)
    bridge_weight: float = _doc("bridge decoder: a step outside the predicted space costs 1 + this", 10.0)
    bridge_min_inside: float = _doc("bridge decoder: least fraction of its cells inside the predicted space "
                                    "(else refused: that is A*, not PPNet)", 0.5)
    repair_step: float = _doc("repair: the raw path is densified to this many model pixels", 0.5)

    def __post_init__(self):
        if self.decoder not in DECODERS:
            raise ValueError(f"unknown decoder {self.decoder!r}; valid: {', '.join(DECODERS)}")
        if self.fine < 0:
            raise ValueError(f"fine must be >= 0 (0 = off), got {self.fine!r}")
        if not self.fine_corridors or any(len(c) != 2 or not 0 < c[0] < 1 or int(c[1]) != c[1] or c[1] < 0
                                          for c in self.fine_corridors):
            raise ValueError(f"fine_corridors must be (threshold in (0, 1), dilation >= 0) pairs, "
                             f"got {self.fine_corridors!r}")
        if not 0 <= self.bridge_min_inside <= 1:
            raise ValueError(f"bridge_min_inside must be in [0, 1], got {self.bridge_min_inside!r}")
        for name in ("goal_radius", "centre_weight", "smooth_px", "bridge_weight", "fine_seed_radius", "repair_step"):
            if not getattr(self, name) >= 0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)!r}")
        if not (isinstance(self.fine_band, int) and self.fine_band >= 0):
            raise ValueError(f"fine_band must be an int >= 0 (0 = off), got {self.fine_band!r}")
        if not self.walk_steps >= 1:
            raise ValueError(f"walk_steps must be >= 1, got {self.walk_steps!r}")
        if not self.repair_step > 0:
            raise ValueError(f"repair_step must be > 0, got {self.repair_step!r}")

    def to_dict(self) -> dict:
        return {f.name: getattr(self, f.name) for f in fields(self)}

    def safe_for(self, problem) -> bool:
        """Whether the decoders step on the safe cells first for ``problem``: ``safe``, and for the
        hybrid decoder on a circle world only with ``safe_circles`` (its bridge, the last stage, still
        keeps to the safe cells when ``safe``)."""
        return self.safe and (self.decoder != "hybrid" or problem.circles is None or self.safe_circles)


@dataclass(frozen=True)
class PPNetConfig:
    """Every knob of :class:`ppnet.planners.ppnet.planner.PPNetPlanner` (one model) and of
    :class:`~ppnet.planners.ppnet.planner.AutoPPNetPlanner` (the shipped models per problem)."""

    model: str | None = _doc("model folder or shipped name (AutoPPNetPlanner: none, chosen per problem)", None)
    seg: str | None = _doc("SpaceSegNet checkpoint file (instead of model)", None)
    gen: str | None = _doc("WaypointGenNet checkpoint file (instead of model; none: decoder astar only)", None)
    device: str = _doc("torch device of the networks", "cpu")
    backend: str = _doc("network runtime: auto (onnx when installed, else torch) | onnx | onnx-int8 | torch", "auto")
    threads: int | None = _doc("inference threads (none: the runtime's default)", None)
    fallback: str | None = _doc("astar: grid A* from scratch when PPNet's path fails (planner ppnet_astar)", None)
    corridor_threshold: float = _doc("the corridor search runs in P(space) > this", 0.3)
    view: str | int = _doc("network input side: model (the model's own) | auto (by the clearance) | a multiple "
                           "of 32", "model")
    view_max: int = _doc("view auto / clearance-view models: at most this side, px", 512)
    overlap: bool = _doc("run the networks in a second thread beside the CPU work (same result)", False)
    straight: bool = _doc("try the straight segment start -> goal before the networks", True)
    net_chunk: int = _doc("problems per network call in plan_batch", 4)
    frozen_views: int = _doc("views of frozen (read-only) map grids kept, the latest (a map planned on again and "
                             "again is pooled once per view side)", 8)
    batch_checker_cells: int = _doc("plan_batch holds the exact checkers of maps up to this many cells", 512 * 512)
    cspace_view_cells: int = _doc("clearance-view model on a map: at most this many map cells per view pixel", 8)
    cspace_small_view: float = _doc("... and a map smaller than its side / this at this fraction of the map's side",
                                    3 / 8)
    cspace_retry_view: float = _doc("AutoPPNetPlanner: a large-map model that failed is retried at this fraction "
                                    "of the map's side when that is finer", 3 / 16)
    large_map_side: int = _doc("AutoPPNetPlanner: maps of at least this many cells per side go to the large-map "
                               "models first", 256)
    extract: ExtractConfig = _doc("the extraction's knobs (named flat in options: decoder=..., fine=...)",
                                  factory=ExtractConfig)

    def __post_init__(self):
        if not 0.0 < self.corridor_threshold < 1.0:
            raise ValueError(f"corridor_threshold must be in (0, 1), got {self.corridor_threshold}")
        if self.fallback not in (None, "", *FALLBACKS):
            raise ValueError(f"unknown fallback {self.fallback!r}; valid: astar (or none)")
        v = self.view
        if not (v in VIEWS or (isinstance(v, int) and not isinstance(v, bool) and v >= VIEW_STEP
                               and v % VIEW_STEP == 0)):
            raise ValueError(f"view must be 'auto', 'model' or a multiple of {VIEW_STEP}, got {v!r}")
        for name in ("view_max", "net_chunk", "frozen_views", "batch_checker_cells", "cspace_view_cells",
                     "large_map_side"):
            if not getattr(self, name) >= 1:
                raise ValueError(f"{name} must be >= 1, got {getattr(self, name)!r}")
        for name in ("cspace_small_view", "cspace_retry_view"):
            if not 0 < getattr(self, name) <= 1:
                raise ValueError(f"{name} must be in (0, 1], got {getattr(self, name)!r}")
        if self.threads is not None and self.threads < 1:
            raise ValueError(f"threads must be >= 1 (or none), got {self.threads!r}")

    @classmethod
    def from_options(cls, options: dict, base: "PPNetConfig | None" = None) -> "PPNetConfig":
        """``base`` (default: the defaults) with ``options`` set: flat knob names (:func:`knob_names`),
        values checked and coerced (:func:`coerce`). Unknown keys and bad values raise ValueError."""
        base = base or cls()
        bad = sorted(k for k in options if k not in KNOB_TYPES)
        if bad:
            raise ValueError(f"unknown PPNet option(s) {', '.join(map(repr, bad))}; valid: {', '.join(knob_names())}")
        top, ext = {}, {}
        for key, value in options.items():
            (ext if key in _EXTRACT_NAMES else top)[key] = coerce(key, value)
        return replace(base, **top, extract=replace(base.extract, **ext))

    def options(self) -> dict:
        """The flat knob dict (the inverse of :meth:`from_options`)."""
        out = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "extract"}
        return {**out, **self.extract.to_dict()}


def _hints(cls) -> dict:
    return typing.get_type_hints(cls)


_EXTRACT_NAMES = tuple(f.name for f in fields(ExtractConfig))
_TOP_NAMES = tuple(f.name for f in fields(PPNetConfig) if f.name != "extract")
KNOB_TYPES = {**{n: t for n, t in _hints(PPNetConfig).items() if n != "extract"}, **_hints(ExtractConfig)}


def knob_names() -> tuple[str, ...]:
    """Every option name :meth:`PPNetConfig.from_options` takes, in the order of the fields."""
    return _TOP_NAMES + _EXTRACT_NAMES


@dataclass(frozen=True)
class Knob:
    """One knob as ``ppnet plan --list-planners --verbose`` prints it."""

    name: str
    type: str
    default: object
    doc: str


def _type_name(t) -> str:
    args = typing.get_args(t)
    if args:
        return " | ".join("none" if a is type(None) else a.__name__ for a in args)
    return "list of [threshold, dilation]" if t is tuple else t.__name__


def knobs() -> list[Knob]:
    """Every knob of :class:`PPNetConfig` (the extraction's flat), with type, default and doc."""
    out = []
    for cls, names in ((PPNetConfig, _TOP_NAMES), (ExtractConfig, _EXTRACT_NAMES)):
        by = {f.name: f for f in fields(cls)}
        for n in names:
            f = by[n]
            default = f.default if f.default is not MISSING else f.default_factory()
            out.append(Knob(n, _type_name(KNOB_TYPES[n]), default, f.metadata["doc"]))
    return out


def coerce(name: str, value):
    """``value`` as knob ``name``'s type: bools from bool or "true"/"false", ints from int or
    digits, floats from numbers or numeric strings, ``None`` (or "none" / "null") where the knob
    allows it, ``view`` an int or a word, ``fine_corridors`` a list of pairs (or its JSON)."""
    t = KNOB_TYPES[name]
    args = typing.get_args(t)
    kinds = sorted((a for a in args if a is not type(None)), key=lambda a: a is str) if args else [t]
    if type(None) in args and (value is None or (isinstance(value, str) and value.lower() in ("none", "null", ""))):
        return None
    for kind in kinds:
        got = _as(kind, value)
        if got is not _NO:
            return got
    want = " or ".join(_type_name(k) for k in kinds) + (" or none" if type(None) in args else "")
    raise ValueError(f"option {name} must be {want}, got {value!r}")


_NO = object()


def _as(kind, value):
    if kind is bool:
        if isinstance(value, bool):
            return value
        if isinstance(value, str) and value.lower() in ("true", "false"):
            return value.lower() == "true"
        return _NO
    if kind is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
        if isinstance(value, float) and value.is_integer():
            return int(value)
        if isinstance(value, str) and value.strip().lstrip("-").isdigit():
            return int(value)
        return _NO
    if kind is float:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
        if isinstance(value, str):
            try:
                return float(value)
            except ValueError:
                return _NO
        return _NO
    if kind is str:
        if isinstance(value, str):
            return value
        if hasattr(value, "__fspath__"):  # a Path (model / seg / gen)
            return str(value)
        return _NO
    if kind is tuple:  # fine_corridors: [[threshold, dilation], ...]
        if isinstance(value, str):
            try:
                value = json.loads(value)
            except json.JSONDecodeError:
                return _NO
        try:
            pairs = tuple((float(a), int(b)) for a, b in value)
        except (TypeError, ValueError):
            return _NO
        return pairs if all(float(b) == int(b) for _, b in value) else _NO
    return _NO


def knobs_markdown() -> str:
    """The knobs as a Markdown table (docs/usage.md holds it; a test keeps the two equal)."""
    rows = ["| knob | type | default | what it does |", "|---|---|---|---|"]
    for k in knobs():
        rows.append(f"| `{k.name}` | {k.type} | `{json.dumps(k.default)}` | {k.doc.replace('|', '/')} |")
    return "\n".join(rows) + "\n"
