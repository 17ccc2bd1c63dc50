"""The learned planner behind the one planner contract: ``PPNetPlanner(...).plan(problem)``.

Pipeline: problem -> (N x N) problem image at the model's resolution -> SpaceSegNet -> path
space Y (arg-max) -> WaypointGenNet -> probability map M -> extraction (the paper's greedy
arg-max walk; A* inside Y; or "hybrid": the walk, then A* when its path is invalid) -> world path -> repair (push vertices off the obstacles by
their clearance deficit; undoes pixel snapping) -> shortcutting -> exact re-check (``finish``).
``time_ms`` is all of it, after a warm-up run at construction; extras give the stages.
``fallback="astar"`` (planner ``ppnet_astar``; beyond the paper) runs grid A* when PPNet's
path fails, and says so in ``extras["fallback_used"]``; the raw pipeline is ``ppnet``.

A model is a folder holding ``seg.pt`` and ``gen.pt`` (``ppnet.nn.checkpoint`` files), or the
name of such a folder shipped in ``ppnet/weights/``; ``seg=``/``gen=`` name the files directly.
``backend="onnx"`` runs ``seg.onnx``/``gen.onnx`` beside them (``ppnet export --onnx``), or
exports them once into the user cache when they are missing.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np

from ppnet.nn.extract import extract_path, pull_taut
from ppnet.validity import make_checker
from ppnet.planners.base import PlanResult, finish
from ppnet.render import problem_image

DECODERS = ("greedy", "astar", "hybrid")
BACKENDS = ("auto", "torch", "onnx")


def onnx_available() -> bool:
    import importlib.util

    return all(importlib.util.find_spec(m) is not None for m in ("onnxruntime", "onnx", "onnxscript"))


def weights_dir() -> Path:
    return Path(__file__).resolve().parents[1] / "weights"


def shipped_models() -> list[str]:
    d = weights_dir()
    return sorted(p.name for p in d.iterdir() if (p / "seg.pt").exists()) if d.is_dir() else []


def resolve_model(model: str | Path) -> Path:
    """A model folder from a path or a shipped name; raises ValueError listing shipped names."""
    p = Path(model)
    if p.is_dir():
        return p
    q = weights_dir() / str(model)
    if q.is_dir():
        return q
    names = shipped_models()
    raise ValueError(f"no model folder or shipped model named {str(model)!r}; shipped: "
                     f"{', '.join(names) if names else '(none)'}")


def onnx_file(path: Path) -> Path:
    """``NAME.onnx`` beside ``NAME.pt``; else one exported once into the user cache
    (``$PPNET_CACHE`` or ~/.cache/ppnet, keyed by the .pt's hash): shipped weights stay small."""
    import hashlib
    import os

    beside = path.with_suffix(".onnx")
    if beside.exists():
        return beside
    digest = hashlib.sha256(path.read_bytes()).hexdigest()[:16]
    cache = Path(os.environ.get("PPNET_CACHE", Path.home() / ".cache" / "ppnet")) / f"{path.stem}-{digest}.onnx"
    if not cache.exists():
        from ppnet.nn.export import export_onnx

        cache.parent.mkdir(parents=True, exist_ok=True)
        tmp = cache.with_suffix(f".tmp{os.getpid()}.onnx")
        export_onnx(path, tmp, check=False)
        os.replace(tmp, cache)
    return cache


class _TorchNet:
    def __init__(self, path: Path, device: str):
        import torch

        from ppnet.nn.checkpoint import load_model

        self.torch = torch
        self.model, self.meta = load_model(path, map_location=device)
        self.device = device
        self.size = self.model.cfg.image_size

    def __call__(self, x: np.ndarray) -> np.ndarray:
        with self.torch.inference_mode():
            out, _ = self.model(self.torch.from_numpy(x).to(self.device))
            return out.float().cpu().numpy()


class _OnnxNet:
    def __init__(self, path: Path, threads: int | None):
        import json

        import onnxruntime as ort

        onnx_path = onnx_file(path)
        so = ort.SessionOptions()
        # default 1 thread: on this 2-core machine 2 intra-op threads made these small nets slower
        # (c = 1: 31.6 against 20.9 ms median per problem; README, benchmarks/bench_shipped.sh)
        so.intra_op_num_threads = threads or 1
        so.inter_op_num_threads = 1
        self.sess = ort.InferenceSession(str(onnx_path), so, providers=["CPUExecutionProvider"])
        self.input = self.sess.get_inputs()[0].name
        info = json.loads(path.with_suffix(".json").read_text())
        self.meta = info.get("meta", {})
        self.size = info["config"]["image_size"]

    def __call__(self, x: np.ndarray) -> np.ndarray:
        return self.sess.run(None, {self.input: x})[0]


class PPNetPlanner:
    name = "ppnet"

    def __init__(self, model: str | Path | None = None, seg: str | Path | None = None,
                 gen: str | Path | None = None, device: str = "cpu", backend: str = "auto",
                 decoder: str = "hybrid", shortcut: bool = True, repair: bool = True, threads: int | None = None,
                 goal_radius: float = 1.5, keep_maps: bool = False, corridor_threshold: float = 0.3,
                 fallback: str | None = None, bridge: bool = True):
        if backend not in BACKENDS:
            raise ValueError(f"unknown backend {backend!r}; valid: {', '.join(BACKENDS)}")
        auto = backend == "auto"  # onnxruntime when installed (faster here, see the README), else torch
        if auto:
            backend = "onnx" if onnx_available() and device == "cpu" else "torch"
        if decoder not in DECODERS:
            raise ValueError(f"unknown decoder {decoder!r}; valid: {', '.join(DECODERS)}")
        if fallback not in (None, "", "astar"):
            raise ValueError(f"unknown fallback {fallback!r}; valid: astar (or none)")
        self.fallback = None
        if fallback:
            from ppnet.planners.astar import AStarPlanner

            self.fallback = AStarPlanner()
        if model is not None:
            d = resolve_model(model)
            seg = seg or d / "seg.pt"
            gen = gen or (d / "gen.pt" if (d / "gen.pt").exists() else None)
        if seg is None:
            raise ValueError("PPNetPlanner needs model=FOLDER_OR_NAME or seg=FILE")
        if gen is None and decoder != "astar":
            raise ValueError("the greedy decoder needs a WaypointGenNet (gen.pt); use decoder='astar'")
        if threads and backend == "torch":
            import torch

            torch.set_num_threads(threads)
        make = (lambda p: _TorchNet(Path(p), device)) if backend == "torch" else (lambda p: _OnnxNet(Path(p), threads))
        try:
            self.seg = make(seg)
            self.gen = make(gen) if gen is not None else None
        except Exception as e:  # noqa: BLE001 - auto: any ONNX export / load problem -> torch
            if not (auto and backend == "onnx"):
                raise
            import sys

            print(f"ppnet: warning: onnxruntime backend unavailable ({type(e).__name__}: {e}); using torch",
                  file=sys.stderr)
            backend = "torch"
            self.seg = _TorchNet(Path(seg), device)
            self.gen = _TorchNet(Path(gen), device) if gen is not None else None
        self.size = self.seg.size
        if self.gen is not None and self.gen.size != self.size:
            raise ValueError(f"seg and gen resolutions differ: {self.size} vs {self.gen.size}")
        self.backend, self.decoder, self.do_shortcut, self.do_repair = backend, decoder, shortcut, repair
        self.goal_radius, self.keep_maps, self.bridge = goal_radius, keep_maps, bridge
        if not 0.0 < corridor_threshold < 1.0:
            raise ValueError(f"corridor_threshold must be in (0, 1), got {corridor_threshold}")
        self.corridor_logit = float(np.log(corridor_threshold / (1.0 - corridor_threshold)))
        self.last: dict = {}
        z = np.zeros((1, 3, self.size, self.size), np.float32)  # warm-up: allocations, kernels
        for _ in range(2):
            s = self.seg(z)
            if self.gen is not None:
                self.gen(np.zeros((1, 1, self.size, self.size), np.float32))
        self._warm_extraction()

    def _warm_extraction(self) -> None:
        """Run the extraction once on a circle world and on a map: lazy imports (scipy) and
        numba's compiled kernels load here, not in the first timed plan."""
        from ppnet.problem import Problem

        n = self.size
        space = np.zeros((n, n), dtype=bool)
        space[n // 2 - 2:n // 2 + 3, :] = True
        prob = space.astype(np.float64)
        grid = np.zeros((n, n), dtype=bool)
        grid[:n // 4, :n // 4] = True
        for p in (Problem("warm-up", 50.0, (1.0, 25.0), (49.0, 25.0), 1.0, circles=np.array([[25.0, 40.0, 2.0]])),
                  Problem("warm-up", 50.0, (1.0, 25.0), (49.0, 25.0), 1.0, grid=grid)):
            for dec in ("greedy", "astar"):
                extract_path(p, space, prob, dec, space_prob=prob)
            chk = make_checker(p)  # kernels only long / bent paths reach
            pull_taut(np.array([[1.0, 25.0], [25.0, 24.0], [49.0, 25.0]]), chk)
            extract_path(p, space, prob, "hybrid", space_prob=prob)

    def maps(self, problems):
        """(space, corridor, prob, seg_ms, gen_ms, logit) for a batch: space (B, N, N) bool is the
        arg-max mask Y (WaypointGenNet's input), corridor the looser P(space) > corridor_threshold
        mask the corridor search runs in (fewer gaps), prob (B, N, N) the map M or None, logit the
        logit of P(space) (the bridge decoder's guide)."""
        n = self.size
        img = np.stack([problem_image(p.occupancy(n), p.start, p.goal, p.world_size) for p in problems])
        x = np.ascontiguousarray(img.transpose(0, 3, 1, 2), dtype=np.float32) / 255.0  # (B, 3, N, N)
        t = time.perf_counter()
        logits = self.seg(x)  # (B, 2, N, N)
        diff = logits[:, 1] - logits[:, 0]  # (B, N, N): logit of P(space)
        space, corridor = diff > 0, diff > self.corridor_logit
        t1 = time.perf_counter()
        prob = None
        if self.gen is not None:
            m = self.gen(space[:, None].astype(np.float32))  # (B, N, N) logits
            prob = 1.0 / (1.0 + np.exp(-m))
        t2 = time.perf_counter()
        return space, corridor, prob, (t1 - t) * 1e3, (t2 - t1) * 1e3, diff

    def _extract(self, problem, space, corridor, prob, t0, seg_ms, gen_ms, logit=None) -> PlanResult:
        t = time.perf_counter()
        space_prob = None
        if self.bridge and logit is not None and self.decoder == "hybrid":
            space_prob = 1.0 / (1.0 + np.exp(-np.clip(logit, -30.0, 30.0)))
        chk = make_checker(problem)  # one exact checker for the extraction and the re-check
        path, figs = extract_path(problem, corridor, prob, self.decoder, self.do_repair, self.do_shortcut,
                                  self.goal_radius, checker=chk, space_prob=space_prob)
        extras = {"seg_ms": seg_ms, "gen_ms": gen_ms, "decoder": self.decoder, "backend": self.backend,
                  "model_size": self.size, **figs}
        t_check = time.perf_counter()
        extras["extract_ms"] = (t_check - t) * 1e3
        res = finish(problem, path, t0, extras, reason_if_none="no path extracted", checker=chk)
        res.extras["check_ms"] = (time.perf_counter() - t_check) * 1e3
        if self.fallback is not None:
            res.extras["fallback_used"] = False
            if not res.success:  # grid A* from scratch; its own exact re-check decides
                fb = self.fallback.plan(problem)
                res = PlanResult(problem.id, fb.success, fb.path, fb.cost, 0.0, fb.reason,
                                 {**res.extras, "fallback_used": True, "ppnet_reason": res.reason,
                                  "fallback_ms": fb.time_ms})
        stage = "fallback astar" if res.extras.get("fallback_used") else figs.get("decoder_used")
        if res.success and stage:  # the stage that produced the path (benchmark summaries count them)
            res.extras["solved_by"] = stage
        res.time_ms = (time.perf_counter() - t0) * 1e3
        if self.keep_maps:
            self.last = {"space": space, "corridor": corridor, "prob": prob}
        return res

    def plan(self, problem) -> PlanResult:
        t0 = time.perf_counter()
        space, corridor, prob, seg_ms, gen_ms, logit = self.maps([problem])
        return self._extract(problem, space[0], corridor[0], None if prob is None else prob[0], t0, seg_ms, gen_ms,
                             logit[0])

    def plan_batch(self, problems, batch: int = 16) -> list[PlanResult]:
        """Networks run ``batch`` problems at a time; each result's time_ms is its share of the
        batch's network time plus its own extraction and check."""
        out = []
        for a in range(0, len(problems), batch):
            chunk = problems[a:a + batch]
            t0 = time.perf_counter()
            space, corridor, prob, seg_ms, gen_ms, logit = self.maps(chunk)
            share = (time.perf_counter() - t0) * 1e3 / len(chunk)
            for k, p in enumerate(chunk):
                t = time.perf_counter()
                r = self._extract(p, space[k], corridor[k], None if prob is None else prob[k], t,
                                  seg_ms / len(chunk), gen_ms / len(chunk), logit[k])
                r.time_ms += share
                r.extras["batch"] = len(chunk)
                out.append(r)
        return out


def save_figure(path, problem, result: PlanResult, space, prob, title: str = "") -> None:
    """Problem, predicted path space, probability map and path, side by side."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = space.shape[0]
    S = problem.world_size
    ext = (0, S, S, 0)
    img = problem_image(problem.occupancy(n), problem.start, problem.goal, S)
    fig, ax = plt.subplots(1, 4 if prob is not None else 3, figsize=(16 if prob is not None else 12, 4.2))
    ax[0].imshow(img, extent=ext)
    ax[0].set_title("problem")
    ax[1].imshow(img, extent=ext)
    ax[1].imshow(np.ma.masked_where(~space, space), extent=ext, cmap="winter", alpha=0.6)
    ax[1].set_title("predicted path space")
    k = 2
    if prob is not None:
        ax[2].imshow(prob, extent=ext, cmap="magma", vmin=0, vmax=1)
        ax[2].set_title("waypoint probability map")
        k = 3
    ax[k].imshow(img, extent=ext)
    if result.path:
        P = np.asarray(result.path)
        ax[k].plot(P[:, 0], P[:, 1], "-", color="tab:blue" if result.success else "tab:orange", lw=2)
    status = f"cost {result.cost:.2f}" if result.success else f"FAILED: {result.reason}"
    ax[k].set_title(f"{status}, {result.time_ms:.1f} ms")
    for a in ax:
        a.set_xlim(0, S)
        a.set_ylim(S, 0)
        a.set_xticks([])
        a.set_yticks([])
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)
