#!/usr/bin/env bash
# The tiny 64 px pair of clearance C (issue 23: a cheaper first model for the cascade):
#   SpaceSegNet ds-tiny (0.13 M) and WaypointGenNet gen-tiny0 (0.02 M, no attention block), each distilled from the shipped
#   64 px model of that clearance (ppnet-cC-64, --distill 0.5) on that model's own data (the same seeds,
#   regenerated when missing: about 1.5 CPU minutes per clearance on 2 workers); one thread each, so the
#   two clearances train side by side on a 2-core machine (about 20 minutes).
#   bash experiments/tiny64.sh 1      # then: bash experiments/tiny64.sh 1 pack
set -euo pipefail
cd "$(dirname "$0")/.."
C=${1:?clearance: 1 or 3}
PP=${PP:-.venv/bin/ppnet}
case $C in 1) SM=101; SP=102 ;; 3) SM=103; SP=104 ;; *) echo "clearance 1 or 3" >&2; exit 2 ;; esac
T=src/ppnet/weights/ppnet-c$C-64
OUT=${OUT:-runs}
if [ "${2:-train}" = pack ]; then
  $PP pack-model --seg "$OUT/tiny-seg-c$C" --gen "$OUT/tiny0-gen-c$C" --out "src/ppnet/weights/ppnet-c$C-tiny" --half
  $PP export --onnx "src/ppnet/weights/ppnet-c$C-tiny"
  exit
fi
[ -f data/rt_mixed_c$C/problems.jsonl ] || $PP generate --out data/rt_mixed_c$C --count 12000 --clearance $C \
    --seed $SM --workers 2 --image-size 96 --obstacles mixed --quiet
[ -f data/rt_maps_c$C/problems.jsonl ] || $PP generate --out data/rt_maps_c$C --count 4000 --clearance $C \
    --seed $SP --workers 2 --image-size 96 --obstacles maps --quiet
DATA=data/rt_mixed_c$C,data/rt_maps_c$C
$PP train seg --preset ds-tiny --image-size 64 --clearance $C --out "$OUT/tiny-seg-c$C" --optimizer adamw --lr 2e-3 \
    --warmup 200 --iters 6000 --batch 16 --threads 1 --workers 1 --ckpt-every 500 --val-count 96 --data $DATA \
    --val-obstacles circles,mixed,maps --teacher $T/seg.pt --distill 0.5
$PP train gen --preset gen-tiny0 --image-size 64 --clearance $C --out "$OUT/tiny0-gen-c$C" --optimizer adamw --lr 1e-3 \
    --warmup 200 --iters 4000 --batch 16 --threads 1 --workers 1 --ckpt-every 500 --val-count 96 --data $DATA \
    --val-obstacles circles,mixed,maps --seg-model "$OUT/tiny-seg-c$C/model.pt" --pred-frac 0.5 \
    --teacher $T/gen.pt --distill 0.5
