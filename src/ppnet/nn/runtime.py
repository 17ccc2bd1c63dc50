"""Inference runtimes of both networks: eager torch or onnxruntime, one object per model file.

``make_net(path, backend, device, threads)`` returns a callable ``net(x) -> logits`` (numpy in,
numpy out) with ``.size`` (the model's resolution) and ``.meta``. The onnxruntime session is
created once per model with 1 intra-op thread by default (fastest here for these small nets,
see the README). ONNX files come from beside the ``.pt`` (the shipped models carry theirs, so
that planning imports no torch) or are exported once into the user cache (``$PPNET_CACHE`` or
~/.cache/ppnet, keyed by the weights' hash). One graph takes every input side that is a
multiple of :data:`SIDE_STEP` (a model's views of large maps included).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ppnet.nn.onnx_spec import MAX_SIDE, SIDE_STEP

BACKENDS = ("auto", "torch", "onnx", "onnx-int8")


def onnx_available() -> bool:
    import importlib.util

    return all(importlib.util.find_spec(m) is not None for m in ("onnxruntime", "onnx", "onnxscript"))


def onnx_file(path: Path, size: int | None = None) -> Path:
    """``NAME.onnx`` beside ``NAME.pt``; else one exported once into the user cache
    (``$PPNET_CACHE`` or ~/.cache/ppnet, keyed by the .pt's hash): shipped weights stay small.
    ``size``: an input side other than the model's own (exported once per side, cached)."""
    import hashlib
    import os

    beside = path.with_suffix(".onnx")
    if beside.exists() and size is None:
        return beside
    digest = hashlib.sha256(path.read_bytes()).hexdigest()[:16]
    tag = "" if size is None else f"-{size}px"
    cache = Path(os.environ.get("PPNET_CACHE", Path.home() / ".cache" / "ppnet")) / f"{path.stem}-{digest}{tag}.onnx"
    if not cache.exists():
        from ppnet.nn.export import export_onnx

        import contextlib
        import io

        cache.parent.mkdir(parents=True, exist_ok=True)
        tmp = cache.with_suffix(f".tmp{os.getpid()}.onnx")
        with contextlib.redirect_stdout(io.StringIO()):  # the exporter's progress lines are not ours to print
            export_onnx(path, tmp, check=False, size=size)
        os.replace(tmp, cache)
    return cache


def int8_file(path: Path, size: int, count: int = 64, seed: int = 12345) -> Path:
    """An int8 (QDQ, per-channel weights, uint8 activations) onnxruntime static quantisation of
    ``path``'s ONNX file, calibrated on ``count`` mixed-obstacle EDaGe-PP problems at the model's
    resolution (seed ``seed``; SpaceSegNet: problem images, WaypointGenNet: their path spaces);
    cached beside the fp32 export."""
    import os

    fp32 = onnx_file(path)
    out = fp32.with_name(fp32.stem + f"-int8-{count}-{seed}.onnx")
    if out.exists():
        return out
    from onnxruntime.quantization import CalibrationDataReader, QuantFormat, QuantType, quantize_static

    from ppnet.data.edage import EdageConfig
    from ppnet.data.registry import generate_sample
    from ppnet.nn.checkpoint import load_model, model_kind

    model, _ = load_model(path)
    kind = model_kind(model)
    cfg = EdageConfig(image_size=size, obstacles="mixed")
    xs = []
    for i in range(count):
        s = generate_sample(seed, i, cfg)
        x = (s.image.transpose(2, 0, 1)[None] / 255.0 if kind == "seg" else s.space[None, None])
        xs.append(np.ascontiguousarray(x, dtype=np.float32))

    class Reader(CalibrationDataReader):
        def __init__(self):
            self.it = iter(xs)

        def get_next(self):
            x = next(self.it, None)
            return None if x is None else {"x": x}

    tmp = out.with_suffix(f".tmp{os.getpid()}.onnx")
    quantize_static(str(fp32), str(tmp), Reader(), quant_format=QuantFormat.QDQ, per_channel=True,
                    activation_type=QuantType.QUInt8, weight_type=QuantType.QInt8)
    os.replace(tmp, out)
    return out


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
    """onnxruntime sessions of one model file: one for every side when its graph has a dynamic side
    (the shipped models' and every export of this version), else one per side a caller asks for
    (a fixed-side export per side, made once and cached); int8 only at the model's side."""

    def __init__(self, path: Path, threads: int | None, int8: bool = False):
        import json

        info = json.loads(path.with_suffix(".json").read_text())
        self.path, self.threads, self.int8 = path, threads, int8
        self.meta = info.get("meta", {})
        self.size = info["config"]["image_size"]
        onnx_path = int8_file(path, self.size) if int8 else onnx_file(path)
        first = self._session(onnx_path)
        self.dynamic = not int8 and isinstance(first[0].get_inputs()[0].shape[-1], str)  # a named (symbolic) side
        self.sessions = {self.size: first}

    def _session(self, onnx_path: Path):
        import onnxruntime as ort

        so = ort.SessionOptions()
        # default 1 thread: on this 2-core machine 2 intra-op threads made these small nets slower
        # (c = 1: 31.6 against 20.9 ms median per problem; docs/benchmarks.md, benchmarks/bench_shipped.sh)
        so.intra_op_num_threads = self.threads or 1
        so.inter_op_num_threads = 1
        sess = ort.InferenceSession(str(onnx_path), so, providers=["CPUExecutionProvider"])
        return sess, sess.get_inputs()[0].name

    def __call__(self, x: np.ndarray) -> np.ndarray:
        n = x.shape[-1]
        if n not in self.sessions:
            if self.dynamic and n % SIDE_STEP == 0 and n <= MAX_SIDE:
                return self.sessions[self.size][0].run(None, {self.sessions[self.size][1]: x})[0]
            if self.int8:
                raise ValueError(f"the onnx-int8 backend runs at the model's side {self.size} only, got {n}")
            self.sessions[n] = self._session(onnx_file(self.path, n))
        sess, name = self.sessions[n]
        return sess.run(None, {name: x})[0]


def make_net(path, backend: str, device: str = "cpu", threads: int | None = None):
    """A net for ``path`` on ``backend`` ("torch", "onnx" or "onnx-int8")."""
    if backend == "torch":
        return TorchNet(Path(path), device)
    if backend in ("onnx", "onnx-int8"):
        return OnnxNet(Path(path), threads, int8=backend == "onnx-int8")
    raise ValueError(f"unknown backend {backend!r}; valid: torch, onnx, onnx-int8")


def resolve_backend(backend: str, device: str = "cpu") -> str:
    """"auto" -> onnx when onnxruntime is installed and the device is the CPU, else torch."""
    if backend not in BACKENDS:
        raise ValueError(f"unknown backend {backend!r}; valid: {', '.join(BACKENDS)}")
    if backend == "auto":
        return "onnx" if onnx_available() and device == "cpu" else "torch"
    return backend
