#!/usr/bin/env bash
# The paper's PPNet at CPU width, c = 1, resumable across sessions (docs/paper_model.md).
#   SpaceSegNet nat-mini: NAT encoder (dims 32, depths 2-2-6-2) + UPerHead-64 + FCN auxiliary head, 3.0 M
#   parameters, 128 px; the paper's optimiser (SGD, momentum 0.9, lr 0.08, poly decay, warm-up 1500);
#   trained on EDaGe-PP with the paper's labels (its continuous-curvature paths: --labels paper).
#   WaypointGenNet gen-mini (the transformer autoencoder, 0.47 M) on the same data, with the same optimiser
#   (the paper: "SGD ... for all the experiments").
# The checkpoints live in experiments/paper-c1/{seg,gen} (committed): the same command continues from them.
# The dataset is regenerated from its seed when missing (the same bytes; about 7 CPU minutes).
#   bash experiments/paper_c1.sh                 # both, one after the other
#   STAGE=seg bash experiments/paper_c1.sh       # one of them (the two can run at once, one core each)
#   STAGE=gen_mask bash experiments/paper_c1.sh  # WaypointGenNet on the paper's own target, the waypoint mask I_P
#                                                # (--sigma-px 0.3: no blur to speak of), in paper-c1/gen-mask
# MINUTES (default 95): each stage stops with a checkpoint after that wall time; run again to continue.
set -euo pipefail
cd "$(dirname "$0")/.."
PP=${PP:-.venv/bin/ppnet}
STAGE=${STAGE:-all}
MIN=${MINUTES:-${SEG_MINUTES:-95}}
[ -f data/paper_c1_128/problems.jsonl ] || $PP generate --out data/paper_c1_128 --count 20000 --clearance 1 \
    --image-size 128 --labels paper --seed 2101 --workers ${WORKERS:-1} --quiet
if [ "$STAGE" = all ] || [ "$STAGE" = seg ]; then
  $PP train seg --preset nat-mini --image-size 128 --data data/paper_c1_128 --iters 20000 --batch 8 --threads 1 \
      --workers 0 --ckpt-every 250 --val-count 64 --max-minutes "$MIN" --no-progress \
      --out experiments/paper-c1/seg
fi
if [ "$STAGE" = all ] || [ "$STAGE" = gen ]; then
  $PP train gen --preset gen-mini --image-size 128 --data data/paper_c1_128 --iters 20000 --batch 8 \
      --optimizer sgd --threads 1 --workers 0 --ckpt-every 250 --val-count 64 --max-minutes "$MIN" --no-progress \
      --out experiments/paper-c1/gen
fi
if [ "$STAGE" = gen_mask ]; then
  $PP train gen --preset gen-mini --image-size 128 --data data/paper_c1_128 --iters 20000 --batch 8 \
      --optimizer sgd --sigma-px 0.3 --threads 1 --workers 0 --ckpt-every 250 --val-count 64 --max-minutes "$MIN" \
      --no-progress --out experiments/paper-c1/gen-mask
fi
