"""Figures (matplotlib, Agg backend): dataset samples, planned paths; :func:`pyplot` and
:func:`save_figure` are the one set-up and the one (atomic) PNG writer of every figure of ppnet."""

from __future__ import annotations

import os

import numpy as np


def pyplot():
    """``matplotlib.pyplot`` on the Agg backend (imported here, when a figure is drawn)."""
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
    plt = pyplot()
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
    save_figure(fig, path)
    plt.close(fig)


def save_figure(fig, path, dpi="figure") -> None:
    """``fig`` as a PNG at ``path``, written atomically (a reader never sees half a file)."""
    import io

    from ppnet.io import atomic_write_bytes

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    atomic_write_bytes(path, buf.getvalue())


def ppnet_figure(path, problem, result, maps, title: str = "") -> None:
    """PPNet's stages side by side: problem, predicted path space, waypoint probability map,
    path (``maps``: the ``ppnet.planners.ppnet.planner.PPNetMaps`` the result came from)."""
    from ppnet.render import problem_image

    plt = pyplot()
    space, prob = maps.space, maps.prob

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
    save_figure(fig, path)
    plt.close(fig)


def training_figure(runs: dict, path, title: str = "training") -> None:
    """Training curves of runs (label -> run folder with ``log.csv``, :func:`ppnet.nn.zoo.read_log`):
    the training loss (a moving mean over 10 logged rows, log scale) and every validation column
    the runs filled, against the iteration."""
    from ppnet.nn.zoo import read_log

    logs = {label: read_log(run) for label, run in runs.items()}
    val_keys = sorted({k for rows in logs.values() for r in rows for k, v in r.items()
                       if k.startswith("val_") and v is not None})
    plt = pyplot()
    n = 1 + len(val_keys)
    cols = min(n, 3)
    fig, axes = plt.subplots(-(-n // cols), cols, figsize=(4.4 * cols, 3.3 * -(-n // cols)), squeeze=False)
    for ax in axes.flat[n:]:
        ax.axis("off")
    ax0, val_axes = axes.flat[0], list(axes.flat[1:n])
    for c, (label, rows) in enumerate(logs.items()):
        color = f"C{c}"  # one colour per run in every panel
        it = np.array([r["iter"] for r in rows if r.get("loss") is not None])
        loss = np.array([r["loss"] for r in rows if r.get("loss") is not None])
        if len(loss):
            k = min(10, len(loss))
            ax0.plot(it[k - 1:], np.convolve(loss, np.ones(k) / k, mode="valid"), color=color, label=label)
        for ax, key in zip(val_axes, val_keys):
            pts = [(r["iter"], r[key]) for r in rows if r.get(key) is not None]
            if pts:
                ax.plot(*zip(*pts), marker=".", color=color, label=label)
    ax0.set_yscale("log")
    ax0.set_title("training loss (mean of 10 rows)", fontsize=9)
    for ax, key in zip(val_axes, val_keys):
        ax.set_title(key.removeprefix("val_").replace("_", " "), fontsize=9)
    for ax in [ax0, *val_axes]:
        ax.set_xlabel("iteration")
        ax.grid(alpha=0.3)
    ax0.legend(fontsize=8)
    fig.suptitle(title)
    fig.tight_layout()
    save_figure(fig, path)
    plt.close(fig)
