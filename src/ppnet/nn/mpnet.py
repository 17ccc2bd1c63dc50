"""MPNet (Qureshi et al., "Motion Planning Networks"): the obstacle encoder Enet and the planning
network Pnet, the baseline of the paper's Table IV.

* **Enet** is a contractive autoencoder over a point cloud of the obstacles (``points`` xy points
  drawn on the obstacle set, :func:`obstacle_cloud`), flattened to a vector; its latent ``z``
  describes the world. Loss: reconstruction MSE + ``contractive`` x ||dz/dx||_F^2 (the exact
  Jacobian of the encoder, one vector-Jacobian product per latent dimension).
* **Pnet** is an MLP with PReLU and dropout mapping ``[z, x, g]`` (latent, current state, goal;
  that order at training and at planning alike, :func:`pnet_input`) to the next state. Dropout
  stays on at planning time, as in MPNet: it is what makes replanning draw new states.

States are normalised to [-1, 1] by the world size (:func:`to_unit`, :func:`from_unit`).
:class:`MPNetNumpy` is the planner's copy of the weights: the same arithmetic in numpy, with the
dropout masks drawn from the planner's seeded generator (``tests/test_mpnet.py`` holds it to the
torch forward pass).
"""

from __future__ import annotations

import zlib
from dataclasses import asdict, dataclass

import numpy as np
import torch
import torch.nn as nn
import torch.nn.functional as F

from ppnet.config import DictConfig


@dataclass
class MPNetConfig(DictConfig):
    points: int = 700  # obstacle points in Enet's input (MPNet's 2D worlds: 1400)
    latent: int = 28  # Enet latent size (MPNet: 28)
    enc_widths: tuple = (256, 128)  # Enet hidden layers (the decoder mirrors them)
    pnet_widths: tuple = (512, 512, 384, 256, 128, 64)  # Pnet hidden layers
    dropout: float = 0.5  # Pnet dropout, every hidden layer but the last (MPNet: 0.5)
    contractive: float = 1e-3  # weight of the contractive term of Enet's loss (MPNet: 1e-3)
    decoder: bool = True  # Enet's decoder (training only: a shipped model leaves it out)

    def __post_init__(self):
        self.enc_widths = tuple(int(w) for w in self.enc_widths)
        self.pnet_widths = tuple(int(w) for w in self.pnet_widths)
        if self.points < 1 or self.latent < 1 or not self.pnet_widths or not self.enc_widths:
            raise ValueError(f"bad MPNet sizes: {self.points=}, {self.latent=}, {self.enc_widths=}, "
                             f"{self.pnet_widths=}")
        if not 0.0 <= self.dropout < 1.0:
            raise ValueError(f"dropout must be in [0, 1), got {self.dropout=}")


    def to_dict(self) -> dict:
        d = asdict(self)
        d["enc_widths"], d["pnet_widths"] = list(self.enc_widths), list(self.pnet_widths)
        return d


# ----------------------------------------------------------------------------- inputs


def to_unit(xy, world_size: float) -> np.ndarray:
    """World xy -> [-1, 1]^2."""
    return np.asarray(xy, dtype=np.float32) * (2.0 / world_size) - 1.0


def from_unit(u, world_size: float) -> np.ndarray:
    return (np.asarray(u, dtype=np.float64) + 1.0) * (0.5 * world_size)


def problem_seed(seed: int, problem_id) -> int:
    """A stable per-problem seed (any id type; not Python's salted hash)."""
    return (int(seed) * 1_000_003 + zlib.crc32(str(problem_id).encode())) % (2**63)


def obstacle_cloud(problem, points: int, seed: int = 0) -> np.ndarray:
    """(points, 2) world xy drawn uniformly on the obstacle set, sorted by x then y (a fixed order
    for the flattened input). Circles: area-weighted, uniform in each disc; maps: uniform in the
    blocked pixels. A world without obstacles gives ``points`` copies of (-S, -S), outside it."""
    rng = np.random.default_rng(problem_seed(seed, problem.id))
    S = float(problem.world_size)
    if problem.circles is not None and len(problem.circles):
        c = np.asarray(problem.circles, dtype=np.float64)
        w = c[:, 2] ** 2
        k = rng.choice(len(c), size=points, p=w / w.sum())
        r = c[k, 2] * np.sqrt(rng.random(points))
        t = rng.random(points) * 2 * np.pi
        xy = np.stack([c[k, 0] + r * np.cos(t), c[k, 1] + r * np.sin(t)], axis=1)
    elif problem.grid is not None and problem.grid.any():
        rc = np.argwhere(problem.grid)
        k = rng.integers(0, len(rc), size=points)
        px = S / problem.grid.shape[0]
        xy = (rc[k][:, ::-1] + rng.random((points, 2))) * px
    else:
        return np.full((points, 2), -S)
    xy = np.clip(xy, 0.0, S)
    return xy[np.lexsort((xy[:, 1], xy[:, 0]))]


def cloud_input(cloud: np.ndarray, world_size: float) -> np.ndarray:
    """Enet's input vector (2 * points,) of a cloud: normalised xy, flattened."""
    return to_unit(cloud, world_size).reshape(-1)


