"""``ppnet report``: the paper's tables and figures reproduced by one command, each beside the
paper's published numbers (:mod:`ppnet.bench.paper`).

    run_report(out, SCALES["cpu"])  ->  out/results.md, out/results_figures/*.png,
                                        out/parts/<part>/result.json, out/data, out/runs

Every part (``PARTS``) writes ``parts/<part>/result.json`` when it finishes: its rows plus what
was run (command, seeds, scale, machine, commit, ``uptime`` load at start and end, wall time).
A finished part is skipped when the report runs again; an unfinished one starts over from the
steps it had finished (datasets, training runs and benchmark folders are each reused once
complete; training runs resume from their last checkpoint). ``results.md`` is rewritten from
every finished part after each part, so a killed report leaves the tables it had.

Scales: ``smoke`` (about 10 minutes on a 2-core CPU), ``cpu`` (a few hours there), ``paper``
(the paper's sizes: for a GPU machine; its training stages take ``torchrun`` there), and
``test`` (a miniature for the test suite, not offered by the CLI). The learned planners in
Tables IV, V and the figures are the shipped models; Tables I–III train their own models at the
scale's budget.
"""

from __future__ import annotations

import datetime as _dt
import functools
import json
import os
import platform
import shutil
import time
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path

import numpy as np

from ppnet.bench import paper
from ppnet.bench.report import results_figure, run_bench
from ppnet.bench.experiments.names import CLI_SCALES, PART_NAMES
from ppnet.bench.interpreters import available_planners
from ppnet.bench.problems import attach_targets
from ppnet.bench.rows import BenchRow, read_rows
from ppnet.bench.run import run_planner
from ppnet.bench.settings import RunConfig
from ppnet.io import atomic_write_text
from ppnet.problem import Problem, read_problems

TEST_SEED = 20261216  # held-out problems of every table (disjoint from training and validation seeds)
TRAIN_SEED = 300  # the five training sets of Tables III and IV (the same worlds, five label sources)
TIME_SEED = 301  # Table III's generation-time problems
FIG4_SEED = 302  # Fig. 4's worlds (drawn at c = 3, solved at c = 3 and c = 1)
MAPS_SEED = 5  # map suite (as README's map-suite runs)
METHODS = ("rrtstar", "informed_rrtstar", "bitstar", "abitstar")  # the paper's classical planners
IMAGE = 96  # training sets' image side (the shipped models' input)


@dataclass(frozen=True)
class ReportScale:
    name: str
    test_count: int  # held-out c = 1 problems (Table IV, beyond)
    time_limit: float  # OMPL budget per problem, s (Tables IV, V, beyond)
    table5_count: int  # problems of Table V (the first of the held-out set)
    datagen_count: int  # Table III's generation time: samples per method
    datagen_time_limit: float  # planners' budget per sample there, s
    train_count: int  # samples per training set (Tables III, IV)
    label_time_limit: float  # planners' budget per training-set label, s
    workers: int  # processes for labelling the training sets
    study_iters: int  # Tables I, II: SpaceSegNet iterations per preset (equal budget within a table)
    study_batch: int
    study_image: int  # their image side, px
    study_eval: int  # their held-out problems
    table1_iters: int = 0  # Table I's budget when it differs (0 = study_iters)
    study_optimizer: str = ""  # Tables I, II: "" = the paper's SGD (momentum 0.9, poly decay, warm-up)
    study_lr: float = 0.0  # 0: the optimiser's default (SGD: the paper's 0.08)
    study_val: int = 0  # validation problems at each checkpoint (the curves of the figures; 0: none)
    study_ckpt: int = 500  # iterations between checkpoints (and validations)
    # (preset, the paper's row it stands for)
    table1: tuple = (("vit-mini-pup", "ViT"), ("swin-mini-pup", "Swin"), ("nat-mini-pup", "NAT"),
                     ("dinat-mini-pup", "DiNAT"))
    table2: tuple = (("nat-mini-pup128", "PUP-512"), ("nat-mini-uper128", "UPerHead-512"),
                     ("nat-mini-uper64", "UPerHead-256"), ("nat-mini-uper32", "UPerHead-128"),
                     ("nat-mini-uper16", "UPerHead-64"))
    train_image: int = IMAGE  # the five training sets' image side (Table III's PPNet runs at it)
    edage_labels: str = "tightened"  # the EDaGe-PP set's labels: "paper" (the continuous-curvature path) or "tightened"
    label_ratio: float = 1.05  # planner labels: until ratio x the EDaGe-PP label, or the budget; 0: the
    #                            planner's path at its budget, as it returns it (the paper's learning half)
    seg_preset: str = "ds-rt"  # Table III's PPNet (the same for every row)
    gen_preset: str = "gen-rt"
    seg_iters: int = 1000
    gen_iters: int = 500
    ppnet_batch: int = 16
    ppnet_eval: int = 300
    ppnet_optimizer: str = "adamw"  # Table III's training: "adamw" (the shipped models' lrs) or "sgd" (the
    #                                 paper's, lr 0.08)
    ppnet_decoders: tuple = ("greedy",)  # judged besides the default extraction ("paper": the paper's rule)
    mpnet_cae_iters: int = 2000  # Table IV's MPNet (as the shipped mpnet-c1)
    mpnet_pnet_iters: int = 10000
    mpnet_val: int = 100
    fig1_budgets: tuple = (0.05, 0.25, 1.0, 5.0)  # RRT*'s fixed budgets in Fig. 1, s
    fig_time_limit: float = 10.0  # Fig. 5 / 6: each planner's budget to PPNet's cost, s
    fig4_count: int = 3
    maps_per_kind: int = 40
    classical: tuple = METHODS  # Table V's and Fig. 5/6's OMPL planners (the test scale runs two)


