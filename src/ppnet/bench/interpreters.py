"""The interpreters that run planners: this one, or the ``ompl`` 1.7.0 venv
(:func:`ompl17_python`), which OMPL planners each binds (:func:`probe_ompl`), and the
environment of a child interpreter (:func:`child_env`).

The ompl 1.7.0 interpreter is ``$PPNET_OMPL17_PYTHON``, else ``.venv-ompl17/bin/python`` in
the current folder or in the source checkout. Create it with ``make venv-ompl17``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from functools import lru_cache
from pathlib import Path

from ppnet.planners import PLANNERS, PPNET_PLANNERS, get_spec

THREAD_ENV = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
              "NUMBA_NUM_THREADS": "1"}  # one core per worker: no BLAS thread pools spinning


def ompl17_python() -> str | None:
    """Interpreter of the ompl 1.7.0 venv, or None if there is none."""
    env = os.environ.get("PPNET_OMPL17_PYTHON")
    if env:
        return env if Path(env).exists() else None
    here = Path(__file__).resolve()
    for root in (Path.cwd(), here.parents[3] if len(here.parents) > 3 else Path.cwd()):
        p = root / ".venv-ompl17" / "bin" / "python"
        if p.exists():
            return str(p)
    return None


def python_for(name: str) -> str:
    """The interpreter that runs planner ``name`` (ValueError if its environment is missing)."""
    if ":" in name:
        return sys.executable
    spec = get_spec(name)
    if spec.env == "main":
        return sys.executable
    py = ompl17_python()
    if py is None:
        raise ValueError(f"planner {name!r} needs the ompl 1.7.0 venv: run `make venv-ompl17` "
                         f"or set PPNET_OMPL17_PYTHON")
    return py


_PROBE = ("import json, os, sys\n"
          "try:\n"
          "    from ppnet.planners.ompl_planners import bound_planners, ompl_version\n"
          "    r = {'planners': bound_planners(), 'version': ompl_version()}\n"
          "except Exception as e:\n"
          "    r = {'planners': [], 'error': repr(e)}\n"
          "sys.stdout.write(json.dumps(r)); sys.stdout.flush(); os._exit(0)\n")


@lru_cache(maxsize=None)
def probe_ompl(python: str) -> dict:
    """Which OMPL planners an interpreter binds (run in a child: ompl stays out of this one)."""
    try:
        out = subprocess.run([python, "-c", _PROBE], capture_output=True, text=True, timeout=120,
                             env=child_env())
        return json.loads(out.stdout or "{}") or {"planners": []}
    except (OSError, subprocess.TimeoutExpired, json.JSONDecodeError) as e:
        return {"planners": [], "error": repr(e)}


def available_planners() -> dict[str, str]:
    """name -> description, for the planners that can actually run here."""
    import importlib.util

    out = {}
    bound = {"main": None, "ompl17": None}
    for name, spec in PLANNERS.items():
        if name in PPNET_PLANNERS:
            if importlib.util.find_spec("ppnet.planners.ppnet.planner") is None:
                continue
        elif name == "astar_cpp":
            if importlib.util.find_spec("pyastar2d") is None:
                continue
        elif spec.ompl_class:
            if bound[spec.env] is None:
                py = sys.executable if spec.env == "main" else ompl17_python()
                bound[spec.env] = probe_ompl(py) if py else {"planners": []}
            if spec.ompl_class not in bound[spec.env].get("planners", []):
                continue
        out[name] = spec.doc
    return out


def _package_root() -> str:
    """A folder whose only content is (a link to) the ppnet package: what a foreign
    interpreter (the ompl 1.7.0 venv) needs on its path, without this venv's site-packages."""
    import ppnet

    pkg = Path(ppnet.__file__).resolve().parent
    if (pkg.parent / "ppnet" == pkg) and pkg.parent.name == "src":
        return str(pkg.parent)  # a source checkout: src/ holds only ppnet
    global _LINK_DIR
    if _LINK_DIR is None:
        import atexit
        import shutil
        import tempfile

        _LINK_DIR = tempfile.mkdtemp(prefix="ppnet-path-")
        os.symlink(pkg, Path(_LINK_DIR) / "ppnet")
        atexit.register(shutil.rmtree, _LINK_DIR, True)
    return _LINK_DIR


_LINK_DIR: str | None = None


def child_env() -> dict:
    """The environment of a child interpreter: this process's ppnet first on its path (the
    copy the parent imported, not whichever one the child's site-packages hold) and one
    thread per BLAS / OpenMP / numba pool."""
    env = dict(os.environ)
    env.update(THREAD_ENV)
    root = _package_root()
    env["PYTHONPATH"] = root + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    return env
