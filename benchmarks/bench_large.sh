#!/usr/bin/env bash
# Any map, on an otherwise idle machine (uptime load is printed first and last):
#   extra    the map suite's issue-12 families, seeds 5 (c = 1) / 7 (c = 3): narrow doorways and
#            forests at 256 px, large rooms / mazes / forests at 1024 px over 200 units:
#            ppnet, ppnet_astar, astar                         -> out/large/extra_c{1,3}
#   fresh    the three large families again, seeds 61 / 63, drawn after the large-map model and
#            its corridors were chosen: ppnet, ppnet_astar, astar  -> out/large/fresh_c{1,3}
#   scaling  median time and success vs map side (128 .. 2048 px; rooms, mazes, forests at the
#            256 px suite's scale), ppnet, astar, bitstar (1 s)  -> out/large/scaling (+ figure)
# STAGES selects (default "extra fresh scaling"). Every planner re-checks every success exactly;
# "ppnet" is the learned pipeline without a fallback (on maps >= 512 px the large-map model
# first, then the clearance's cascade), "ppnet_astar" the same with grid A* after it.
set -euo pipefail
PPNET=${PPNET:-.venv/bin/ppnet}
PY=${PY:-.venv/bin/python}
OUT=${OUT:-out/large}
STAGES=${STAGES:-extra fresh scaling}
mkdir -p "$OUT"
uptime | tee "$OUT/uptime_start.txt"
for stage in $STAGES; do
  case $stage in
    extra)
      for c in 1 3; do
        [ -f data/maps_extra_c$c/problems.jsonl ] || $PPNET map-suite --out data/maps_extra_c$c --per-kind 20 \
            --kinds narrow,forest,large_rooms,large_maze,large_forest --clearance $c --seed $((3 + 2 * c))
        $PPNET bench --problems data/maps_extra_c$c/problems.jsonl --planners ppnet,ppnet_astar,astar \
          --workers 1 --quiet --out $OUT/extra_c$c
      done ;;
    fresh)
      for c in 1 3; do
        [ -f data/large_c${c}_s6$c/problems.jsonl ] || $PPNET map-suite --out data/large_c${c}_s6$c --per-kind 20 \
            --kinds large_rooms,large_maze,large_forest --clearance $c --seed 6$c
        $PPNET bench --problems data/large_c${c}_s6$c/problems.jsonl --planners ppnet,ppnet_astar,astar \
          --workers 1 --quiet --out $OUT/fresh_c$c
      done ;;
    scaling)
      $PY benchmarks/bench_scaling.py --sides 128,256,512,1024,2048 --per-kind 4 --clearance 1 \
        --planners ppnet,astar,bitstar --out $OUT/scaling --quiet ;;
    *) echo "unknown stage $stage" >&2; exit 2 ;;
  esac
done
uptime | tee "$OUT/uptime_end.txt"
