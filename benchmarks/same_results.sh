#!/usr/bin/env bash
# The planners whose code a refactor moves (ppnet, ppnet_astar, grid A*, the C++ A*), on every problem set
# of the docs' tables: 1,000 held-out EDaGe-PP problems per clearance (seed 20261216), the map suites
# (seeds 5 / 7) and the fresh suites (seeds 41 / 43). One worker, batch 1. Run it before and after a change,
# then compare the rows: `python benchmarks/compare_rows.py BEFORE AFTER` (successes, paths).
#   OUT=out/before bash benchmarks/same_results.sh
set -euo pipefail
PPNET=${PPNET:-.venv/bin/ppnet}
OUT=${OUT:-out/same}
mkdir -p "$OUT"
uptime | tee "$OUT/uptime_start.txt"
git rev-parse HEAD > "$OUT/commit.txt"
for c in 1 3; do
  [ -f data/test_c$c/problems.jsonl ] || $PPNET generate --out data/test_c$c --count 1000 --clearance $c \
      --seed 20261216 --image-size 96 --quiet
  [ -f data/maps_c$c/problems.jsonl ] || $PPNET map-suite --out data/maps_c$c --per-kind 40 --clearance $c --seed $((4 + c))
  [ -f data/maps_fresh_c$c/problems.jsonl ] || $PPNET map-suite --out data/maps_fresh_c$c --per-kind 30 \
      --clearance $c --seed $((40 + c))
  for set in test maps maps_fresh; do
    src=data/${set}_c$c/problems.jsonl
    [ $set = test ] && src=data/test_c$c/problems.jsonl
    $PPNET bench --problems $src --planners ppnet,ppnet_astar,astar,astar_cpp --workers 1 --quiet --out $OUT/${set}_c$c
  done
done
uptime | tee "$OUT/uptime_end.txt"
