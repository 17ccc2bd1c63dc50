"""Dataset folders of per-sample generators: generation (multiprocess, resumable,
shardable), merge, verify, reading.

Layout of a dataset folder::

    manifest.json            generator (its version in ppnet.data.registry), all settings,
                             seed, count, index range
    problems.jsonl           one record per sample, in index order (written last)
    samples/0000/0000042_*.png           the sample's images (ppnet.data.sample)
    .chunks/                 per-chunk records while a run is in progress

A record is :func:`ppnet.data.sample.sample_record`: the problem (schema of
:mod:`ppnet.problem`) plus ``path``, ``cost`` and ``files`` (paths relative to the dataset
folder). Samples are generated in chunks of ``CHUNK`` indices; a chunk's record file is
written (atomically) only after its images, so a run killed at any moment and re-run with
the same arguments redoes at most the chunks in flight and ends with the same bytes. Sample
i depends only on (seed, i, settings), so any worker count, any shard split and any machine
give the same dataset. Planner-labelled datasets (:mod:`ppnet.data.planned`) use the same
layout and records (plus the planner's keys) and verify the same way.
"""

from __future__ import annotations

import json
import os
import shutil
from dataclasses import dataclass
from multiprocessing import get_context
from pathlib import Path

import numpy as np

from ppnet.data.edage import EdageConfig
from ppnet.data.registry import SAMPLED, generate_sample, generator_for
from ppnet.data.sample import sample_bytes, write_files
from ppnet.io import atomic_write_text, load_png
from ppnet.problem import dumps_record

CHUNK = 100  # samples per resumable unit


class DatasetError(ValueError):
    """A dataset folder that does not match what was asked, or is damaged."""


@dataclass
class GenerateJob:
    out: Path
    cfg: EdageConfig
    seed: int
    count: int  # size of the whole dataset (all shards)
    shard: tuple[int, int] | None = None  # (k, n): k-th (0-based) of n index ranges

    @property
    def index_range(self) -> tuple[int, int]:
        if self.shard is None:
            return 0, self.count
        k, n = self.shard
        return k * self.count // n, (k + 1) * self.count // n

    def manifest(self) -> dict:
        lo, hi = self.index_range
        return {"generator": generator_for(SAMPLED, self.cfg.obstacles).version, "seed": int(self.seed),
                "count": int(self.count), "shard": list(self.shard) if self.shard else None, "index_range": [lo, hi],
                "config": self.cfg.to_dict(), **_paper_comparison(self.cfg)}

    def chunks(self) -> list[tuple[int, int]]:
        lo, hi = self.index_range
        return [(a, min(a + CHUNK, hi)) for a in range(lo, hi, CHUNK)]


def _paper_comparison(cfg: EdageConfig) -> dict:
    if cfg.obstacles not in ("circles", "mixed"):  # not EDaGe-PP
        return {}
    from ppnet.data.edage import paper_comparison

    return paper_comparison(cfg)


def _chunk_path(out: Path, a: int) -> Path:
    return out / ".chunks" / f"chunk_{a:07d}.jsonl"


def encode_chunk(shared: dict, chunk: tuple[int, int]) -> tuple[str, dict[str, bytes]]:
    """Samples [a, b) of ``shared`` = {"config": EdageConfig.to_dict(), "seed": s} as (their
    record lines, {file: PNG bytes}): pure in (seed, a, b, config), so any process or machine
    makes the same bytes. A Ray task returns it (:mod:`ppnet.distributed`); the driver writes it."""
    cfg = EdageConfig.from_dict(shared["config"])
    lines, files = [], {}
    for i in range(*chunk):
        rec, data = sample_bytes(generate_sample(shared["seed"], i, cfg))
        lines.append(dumps_record(rec) + "\n")
        files.update(data)
    return "".join(lines), files


def _write_chunk(out: Path, a: int, lines: str, files: dict[str, bytes]) -> None:
    """The images of a chunk in place, then (atomically) its record file: the chunk is done."""
    for d in {rel.rsplit("/", 1)[0] for rel in files}:
        (out / d).mkdir(parents=True, exist_ok=True)
    write_files(out, files, atomic=False)
    atomic_write_text(_chunk_path(out, a), lines)


def _run_chunk(args) -> int:
    out, cfg_dict, seed, a, b = args
    _write_chunk(Path(out), a, *encode_chunk({"config": cfg_dict, "seed": seed}, (a, b)))
    return b - a


