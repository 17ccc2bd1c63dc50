#!/usr/bin/env bash
# Throughput of `ppnet plan` under two source trees, in rounds in turns (the VM drifts between runs):
# wall time over FILE less that over its first 64 problems (start-up cancelled), problems/s per round.
#   bash benchmarks/ab_plan.sh SRC_A SRC_B FILE [ROUNDS] -- PLAN ARGS...
#   e.g. git worktree add /tmp/before <commit>; bash benchmarks/ab_plan.sh /tmp/before/src src \
#        out/speed_s6_tp/tp_big.jsonl 3 -- --planner astar --workers 2
# Prints one line per (round, tree); the last run's rows stay in out/ab_plan_<A|B>.jsonl.
set -euo pipefail
A=$1; B=$2; FILE=$3; ROUNDS=${4:-3}; shift 4; [ "${1:-}" = "--" ] && shift
PY=${PY:-.venv/bin/python}
mkdir -p out
head -64 "$FILE" > out/ab_plan_first64.jsonl
N=$(( $(grep -c . "$FILE") - 64 ))
run() {  # SRC PROBLEMS OUT -> wall seconds
  local t0 t1
  t0=$(date +%s.%N)
  PYTHONPATH=$1 "$PY" -c "import sys; from ppnet.cli import main; sys.exit(main())" plan --problems "$2" \
      --out "$3" --quiet "${@:4}" >/dev/null
  t1=$(date +%s.%N)
  echo "$t1 - $t0" | bc -l
}
for r in $(seq "$ROUNDS"); do
  for tag in A B; do
    src=$A; [ $tag = B ] && src=$B
    s=$(run "$src" out/ab_plan_first64.jsonl out/ab_plan_small.jsonl "$@")
    b=$(run "$src" "$FILE" "out/ab_plan_$tag.jsonl" "$@")
    printf "round %s %s (%s): %.1f problems/s (big %.3f s, first 64 %.3f s)\n" "$r" "$tag" "$src" \
        "$(echo "$N / ($b - $s)" | bc -l)" "$b" "$s"
  done
done
