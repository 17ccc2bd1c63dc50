"""Shipped models: ``ppnet/weights/<name>/`` with ``seg.pt``, ``gen.pt`` and ``model_card.json``.

Finding them (by path or shipped name), reading their cards, packing a model folder. Which
model plans which problem is the planner's choice (:mod:`ppnet.planners.ppnet.cascade`).
A model is a folder holding
``seg.pt`` and ``gen.pt`` (``ppnet.nn.checkpoint`` files), or the name of such a folder shipped
in ``ppnet/weights/``.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path


def weights_dir() -> Path:
    return Path(__file__).resolve().parents[1] / "weights"


def shipped_models() -> list[str]:
    d = weights_dir()
    return sorted(p.name for p in d.iterdir() if (p / "seg.pt").exists()) if d.is_dir() else []


def resolve_model(model: str | Path) -> Path:
    """A model folder from a path or a shipped name; raises ValueError listing shipped names."""
    p = Path(model)
    if p.is_dir():
        return p
    q = weights_dir() / str(model)
    if q.is_dir():
        return q
    names = shipped_models()
    raise ValueError(f"no model folder or shipped model named {str(model)!r}; shipped: "
                     f"{', '.join(names) if names else '(none)'}")


def shipped_cards() -> dict[str, dict]:
    """Model name -> model card, for every shipped model that has one."""
    out = {}
    for name in shipped_models():
        card = weights_dir() / name / "model_card.json"
        if card.exists():
            out[name] = json.loads(card.read_text())
    return out


TRAIN_WORLD = 50.0  # world side of the training problems when a card does not say


def write_model_card(folder, clearance: float, **fields) -> dict:
    """``model_card.json`` of a packed model folder: the pack's ``card.json`` (presets,
    parameter counts, iterations, validation) plus ``clearance`` and whatever is given
    (training data, wall time, hardware, held-out figures)."""
    from ppnet.io import atomic_write_text

    folder = Path(folder)
    base = folder / "card.json"
    card = json.loads(base.read_text()) if base.exists() else {}
    card.update(fields)
    card["clearance"] = float(clearance)
    atomic_write_text(folder / "model_card.json", json.dumps(card, indent=2, sort_keys=True) + "\n")
    return card


def pack_model(seg, gen, out, half: bool = False) -> dict:
    """Write a model folder ``out`` (``seg.pt``, ``gen.pt``, ``card.json``) from two model
    files; ``half`` stores float16 weights. Returns the card."""
    from ppnet.io import atomic_write_text
    from ppnet.nn.checkpoint import load_model, model_kind, save_model

    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    card = {}
    for kind, src in (("seg", Path(seg)), ("gen", Path(gen))):
        model, meta = load_model(src)
        got = model_kind(model)
        if got != kind:
            raise ValueError(f"{src} is a {got} model, expected {kind}")
        if half:
            save_model(out / f"{kind}.pt", model, meta, half=True)
        else:
            shutil.copyfile(src, out / f"{kind}.pt")
            shutil.copyfile(src.with_suffix(".json"), out / f"{kind}.json")
        card[kind] = {"source": str(src), "params": sum(p.numel() for p in model.parameters()),
                      "iter": meta.get("iter"), "val": meta.get("val"),
                      "preset": meta.get("train_config", {}).get("preset")}
        if (src.parent / "log.csv").exists():  # the run's log: wall time over its sessions, last validation
            card[kind]["training"] = run_summary(src.parent)
    atomic_write_text(out / "card.json", json.dumps(card, indent=2) + "\n")
    return card


def pack_mpnet(src, out, half: bool = True) -> dict:
    """Write an MPNet model folder ``out`` (``mpnet.pt`` without Enet's decoder, ``card.json``)
    from a training run's ``mpnet.pt`` (or its folder). Returns the card."""
    from ppnet.io import atomic_write_text
    from ppnet.nn.checkpoint import load_model, model_kind, save_model
    from ppnet.nn.mpnet import planning_copy

    src = Path(src)
    src = src / "mpnet.pt" if src.is_dir() else src
    model, meta = load_model(src)
    if model_kind(model) != "mpnet":
        raise ValueError(f"{src} is a {model_kind(model)} model, not an MPNet")
    small = planning_copy(model)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    save_model(out / "mpnet.pt", small, meta, half=half)
    card = {"mpnet": {"source": str(src), "params": sum(p.numel() for p in small.parameters()),
                      "iter": meta.get("iter"), "val": meta.get("val"), "data": meta.get("data"),
                      "waypoints": meta.get("train_config", {}).get("waypoints")}}
    atomic_write_text(out / "card.json", json.dumps(card, indent=2) + "\n")
    return card


def read_log(run) -> list[dict]:
    """A training run's ``log.csv`` rows (``ppnet train``), numbers as floats, blanks as None."""
    import csv

    path = Path(run) / "log.csv"
    if not path.exists():
        raise ValueError(f"{run}: no log.csv (not a training run folder)")
    with open(path, newline="") as f:
        return [{k: (float(v) if v not in ("", None) else None) for k, v in row.items()} for row in csv.DictReader(f)]


def run_summary(run) -> dict:
    """What a training run's log says about it: iterations, wall time summed over its sessions
    (each resumed session restarts ``elapsed_s``), the sessions, the speed of the last one and the
    last validation row (the columns that validation filled)."""
    rows = read_log(run)
    if not rows:
        return {"iters": 0, "wall_s": 0.0, "sessions": 0}
    wall, sessions, last_elapsed = 0.0, 1, 0.0
    for r in rows:
        e = r.get("elapsed_s")
        if e is None:
            continue
        if e < last_elapsed:  # a resumed session
            wall += last_elapsed
            sessions += 1
        last_elapsed = e
    wall += last_elapsed
    val_keys = [k for k in rows[0] if k.startswith("val_")]
    vals = [r for r in rows if any(r.get(k) is not None for k in val_keys)]
    speed = [r["it_per_s"] for r in rows if r.get("it_per_s")]
    return {"iters": int(rows[-1]["iter"]), "wall_s": round(wall, 1), "sessions": sessions,
            "it_per_s_last": speed[-1] if speed else None,
            "last_val": {k: v for k, v in vals[-1].items() if k.startswith("val_") and v is not None} if vals else {}}