def parse_shard(text: str | None) -> tuple[int, int] | None:
    if text is None:
        return None
    try:
        k, n = (int(v) for v in text.split("/"))
    except ValueError:
        raise ValueError(f"--shard must be K/N with integers, got {text!r}") from None
    if not (n >= 1 and 0 <= k < n):
        raise ValueError(f"--shard K/N needs 0 <= K < N, got {text!r}")
    return k, n


def generate_dataset(job: GenerateJob, workers: int = 1, progress: bool = True, executor=None) -> dict:
    """Generate (or resume) a dataset folder. Returns a summary dict. ``executor`` (a Ray
    executor of :mod:`ppnet.distributed`; None: ``workers`` processes here) makes the chunks
    elsewhere; this process writes them, as chunk files, the same bytes either way."""
    out = job.out
    out.mkdir(parents=True, exist_ok=True)
    man_path = out / "manifest.json"
    manifest = job.manifest()
    man_text = json.dumps(manifest, indent=2, sort_keys=True) + "\n"
    if man_path.exists():
        if man_path.read_text() != man_text:
            raise DatasetError(f"{out} holds a different dataset (manifest.json differs); "
                               "use another --out or the same arguments as before")
    else:
        if any(p.name != ".chunks" for p in out.iterdir()):
            raise DatasetError(f"{out} is not empty and has no manifest.json; refusing to write into it")
        atomic_write_text(man_path, man_text)
    final = out / "problems.jsonl"
    if final.exists():
        return {"generated": 0, "skipped": job.index_range[1] - job.index_range[0], "out": str(out)}
    todo = [(a, b) for a, b in job.chunks() if not _chunk_path(out, a).exists()]
    done = sum(b - a for a, b in job.chunks()) - sum(b - a for a, b in todo)
    tasks = [(str(out), job.cfg.to_dict(), job.seed, a, b) for a, b in todo]
    from tqdm import tqdm

    lo, hi = job.index_range
    bar = tqdm(total=hi - lo, initial=done, unit="sample", disable=not progress, desc="generate")
    if executor is not None:
        shared = {"config": job.cfg.to_dict(), "seed": job.seed}
        for (a, b), (lines, files) in executor.map(encode_chunk, shared, todo, what="samples"):
            _write_chunk(out, a, lines, files)
            bar.update(b - a)
    elif workers <= 1 or len(tasks) <= 1:
        for t in tasks:
            bar.update(_run_chunk(t))
    else:
        with get_context("spawn").Pool(workers) as pool:
            for n in pool.imap_unordered(_run_chunk, tasks):
                bar.update(n)
    bar.close()
    _assemble(out, job)
    return {"generated": sum(b - a for a, b in todo), "skipped": done, "out": str(out)}


def _assemble(out: Path, job: GenerateJob) -> None:
    parts = []
    for a, _ in job.chunks():
        parts.append(_chunk_path(out, a).read_text())
    atomic_write_text(out / "problems.jsonl", "".join(parts))
    shutil.rmtree(out / ".chunks", ignore_errors=True)


def read_manifest(root: str | os.PathLike) -> dict:
    p = Path(root) / "manifest.json"
    try:
        return json.loads(p.read_text())
    except FileNotFoundError:
        raise DatasetError(f"{root} has no manifest.json (not a ppnet dataset)") from None
    except json.JSONDecodeError as e:
        raise DatasetError(f"{p}: malformed JSON ({e.msg})") from None


def read_records(root: str | os.PathLike) -> list[dict]:
    p = Path(root) / "problems.jsonl"
    if not p.exists():
        raise DatasetError(f"{root} has no problems.jsonl (generation not finished? re-run it to resume)")
    recs = []
    for lineno, line in enumerate(p.read_text().splitlines(), 1):
        try:
            recs.append(json.loads(line))
        except json.JSONDecodeError as e:
            raise DatasetError(f"{p}:{lineno}: malformed JSON ({e.msg})") from None
    return recs


