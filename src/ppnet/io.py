"""Atomic file writes: write to a temporary file in the same folder, then rename."""

from __future__ import annotations

import io
import os
from pathlib import Path

import numpy as np


def atomic_write_bytes(path: str | os.PathLike, data: bytes) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.parent / f".{path.name}.{os.getpid()}.tmp"  # one writer per process and path
    try:
        with open(tmp, "wb") as f:
            f.write(data)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise


def atomic_write_text(path: str | os.PathLike, text: str) -> None:
    atomic_write_bytes(path, text.encode())


def png_bytes(img: np.ndarray, compress_level: int = 1) -> bytes:
    """Lossless PNG of a bool (1-bit), uint8 gray or uint8 RGB array."""
    from PIL import Image

    if img.dtype == bool:
        im = Image.frombytes("1", img.shape[::-1], np.packbits(img, axis=1).tobytes())
    else:
        im = Image.fromarray(img)
    buf = io.BytesIO()
    im.save(buf, format="PNG", compress_level=compress_level)
    return buf.getvalue()


def save_png(path: str | os.PathLike, img: np.ndarray) -> None:
    atomic_write_bytes(path, png_bytes(img))


def load_png(path: str | os.PathLike) -> np.ndarray:
    """A PNG as uint8 (H, W) gray or (H, W, 3) RGB; 1-bit images come back as bool."""
    from PIL import Image

    with Image.open(path) as im:
        if im.mode == "1":
            return np.array(im, dtype=bool)
        if im.mode in ("L", "RGB"):
            return np.array(im)
        return np.array(im.convert("RGB"))


def git_commit() -> str:
    """The commit of the checkout ppnet runs from ("" outside a git checkout): recorded in results and checkpoints."""
    import subprocess

    try:
        root = Path(__file__).resolve().parents[2]
        out = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True, timeout=5)
        return out.stdout.strip() if out.returncode == 0 else ""
    except Exception:
        return ""
