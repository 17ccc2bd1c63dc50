#!/usr/bin/env bash
# The shipped models' table (issue 5): 1,000 held-out EDaGe-PP problems per clearance
# (seeds 777 / 779, disjoint from every training and validation seed), PPNet beside grid A*,
# BIT* and RRT* (time to 1.05 x the exact optimum, 1 s limit); PPNet's inference variants
# (torch / onnxruntime, 1 / 2 threads) on the first 300; then the non-circle map suite with
# the raw pipeline, PPNet + A* fallback and A*.
# Run on an otherwise idle machine: timings are wall times per problem, --workers 1.
# PPNET_OPTS: the options of the headline ppnet run (default: the planner's defaults).
set -euo pipefail
PPNET=${PPNET:-.venv/bin/ppnet}
OUT=${OUT:-out/shipped}
read -r -a OPTS <<< "${PPNET_OPTS:-}"
for c in 1 3; do
  seed=$([ "$c" = 1 ] && echo 777 || echo 779)
  [ -f data/test_c$c/problems.jsonl ] || $PPNET generate --out data/test_c$c --count 1000 --clearance $c --seed $seed --image-size 64 --quiet
  $PPNET bench --problems data/test_c$c/problems.jsonl --planners ppnet,astar,bitstar,rrtstar \
    --target-ratio 1.05 --time-limit 1 --workers 1 --quiet --out $OUT/test_c$c "${OPTS[@]}"
  for backend in torch onnx; do
    for threads in 1 2; do
      $PPNET bench --problems data/test_c$c/problems.jsonl --planners ppnet --limit 300 --workers 1 --quiet \
        --option backend=$backend --option threads=$threads --out $OUT/speed_c${c}_${backend}_$threads
    done
  done
  [ -f data/maps_c$c/problems.jsonl ] || $PPNET map-suite --out data/maps_c$c --per-kind 40 --clearance $c --seed $((4 + c))
  $PPNET bench --problems data/maps_c$c/problems.jsonl --planners ppnet,ppnet_astar,astar --workers 1 --quiet \
    --out $OUT/maps_c$c "${OPTS[@]}"
done