SCALES = {
    "test": ReportScale("test", test_count=4, time_limit=0.05, table5_count=2, datagen_count=2,
                        datagen_time_limit=0.2, train_count=4, label_time_limit=0.5, workers=1,
                        study_iters=2, study_batch=2, study_image=64, study_eval=2,
                        table1=(("nat-mini-pup", "NAT"),), table2=(("nat-mini-uper16", "UPerHead-64"),),
                        seg_iters=2, gen_iters=2, ppnet_batch=2, ppnet_eval=2, edage_labels="paper",
                        label_ratio=0.0, ppnet_decoders=("paper", "greedy"),
                        mpnet_cae_iters=2, mpnet_pnet_iters=4, mpnet_val=2, fig1_budgets=(0.05,),
                        fig_time_limit=0.05, fig4_count=1, maps_per_kind=1, classical=("bitstar", "abitstar")),
    "smoke": ReportScale("smoke", test_count=50, time_limit=0.25, table5_count=10, datagen_count=10,
                         datagen_time_limit=1.0, train_count=40, label_time_limit=1.0, workers=2,
                         study_iters=10, study_batch=4, study_image=64, study_eval=10,
                         study_optimizer="adamw", study_lr=2e-3,
                         seg_iters=10, gen_iters=10, ppnet_batch=4, ppnet_eval=20,
                         mpnet_cae_iters=20, mpnet_pnet_iters=100, mpnet_val=10, fig1_budgets=(0.05, 0.25),
                         fig_time_limit=1.0, fig4_count=2, maps_per_kind=2),
    # Tables I-III at 128 px (the hierarchical encoders end on a 4 x 4 grid there, not 2 x 2) with one
    # budget for every row of Tables I and II and every network of Table III: 5,000 iterations x 8, where
    # nat-mini's validation IoU flattens at 128 px (0.54 at 1,000, 0.60 at 2,500, 0.65 at 5,000 and
    # 0.60-0.65 up to 7,000 iterations with SGD 0.08: the paper-c1 run's log.csv). Optimiser: the paper's
    # SGD (lr 0.08, momentum 0.9, poly decay, warm-up 500), as the issue asks: the earlier AdamW 2e-3 was
    # chosen to converge within 600 iterations at 64 px; at 128 px SGD reached the IoUs above (the same
    # run) and AdamW has not been measured there, so nothing shows SGD worse. Table III: nat-mini + gen-mini (the paper's NAT + UPerHead
    # and WaypointGenNet at the mini width, as ppnet-paper-c1), the EDaGe-PP set with the paper's labels,
    # the planners' labels as they return them after the budget; judged by the paper's rule (exact and at
    # the image's resolution), the greedy walk and the default extraction. `ppnet report --scale cpu
    # --plan`: about 32 CPU-hours here (2 cores, quiet), i.e. about 11 three-hour sessions.
    "cpu": ReportScale("cpu", test_count=500, time_limit=1.0, table5_count=100, datagen_count=100,
                       datagen_time_limit=5.0, train_count=4000, label_time_limit=5.0, workers=2,
                       study_iters=5000, study_batch=8, study_image=128, study_eval=100, table1_iters=5000,
                       study_val=64, study_ckpt=250, train_image=128, edage_labels="paper", label_ratio=0.0,
                       seg_preset="nat-mini", gen_preset="gen-mini", seg_iters=5000, gen_iters=5000,
                       ppnet_batch=8, ppnet_optimizer="sgd", ppnet_decoders=("paper", "greedy")),
    "paper": ReportScale("paper", test_count=10_000, time_limit=60.0, table5_count=10_000, datagen_count=10_000,
                         datagen_time_limit=60.0, train_count=320_000, label_time_limit=60.0, workers=16,
                         study_iters=80_000, study_batch=8, study_image=224, study_eval=10_000,
                         study_optimizer="", study_lr=0.0,  # the paper's SGD, lr 0.08
                         table1=(("vit-b-pup512", "ViT"), ("swin-b-pup512", "Swin"), ("nat-b-pup512", "NAT"),
                                 ("dinat-b-pup512", "DiNAT")),
                         table2=(("nat-b-pup512", "PUP-512"), ("nat-b-uper512", "UPerHead-512"),
                                 ("nat-b-uper256", "UPerHead-256"), ("nat-b-uper128", "UPerHead-128"),
                                 ("nat-b-uper64", "UPerHead-64")),
                         seg_iters=80_000, gen_iters=80_000, ppnet_batch=8, ppnet_eval=10_000,
                         mpnet_pnet_iters=80_000, mpnet_val=1000, fig1_budgets=(15.0, 30.0, 60.0),
                         fig_time_limit=60.0, fig4_count=3, maps_per_kind=200),
}


@dataclass
class Context:
    out: Path
    scale: ReportScale
    progress: bool = True
    log: object = print
    seeds: dict = field(default_factory=dict)  # what the running part used
    executor: object = None  # a Ray executor (ppnet.distributed) for the datasets and benchmarks; None: here

    @property
    def data(self) -> Path:
        return self.out / "data"

    @property
    def runs(self) -> Path:
        return self.out / "runs"

    @property
    def figures(self) -> Path:
        return self.out / "results_figures"

    def part_dir(self, name: str) -> Path:
        return self.out / "parts" / name

    def say(self, text: str) -> None:
        self.log(f"[report {self.scale.name}] {text}")


# ----------------------------------------------------------------------------- shared steps


def _load() -> float:
    try:
        return round(os.getloadavg()[0], 2)
    except OSError:  # pragma: no cover - platforms without it
        return float("nan")


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).strftime("%Y-%m-%d %H:%M:%S UTC")


def machine() -> str:
    return f"{platform.platform()}, {os.cpu_count()} CPU cores, Python {platform.python_version()}"


def test_problems(ctx: Context, clearance: float = 1.0, count: int | None = None, seed: int = TEST_SEED) -> list[Problem]:
    """The held-out EDaGe-PP problems (``ppnet generate --seed 20261216``), generated once."""
    from ppnet.data.dataset import GenerateJob, generate_dataset
    from ppnet.data.edage import EdageConfig

    count = ctx.scale.test_count if count is None else count
    folder = ctx.data / f"test_s{seed}_c{clearance:g}_n{count}"
    if not (folder / "manifest.json").exists():
        generate_dataset(GenerateJob(out=folder, cfg=EdageConfig(clearance=clearance, image_size=IMAGE), seed=seed,
                                     count=count), workers=1, progress=False, executor=ctx.executor)
    ctx.seeds.setdefault("test problems", seed)
    return read_problems(folder / "problems.jsonl")


def _set_config(scale: ReportScale, method: str):
    """The EdageConfig of a training set: c = 1, ``train_image`` px; the EDaGe-PP set's labels as
    ``edage_labels`` (the planners' sets take their own paths)."""
    from ppnet.data.edage import EdageConfig

    if scale.edage_labels not in ("paper", "tightened"):
        raise ValueError(f"edage_labels must be 'paper' or 'tightened', got {scale.edage_labels!r}")
    return EdageConfig(clearance=1.0, image_size=scale.train_image,
                       tighten=not (method == "edage" and scale.edage_labels == "paper"))


def _same_set(manifest: dict, scale: ReportScale, seed: int, method: str) -> bool:
    cfg = manifest.get("config", {})
    labels = manifest.get("labels", {})
    made_by = labels.get("method", "edage")
    same_labels = (cfg.get("tighten", True) == _set_config(scale, method).tighten if method == "edage"
                   else labels.get("ratio") == scale.label_ratio and labels.get("time_limit") == scale.label_time_limit)
    return (manifest.get("count") == scale.train_count and manifest.get("seed") == seed
            and cfg.get("image_size") == scale.train_image and cfg.get("clearance") == 1.0
            and cfg.get("obstacles", "circles") == "circles" and made_by == method and same_labels)


def train_sets(ctx: Context) -> dict[str, Path]:
    """The five training sets: the same ``train_count`` worlds (seed 300, c = 1, ``train_image``
    px), labelled by EDaGe-PP (``edage_labels``: ``--labels paper`` = the paper's curves) and by
    RRT*, IRRT*, BIT*, ABIT* (``label_ratio`` 0: their path after ``label_time_limit``, as they
    return it; else until that x the EDaGe-PP label, or the budget): ``ppnet generate --count N
    --clearance 1 --seed 300 --image-size PX [--labels paper] [--method M]``."""
    from ppnet.bench.labels import label_solver, remote_label_solver
    from ppnet.data.dataset import GenerateJob, generate_dataset
    from ppnet.data.planned import PlannerJob, generate_planner_dataset

    s = ctx.scale
    ctx.seeds["training sets"] = TRAIN_SEED
    sets = {}
    for m in ("edage",) + METHODS:
        folder = ctx.data / f"{m}_c1"
        if m != "edage" and not _has_planner(m) and not (folder / "manifest.json").exists():
            ctx.say(f"training set {m}: planner not installed here, left out (make venv-ompl17)")
            continue
        man = folder / "manifest.json"
        if man.exists():
            if not _same_set(json.loads(man.read_text()), s, TRAIN_SEED, m):
                raise ValueError(f"{folder} holds another dataset than {s.train_count} samples of seed {TRAIN_SEED} "
                                 f"at {s.train_image} px labelled by {m} as this scale labels it; remove it or use "
                                 "another --out")
            sets[m] = folder
            continue
        ctx.say(f"training set {m}: {s.train_count} samples")
        if m == "edage":
            generate_dataset(GenerateJob(out=folder, cfg=_set_config(s, m), seed=TRAIN_SEED,
                                         count=s.train_count), workers=s.workers, progress=ctx.progress,
                             executor=ctx.executor)
        else:  # written whole into a new folder: a killed run leaves only the .partial folder
            part = folder.with_name(folder.name + ".partial")
            shutil.rmtree(part, ignore_errors=True)
            job = PlannerJob(part, s.train_count, seed=TRAIN_SEED, cfg=_set_config(s, m), method=m,
                             ratio=s.label_ratio, time_limit=s.label_time_limit)
            generate_planner_dataset(job, label_solver if ctx.executor is None else remote_label_solver(ctx.executor),
                                     workers=s.workers, progress=ctx.progress)
            part.rename(folder)
        sets[m] = folder
    return sets


