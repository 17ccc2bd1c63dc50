"""Every planner by name: a plain dict, ``PLANNERS[name] -> PlannerSpec``.

All planners follow one contract (:mod:`ppnet.planners.base`): ``plan(problem) ->
PlanResult``. A spec says how to build the planner, which options it takes, and which
Python environment runs it:

* ``"main"``: this interpreter (in-process, or in worker processes for isolation);
* ``"ompl17"``: the separate venv holding ``ompl==1.7.0`` (ABIT*, AIT*, EIT* are bound
  only there; its interpreter aborts at exit, so it always runs in worker processes).
  Finding that interpreter (:mod:`ppnet.bench.interpreters`) and running planners in worker
  processes (:mod:`ppnet.bench.workers`) is the bench's job; this module only names the planners.

The lists of planners that other modules need (learned ones, OMPL algorithms) are read
from this dict, not written again elsewhere.
"""

from __future__ import annotations

import ast
import importlib.util
from dataclasses import dataclass, replace
from typing import Callable

from ppnet.planners.ppnet.config import Knob, knob_names, knobs

OMPL_OPTIONS = ("time_limit", "until", "reference", "seed", "range")
OMPL_SETTINGS = "ppnet.planners.ompl_planners:OmplConfig"
ASTAR_SETTINGS = "ppnet.geometry.gridpath:AStarConfig"
PPNET_ASTAR_DEFAULTS = {"fallback": "astar"}  # ppnet_astar is ppnet with these knobs set
OPTION_DOCS = {"model": "model folder or shipped name (default: the shipped model nearest the clearance)"}


@dataclass(frozen=True)
class PlannerSpec:
    factory: Callable  # (**options) -> planner with .plan(problem)
    env: str  # "main" or "ompl17": the Python environment that can run it
    options: tuple | None  # option names the factory accepts (None: the factory checks them)
    doc: str  # one line for --list-planners
    ompl_class: str | None = None  # our OMPL name (ompl_planners.OMPL_CLASSES) for OMPL planners
    learned: bool = False  # a learned planner: takes a model (--model), draws its predicted maps (--png)
    # where its options are documented (--list-planners --verbose): "module:Class" (a dataclass: its fields
    # and their comments) or "module:Class.__init__" (the arguments), read from the source, not imported
    settings: tuple[str, ...] = ()


def _astar(**kw):
    from ppnet.planners.astar import AStarPlanner

    return AStarPlanner(**kw)


def _astar_cpp(**kw):
    from ppnet.planners.astar import AStarPlanner

    if "engine" in kw:
        raise ValueError("planner 'astar_cpp' is astar with engine=pyastar2d; it takes no engine option")
    planner = AStarPlanner(engine="pyastar2d", **kw)
    planner.name = "astar_cpp"
    return planner


def _optimum(**kw):
    from ppnet.planners.optimum import OptimumPlanner

    if kw:
        raise ValueError(f"planner 'optimum' takes no options, got {sorted(kw)}")
    return OptimumPlanner()


def _ompl(name: str, cls_name: str | None = None):
    def make(**kw):
        from ppnet.planners.ompl_planners import OmplPlanner

        planner = OmplPlanner(cls_name or name, **kw)
        planner.name = name
        return planner

    return make


def _ompl_spec(name: str, env: str, doc: str, cls_name: str | None = None) -> "PlannerSpec":
    """The spec of OMPL planner ``name`` (``cls_name``: the OMPL algorithm when the name differs)."""
    return PlannerSpec(_ompl(name, cls_name), env, OMPL_OPTIONS, doc, cls_name or name, settings=(OMPL_SETTINGS,))


def _ppnet(**kw):
    """PPNet with ``model=FOLDER_OR_NAME`` (or seg=/gen= files); without one, the shipped
    model of the nearest clearance, chosen per problem (``ppnet.nn.zoo``)."""
    if kw.get("model") is None and kw.get("seg") is None:
        from ppnet.planners.ppnet.planner import AutoPPNetPlanner

        kw.pop("model", None)
        return AutoPPNetPlanner(**kw)
    from ppnet.planners.ppnet.planner import PPNetPlanner

    return PPNetPlanner(**kw)


def _mpnet(**kw):
    from ppnet.planners.mpnet import MPNetPlanner

    return MPNetPlanner(**kw)


PLANNERS: dict[str, PlannerSpec] = {
    "astar": PlannerSpec(_astar, "main", ("resolution", "connectivity", "shortcut", "seed_radius", "retry_unpadded",
                                          "prove_no_path", "engine"),
                         "8-connected grid A* on the map's own grid (circle worlds: 224^2) + line-of-sight shortcut "
                         "(numba); proves 'no path exists'", settings=(ASTAR_SETTINGS,)),
    "astar_cpp": PlannerSpec(_astar_cpp, "main", ("resolution", "seed_radius", "retry_unpadded", "prove_no_path"),
                             "astar with the outside C++ search pyastar2d (optional: pip install 'ppnet[cpp]'): the "
                             "same inflation, shortcut, re-check and no-path proof, timed the same way",
                             settings=(ASTAR_SETTINGS,)),
    "optimum": PlannerSpec(_optimum, "main", (), "reference optimum: exact tangent graph (circles), fine grid (maps)"),
    **{name: _ompl_spec(name, env, doc, cls) for name, env, doc, cls in (
        ("rrtstar", "main", "OMPL 2.0 RRT*", None),
        ("informed_rrtstar", "main", "OMPL 2.0 Informed RRT*", None),
        ("bitstar", "main", "OMPL 2.0 BIT*", None),
        ("aorrtc", "main", "OMPL 2.0 AORRTC (ignores cost thresholds)", None),
        ("abitstar", "ompl17", "OMPL 1.7 ABIT* (isolated worker venv)", None),
        ("aitstar", "ompl17", "OMPL 1.7 AIT* (isolated worker venv)", None),
        ("eitstar", "ompl17", "OMPL 1.7 EIT* (isolated worker venv)", None),
        ("bitstar_ompl17", "ompl17", "OMPL 1.7 BIT*: calibrates the 1.7 binding overhead against bitstar", "bitstar"),
    )},
    "ppnet": PlannerSpec(_ppnet, "main", knob_names(),
                         "PPNet (learned): shipped model of the nearest clearance, or --option model=DIR; "
                         "--option decoder=paper: the paper's extraction rule alone",
                         learned=True),
    "ppnet_astar": PlannerSpec(lambda **kw: _ppnet(**{**PPNET_ASTAR_DEFAULTS, **kw}), "main", knob_names(),
                               "PPNet, then grid A* with its no-path proof when PPNet's path fails (extras: "
                               "fallback_used, no_path); the default of ppnet plan", learned=True),
    "mpnet": PlannerSpec(_mpnet, "main", ("model", "seed", "plan_steps", "replan_steps"),
                         "MPNetPath:NP(B), neural planning + neural replanning (learned baseline; "
                         "--option model=DIR, default the shipped MPNet)",
                         settings=("ppnet.planners.mpnet:MPNetPlanner.__init__",
                                   "ppnet.planners.mpnet:MPNetPlanConfig")),
}

