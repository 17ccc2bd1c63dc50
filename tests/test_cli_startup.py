"""The CLI starts without the heavy libraries: ``--help`` imports neither torch nor numba, and a
plan with the default planner on the onnx backend imports no torch, even with an empty model
cache (the shipped models carry their ONNX graphs)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

ARENA = Path(__file__).parent / "data" / "movingai" / "arena.map"

PROBE = """
import json, sys
from ppnet.cli import main
rc = main(sys.argv[1:])
print(json.dumps({"rc": rc, "heavy": sorted(m for m in ("torch", "numba", "matplotlib", "ray", "rclpy")
                                            if m in sys.modules)}))
"""


def _probe(args, tmp_path):
    env = {**os.environ, "PPNET_CACHE": str(tmp_path / "cache")}
    out = subprocess.run([sys.executable, "-c", PROBE, *args], capture_output=True, text=True, env=env, timeout=300)
    return out, json.loads(out.stdout.strip().splitlines()[-1])


def test_help_imports_no_heavy_library():
    code = "import sys; from ppnet.cli import build_parser; build_parser(); " \
           "print(sorted(m for m in ('torch', 'numba', 'matplotlib', 'scipy') if m in sys.modules))"
    res = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert res.stdout.strip() == "[]", res.stdout + res.stderr


def test_plan_with_the_onnx_backend_imports_no_torch(tmp_path):
    out, info = _probe(["plan", "--map", str(ARENA), "--start", "5", "5", "--goal", "40", "40",
                        "--clearance", "1", "--option", "backend=onnx"], tmp_path)
    assert info["rc"] == 0, out.stderr
    result = json.loads(out.stdout.strip().splitlines()[0])
    assert result["success"] and result["backend"] == "onnx", result
    assert "torch" not in info["heavy"], info
    assert not (tmp_path / "cache").exists(), "the shipped ONNX graphs should be used, not a fresh export"


def test_a_large_maps_view_uses_the_shipped_graph(tmp_path):
    """ppnet-large sees a 256 px map at 96 px, not its own 128: the same dynamic-side graph serves it."""
    import numpy as np

    from ppnet.maps import save_map_png

    grid = np.zeros((256, 256), bool)
    grid[40:220, 120:136] = True  # a wall between start and goal
    save_map_png(tmp_path / "wall.png", grid)
    out, info = _probe(["plan", "--map", str(tmp_path / "wall.png"), "--start", "20", "128", "--goal", "236", "128",
                        "--clearance", "1", "--world-size", "256", "--planner", "ppnet"], tmp_path)
    assert info["rc"] == 0, out.stderr
    result = json.loads(out.stdout.strip().splitlines()[0])
    assert result["success"] and result["model"] == "ppnet-large" and result["view"] == 96, result
    assert "torch" not in info["heavy"]
    assert not (tmp_path / "cache").exists()