def bench_once(ctx: Context, folder: Path, problems: list[Problem], planners: list[str], cfg: RunConfig,
               meta: dict | None = None) -> tuple[dict, dict[str, list[BenchRow]]]:
    """``run_bench`` into ``folder`` unless it finished there before; (summary, rows by planner)."""
    if not (folder / "summary.json").exists():
        ctx.say(f"bench {', '.join(planners)} on {len(problems)} problems -> {folder}")
        if ctx.executor is not None:
            cfg = replace(cfg, executor=ctx.executor)
        run_bench(problems, planners, cfg, folder, meta=meta, progress=ctx.progress)
    summary = json.loads((folder / "summary.json").read_text())
    rows = {n: read_rows(folder / f"{n.replace(':', '_').replace('/', '_')}.jsonl") for n in planners}
    return summary, rows


@functools.lru_cache(maxsize=None)
def _available() -> frozenset:
    return frozenset(available_planners())


def _has_planner(name: str) -> bool:
    return name in _available()


def _pct(x) -> str:
    return "–" if x is None else f"{100 * x:.1f} %"


def _f(x, nd=3) -> str:
    return "–" if x is None or (isinstance(x, float) and not np.isfinite(x)) else f"{x:.{nd}f}"


def _pm(st: dict | None, nd=3, scale=1.0) -> str:
    if not st or st.get("mean") is None:
        return "–"
    return f"{st['mean'] * scale:.{nd}f} ± {st['std'] * scale:.{nd}f}"


# ----------------------------------------------------------------------------- Tables I and II


def _seg_study(ctx: Context, pairs, iters: int) -> list[dict]:
    from ppnet.bench.experiments.study import SegStudy, seg_study

    s = ctx.scale
    ctx.seeds.update({"held-out problems": TEST_SEED, "training data": "online, seed 0", "model init": 0})
    rows = seg_study([p for p, _ in pairs], ctx.runs / "seg_study",
                     SegStudy(iters=iters, batch=s.study_batch, image_size=s.study_image, eval_count=s.study_eval,
                              eval_seed=TEST_SEED, clearance=1.0, threads=1, progress=ctx.progress,
                              optimizer=s.study_optimizer, lr=s.study_lr, val_count=s.study_val,
                              ckpt_every=s.study_ckpt))
    for r, (_p, name) in zip(rows, pairs):
        r["paper_row"] = name
    return rows


def curves_figure(ctx: Context, runs: dict, name: str, title: str) -> str:
    """The training curves of ``runs`` (label -> run folder with its log.csv) as
    ``results_figures/<name>``; the file name."""
    from ppnet.figures import training_figure

    ctx.figures.mkdir(parents=True, exist_ok=True)
    training_figure({k: v for k, v in runs.items() if (Path(v) / "log.csv").exists()}, ctx.figures / name, title)
    return name


def _seg_part(ctx: Context, pairs, iters: int, name: str, title: str) -> dict:
    rows = _seg_study(ctx, pairs, iters)
    runs = {f"{n} ({p})": ctx.runs / "seg_study" / p for p, n in pairs}
    return {"rows": rows, "figure": curves_figure(ctx, runs, name, title)}


def part_table1(ctx: Context) -> dict:
    return _seg_part(ctx, ctx.scale.table1, ctx.scale.table1_iters or ctx.scale.study_iters, "table1_curves.png",
                     "Table I: SpaceSegNet encoders (PUP)")


def part_table2(ctx: Context) -> dict:
    return _seg_part(ctx, ctx.scale.table2, ctx.scale.study_iters, "table2_curves.png",
                     "Table II: SpaceSegNet decoders (NAT)")


def _curves_lines(res: dict) -> list[str]:
    return ["", f"Training curves (loss; validation columns where the runs validated): "
                f"![curves](results_figures/{res['figure']})"] if res.get("figure") else []