def pnet_input(z, x, g):
    """Pnet's input: [latent, current state, goal] (the one place that sets the order)."""
    if isinstance(z, torch.Tensor):
        return torch.cat([z, x, g], dim=-1)
    return np.concatenate([z, x, g], axis=-1)


# ----------------------------------------------------------------------------- the networks


def _mlp(widths: list[int], dropout: float = 0.0, drop_last_hidden: bool = False) -> nn.Sequential:
    """Linear + PReLU (+ dropout) per hidden layer, a plain Linear at the end."""
    layers: list[nn.Module] = []
    n = len(widths) - 1
    for i in range(n):
        layers.append(nn.Linear(widths[i], widths[i + 1]))
        if i < n - 1:
            layers.append(nn.PReLU())
            if dropout and (i < n - 2 or drop_last_hidden):
                layers.append(nn.Dropout(dropout))
    return nn.Sequential(*layers)


class MPNet(nn.Module):
    def __init__(self, cfg: MPNetConfig):
        super().__init__()
        self.cfg = cfg
        d = 2 * cfg.points
        self.encoder = _mlp([d, *cfg.enc_widths, cfg.latent])
        self.decoder = _mlp([cfg.latent, *reversed(cfg.enc_widths), d]) if cfg.decoder else None
        self.pnet = _mlp([cfg.latent + 4, *cfg.pnet_widths, 2], cfg.dropout)

    def encode(self, cloud: torch.Tensor) -> torch.Tensor:
        return self.encoder(cloud)  # (B, 2P) -> (B, latent)

    def cae_forward(self, cloud: torch.Tensor):
        """(reconstruction, loss): MSE + contractive x ||dz/dcloud||_F^2 (batch mean)."""
        if self.decoder is None:
            raise ValueError("this MPNet was packed without Enet's decoder (planning only)")
        x = cloud.detach().requires_grad_(True)  # (B, 2P)
        z = self.encoder(x)  # (B, latent)
        recon = self.decoder(z)
        mse = F.mse_loss(recon, cloud)
        jac = 0.0
        if self.cfg.contractive:
            for k in range(z.shape[1]):  # row k of every sample's Jacobian
                (g,) = torch.autograd.grad(z[:, k].sum(), x, create_graph=True)
                jac = jac + g.pow(2).sum(dim=1).mean()
        return recon, mse + self.cfg.contractive * jac

    def forward(self, z, state, goal, target=None):
        """Next state (B, 2) in [-1, 1] units from latent (B, latent), state and goal (B, 2)."""
        out = self.pnet(pnet_input(z, state, goal))
        loss = None if target is None else F.mse_loss(out, target)
        return out, loss


# ----------------------------------------------------------------------------- planning-time copy


def _layers(seq: nn.Sequential) -> list[tuple[np.ndarray, np.ndarray, float | None, bool]]:
    """(W^T, b, PReLU slope or None, dropout after) per Linear of an _mlp."""
    mods = list(seq)
    out = []
    for i, m in enumerate(mods):
        if isinstance(m, nn.Linear):
            nxt = mods[i + 1] if i + 1 < len(mods) else None
            slope = float(nxt.weight.detach().reshape(-1)[0]) if isinstance(nxt, nn.PReLU) else None
            drop = i + 2 < len(mods) and isinstance(mods[i + 2], nn.Dropout)
            out.append((m.weight.detach().float().numpy().T.copy(), m.bias.detach().float().numpy().copy(),
                        slope, drop))
    return out


class MPNetNumpy:
    """Enet's encoder and Pnet as numpy matrices (float32): no torch call per planning step."""

    def __init__(self, model: MPNet):
        self.cfg = model.cfg
        self.enc = _layers(model.encoder)
        self.pnet = _layers(model.pnet)

    @staticmethod
    def _run(layers, h, rng=None, p: float = 0.0):
        for W, b, slope, drop in layers:
            h = h @ W + b
            if slope is not None:
                h = np.where(h >= 0, h, np.float32(slope) * h)
            if drop and rng is not None and p > 0:
                h = h * ((rng.random(h.shape, dtype=np.float32) >= p) * np.float32(1.0 / (1.0 - p)))
        return h

    def encode(self, cloud_vec: np.ndarray) -> np.ndarray:
        return self._run(self.enc, np.asarray(cloud_vec, dtype=np.float32))

    def step(self, z, x, g, rng: np.random.Generator | None) -> np.ndarray:
        """Next state(s) in [-1, 1] units; ``rng`` draws the dropout masks (None: dropout off)."""
        return self._run(self.pnet, pnet_input(z, x, g).astype(np.float32), rng, self.cfg.dropout)


def planning_copy(model: MPNet) -> MPNet:
    """The same MPNet without Enet's decoder (what planning needs; a third smaller)."""
    cfg = MPNetConfig.from_dict({**model.cfg.to_dict(), "decoder": False})
    out = MPNet(cfg)
    out.encoder.load_state_dict(model.encoder.state_dict())
    out.pnet.load_state_dict(model.pnet.state_dict())
    return out.eval()
