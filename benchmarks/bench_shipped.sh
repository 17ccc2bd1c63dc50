#!/usr/bin/env bash
# The shipped models' tables, on an otherwise idle machine (timings are wall times
# per problem, --workers 1, PPNet in-process):
#   speed   PPNet's inference variants (torch / onnxruntime x 1 / 2 threads) on the first 300
#           held-out problems per clearance             -> out/shipped/speed_c{1,3}_{backend}_{threads}
#   test    1,000 held-out EDaGe-PP problems per clearance (seeds 777 / 779, disjoint from every
#           training and validation seed): PPNet (default options) beside grid A*, BIT* and RRT*
#           (time to 1.05 x the exact optimum, 1 s limit)  -> out/shipped/test_c{1,3}
#   maps    the non-circle map suite: raw PPNet, PPNet + A* fallback, A*  -> out/shipped/maps_c{1,3}
# STAGES selects (default "speed test maps").
set -euo pipefail
PPNET=${PPNET:-.venv/bin/ppnet}
OUT=${OUT:-out/shipped}
STAGES=${STAGES:-speed test maps}
for c in 1 3; do
  seed=$([ "$c" = 1 ] && echo 777 || echo 779)
  [ -f data/test_c$c/problems.jsonl ] || $PPNET generate --out data/test_c$c --count 1000 --clearance $c --seed $seed --image-size 64 --quiet
  [ -f data/maps_c$c/problems.jsonl ] || $PPNET map-suite --out data/maps_c$c --per-kind 40 --clearance $c --seed $((4 + c))
done
for stage in $STAGES; do
  for c in 1 3; do
    case $stage in
      speed)
        for backend in torch onnx; do
          for threads in 1 2; do
            $PPNET bench --problems data/test_c$c/problems.jsonl --planners ppnet --limit 300 --workers 1 --quiet \
              --option backend=$backend --option threads=$threads --out $OUT/speed_c${c}_${backend}_$threads
          done
        done ;;
      test)
        $PPNET bench --problems data/test_c$c/problems.jsonl --planners ppnet,astar,bitstar,rrtstar \
          --target-ratio 1.05 --time-limit 1 --workers 1 --quiet --out $OUT/test_c$c ;;
      maps)
        $PPNET bench --problems data/maps_c$c/problems.jsonl --planners ppnet,ppnet_astar,astar --workers 1 --quiet \
          --out $OUT/maps_c$c ;;
    esac
  done
done
