"""Table IV (PPNet vs MPNetPath) from `ppnet bench` summaries, beside the paper's numbers.

    .venv/bin/python benchmarks/table4.py out/mpnet/test_c1/summary.json [out/mpnet/maps_c1/summary.json]

Time is the planner's wall time per problem (validity re-check included), cost the path length
of the solved problems only (each planner's own successes), success the verified rate.
"""

import json
import sys

PAPER = {  # Table IV: time s (mean +- std), cost (mean +- std), success %
    "ppnet": ("PPNet", (0.015, None), (39.3, None), 94.68),
    "mpnet_rrtstar": ("MPNetPath-RRT*", (0.110, 0.123), (43.8, 10.8), 29.75),
    "mpnet_irrtstar": ("MPNetPath-IRRT*", (0.137, 0.131), (52.7, 16.1), 53.68),
    "mpnet_bitstar": ("MPNetPath-BIT*", (0.131, 0.141), (48.3, 13.7), 40.90),
    "mpnet_abitstar": ("MPNetPath-ABIT*", (0.126, 0.139), (47.3, 13.4), 40.35),
    "mpnet_edage": ("MPNetPath-EDaGe-PP", (0.115, 0.156), (42.8, 10.7), 24.48),
    "astar": ("grid A* (not in the paper)", None, None, None),
    "bitstar": ("BIT*, until 1.05 x optimum (not in the paper)", None, None, None),
}


def pm(mean, std, nd):
    if mean is None:
        return "–"
    return f"{mean:.{nd}f}" + ("" if std is None else f" ± {std:.{nd}f}")


def main(test_path: str, maps_path: str | None = None) -> None:
    s = json.loads(open(test_path).read())
    meta = s["meta"]
    print(f"Table IV, measured on {meta['problems']} held-out problems ({meta.get('problems_file', '')}); "
          f"paper's figures beside.\n")
    print("| planner | time s, measured | paper | cost, measured | paper | success, measured | paper |")
    print("|---|---|---|---|---|---|---|")
    for name, row in s["planners"].items():
        label, t, c, ok = PAPER.get(name, (name, None, None, None))
        tm, cm = row["time_ms"], row["cost"]
        print(f"| {label} | {pm(tm['mean'] / 1e3, tm['std'] / 1e3, 4)} | {pm(*(t or (None, None)), 3)} "
              f"| {pm(cm['mean'], cm['std'], 1)} | {pm(*(c or (None, None)), 1)} "
              f"| {100 * row['success_rate']:.2f} % | {'–' if ok is None else f'{ok:.2f} %'} |")
    if maps_path:
        m = json.loads(open(maps_path).read())
        kinds = sorted({k for row in m["planners"].values() for k in row.get("by_kind", {})})
        print(f"\nMap suite ({m['meta']['problems']} problems), verified success per kind:\n")
        print("| planner | " + " | ".join(kinds) + " | all |")
        print("|---|" + "---|" * (len(kinds) + 1))
        for name, row in m["planners"].items():
            bk = row.get("by_kind", {})
            cells = [f"{bk[k]['successes']}/{bk[k]['problems']}" if k in bk else "–" for k in kinds]
            print(f"| {PAPER.get(name, (name,))[0]} | " + " | ".join(cells) + f" | {100 * row['success_rate']:.1f} % |")


if __name__ == "__main__":
    main(*sys.argv[1:3])
