"""Pack the paper's PPNet (experiments/paper_c1.sh, paper_c3.sh) as a shipped model with its card.

    .venv/bin/python experiments/pack_paper.py --clearance 1 --seg experiments/paper-c1/seg \
        --gen experiments/paper-c1/gen-mask --out src/ppnet/weights/ppnet-paper-c1 [--eval J.json]

Writes OUT/seg.pt and OUT/gen.pt (float16 weights), OUT/card.json (presets, parameters, iterations,
last validation, the runs' wall time from their logs) and OUT/model_card.json: the card plus the
architecture beside the paper's, the data, the commands and, with ``--eval``, the held-out figures of
``ppnet model-eval`` (run it on OUT first, then this script again with ``--eval``). The card says
``"default": false``: the planner's cascade never picks the model; a user selects it with
``--option model=ppnet-paper-cC``.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from ppnet.bench.paper import TABLE4
from ppnet.nn.zoo import pack_model, write_model_card

PAPER = {
    "spacesegnet": "NAT-Base encoder (embed 128, depths 3-4-18-5, heads 4-8-16-32, kernel 7) + UPerHead-64 + "
                   "FCN auxiliary head; 91.2 M parameters, 14.44 GFLOPs at 224 px",
    "waypointgennet": "transformer-based autoencoder (conv encoder, transformer blocks, conv decoder), MSE on the "
                      "waypoint mask I_P",
    "resolution": 224,
    "optimiser": "SGD, momentum 0.9, weight decay 0, lr 0.08, poly decay, batch 8, 80,000 iterations",
    "table_iv": dict(zip(("time_s_mean", "time_s_std", "cost_mean", "cost_std", "success_pct"), TABLE4["PPNet"])),
}
HERE = {
    "spacesegnet": "nat-mini: NAT encoder (embed 32, depths 2-2-6-2, heads 2-4-8-16, kernel 7) + UPerHead-64 + "
                   "FCN-64 auxiliary head (weight 0.4); cross-entropy + Dice",
    "waypointgennet": "gen-mini: the same design (stem 16, widths 32-64-96, 3 transformer blocks at 1/8), MSE on "
                      "the waypoint mask (--sigma-px 0.3: the binary mask I_P, no blur to speak of)",
    "resolution": 128,
    "optimiser": "SGD, momentum 0.9, weight decay 0, lr 0.08, poly decay (power 1, floor 1e-4), warm-up 1,500, "
                 "batch 8, 20,000 iterations, one CPU thread",
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--clearance", type=float, required=True)
    ap.add_argument("--seg", type=Path, required=True, help="SpaceSegNet run folder (its model.pt)")
    ap.add_argument("--gen", type=Path, required=True, help="WaypointGenNet run folder (its model.pt)")
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--eval", type=Path, default=None, help="ppnet model-eval --json of OUT")
    ap.add_argument("--note", default="", help="one line on how these weights were trained (a warm start, say)")
    ap.add_argument("--card-only", action="store_true", help="rewrite OUT/model_card.json only (OUT packed before)")
    args = ap.parse_args()
    packed = (json.loads((args.out / "card.json").read_text()) if args.card_only
              else pack_model(args.seg / "model.pt", args.gen / "model.pt", args.out, half=True))
    c = int(args.clearance) if float(args.clearance).is_integer() else args.clearance
    fields = {
        "default": False,
        "image_size": 128,
        "architecture": {"paper": PAPER, "here": HERE},
        "data": f"EDaGe-PP, 20,000 samples at c = {c}, 128 px, --labels paper (the continuous-curvature curves), "
                f"n_I = 1, seed {2100 + int(c)} (data/paper_c{c}_128, regenerated from its seed)",
        "commands": [f"bash experiments/paper_c{c}.sh", f"STAGE=gen_mask bash experiments/paper_c{c}.sh"
                     if c == 1 else f"STAGE=gen_mask2 bash experiments/paper_c{c}.sh",
                     f".venv/bin/python experiments/pack_paper.py --clearance {c} --seg {args.seg} --gen {args.gen} "
                     f"--out {args.out} --eval J.json",
                     f"ppnet model-eval {args.out.name} --count 1000 --clearance {c} --backend torch --threads 1 "
                     f"--decoders paper paper_trail greedy hybrid --json J.json"],
        "curves": f"ppnet curves seg={args.seg} gen={args.gen} --out curves.png (docs/paper_model.md)",
        "hardware": "2-core AMD EPYC VM, one thread per network, no GPU",
        "training": {k: packed[k].get("training") for k in ("seg", "gen")},
        "note": args.note,
    }
    if args.eval is not None:
        fields["heldout_results"] = json.loads(args.eval.read_text())
    card = write_model_card(args.out, args.clearance, **fields)
    print(json.dumps({k: card[k] for k in ("seg", "gen")}, indent=1, default=str)[:2000])


if __name__ == "__main__":
    main()
