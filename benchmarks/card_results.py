"""Copy a benchmark's figures into a shipped model's card (``model_card.json``), atomically.

    .venv/bin/python benchmarks/card_results.py --card src/ppnet/weights/ppnet-c1/model_card.json \\
        --key heldout_results --bench out/realtime/test_c1 --command "bash benchmarks/bench_realtime.sh (stage test)"

Takes planner ``ppnet`` from ``BENCH/summary.json`` (problems, successes, success rate, cost
ratio, time, failures, stages; by kind when the summary has it), adds grid A*'s median time
from the same run (and BIT*'s time to the target when it ran) and the ``uptime`` load when given.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from ppnet.io import atomic_write_text


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--card", required=True)
    ap.add_argument("--key", required=True, help="heldout_results | map_suite_results | ...")
    ap.add_argument("--bench", required=True, help="a ppnet bench output folder")
    ap.add_argument("--planner", default="ppnet")
    ap.add_argument("--command", required=True)
    ap.add_argument("--load", default="", help="uptime load averages during the run, as text")
    args = ap.parse_args()
    summary = json.loads((Path(args.bench) / "summary.json").read_text())
    planners = summary["planners"]
    me = planners[args.planner]
    out = {k: me[k] for k in ("problems", "successes", "success_rate", "cost_ratio", "time_ms", "failures",
                              "solved_by", "by_kind") if k in me}
    if "astar" in planners:
        out["astar_same_run_time_ms_median"] = planners["astar"]["time_ms"]["median"]
    if "bitstar" in planners and planners["bitstar"].get("target"):
        out["bitstar_same_run_time_to_target_median"] = planners["bitstar"]["target"]["time_ms_median"]
    out["command"] = args.command
    if args.load:
        out["load"] = args.load
    card_path = Path(args.card)
    card = json.loads(card_path.read_text())
    card[args.key] = out
    atomic_write_text(card_path, json.dumps(card, indent=2, sort_keys=True) + "\n")
    print(f"{card_path}: {args.key} <- {args.bench} ({me['successes']}/{me['problems']})")


if __name__ == "__main__":
    main()
