"""Loading occupancy maps: PNG images and MovingAI ``.map`` files.

PNG: white is free, black is blocked; colour and gray images are thresholded at half
intensity (luminance < 128 is blocked), alpha is ignored. MovingAI: ``.`` and ``G`` are
free, every other character is blocked. The N x N grid covers the whole world [0, S]^2,
row 0 at the top (y = 0). A W x H map that is not square is padded with blocked cells on the
right or at the bottom to N = max(W, H): pixel (0, 0) stays at the world's origin, the map
keeps its aspect ratio and S is the world length of its longer side.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np


class MapError(ValueError):
    """An unreadable or unusable map file."""


def load_map(path: str | os.PathLike) -> np.ndarray:
    """(N, N) bool occupancy grid, True = blocked (non-square maps padded, blocked)."""
    path = Path(path)
    if not path.is_file():
        raise MapError(f"map file not found: {path}")
    if path.suffix.lower() == ".map":
        grid = _load_movingai(path)
    else:
        grid = _load_image(path)
    if grid.ndim != 2 or 0 in grid.shape:
        raise MapError(f"map {path} is empty ({grid.shape[1] if grid.ndim == 2 else 0} x "
                       f"{grid.shape[0]} cells)")
    return pad_square(grid)


def pad_square(grid: np.ndarray) -> np.ndarray:
    """A (H, W) grid padded with blocked cells (right / bottom) to max(H, W) square."""
    h, w = grid.shape
    if h == w:
        return grid
    n = max(h, w)
    out = np.ones((n, n), dtype=bool)
    out[:h, :w] = grid
    return out


def _load_image(path: Path) -> np.ndarray:
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as im:
            gray = np.asarray(im.convert("L"), dtype=np.uint8)
    except (UnidentifiedImageError, OSError) as e:
        raise MapError(f"cannot read map image {path}: {e}") from None
    return gray < 128


def _load_movingai(path: Path) -> np.ndarray:
    try:
        lines = path.read_text().splitlines()
    except (OSError, UnicodeDecodeError) as e:
        raise MapError(f"cannot read MovingAI map {path}: {e}") from None
    header = {}
    i = 0
    while i < len(lines) and lines[i].strip().lower() != "map":
        parts = lines[i].split()
        if len(parts) == 2:
            header[parts[0].lower()] = parts[1]
        i += 1
    try:
        h, w = int(header["height"]), int(header["width"])
    except (KeyError, ValueError):
        raise MapError(f"MovingAI map {path}: missing or bad 'height'/'width' header") from None
    rows = lines[i + 1:i + 1 + h]
    if len(rows) != h or any(len(r) < w for r in rows):
        raise MapError(f"MovingAI map {path}: expected {h} rows of {w} characters")
    arr = np.array([list(r[:w]) for r in rows])
    return ~np.isin(arr, [".", "G"])


def save_map_png(path: str | os.PathLike, grid: np.ndarray) -> None:
    """Write an occupancy grid as a black/white PNG (atomic)."""
    from ppnet.io import save_png

    save_png(path, ~np.asarray(grid, dtype=bool))