DEFAULT_PLANNER = "ppnet_astar"  # what `ppnet plan` runs without --planner: an answer for every problem
PPNET_PLANNERS = tuple(n for n, s in PLANNERS.items() if s.learned)  # model options, figures with maps
# every OMPL algorithm once, under its own name (bitstar_ompl17 is BIT* again, for calibration):
# the planners that label planner datasets (ppnet generate --method)
OMPL_METHODS = tuple(n for n, s in PLANNERS.items() if s.ompl_class == n)


def get_spec(name: str) -> PlannerSpec:
    if name not in PLANNERS:
        raise ValueError(f"unknown planner {name!r}; known: {', '.join(PLANNERS)}")
    return PLANNERS[name]


def check_options(name: str, options: dict) -> dict:
    spec = get_spec(name)
    if spec.options is None:
        return dict(options)
    bad = sorted(set(options) - set(spec.options))
    if bad:
        raise ValueError(f"planner {name!r} does not take option(s) {bad}; it takes {list(spec.options)}")
    return dict(options)


def make_planner_local(name: str, **options):
    """Build a planner in this interpreter (raises ValueError if it cannot run here).

    ``name`` is a key of :data:`PLANNERS`, or ``"package.module:Factory"`` for a planner
    of your own (it must be importable where it runs, worker processes included).
    """
    if ":" in name:
        import importlib

        mod, _, attr = name.partition(":")
        try:
            factory = getattr(importlib.import_module(mod), attr)
        except (ImportError, AttributeError) as e:
            raise ValueError(f"cannot import planner {name!r}: {e}") from None
        return factory(**options)
    spec = get_spec(name)
    check_options(name, options)
    return spec.factory(**options)


def planner_knobs(name: str) -> list[Knob]:
    """The options planner ``name`` takes, each with its type, default and one-line doc: PPNet's
    from :class:`ppnet.planners.ppnet.config.PPNetConfig`, the others from the dataclasses and
    arguments their spec names (``settings``), read from the source files (nothing is imported:
    OMPL need not be installed to list them), in the order of ``options``."""
    spec = get_spec(name)
    if spec.options == knob_names():
        fixed = PPNET_ASTAR_DEFAULTS if name == "ppnet_astar" else {}
        return [replace(k, default=fixed[k.name]) if k.name in fixed else k for k in knobs()]
    found: dict[str, Knob] = {}
    for where in spec.settings:
        for k in _source_knobs(where):
            if k.name not in found or not found[k.name].doc:
                found[k.name] = k
    names = spec.options if spec.options is not None else tuple(found)
    return [found.get(n, Knob(n, "?", None, OPTION_DOCS.get(n, ""))) for n in names]


def _source_knobs(where: str) -> list[Knob]:
    """The fields of dataclass ``module:Class`` (type, default, trailing comment) or the
    arguments of ``module:Class.__init__`` (self left out), read from the module's source."""
    mod, _, qual = where.partition(":")
    origin = importlib.util.find_spec(mod).origin
    src = open(origin, encoding="utf-8").read()
    lines = src.splitlines()
    cls_name, _, func = qual.partition(".")
    cls = next(n for n in ast.walk(ast.parse(src)) if isinstance(n, ast.ClassDef) and n.name == cls_name)

    def comment(lineno: int) -> str:
        text = lines[lineno - 1].partition("  # ")[2].strip()
        k = lineno
        while k < len(lines) and lines[k].strip().startswith("#") and text:  # continued on the next lines
            text += " " + lines[k].strip().lstrip("#").strip()
            k += 1
        return text

    def value(node):
        if node is None:
            return None
        try:
            return ast.literal_eval(node)
        except ValueError:
            return ast.unparse(node)

    out = []
    if func:
        fn = next(n for n in cls.body if isinstance(n, ast.FunctionDef) and n.name == func)
        args = fn.args.args[1:]
        defaults = [None] * (len(args) - len(fn.args.defaults)) + list(fn.args.defaults)
        for a, d in zip(args, defaults):
            out.append(Knob(a.arg, ast.unparse(a.annotation) if a.annotation else "?", value(d),
                            OPTION_DOCS.get(a.arg, "")))
        return out
    for n in cls.body:
        if isinstance(n, ast.AnnAssign) and isinstance(n.target, ast.Name):
            out.append(Knob(n.target.id, ast.unparse(n.annotation), value(n.value), comment(n.lineno)))
    return out
