#!/usr/bin/env bash
# The README's headline table: one run, every planner on the same 300 held-out c = 1 EDaGe-PP problems
# (seed 20261216, disjoint from every training and validation seed) and the 200-map suite (c = 1, seed 5),
# one worker, BIT* until 1.05 x the exact optimum or 1 s. Prints `uptime` first; read times as ratios to
# grid A* in the same run.
#   bash benchmarks/headline.sh            -> out/headline/{circles,maps}/summary.md
set -euo pipefail
PPNET=${PPNET:-.venv/bin/ppnet}
OUT=${OUT:-out/headline}
mkdir -p "$OUT" data
uptime | tee "$OUT/uptime_start.txt"
[ -f data/test_c1/problems.jsonl ] || $PPNET generate --out data/test_c1 --count 1000 --clearance 1 --seed 20261216 \
    --image-size 96 --quiet
head -300 data/test_c1/problems.jsonl > data/test_c1_300.jsonl
[ -f data/maps_c1/problems.jsonl ] || $PPNET map-suite --out data/maps_c1 --per-kind 40 --clearance 1 --seed 5
$PPNET bench --problems data/test_c1_300.jsonl --planners ppnet,ppnet_astar,astar,astar_cpp,bitstar,mpnet,optimum \
    --target-ratio 1.05 --time-limit 1 --workers 1 --quiet --out "$OUT/circles"
$PPNET bench --problems data/maps_c1/problems.jsonl --planners ppnet,ppnet_astar,astar,astar_cpp,bitstar,optimum \
    --time-limit 1 --workers 1 --quiet --out "$OUT/maps"
uptime | tee "$OUT/uptime_end.txt"
