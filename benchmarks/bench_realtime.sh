#!/usr/bin/env bash
# The real-time tables, on an otherwise idle machine (uptime load is printed first):
#   test        1,000 held-out EDaGe-PP problems per clearance (seed 20261216, disjoint from every
#               training and validation seed): ppnet (the learned pipeline, no fallback: the shipped
#               cascade, 64 px then 96 px where the first failed) beside grid
#               A* and BIT* (until 1.05 x the exact optimum, 1 s limit), batch 1, one process
#                                                              -> out/realtime/test_c{1,3}
#   maps        the map suite (256 px; mazes, bug traps, rooms, rectangles, walls; seeds 5 / 7):
#               ppnet, ppnet_astar, astar                      -> out/realtime/maps_c{1,3}
#   fresh       map suites of seeds never looked at before choosing the cascade (41 / 43, 30 per
#               family): ppnet, astar                           -> out/realtime/fresh_c{1,3}
#   throughput  problems/s at batch 1 / 16 / 64 in 1 and 2 worker processes (c = 1, the cascade)
#                                                              -> out/realtime/throughput.txt
#   frontier    speed / accuracy of the variants (runtime, precision, model), A* in the same run
#                                                              -> out/realtime/frontier_c1
#   runtimes    onnxruntime vs its pixel-shuffle form vs OpenVINO (if installed) on the 64 px nets
#                                                              -> out/realtime/runtimes.json
# STAGES selects (default "test maps fresh throughput frontier runtimes"); OLD=DIR adds the previous
# shipped model folder (OLD_LABEL names it) to the frontier and to the c = 1 map suite
# (-> out/realtime/maps_c1_old).
set -euo pipefail
PPNET=${PPNET:-.venv/bin/ppnet}
PY=${PY:-.venv/bin/python}
OUT=${OUT:-out/realtime}
STAGES=${STAGES:-test maps fresh throughput frontier runtimes}
OLD_LABEL=${OLD_LABEL:-previous default}
mkdir -p "$OUT"
uptime | tee "$OUT/uptime_start.txt"
for c in 1 3; do
  [ -f data/test_c$c/problems.jsonl ] || $PPNET generate --out data/test_c$c --count 1000 --clearance $c \
      --seed 20261216 --image-size 96 --quiet
  [ -f data/maps_c$c/problems.jsonl ] || $PPNET map-suite --out data/maps_c$c --per-kind 40 --clearance $c --seed $((4 + c))
done
for stage in $STAGES; do
  case $stage in
    test)
      for c in 1 3; do
        $PPNET bench --problems data/test_c$c/problems.jsonl --planners ppnet,astar,bitstar \
          --target-ratio 1.05 --time-limit 1 --workers 1 --quiet --out $OUT/test_c$c
      done ;;
    maps)
      for c in 1 3; do
        $PPNET bench --problems data/maps_c$c/problems.jsonl --planners ppnet,ppnet_astar,astar --workers 1 --quiet \
          --out $OUT/maps_c$c
      done
      if [ -n "${OLD:-}" ]; then  # the previous model on the c = 1 suite, A* beside it
        $PPNET bench --problems data/maps_c1/problems.jsonl --planners ppnet,astar --model "$OLD" --workers 1 --quiet \
          --out $OUT/maps_c1_old
      fi ;;
    fresh)
      for c in 1 3; do
        [ -f data/maps_fresh_c$c/problems.jsonl ] || $PPNET map-suite --out data/maps_fresh_c$c --per-kind 30 \
            --clearance $c --seed $((40 + c))
        $PPNET bench --problems data/maps_fresh_c$c/problems.jsonl --planners ppnet,astar --workers 1 --quiet \
          --out $OUT/fresh_c$c
      done ;;
    throughput)
      $PY benchmarks/bench_ppnet_throughput.py --problems data/test_c1/problems.jsonl --count 1000 \
        --batch 1 16 64 --workers 1 2 | tee $OUT/throughput.txt ;;
    frontier)
      extra=()
      [ -n "${OLD:-}" ] && extra=(--variant "$OLD_LABEL, onnx=model=$OLD,backend=onnx")
      $PY benchmarks/bench_frontier.py --problems data/test_c1/problems.jsonl --count 300 \
        --variant "64 px, onnx fp32 (default, first)=model=ppnet-c1-64,backend=onnx" \
        --variant "64 px, onnx int8=model=ppnet-c1-64,backend=onnx-int8" \
        --variant "64 px, torch=model=ppnet-c1-64,backend=torch" \
        --variant "64 px, onnx 2 threads=model=ppnet-c1-64,backend=onnx,threads=2" \
        --variant "96 px, onnx fp32 (default, second)=model=ppnet-c1,backend=onnx" \
        "${extra[@]}" --out $OUT/frontier_c1 ;;
    runtimes)
      $PY benchmarks/bench_runtimes.py --model ppnet-c1-64 --out $OUT/runtimes.json ;;
  esac
done
uptime | tee "$OUT/uptime_end.txt"
