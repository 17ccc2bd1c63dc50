"""Training data for both networks: generated on the fly, or read from a dataset folder.

An item is a dict of tensors for one sample:
``image`` (3, N, N) float in [0, 1] (the problem image I_Prob), ``space`` (N, N) int64
(I_S, SpaceSegNet's target), ``target`` (N, N) float (WaypointGenNet's graded target, 1 on
the reference path) and ``index`` (the generator index). Which sample a batch holds depends
only on (iteration, batch size, rank) through :class:`ResumableSampler`, so a resumed run
sees exactly the batches of an uninterrupted one, for any number of loader workers.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np
import torch
from scipy.ndimage import distance_transform_edt

from ppnet.data.edage import EdageConfig
from ppnet.data.registry import generate_sample

from ppnet.nn.train_config import ONLINE, VAL_SEED  # noqa: F401 (re-exported)


@dataclass
class DataConfig:
    source: str = ONLINE  # "online" (generator in the loader workers) or a dataset folder
    seed: int = 0  # generator seed of the training samples (online)
    clearance: float = 1.0  # required clearance of the generated problems
    world_size: float = 50.0  # side of the world square
    image_size: int = 224  # pixels per side (the model's resolution)
    sigma_px: float = 0.0  # graded target: Gaussian sigma in pixels; 0 = max(1, clearance_px / 2)
    obstacles: str = "circles"  # obstacle families of generated (online / validation) problems: "a,b"

    def families(self) -> list[str]:
        return [f.strip() for f in self.obstacles.split(",") if f.strip()] or ["circles"]

    def edage(self, obstacles: str | None = None) -> EdageConfig:
        return EdageConfig(clearance=self.clearance, image_size=self.image_size, world_size=self.world_size,
                           obstacles=obstacles or self.families()[0])

    def sigma(self) -> float:
        if self.sigma_px > 0:
            return self.sigma_px
        return max(1.0, 0.5 * self.clearance * self.image_size / self.world_size)

    def to_dict(self) -> dict:
        return asdict(self)


def graded_target(waypoints: np.ndarray, sigma_px: float) -> np.ndarray:
    """(N, N) float32: exp(-d^2 / 2 sigma^2), d = pixel distance to the nearest path pixel."""
    d = distance_transform_edt(~np.asarray(waypoints, dtype=bool))
    return np.exp(-(d * d) / (2.0 * sigma_px * sigma_px)).astype(np.float32)


def to_item(image: np.ndarray, space: np.ndarray, waypoints: np.ndarray, sigma_px: float, index: int) -> dict:
    return {
        "image": torch.from_numpy(np.ascontiguousarray(image.transpose(2, 0, 1))).float() / 255.0,  # (3, N, N)
        "space": torch.from_numpy(space.astype(np.int64)),  # (N, N)
        "target": torch.from_numpy(graded_target(waypoints, sigma_px)),  # (N, N)
        "index": int(index),
    }


class OnlineSamples(torch.utils.data.Dataset):
    """Sample i is ``generate_sample(seed, i, cfg)``: pure, so workers need no coordination."""

    def __init__(self, cfg: DataConfig, seed: int | None = None):
        self.cfg, self.seed = cfg, cfg.seed if seed is None else seed
        self.ecfg, self.s = cfg.edage(), cfg.sigma()

    def __len__(self):
        return 2 ** 31 - 1

    def sample(self, i: int):
        return generate_sample(self.seed, int(i), self.ecfg)

    def __getitem__(self, i):
        s = self.sample(i)
        return to_item(s.image, s.space, s.waypoints, self.s, i)


class DirSamples(torch.utils.data.Dataset):
    """Records of a dataset folder (``problems.jsonl`` + PNGs). At the dataset's own size the
    PNGs are used as they are; at another model size the sample is rendered again from its
    record the way the planner renders problems (``Problem.occupancy(N)``: circles rasterised
    at N, maps by ``ppnet.render.resample_grid``, blocked if any covered pixel is), with the
    path space and waypoint line drawn around the record's path at N. Training and planning
    thus see one resampling rule."""

    def __init__(self, cfg: DataConfig):
        from ppnet.data.dataset import read_records

        self.root = Path(cfg.source)
        self.records = read_records(self.root)
        if not self.records:
            raise ValueError(f"{self.root}: the dataset is empty")
        from ppnet.data.dataset import read_manifest

        ecfg = read_manifest(self.root).get("config", {})
        self.obstacles, self.marker = ecfg.get("obstacles", "maps"), int(ecfg.get("marker", 7))
        self.n, self.s = cfg.image_size, cfg.sigma()

    def __len__(self):
        return len(self.records)

    def __getitem__(self, i):
        from ppnet.data.sample import load_sample_arrays

        rec = self.records[i]
        img, space, wp = load_sample_arrays(self.root, rec)
        if img.shape[0] != self.n:
            img, space, wp = render_sample(rec, self.root, self.n, self.obstacles, self.marker)
        if img.ndim == 2:
            img = np.repeat(img[..., None], 3, axis=2)
        return to_item(img[..., :3], space, wp, self.s, rec.get("index", i))


def render_sample(rec: dict, root, n: int, obstacles: str = "maps",
                  marker: int = 7) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(image, path space, waypoints) of a dataset record at n x n, rendered like a planned
    problem (the dataset's ``obstacles`` family "cspace": its clearance view)."""
    from ppnet.problem import problem_from_dict
    from ppnet.render import problem_image, tube_mask, waypoint_mask

    p = problem_from_dict(rec, base_dir=root, check=False)
    path = np.asarray(rec["path"], dtype=np.float64)
    if obstacles == "cspace":  # the map's clearance view at n
        from ppnet.data.maptraining import cspace_arrays

        return cspace_arrays(p.grid, path, p.start, p.goal, p.world_size, p.clearance, n, marker)
    img = problem_image(p.occupancy(n), p.start, p.goal, p.world_size)
    return img, tube_mask(path, p.clearance, p.world_size, n), waypoint_mask(path, p.world_size, n)


