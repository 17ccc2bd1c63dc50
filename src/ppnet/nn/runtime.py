"""Inference runtimes of both networks: eager torch or onnxruntime, one object per model file.

``make_net(path, backend, device, threads)`` returns a callable ``net(x) -> logits`` (numpy in,
numpy out) with ``.size`` (the model's resolution) and ``.meta``. The onnxruntime session is
created once per model with 1 intra-op thread by default (fastest here for these small nets,
see the README); ONNX files come from beside the ``.pt`` or are exported once into the user
cache (``$PPNET_CACHE`` or ~/.cache/ppnet, keyed by the weights' hash), so shipped weights
stay small.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

BACKENDS = ("auto", "torch", "onnx")


def onnx_available() -> bool:
    import importlib.util

    return all(importlib.util.find_spec(m) is not None for m in ("onnxruntime", "onnx", "onnxscript"))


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


class TorchNet:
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


class OnnxNet:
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


def make_net(path, backend: str, device: str = "cpu", threads: int | None = None):
    """A net for ``path`` on ``backend`` ("torch" or "onnx")."""
    if backend == "torch":
        return TorchNet(Path(path), device)
    if backend == "onnx":
        return OnnxNet(Path(path), threads)
    raise ValueError(f"unknown backend {backend!r}; valid: torch, onnx")


def resolve_backend(backend: str, device: str = "cpu") -> str:
    """"auto" -> onnx when onnxruntime is installed and the device is the CPU, else torch."""
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; valid: {', '.join(BACKENDS)}")
    if backend == "auto":
        return "onnx" if onnx_available() and device == "cpu" else "torch"
    return backend
