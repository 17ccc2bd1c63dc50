"""model_card.json of ppnet-c1-tiny / ppnet-c3-tiny, after `bash experiments/tiny64.sh C pack`: the
pack's card.json plus the training record (commands, wall times of the 17 December 2026 runs,
hardware) and the reason. It rewrites the card from card.json, so run it before the held-out
figures are added (benchmarks/card_results.py --key heldout_results from a bench_speed.py run).

    .venv/bin/python experiments/tiny64_card.py
"""

from __future__ import annotations

from ppnet.nn.zoo import write_model_card

WEIGHTS = "src/ppnet/weights"
WALL_S = {1: (724.4, 357.3), 3: (717.6, 361.0)}  # (seg, gen) elapsed_s at the last iteration (runs/*/log.csv)
WHY = ("issue 23: the first of the c = {C} cascade (card \"cascade\": 0), ppnet-c{C}-64 second and ppnet-c{C} "
       "(96 px) third, each on the problems the one before did not solve. Its two networks take under half the "
       "64 px model's time (batch 1, 1 thread, onnxruntime, c = 1: SpaceSegNet / WaypointGenNet 0.272 / 0.195 ms "
       "against 0.612 / 0.408; benchmarks/bench_runtimes.py --model ppnet-c1-tiny, then --model ppnet-c1-64, "
       "15:33 UTC, load 0.7: docs/speed_runs/2026-12-17c/rt_*.json)")
GEN_NOTE = ("gen-tiny (the same with one attention block, 0.05 M) was trained first the same way; on the 1,000 "
            "held-out circle worlds in rounds in turns (bench_speed.py --stages circles, 15:29-15:31 UTC) the "
            "block-free one was as accurate (100 % verified in the cascade, cost 1.0054 / 1.0037 against "
            "1.0057 / 1.0038) and no slower, so it is the one shipped")


def card_fields(c: int) -> dict:
    seg_s, gen_s = WALL_S[c]
    teacher = f"src/ppnet/weights/ppnet-c{c}-64"
    return dict(
        cascade=0, default=True, image_size=64, obstacles="mixed,maps", heldout_test_seed=20261216,
        pack=(f"bash experiments/tiny64.sh {c} pack  (ppnet pack-model --seg runs/tiny-seg-c{c} --gen "
              f"runs/tiny0-gen-c{c} --out src/ppnet/weights/ppnet-c{c}-tiny --half; ppnet export --onnx "
              f"src/ppnet/weights/ppnet-c{c}-tiny)"),
        training={
            "command": f"bash experiments/tiny64.sh {c}",
            "seg": {"preset": "ds-tiny", "iterations": 6000, "batch": 16, "optimizer": "adamw, lr 2e-3, warm-up 200",
                    "from": "scratch", "teacher": f"{teacher}/seg.pt (--distill 0.5)",
                    "wall_minutes": round(seg_s / 60, 1)},
            "gen": {"preset": "gen-tiny0", "iterations": 4000, "batch": 16, "optimizer": "adamw, lr 1e-3, warm-up 200",
                    "from": "scratch", "teacher": f"{teacher}/gen.pt (--distill 0.5)",
                    "input": "half of each batch the tiny SpaceSegNet's prediction (--pred-frac 0.5)",
                    "wall_minutes": round(gen_s / 60, 1), "note": GEN_NOTE},
            "data": (f"data/rt_mixed_c{c} (12,000 EDaGe-PP samples, mixed obstacles) + data/rt_maps_c{c} (4,000, "
                     "maps): the 64 px model's own data, the same seeds, rendered at 64 px"),
            "hardware": ("2-core x86-64 CPU dev machine, no GPU; 1 torch thread and 1 loader worker per run, "
                         "c = 1 and c = 3 side by side"),
            "when": "2026-12-17 14:51-15:27 UTC"},
        why=WHY.format(C=c))


def main() -> None:
    for c in (1, 3):
        write_model_card(f"{WEIGHTS}/ppnet-c{c}-tiny", c, **card_fields(c))
        print(f"wrote {WEIGHTS}/ppnet-c{c}-tiny/model_card.json")


if __name__ == "__main__":
    main()
