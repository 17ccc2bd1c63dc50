#!/usr/bin/env bash
# The paper's PPNet at CPU width, c = 3, warm-started from the c = 1 run (docs/paper_model.md).
#   The same presets as experiments/paper_c1.sh (SpaceSegNet nat-mini, WaypointGenNet gen-mini on the paper's
#   waypoint mask, --sigma-px 0.3), trained on EDaGe-PP with the paper's labels at c = 3 (seed 2103), each
#   network warm-started (--init) from its c = 1 model and fine-tuned with the paper's optimiser (SGD, momentum
#   0.9, poly decay, warm-up) at a quarter of its peak (lr 0.02: a fine-tune, not a run from scratch).
#   Resumable: the same command continues from experiments/paper-c3/{seg,gen-mask}/ckpt.pt.
#   STAGE=seg|gen_mask|all (default all); MINUTES (default 30) per stage, then a checkpoint; ITERS (default 2500).
#   STAGE=gen_mask2: WaypointGenNet again from the gen_mask result, 3,000 iterations at the paper's peak lr 0.08
#   (2,500 at lr 0.02 left M speckled and broken at c = 3: its paper-rule success was 0 %), in paper-c3/gen-mask-2;
#   pack_paper.py takes that folder.
set -euo pipefail
cd "$(dirname "$0")/.."
PP=${PP:-.venv/bin/ppnet}
STAGE=${STAGE:-all}
MIN=${MINUTES:-30}
IT=${ITERS:-2500}
C1=${C1:-experiments/paper-c1}
[ -f data/paper_c3_128/problems.jsonl ] || $PP generate --out data/paper_c3_128 --count 20000 --clearance 3 \
    --image-size 128 --labels paper --seed 2103 --workers ${WORKERS:-1} --quiet
if [ "$STAGE" = all ] || [ "$STAGE" = seg ]; then
  $PP train seg --preset nat-mini --image-size 128 --data data/paper_c3_128 --clearance 3 --iters "$IT" --batch 8 \
      --lr 0.02 --warmup 200 --init "$C1/seg/model.pt" --threads 1 --workers 0 --ckpt-every 250 --val-count 64 \
      --max-minutes "$MIN" --no-progress --out experiments/paper-c3/seg
fi
if [ "$STAGE" = all ] || [ "$STAGE" = gen_mask ]; then
  $PP train gen --preset gen-mini --image-size 128 --data data/paper_c3_128 --clearance 3 --iters "$IT" --batch 8 \
      --optimizer sgd --lr 0.02 --warmup 200 --sigma-px 0.3 --init "$C1/gen-mask/model.pt" --threads 1 --workers 0 \
      --ckpt-every 250 --val-count 64 --max-minutes "$MIN" --no-progress --out experiments/paper-c3/gen-mask
fi
if [ "$STAGE" = gen_mask2 ]; then
  $PP train gen --preset gen-mini --image-size 128 --data data/paper_c3_128 --clearance 3 --iters 3000 --batch 8 \
      --optimizer sgd --lr 0.08 --warmup 200 --sigma-px 0.3 --init experiments/paper-c3/gen-mask/model.pt \
      --threads 1 --workers 0 --ckpt-every 250 --val-count 64 --max-minutes "$MIN" --no-progress \
      --out experiments/paper-c3/gen-mask-2
fi