def make_dataset(cfg: DataConfig) -> torch.utils.data.Dataset:
    """Online samples, one dataset folder, or the concatenation of folders ``"a,b,..."``."""
    if cfg.source == ONLINE:
        return OnlineSamples(cfg)
    roots = [r.strip() for r in cfg.source.split(",") if r.strip()]
    for r in roots:
        if not Path(r).is_dir():
            raise ValueError(f"data must be 'online' or dataset folders, got {r!r} (not a folder)")
    parts = [DirSamples(replace(cfg, source=r)) for r in roots]
    return parts[0] if len(parts) == 1 else torch.utils.data.ConcatDataset(parts)


class ResumableSampler(torch.utils.data.Sampler):
    """Indices of batches ``start_iter, start_iter + 1, ...`` of one rank.

    Global position p = (iteration * world + rank) * batch + j. Online data uses p itself as
    the generator index; a finite dataset uses epoch e = p // len through a permutation seeded
    by (seed, e).
    """

    def __init__(self, length: int, batch: int, start_iter: int, stop_iter: int, seed: int = 0,
                 rank: int = 0, world: int = 1, finite: bool = True):
        self.length, self.batch, self.start, self.stop = length, batch, start_iter, stop_iter
        self.seed, self.rank, self.world, self.finite = seed, rank, world, finite
        self._perm_epoch, self._perm = -1, None

    def _index(self, p: int) -> int:
        if not self.finite:
            return p
        e, k = divmod(p, self.length)
        if e != self._perm_epoch:
            self._perm = np.random.default_rng([self.seed, e]).permutation(self.length)
            self._perm_epoch = e
        return int(self._perm[k])

    def __iter__(self):
        for t in range(self.start, self.stop):
            base = (t * self.world + self.rank) * self.batch
            for j in range(self.batch):
                yield self._index(base + j)

    def __len__(self):
        return (self.stop - self.start) * self.batch


def validation_samples(cfg: DataConfig, count: int, seed: int = VAL_SEED) -> list:
    """``count`` generator samples of a seed disjoint from training (problem + arrays), split
    evenly over the obstacle families of ``cfg.obstacles``."""
    fams = cfg.families()
    out = []
    for k, fam in enumerate(fams):
        ecfg = cfg.edage(fam)
        n = count // len(fams) + (k < count % len(fams))
        out += [generate_sample(seed, i, ecfg) for i in range(n)]
    return out
