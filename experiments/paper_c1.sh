#!/usr/bin/env bash
# The paper's PPNet at CPU width, c = 1, resumable across sessions (issue: the paper's own PPNet).
#   SpaceSegNet nat-mini: NAT encoder (dims 32, depths 2-2-6-2) + UPerHead-64 + FCN auxiliary head, 3.0 M
#   parameters, 128 px; the paper's optimiser (SGD, momentum 0.9, lr 0.08, poly decay, warm-up 1500);
#   trained on EDaGe-PP with the paper's labels (its continuous-curvature paths: --labels paper).
#   Then (not started yet) WaypointGenNet gen-mini (the transformer autoencoder, 0.47 M) on the same data.
# The checkpoint lives in experiments/paper-c1/seg (committed): the same command continues from it.
# The dataset is regenerated from its seed when missing (the same bytes; about 7 CPU minutes).
#   bash experiments/paper_c1.sh              # SEG_MINUTES=95 by default: stop with a checkpoint after that
set -euo pipefail
cd "$(dirname "$0")/.."
PP=${PP:-.venv/bin/ppnet}
[ -f data/paper_c1_128/problems.jsonl ] || $PP generate --out data/paper_c1_128 --count 20000 --clearance 1 \
    --image-size 128 --labels paper --seed 2101 --workers ${WORKERS:-1} --quiet
$PP train seg --preset nat-mini --image-size 128 --data data/paper_c1_128 --iters 20000 --batch 8 --threads 1 \
    --workers 0 --ckpt-every 250 --val-count 64 --max-minutes ${SEG_MINUTES:-95} --no-progress \
    --out experiments/paper-c1/seg