def merge_datasets(out: str | os.PathLike, shards: list[str | os.PathLike], link: bool = True) -> dict:
    """Join shard folders of one seeded dataset into a single dataset folder."""
    out = Path(out)
    mans = [read_manifest(s) for s in shards]
    base = {k: v for k, v in mans[0].items() if k not in ("shard", "index_range")}
    for s, m in zip(shards, mans):
        if {k: v for k, v in m.items() if k not in ("shard", "index_range")} != base:
            raise DatasetError(f"{s} is a shard of a different dataset (seed, count or settings differ)")
    ranges = sorted((tuple(m["index_range"]), s) for m, s in zip(mans, shards))
    pos = 0
    for (lo, hi), s in ranges:
        if lo != pos:
            raise DatasetError(f"shards do not tile [0, {base['count']}): gap or overlap at index {pos} ({s})")
        pos = hi
    if pos != base["count"]:
        raise DatasetError(f"shards cover [0, {pos}) of [0, {base['count']}): missing shards")
    if out.exists() and any(out.iterdir()):
        raise DatasetError(f"{out} is not empty")
    parts = []
    for (lo, hi), s in ranges:
        s = Path(s)
        text = (s / "problems.jsonl").read_text() if (s / "problems.jsonl").exists() else None
        if text is None:
            raise DatasetError(f"{s} is not finished (no problems.jsonl); re-run its generate command")
        parts.append(text)
        for line in text.splitlines():
            rec = json.loads(line)
            for rel in rec["files"].values():
                dst = out / rel
                dst.parent.mkdir(parents=True, exist_ok=True)
                try:
                    if not link:
                        raise OSError
                    os.link(s / rel, dst)
                except OSError:
                    shutil.copyfile(s / rel, dst)
    manifest = dict(base, shard=None, index_range=[0, base["count"]])
    atomic_write_text(out / "manifest.json", json.dumps(manifest, indent=2, sort_keys=True) + "\n")
    atomic_write_text(out / "problems.jsonl", "".join(parts))
    return {"out": str(out), "count": base["count"], "shards": len(shards)}


def _verify_record(root: Path, rec: dict, cfg: EdageConfig) -> list[str]:
    from scipy.ndimage import label

    from ppnet.problem import ProblemError, problem_from_dict
    from ppnet.render import problem_image, tube_mask, waypoint_mask, xy_to_rc
    from ppnet.geometry.validity import check_path

    pid = rec.get("id")
    errs = []
    try:
        p = problem_from_dict({k: v for k, v in rec.items()}, base_dir=root)
    except ProblemError as e:
        return [str(e)]
    path = np.asarray(p.extra.get("path", []), dtype=np.float64)
    chk = check_path(p, path)
    if not chk.valid:
        errs.append(f"problem {pid!r}: reference path invalid: {chk.reason}")
    if abs(chk.cost - float(p.extra.get("cost", np.nan))) > 1e-6:
        errs.append(f"problem {pid!r}: cost {p.extra.get('cost')} != path length {chk.cost}")
    files = p.extra.get("files", {})
    imgs = {}
    for k in ("problem", "space", "waypoints"):
        f = root / files.get(k, "")
        try:
            imgs[k] = load_png(f)
        except (OSError, ValueError) as e:
            errs.append(f"problem {pid!r}: cannot read {k} image {f}: {e}")
    if errs:
        return errs
    N, S = cfg.image_size, p.world_size
    if len(path) >= 2:
        space = tube_mask(path, p.clearance, S, N)
        want = problem_image(p.occupancy(N) & ~space, p.start, p.goal, S, cfg.marker)
        if imgs["problem"].shape != want.shape or not np.array_equal(imgs["problem"], want):
            errs.append(f"problem {pid!r}: problem image does not match the record's obstacles/start/goal")
        if not np.array_equal(imgs["space"].astype(bool), space):
            errs.append(f"problem {pid!r}: space mask does not match the tube of the path")
        wp = imgs["waypoints"].astype(bool)
        if not np.array_equal(wp, waypoint_mask(path, S, N)):
            errs.append(f"problem {pid!r}: waypoint mask does not match the path")
        _, ncomp = label(wp, structure=np.ones((3, 3)))
        if ncomp != 1:
            errs.append(f"problem {pid!r}: waypoint mask has {ncomp} 8-connected pieces (gaps)")
        for name, pt in (("start", p.start), ("goal", p.goal)):
            r, c = xy_to_rc(np.asarray(pt), S, N)[0]
            px = imgs["problem"][r, c]
            if not (px[0] == 255 and px[1] == 0 and px[2] == 0):
                errs.append(f"problem {pid!r}: no red marker at the {name}")
    return errs


def verify_dataset(root: str | os.PathLike, progress: bool = True) -> tuple[int, list[str]]:
    """Re-check every sample; returns (number checked, list of defects)."""
    from tqdm import tqdm

    root = Path(root)
    man = read_manifest(root)
    cfg = EdageConfig.from_dict(man["config"])
    recs = read_records(root)
    errs = []
    lo, hi = man["index_range"]
    if len(recs) != hi - lo:
        errs.append(f"problems.jsonl has {len(recs)} records, manifest says {hi - lo}")
    ids = [r.get("id") for r in recs]
    if ids != list(range(lo, lo + len(recs))):
        errs.append("record ids are not the consecutive index range of the manifest")
    for rec in tqdm(recs, unit="sample", desc="verify", disable=not progress):
        errs.extend(_verify_record(root, rec, cfg))
    return len(recs), errs