def _seg_table(rows: list[dict], quoted: dict, label: str) -> list[str]:
    out = [f"| {label} (the paper's row) | preset | params | GMACs | IoU | corridor success | predicted share of "
           "the map | paper: params | paper: GFLOPs | paper: IoU |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        name = r["paper_row"]
        q = quoted.get(name)
        qp = (f"{q[0]:.1f} M", f"{q[1]:.2f} G", f"{q[2]:.2f} %") if q else ("–", "–", "–")
        if r.get("iou") is None:  # diverged: no figures
            out.append(f"| {name} | `{r['preset']}` | {r['params'] / 1e6:.2f} M | {_f(r.get('gmacs'), 2)} | "
                       f"{r.get('status')} | | | {qp[0]} | {qp[1]} | {qp[2]} |")
            continue
        out.append(f"| {name} | `{r['preset']}` | {r['params'] / 1e6:.2f} M | {_f(r.get('gmacs'), 2)} | "
                   f"{100 * r['iou']:.2f} % | {_pct(r.get('corridor_success'))} | {_pct(r.get('space_frac'))} "
                   f"(label {_pct(r.get('gt_space_frac'))}) | {qp[0]} | {qp[1]} | {qp[2]} |")
    return out


def render_table1(res: dict, ctx: Context) -> list[str]:
    s = ctx.scale
    rows = res["rows"]
    lines = _seg_table(rows, paper.TABLE1, "encoder") + _curves_lines(res)
    ok = [r for r in rows if r.get("iou") is not None]
    best = max(ok, key=lambda r: r["iou"]) if ok else None
    lines += ["", f"Each SpaceSegNet trained {rows[0]['iters'] if rows else s.study_iters} iterations × "
              f"{s.study_batch} samples at "
              f"{s.study_image} px ({s.study_optimizer or 'sgd'}, lr {s.study_lr or 0.08:g}; online EDaGe-PP data, "
              f"c = 1), evaluated on {s.study_eval} held-out problems "
              f"(seed {TEST_SEED}); corridor success = the corridor search in the predicted space gives an exactly "
              f"valid path. GMACs at {s.study_image} px (the paper's FLOPs count multiply-adds at 224 px, "
              "so only the ordering compares). A prediction that covers much of the map lets the corridor "
              "search succeed without the net having learnt much: read success beside IoU and the predicted "
              "share of the map (the label's beside it)."]
    if best:
        lines.append(f"Best measured IoU: {best['paper_row']} ({100 * best['iou']:.1f} %); "
                     "the paper's best: NAT (61.9 %), DiNAT did not converge (0 %).")
    return lines


def render_table2(res: dict, ctx: Context) -> list[str]:
    rows = res["rows"]
    lines = _seg_table(rows, paper.TABLE2, "decoder") + _curves_lines(res)
    lines += ["", f"{rows[0]['iters'] if rows else ''} iterations each, the held-out problems and settings of Table I, "
              "decoders on the NAT encoder; at the mini scale "
              "the decoder widths are scaled as the encoder's (nat-mini is a quarter of NAT-Base's width), so "
              "UPerHead-16 stands for the paper's UPerHead-64 and PUP-128 for PUP-512."]
    return lines


# ----------------------------------------------------------------------------- data and Table III


def part_data(ctx: Context) -> dict:
    sets = train_sets(ctx)
    rows = []
    for m, folder in sets.items():
        man = json.loads((folder / "manifest.json").read_text())
        lab = man.get("labels", {})
        rows.append({"method": m, "folder": str(folder), "count": man["count"], "generator": man.get("generator"),
                     "attempts": lab.get("attempts"), "failures": lab.get("failures"),
                     "timing": lab.get("timing")})
    return {"rows": rows}


def render_data(res: dict, ctx: Context) -> list[str]:
    lines = ["| training set | samples | generator | planner attempts | unsolved within budget |", "|---|---|---|---|---|"]
    for r in res["rows"]:
        lines.append(f"| {paper.PLANNER_NAMES.get(r['method'], r['method'])} | {r['count']} | `{r['generator']}` | "
                     f"{r['attempts'] if r['attempts'] is not None else '–'} | "
                     f"{r['failures'] if r['failures'] is not None else '–'} |")
    s = ctx.scale
    until = (f"label with their path after {s.label_time_limit:g} s, as they return it (no cost target)"
             if not s.label_ratio else f"run until {s.label_ratio:g} × the EDaGe-PP label's cost or "
             f"{s.label_time_limit:g} s")
    edage = ("are the paper's continuous-curvature curves (`--labels paper`)" if s.edage_labels == "paper"
             else "are tightened")
    lines += ["", f"The same {s.train_count} worlds (seed {TRAIN_SEED}, c = 1, {s.train_image} px) in each; EDaGe-PP's "
              f"labels {edage}; "
              f"planners {until} (`ppnet generate --method M`); an "
              "unsolved world is replaced by the next one. Used by Tables III (learning half) and IV."]
    return lines


def part_table3(ctx: Context) -> dict:
    """Generation time per method (solutions vs formatting; planners until 1.05 x PPNet's cost
    on the same problem, as the paper did) and PPNet trained on each of the five sets."""
    import tempfile

    from ppnet.bench.labels import label_solver
    from ppnet.data.edage import EdageConfig
    from ppnet.data.planned import PlannerJob, generate_planner_dataset
    from ppnet.planners import make_planner_local

    s = ctx.scale
    d = ctx.part_dir("table3")
    ctx.seeds.update({"generation-time problems": TIME_SEED, "training sets": TRAIN_SEED, "held-out problems": TEST_SEED})
    tfile = d / "time.json"
    if tfile.exists():
        timing = json.loads(tfile.read_text())
    else:
        cfg = EdageConfig(clearance=1.0, image_size=IMAGE)
        timing = {}
        with tempfile.TemporaryDirectory(dir=ctx.out) as tmp:
            ctx.say(f"Table III: generation time, {s.datagen_count} samples per method")
            timing["edage"] = _edage_timing(Path(tmp) / "edage", s.datagen_count, cfg)
            ppnet = make_planner_local("ppnet")
            ppnet_ok = []

            def reference(q: Problem) -> float:
                r = ppnet.plan(q)
                ppnet_ok.append(bool(r.success))
                return r.cost if r.success else float("nan")

            for m in METHODS:
                if not _has_planner(m):
                    timing[m] = {"skipped": f"planner {m} is not installed here"}
                    continue
                ppnet_ok.clear()
                job = PlannerJob(Path(tmp) / m, s.datagen_count, seed=TIME_SEED, cfg=cfg, method=m,
                                 time_limit=s.datagen_time_limit)
                out = generate_planner_dataset(job, label_solver, progress=ctx.progress, reference=reference,
                                               reference_name="ppnet")
                tm = out["timing"]
                timing[m] = {"samples": out["generated"], "solve_s": tm["solve_s"], "format_s": tm["format_s"],
                             "total_s": tm["planner_method_s"], "attempts": out["attempts"],
                             "failures": out["failures"], "ppnet_references": len(ppnet_ok),
                             "ppnet_unsolved": len(ppnet_ok) - sum(ppnet_ok)}
        atomic_write_text(tfile, json.dumps(timing, indent=2) + "\n")
    from ppnet.bench.experiments.study import PPNetStudy, ppnet_study

    sets = train_sets(ctx)
    learn = ppnet_study({m: str(f) for m, f in sets.items()}, ctx.runs / "table3",
                        PPNetStudy(seg_preset=s.seg_preset, gen_preset=s.gen_preset, seg_iters=s.seg_iters,
                                   gen_iters=s.gen_iters, batch=s.ppnet_batch, eval_count=s.ppnet_eval,
                                   eval_seed=TEST_SEED, clearance=1.0, threads=1, progress=ctx.progress,
                                   optimizer=s.ppnet_optimizer, decoders=tuple(s.ppnet_decoders),
                                   val_count=s.study_val))
    runs = {f"{paper.PLANNER_NAMES.get(m, m)} {k}": ctx.runs / "table3" / m / k for m in sets for k in ("seg", "gen")}
    return {"time": timing, "rows": learn, "figure": curves_figure(ctx, runs, "table3_curves.png",
                                                                 "Table III: PPNet trained on each training set")}


def _edage_timing(folder: Path, count: int, cfg) -> dict:
    """EDaGe-PP's time per sample, split as a planner method's is: solutions = drawing the
    problem with its path (the whole sample, less the formatting it contains); formatting =
    what a planner's path gets (``ppnet.data.planned``: circles raster, tube and waypoint masks,
    problem image) plus writing the files. Compiled code is warmed up first."""
    from ppnet.data.planned import format_sample
    from ppnet.data.registry import generate_sample
    from ppnet.data.sample import sample_files, write_sample

    generate_sample(TIME_SEED, 10**6, cfg)  # compile once, outside the clock
    solve = fmt = 0.0
    for i in range(count):
        t0 = time.perf_counter()
        smp = generate_sample(TIME_SEED, i, cfg)
        t1 = time.perf_counter()
        p = smp.problem
        again = format_sample(i, p, np.asarray(smp.path), cfg, {})
        t2 = time.perf_counter()
        (folder / sample_files(i)["problem"]).parent.mkdir(parents=True, exist_ok=True)
        write_sample(folder, again)
        t3 = time.perf_counter()
        solve += max((t1 - t0) - (t2 - t1), 0.0)
        fmt += t3 - t1
    return {"samples": count, "solve_s": solve, "format_s": fmt, "total_s": solve + fmt, "attempts": count,
            "failures": 0}


def render_table3(res: dict, ctx: Context) -> list[str]:
    s = ctx.scale
    tm = res["time"]
    e = tm.get("edage", {})
    learn = {r["label"]: r for r in res["rows"]}
    optim = "the paper's SGD, lr 0.08" if s.ppnet_optimizer == "sgd" else "AdamW, the shipped models' lrs"
    lines = ["| method | solutions, ms / sample | formatting, ms / sample | × EDaGe-PP (solutions / all) | "
             "unsolved | PPNet trained on it: cost | the paper's rule: success, exact | at the image's resolution | "
             "its greedy walk on safe cells: success | default extraction: success | its IoU | "
             "paper: generation | paper: × EDaGe-PP | paper: cost | paper: success |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for m in METHODS + ("edage",):
        name = paper.PLANNER_NAMES[m]
        t = tm.get(m, {})
        q = paper.TABLE3[name]
        lr = learn.get(m, {})
        cost = f"{lr['cost_mean']:.2f} ± {lr['cost_std']:.2f}" if lr.get("cost_mean") is not None else "–"
        succ = (f"{_pct(lr.get('paper_success'))} | {_pct(lr.get('paper_image_success'))} | "
                f"{_pct(lr.get('greedy_success'))} | {_pct(lr.get('success'))} | {_pct(lr.get('iou'))}")
        qp = (q[0], f"{q[1]}× / {q[2]}×", f"{q[3]} ± {q[4]}", f"{q[5]:.2f} %")
        if "skipped" in t or not t:
            lines.append(f"| {name} | {t.get('skipped', 'not run')} | | | | {cost} | {succ} | {' | '.join(qp)} |")
            continue
        n = max(t["samples"], 1)
        per = (1e3 * t["solve_s"] / n, 1e3 * t["format_s"] / n)
        ratio = "1× / 1×" if m == "edage" else (f"{t['solve_s'] / max(e.get('solve_s', 1e-9), 1e-9):.1f}× / "
                                              f"{t['total_s'] / max(e.get('total_s', 1e-9), 1e-9):.1f}×")
        lines.append(f"| {name} | {per[0]:.1f} | {per[1]:.1f} | {ratio} | {t.get('failures', 0)} of "
                     f"{t.get('attempts', n)} | {cost} | {succ} | {' | '.join(qp)} |")
    lines += ["", f"Generation time: {s.datagen_count} problems per method (seed {TIME_SEED}, c = 1, {IMAGE} px). "
              "A planner's solutions column is its solving time (until 1.05 × the shipped PPNet's cost on the "
              f"same problem, as the paper did, or {s.datagen_time_limit:g} s, charged in full when missed); "
              "EDaGe-PP's is drawing the problem with its path (its whole sample less the formatting in it). "
              "Formatting is the same step for every method: the obstacle raster, the tube and waypoint masks, the "
              "problem image and the files. Drawing the problems is not charged to the planners. Learning half: SpaceSegNet "
              f"`{s.seg_preset}` {s.seg_iters} iterations and WaypointGenNet `{s.gen_preset}` {s.gen_iters} "
              f"iterations × {s.ppnet_batch} at {s.train_image} px "
              f"({optim}) "
              f"on each training set (Table III's data part), the same for every row, "
              f"planned on the same {s.ppnet_eval} held-out problems (seed {TEST_SEED}). The paper's rule: "
              "`decoder=paper`, the arg-max walk on M, checked exactly (at clearance c) and at the image's "
              "resolution (exact clearance >= c - half a pixel: a walk of pixel centres cannot follow a curve "
              "closer than that; `image_success` of ppnet.bench.evaluate). The greedy walk is the same walk "
              "restricted to safe cells; the default extraction searches the predicted space and bridges gaps "
              "with A* over safe cells, so its success says little about what the networks learnt. "
              "The paper: EDaGe-PP labels give about 2× the planners' success."]
    if res.get("figure"):
        lines += ["", f"Training curves of every row: ![curves](results_figures/{res['figure']})"]
    return lines


# ----------------------------------------------------------------------------- Table IV


def mpnet_runs(ctx: Context, sets: dict[str, Path]) -> dict[str, Path]:
    """One MPNet per training set; the obstacle encoder (Enet) trained once on the EDaGe-PP
    set's worlds (the five sets hold the same worlds) and reused (``ppnet train mpnet``)."""
    from ppnet.nn.mpnet_train import MPNetTrainConfig, train_mpnet
    from ppnet.planners.mpnet import MPNetPlanner

    s = ctx.scale
    every = min(1000, s.mpnet_pnet_iters)
    runs = {}
    for m in sets:  # "edage" first
        out = ctx.runs / "mpnet" / m
        if not _mpnet_finished(out, s.mpnet_pnet_iters, m, s.train_count):
            ctx.say(f"MPNet on the {m} set: {s.mpnet_pnet_iters} Pnet iterations")
            enc = {} if m == "edage" else {"encoder": str(runs["edage"])}
            cae = {"cae_iters": s.mpnet_cae_iters} if m == "edage" else {}
            train_mpnet(MPNetTrainConfig(data=str(sets[m]), out=str(out), pnet_iters=s.mpnet_pnet_iters,
                                         ckpt_every=every, val_count=s.mpnet_val, threads=1,
                                         progress=ctx.progress, **enc, **cae),
                        planner_from_model=MPNetPlanner.from_model)
        runs[m] = out
    return runs


def _mpnet_finished(out: Path, iters: int, method: str, count: int) -> bool:
    """A finished run of the same settings: its iterations, Pnet/Enet budgets, waypoints and a
    training set of the same method, seed and size (paths may differ: a copied run)."""
    try:
        meta = json.loads((out / "mpnet.json").read_text())["meta"]
    except (OSError, ValueError, KeyError):
        return False
    tc, data = meta.get("train_config", {}), (meta.get("data") or [{}])[0]
    made_by = (data.get("labels") or {}).get("method", "edage")
    return (tc.get("pnet_iters") == iters and tc.get("waypoints") == "raw" and int(meta.get("iter", 0)) >= iters
            and made_by == method and data.get("seed") == TRAIN_SEED and data.get("count") == count)


def part_table4(ctx: Context) -> dict:
    s = ctx.scale
    sets = train_sets(ctx)
    runs = mpnet_runs(ctx, sets)
    variants = {f"mpnet_{m}": ("mpnet", {"model": str(r)}) for m, r in runs.items()}
    planners = ["ppnet", *variants, "astar", "bitstar"]
    cfg = RunConfig(time_limit=s.time_limit, until=1.05, variants=variants)
    ctx.seeds.update({"held-out problems": TEST_SEED, "training sets": TRAIN_SEED, "OMPL": cfg.seed})
    summary, _ = bench_once(ctx, ctx.part_dir("table4") / "bench", test_problems(ctx), planners, cfg)
    return {"planners": planners, "summary": summary["planners"]}


_T4_NAMES = {"mpnet_rrtstar": "MPNetPath-RRT*", "mpnet_informed_rrtstar": "MPNetPath-IRRT*",
             "mpnet_bitstar": "MPNetPath-BIT*", "mpnet_abitstar": "MPNetPath-ABIT*",
             "mpnet_edage": "MPNetPath-EDaGe-PP", "ppnet": "PPNet", "astar": "grid A* (not in the paper)",
             "bitstar": "BIT* until 1.05 × optimum (not in the paper)"}


def render_table4(res: dict, ctx: Context) -> list[str]:
    lines = ["| method | time, s | cost | verified success | paper: time, s | paper: cost | paper: success |",
             "|---|---|---|---|---|---|---|"]
    for n in res["planners"]:
        sm = res["summary"][n]
        q = paper.TABLE4.get(_T4_NAMES[n])
        qp = ("–", "–", "–") if q is None else (
            f"{q[0]:.3f}" + (f" ± {q[1]:.3f}" if q[1] is not None else ""), f"{q[2]} ± {q[3]}", f"{q[4]:.2f} %")
        lines.append(f"| {_T4_NAMES[n]} | {_pm(sm['time_ms'], 4, 1e-3)} | {_pm(sm['cost'], 1)} | "
                     f"{_pct(sm['success_rate'])} | {' | '.join(qp)} |")
    s = ctx.scale
    lines += ["", f"{s.test_count} held-out problems (c = 1, seed {TEST_SEED}); PPNet = the shipped default model; "
              f"each MPNet trained on one of the five sets ({s.mpnet_pnet_iters} Pnet iterations, Enet "
              f"{s.mpnet_cae_iters} once); time = wall time per problem over all problems, exact re-check "
              "included; cost over the successes."]
    return lines


# ----------------------------------------------------------------------------- Table V


def part_table5(ctx: Context) -> dict:
    s = ctx.scale
    d = ctx.part_dir("table5")
    problems = test_problems(ctx)[: s.table5_count]
    summary, _ = bench_once(ctx, d / "ppnet", problems, ["ppnet"], RunConfig(time_limit=s.time_limit))
    planners = [m for m in s.classical if _has_planner(m)]
    out = {"ppnet": summary["planners"]["ppnet"], "planners": planners, "ratios": {},
           "missing": [m for m in s.classical if m not in planners]}
    ctx.seeds.update({"held-out problems": TEST_SEED, "OMPL": 0})
    targeted, out["left_out"] = attach_targets([replace(p, extra=dict(p.extra)) for p in problems],
                                               d / "ppnet" / "ppnet.jsonl")
    for pct, ratio in ((0, 1.0), (2, 1.02), (5, 1.05)):
        cfg = RunConfig(time_limit=s.time_limit, until=ratio, reference="target_cost")
        sm, _ = bench_once(ctx, d / f"plus{pct}", targeted, planners, cfg)
        out["ratios"][str(pct)] = {n: sm["planners"][n] for n in planners}
    return out


def render_table5(res: dict, ctx: Context) -> list[str]:
    s = ctx.scale
    lines = ["| method | +0 % PPNet cost | +2 % | +5 % | paper: +0 % | paper: +2 % | paper: +5 % |",
             "|---|---|---|---|---|---|---|"]
    for n in res["planners"]:
        cells = []
        for pct in ("0", "2", "5"):
            tg = res["ratios"][pct][n].get("target", {})
            st = tg.get("time_ms_of_reached")
            cells.append(f"{_pm(st, 3, 1e-3)} s ({tg.get('reached', 0)} of {res['ratios'][pct][n]['problems']} "
                         "reached)")
        q = paper.TABLE5[paper.PLANNER_NAMES[n]]
        lines.append(f"| {paper.PLANNER_NAMES[n]} | {' | '.join(cells)} | "
                     + " | ".join(f"{a:.3f} ± {b:.3f}" for a, b in q) + " |")
    pp = res["ppnet"]
    lines.append(f"| PPNet (the shipped model) | {_pm(pp['time_ms'], 4, 1e-3)} s, {_pct(pp['success_rate'])} verified "
                 f"| | | {paper.PPNET_TIME_S} | | |")
    lines += ["", f"The first {s.table5_count} held-out problems (seed {TEST_SEED}) that PPNet solved "
              f"({res.get('left_out', 0)} it did not solve are left out); each planner runs until its cost is within "
              f"+0 / 2 / 5 % of PPNet's path on the same problem, or {s.time_limit:g} s. Times are means ± std over "
              "the problems where the target was reached; the unreached are counted beside them (the paper does not "
              "say how it treated them)."]
    if res.get("missing"):
        lines.append(f"Not installed here, so not run: {', '.join(res['missing'])} (`make venv-ompl17`).")
    return lines


# ----------------------------------------------------------------------------- figures


def _hard_problem(problems: list[Problem]) -> Problem:
    """The problem (of the first 50) whose optimum is longest against the straight line."""
    from ppnet.bench.stats import optimal_costs

    ps = problems[:50]
    opt = optimal_costs(ps)

    def detour(i):
        p = ps[i]
        line = float(np.hypot(p.goal[0] - p.start[0], p.goal[1] - p.start[1]))
        return opt[i] / line if opt[i] is not None and np.isfinite(opt[i]) and line > 0 else 0.0

    return ps[max(range(len(ps)), key=detour)]


def part_fig1(ctx: Context) -> dict:
    s = ctx.scale
    p = _hard_problem(test_problems(ctx))
    [pp] = run_planner("ppnet", [p], RunConfig(), progress=False)
    rows = [pp]
    for b in s.fig1_budgets:
        [r] = run_planner("rrtstar", [p], RunConfig(time_limit=b), progress=False)
        r.planner = f"RRT* {b:g} s"
        rows.append(r)
    reach = None
    if pp.success:
        q = replace(p, extra={"target_cost": pp.cost})
        [reach] = run_planner("rrtstar", [q], RunConfig(time_limit=max(s.fig1_budgets), until=1.05,
                                                         reference="target_cost"), progress=False)
    ctx.figures.mkdir(parents=True, exist_ok=True)
    png = ctx.figures / "fig1_ppnet_vs_rrtstar.png"
    results_figure([(p, r, f"{r.planner}: " + (f"cost {r.cost:.2f}, {r.time_ms / 1e3:.3f} s" if r.success
                                                else f"failed ({r.reason[:40]})")) for r in rows], png, cols=len(rows))
    ctx.seeds.update({"problem": f"held-out seed {TEST_SEED}, id {p.id}", "OMPL": 0})
    return {"problem": p.id, "rows": [_row_brief(r) for r in rows], "reach": _row_brief(reach) if reach else None,
            "figure": png.name}


def _row_brief(r: BenchRow) -> dict:
    return {"planner": r.planner, "success": r.success, "cost": r.cost, "time_ms": r.time_ms, "reason": r.reason,
            "threshold_reached": r.extras.get("threshold_reached"), "threshold_ms": r.extras.get("threshold_ms")}


def render_fig1(res: dict, ctx: Context) -> list[str]:
    lines = [f"![Fig. 1](results_figures/{res['figure']})", "", "| planner | time, s | cost |", "|---|---|---|"]
    for r in res["rows"]:
        lines.append(f"| {r['planner']} | {r['time_ms'] / 1e3:.3f} | {_f(r['cost'], 2) if r['success'] else 'failed'} |")
    rc = res.get("reach")
    if rc:
        lines.append("| RRT* until within 5 % of PPNet's cost | "
                     + (f"{rc['threshold_ms'] / 1e3:.3f} | {_f(rc['cost'], 2)} |" if rc.get("threshold_reached")
                        else f"not reached in {max(ctx.scale.fig1_budgets):g} s | |"))
    q = paper.FIG1
    lines += ["", "Paper (quoted; its own problem, not this one): PPNet "
              f"{q['PPNet'][0]} s, cost {q['PPNet'][1]}; RRT* after 15 / 30 / 60 s: cost "
              f"{q['RRT* 15 s'][1]} / {q['RRT* 30 s'][1]} / {q['RRT* 60 s'][1]}, i.e. within 5 % of PPNet's only "
              "after a tree of over 20,000 vertices.", "",
              f"Held-out problem {res['problem']}: the one of the first 50 whose optimum detours most from the "
              "straight line. RRT* runs for each fixed budget (its cost at the end is shown)."]
    return lines


def u_turn_problem(clearance: float = 1.0) -> Problem:
    """Fig. 6's kind of world: the start inside a U of circles whose bottom faces the goal, so
    every path leaves by the open side and turns back (a hard case for sampling planners)."""
    r = 1.2
    circles = []
    for x in np.arange(14.0, 36.01, 2.0):  # the bottom of the U, between start and goal
        circles.append((x, 32.0, r))
    for y in np.arange(12.0, 31.99, 2.0):  # its two arms
        circles.append((14.0, y, r))
        circles.append((36.0, y, r))
    for x, y, rr in ((8.0, 40.0, 3.0), (42.0, 42.0, 3.0), (25.0, 6.0, 2.0), (5.0, 20.0, 2.5), (45.0, 18.0, 2.5)):
        circles.append((x, y, rr))  # a few others
    return Problem("u-turn", 50.0, (25.0, 26.0), (25.0, 42.0), clearance, np.array(circles, dtype=np.float64))


FIG_PLANNERS = ("ppnet", "astar", "optimum", "rrtstar", "informed_rrtstar", "bitstar", "abitstar", "mpnet")


def part_fig56(ctx: Context) -> dict:
    s = ctx.scale
    worlds = {"random": _hard_problem(test_problems(ctx)), "u-turn": u_turn_problem()}
    variants = {"ppnet_paper_rule": ("ppnet", {"decoder": "paper"})}
    out = {}
    ctx.figures.mkdir(parents=True, exist_ok=True)
    for key, p in worlds.items():
        [pp] = run_planner("ppnet", [p], RunConfig(), progress=False)
        rows = [pp]
        for name in list(variants) + [n for n in FIG_PLANNERS[1:] if n not in METHODS or n in s.classical]:
            if name not in variants and not _has_planner(name):
                continue
            q = replace(p, extra={"target_cost": pp.cost} if pp.success else {})
            until = {"until": 1.0, "reference": "target_cost"} if pp.success else {}
            [r] = run_planner(name, [q], RunConfig(time_limit=s.fig_time_limit, variants=variants, **until),
                              progress=False)
            rows.append(r)
        png = ctx.figures / f"fig56_{key}.png"
        results_figure([(p, r, f"{r.planner}: " + (f"cost {r.cost:.2f}, {r.time_ms / 1e3:.3f} s" if r.success
                                                    else "failed")) for r in rows], png, cols=4)
        out[key] = {"problem": p.id, "rows": [_row_brief(r) for r in rows], "figure": png.name}
    ctx.seeds.update({"random world": f"held-out seed {TEST_SEED}", "OMPL": 0})
    return out


def render_fig56(res: dict, ctx: Context) -> list[str]:
    s = ctx.scale
    lines = []
    for key, fig, quoted, cost in (("random", 5, paper.FIG5, paper.FIG5_COST), ("u-turn", 6, paper.FIG6, paper.FIG6_COST)):
        w = res[key]
        lines += [f"**{key} world** (problem {w['problem']}):", "", f"![{key}](results_figures/{w['figure']})", "",
                  f"| planner | time, s | to PPNet's cost, s | cost | paper ({key} world, Fig. {fig}, PPNet's cost "
                  f"{cost:g}): time to PPNet's cost, s |",
                  "|---|---|---|---|---|"]
        for r in w["rows"]:
            q = quoted.get(paper.PLANNER_NAMES.get(r["planner"], "PPNet" if r["planner"] == "ppnet" else ""))
            reach = ("–" if r.get("threshold_reached") is None else
                     (f"{r['threshold_ms'] / 1e3:.3f}" if r["threshold_reached"] else "not reached"))
            lines.append(f"| {r['planner']} | {r['time_ms'] / 1e3:.3f} | {reach} | "
                         f"{_f(r['cost'], 2) if r['success'] else 'failed'} | {q if q else '–'} |")
        lines.append("")
    lines.append(f"OMPL planners run until PPNet's cost (+0 %) or {s.fig_time_limit:g} s; the others run once. "
                 "The u-turn world is ours (the paper's is not published): the start inside a U whose closed side "
                 "faces the goal.")
    return lines


def part_fig4(ctx: Context) -> dict:
    s = ctx.scale
    ps = test_problems(ctx, clearance=3.0, count=s.fig4_count, seed=FIG4_SEED)
    panels, rows = [], []
    for p in ps:
        for c in (1.0, 3.0):
            q = replace(p, clearance=c, extra={})
            [r] = run_planner("ppnet", [q], RunConfig(), progress=False)
            panels.append((q, r, f"c = {c:g}: " + (f"cost {r.cost:.2f}, {r.time_ms:.1f} ms" if r.success else "failed")))
            rows.append({"problem": p.id, "clearance": c, **_row_brief(r), "model": r.extras.get("model")})
    ctx.figures.mkdir(parents=True, exist_ok=True)
    png = ctx.figures / "fig4_clearance.png"
    results_figure(panels, png, cols=2)
    ctx.seeds["worlds"] = f"EDaGe-PP c = 3, seed {FIG4_SEED}"
    return {"rows": rows, "figure": png.name}


def render_fig4(res: dict, ctx: Context) -> list[str]:
    lines = [f"![Fig. 4](results_figures/{res['figure']})", "", "| problem | clearance | model | cost | time, ms |",
             "|---|---|---|---|---|"]
    for r in res["rows"]:
        lines.append(f"| {r['problem']} | {r['clearance']:g} | `{r.get('model')}` | "
                     f"{_f(r['cost'], 2) if r['success'] else 'failed'} | {r['time_ms']:.1f} |")
    lines += ["", f"Worlds drawn at c = 3 (seed {FIG4_SEED}), so that both clearances are feasible; each solved by the "
              "shipped PPNet at c = 1 and c = 3 (the model of the nearest clearance)."]
    return lines


# ----------------------------------------------------------------------------- beyond the paper


def part_beyond(ctx: Context) -> dict:
    from ppnet.data.mapsuites import map_suite

    s = ctx.scale
    d = ctx.part_dir("beyond")
    variants = {"ppnet_paper_rule": ("ppnet", {"decoder": "paper"}), "astar_polished": ("astar", {"polish": True}),
                "bitstar_polished": ("bitstar", {"polish": True})}
    planners = ["ppnet", *[v for v in variants if v.startswith("ppnet")], "ppnet_astar", "astar",
                *[v for v in variants if v.startswith("astar")], "bitstar",
                *[v for v in variants if v.startswith("bitstar")], "optimum"]
    cfg = RunConfig(time_limit=s.time_limit, until=1.05, variants=variants)
    test, _ = bench_once(ctx, d / "test_c1", test_problems(ctx), planners, cfg)
    maps_dir = ctx.data / f"maps_c1_k{s.maps_per_kind}"
    if not (maps_dir / "problems.jsonl").exists():
        map_suite(maps_dir, per_kind=s.maps_per_kind, clearance=1.0, seed=MAPS_SEED)
    map_planners = ["ppnet", "ppnet_astar", "astar", "mpnet"]
    maps, _ = bench_once(ctx, d / "maps_c1", read_problems(maps_dir / "problems.jsonl"), map_planners,
                         RunConfig(time_limit=s.time_limit))
    ctx.seeds.update({"held-out problems": TEST_SEED, "map suite": MAPS_SEED})
    return {"test": {"planners": planners, "summary": test["planners"]},
            "maps": {"planners": map_planners, "summary": maps["planners"]}}


def render_beyond(res: dict, ctx: Context) -> list[str]:
    s = ctx.scale
    lines = ["| planner | verified success | cost / optimum, mean (as planned) | time median, ms | solved by stage |",
             "|---|---|---|---|---|"]
    for n in res["test"]["planners"]:
        sm = res["test"]["summary"][n]
        stages = ", ".join(f"{k} {v}" for k, v in (sm.get("solved_by") or {}).items())
        planned = (sm.get("polish") or {}).get("cost_ratio_planned", {}).get("mean")
        ratio = _f(sm["cost_ratio"]["mean"], 4) + (f" ({planned:.4f})" if planned is not None else "")
        lines.append(f"| {n} | {_pct(sm['success_rate'])} | {ratio} | {_f(sm['time_ms']['median'], 2)} | "
                     f"{stages or '–'} |")
    lines += ["", f"The same {s.test_count} held-out problems as Table IV. `bitstar` runs until 1.05 × the optimum "
              f"or {s.time_limit:g} s; `optimum` is the exact tangent-graph optimum (its time is the exact solver's)."]
    if any(n.endswith("_polished") for n in res["test"]["planners"]):
        lines.append("`*_polished`: the same planner's path after the shortcut + pull-taut PPNet's paths get "
                     "(`polish=true`; the ratio as planned in brackets; polishing time not in the time column), so "
                     "their costs compare like with like with `ppnet`'s.")
    if "ppnet_paper_rule" in res["test"]["planners"]:
        lines.append("`ppnet_paper_rule`: the paper's extraction exactly (greedy arg-max walk on M, no safe cells, no "
                     "corridor search, no bridge; `--option decoder=paper`).")
    kinds = sorted({k for n in res["maps"]["planners"] for k in (res["maps"]["summary"][n].get("by_kind") or {})})
    lines += ["", "Map suite (256 px, c = 1; mazes, bug traps, rooms, rectangles, walls):", "",
              "| planner | " + " | ".join(kinds) + " | all | cost / optimum | time median, ms |",
              "|---|" + "---|" * (len(kinds) + 3)]
    for n in res["maps"]["planners"]:
        sm = res["maps"]["summary"][n]
        bk = sm.get("by_kind") or {}
        cells = [f"{bk[k]['successes']}/{bk[k]['problems']}" if k in bk else "–" for k in kinds]
        lines.append(f"| {n} | {' | '.join(cells)} | {_pct(sm['success_rate'])} | {_f(sm['cost_ratio']['mean'], 3)} | "
                     f"{_f(sm['time_ms']['median'], 1)} |")
    return lines


# ----------------------------------------------------------------------------- the report

PARTS = {  # name: (run, render, title); run order
    "table1": (part_table1, render_table1, "Table I: SpaceSegNet encoders (with PUP)"),
    "table2": (part_table2, render_table2, "Table II: SpaceSegNet decoders (on NAT)"),
    "data": (part_data, render_data, "Training sets of Tables III and IV"),
    "table3": (part_table3, render_table3, "Table III: data generation, and PPNet trained on each dataset"),
    "table4": (part_table4, render_table4, "Table IV: PPNet vs MPNetPath"),
    "table5": (part_table5, render_table5, "Table V: time for the classical planners to reach PPNet's cost"),
    "fig1": (part_fig1, render_fig1, "Fig. 1: PPNet vs RRT* at fixed budgets"),
    "fig4": (part_fig4, render_fig4, "Fig. 4: the same problems at clearance 1 and 3"),
    "fig56": (part_fig56, render_fig56, "Fig. 5 and 6: a random world and a u-turn world, every planner"),
    "beyond": (part_beyond, render_beyond, "Beyond the paper: grid A*, the exact optimum, fallback, map suite"),
}
assert tuple(PARTS) == PART_NAMES, f"ppnet.bench.experiments.names.PART_NAMES must list {tuple(PARTS)}"


def parse_parts(text: str | None) -> list[str]:
    if not text:
        return list(PARTS)
    names = [t.strip() for t in text.split(",") if t.strip()]
    bad = [n for n in names if n not in PARTS]
    if bad:
        raise ValueError(f"unknown report part(s) {', '.join(bad)}; valid: {', '.join(PARTS)}")
    return names


def run_report(out, scale: ReportScale, parts: list[str] | None = None, progress: bool = True, log=print,
               executor=None) -> Path:
    """Run the parts not yet finished in ``out`` and (re)write ``out/results.md``. ``executor``
    (Ray, :mod:`ppnet.distributed`) makes the datasets and runs the benchmarks; the timed
    single-problem figures and the generation-time study stay on this machine."""
    from ppnet.io import git_commit

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    scale_file = out / "scale.json"
    if scale_file.exists():
        was = json.loads(scale_file.read_text()).get("name")
        if was != scale.name:
            raise ValueError(f"{out} holds a report at scale {was!r}, not {scale.name!r}; use another --out")
    else:
        atomic_write_text(scale_file, json.dumps(asdict(scale), indent=2) + "\n")
    for name in parts or list(PARTS):
        result = out / "parts" / name / "result.json"
        ctx = Context(out, scale, progress, log, executor=executor)
        if result.exists():
            ctx.say(f"{name}: finished before, skipped")
            continue
        ctx.say(f"{name}: {PARTS[name][2]}")
        started, load0, t = _now(), _load(), time.perf_counter()
        res = PARTS[name][0](ctx)
        res["meta"] = {"part": name, "command": f"ppnet report --out {out} --scale {scale.name} --parts {name}",
                       "scale": scale.name, "seeds": ctx.seeds, "machine": machine(), "commit": git_commit(),
                       "started": started, "finished": _now(), "wall_s": round(time.perf_counter() - t, 1),
                       "load_start": load0, "load_end": _load()}
        atomic_write_text(result, json.dumps(res, indent=2, default=_json_default) + "\n")
        write_results(out, scale)
    return write_results(out, scale)


def _json_default(o):
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (np.floating,)):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


def write_results(out, scale: ReportScale) -> Path:
    """``results.md`` from every finished part (the others are listed as not run); a part's
    ``DIR/notes/<part>.md``, when present, follows its table (the hand-written discussion)."""
    out = Path(out)
    ctx = Context(out, scale, progress=False)
    done = {n: json.loads((out / "parts" / n / "result.json").read_text())
            for n in PARTS if (out / "parts" / n / "result.json").exists()}
    lines = ["# PPNet, reproduced: the paper's tables beside the measured ones", "",
             f"Scale `{scale.name}`; written {_now()} by `ppnet report --out {out} --scale {scale.name}`. "
             "Every **paper** column is quoted from the paper (not measured here); every other figure was "
             "measured by the part's command, on the machine named under it.", ""]
    if len(done) < len(PARTS):
        lines += [f"Not run (yet): {', '.join(n for n in PARTS if n not in done)}.", ""]
    if (out / "notes" / "summary.md").exists():
        lines += [(out / "notes" / "summary.md").read_text().strip(), ""]
    for name, (_run, render, title) in PARTS.items():
        if name not in done:
            continue
        res = done[name]
        m = res["meta"]
        lines += [f"## {title}", ""]
        lines += render(res, ctx)
        note = out / "notes" / f"{name}.md"
        if note.exists():  # a reader's paragraph on where and why the result differs (written by hand)
            lines += ["", note.read_text().strip()]
        lines += ["", f"<sub>`{m['command']}` · started {m['started']}, {m['wall_s']:.0f} s · load {m['load_start']} → "
                      f"{m['load_end']} · seeds: " + "; ".join(f"{k} {v}" for k, v in m["seeds"].items())
                  + f" · {m['machine']} · commit {m['commit']}</sub>", ""]
    path = out / "results.md"
    atomic_write_text(path, "\n".join(lines) + "\n")
    return path
