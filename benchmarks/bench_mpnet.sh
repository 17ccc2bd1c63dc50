#!/usr/bin/env bash
# The paper's Table IV: PPNet against MPNetPath:NP(B) trained on each of the five
# training sets, with grid A* and BIT* (until 1.05 x the exact optimum, 1 s limit), in ONE
# `ppnet bench` run on the same 1,000 held-out problems (c = 1, seed 20261216: disjoint from the
# MPNet training problems, seed 300, and their validation, seed 900002); then the map suite.
#
#   1. data   the five training sets: the same 4,000 EDaGe-PP problems (seed 300), labelled by
#             EDaGe-PP and by RRT*, IRRT*, BIT*, ABIT* (until 1.05 x the EDaGe-PP label's cost)
#   2. train  one MPNet per set; Enet (the obstacle autoencoder) once, on the EDaGe-PP set's
#             worlds (the five sets hold the same worlds), reused by the other four
#   3. bench  -> $OUT/test_c1 (summary.md, summary.json, per-planner rows) and $OUT/maps_c1
#   4. table  -> $OUT/table4.md (benchmarks/table4.py: measured beside the paper's rows)
# STAGES selects (default "data train bench table"); RUNS is the folder of the MPNet runs.
set -euo pipefail
PPNET=${PPNET:-.venv/bin/ppnet}
PY=${PY:-.venv/bin/python}
DATA=${DATA:-data/mpnet}
RUNS=${RUNS:-runs/mpnet}
OUT=${OUT:-out/mpnet}
STAGES=${STAGES:-data train bench table}
METHODS="rrtstar informed_rrtstar bitstar abitstar"
mkdir -p "$OUT"
uptime | tee "$OUT/uptime_start.txt"
for stage in $STAGES; do
  case $stage in
    data)
      [ -f $DATA/edage_c1/manifest.json ] || $PPNET generate --out $DATA/edage_c1 --count 4000 --clearance 1 \
          --seed 300 --image-size 96 --quiet
      for m in $METHODS; do
        [ -f $DATA/${m}_c1/manifest.json ] || $PPNET generate --out $DATA/${m}_c1 --count 4000 --clearance 1 \
            --seed 300 --image-size 96 --method $m --quiet
      done ;;
    train)
      T="$PPNET train mpnet --no-progress --pnet-iters 10000 --ckpt-every 1000 --val-count 100"
      $T --data $DATA/edage_c1 --out $RUNS/edage --cae-iters 2000
      for m in $METHODS; do $T --data $DATA/${m}_c1 --out $RUNS/$m --encoder $RUNS/edage; done ;;
    bench)
      [ -f data/test_c1/problems.jsonl ] || $PPNET generate --out data/test_c1 --count 1000 --clearance 1 \
          --seed 20261216 --image-size 96 --quiet
      [ -f data/maps_c1/problems.jsonl ] || $PPNET map-suite --out data/maps_c1 --per-kind 40 --clearance 1 --seed 5
      V=(--variant mpnet_rrtstar=mpnet:model=$RUNS/rrtstar --variant mpnet_irrtstar=mpnet:model=$RUNS/informed_rrtstar
         --variant mpnet_bitstar=mpnet:model=$RUNS/bitstar --variant mpnet_abitstar=mpnet:model=$RUNS/abitstar
         --variant mpnet_edage=mpnet:model=$RUNS/edage)
      NAMES=mpnet_rrtstar,mpnet_irrtstar,mpnet_bitstar,mpnet_abitstar,mpnet_edage
      $PPNET bench --problems data/test_c1/problems.jsonl --planners ppnet,$NAMES,astar,bitstar \
          --target-ratio 1.05 --time-limit 1 "${V[@]}" --out $OUT/test_c1 --quiet > /dev/null
      $PPNET bench --problems data/maps_c1/problems.jsonl --planners ppnet,$NAMES,astar "${V[@]}" \
          --out $OUT/maps_c1 --quiet > /dev/null ;;
    table)
      $PY benchmarks/table4.py $OUT/test_c1/summary.json $OUT/maps_c1/summary.json > $OUT/table4.md
      cat $OUT/table4.md ;;
    *) echo "unknown stage $stage" >&2; exit 2 ;;
  esac
done
uptime | tee "$OUT/uptime_end.txt"
