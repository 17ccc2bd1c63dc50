"""Figures (matplotlib, Agg backend): dataset samples, planned paths."""

from __future__ import annotations

import os

import numpy as np


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def overlay(image: np.ndarray, space: np.ndarray | None = None, waypoints: np.ndarray | None = None) -> np.ndarray:
    """RGB float image: problem, path space tinted green, waypoint line blue."""
    img = image.astype(np.float64) / 255.0
    if space is not None:
        sel = space & ~(img[..., 1] < 0.1)  # keep red markers and black visible
        img[sel] = img[sel] * 0.55 + np.array([0.1, 0.45, 0.1])
    if waypoints is not None:
        img[waypoints] = [0.1, 0.2, 1.0]
    return img


def samples_figure(samples, path: str | os.PathLike, title: str = "EDaGe-PP samples") -> None:
    """Grid of samples: problem image with the path space (green) and reference path (blue)."""
    plt = _plt()
    n = len(samples)
    cols = min(n, 4)
    rows = (n + cols - 1) // cols
    fig, axes = plt.subplots(rows, cols, figsize=(3.2 * cols, 3.4 * rows), squeeze=False)
    for ax in axes.flat:
        ax.axis("off")
    for ax, s in zip(axes.flat, samples):
        ax.imshow(overlay(s.image, s.space, s.waypoints), interpolation="nearest")
        ax.set_title(f"#{s.index}  c={s.problem.clearance:g}  cost {s.problem.extra['cost']:.1f}", fontsize=9)
    fig.suptitle(title)
    fig.tight_layout()
    _save(fig, path)
    plt.close(fig)


def _save(fig, path) -> None:
    import io

    from ppnet.io import atomic_write_bytes

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100)
    atomic_write_bytes(path, buf.getvalue())
