"""``ppnet demo``: the main job out of the box."""

from __future__ import annotations

from pathlib import Path

DEMO_SEED = 2026  # fresh problems: disjoint from the training (101, 103) and validation (900001) seeds


def register(sub) -> None:
    p = sub.add_parser("demo", help="plan fresh problems and a hand-made wall map with the shipped model",
                       description="The main job: plans a few fresh EDaGe-PP problems per shipped clearance "
                                   "and the hand-made wall map with the shipped PPNet models, writes a figure "
                                   "per problem (problem, predicted path space, waypoint probability map, "
                                   "path, cost, time) and prints a line each. Without shipped weights it "
                                   "draws EDaGe-PP samples instead.")
    p.add_argument("--out", type=Path, default=Path("out/demo"), help="output folder for figures")
    p.add_argument("--count", type=int, default=3, help="fresh problems per clearance (0: the hand-made map only)")
    p.add_argument("--seed", type=int, default=DEMO_SEED, help="seed of the fresh problems")
    p.set_defaults(func=cmd_demo)


def _hand_made_problem(clearance: float):
    from importlib.resources import files

    from ppnet.maps import load_map
    from ppnet.problem import Problem, validate_problem

    grid = load_map(files("ppnet") / "assets" / "walls.png")
    p = Problem("hand-made-walls", 50.0, (6.0, 20.0), (40.0, 35.0), clearance, grid=grid, map_path="walls.png")
    validate_problem(p)
    return p


def cmd_demo(args) -> int:
    if args.count < 0:
        raise ValueError(f"--count must be >= 0, got {args.count}")
    args.out.mkdir(parents=True, exist_ok=True)
    try:
        from ppnet.nn.zoo import shipped_cards
    except ImportError:
        shipped_cards = dict
    cards = shipped_cards()
    if not cards:
        return _samples_demo(args)
    from ppnet.data.edage import EdageConfig
    from ppnet.data.registry import generate_sample
    from ppnet.figures import ppnet_figure
    from ppnet.planners.ppnet.planner import PPNetPlanner

    defaults = {n: c for n, c in cards.items() if c.get("default", True) is not False}  # not the superseded ones
    for name, card in sorted(defaults.items(), key=lambda kv: kv[1]["clearance"]):
        c = float(card["clearance"])
        planner = PPNetPlanner(model=name)
        obstacles = card.get("obstacles", "circles").split(",")[0]  # the model's first training family
        probs = [generate_sample(args.seed, i, EdageConfig(clearance=c, obstacles=obstacles)).problem
                 for i in range(args.count)]
        for p in probs:
            p.extra = {}
        probs.append(_hand_made_problem(c))
        for p in probs:
            r, maps = planner.plan_with_maps(p)
            fig = args.out / f"{name}_{p.id}.png"
            ppnet_figure(fig, p, r, maps, f"{name}: problem {p.id}, clearance {c:g}")
            status = f"cost {r.cost:.2f}" if r.success else f"FAILED ({r.reason})"
            print(f"{name}  {str(p.id):>16}  {status}  {r.time_ms:.1f} ms  "
                  f"(seg {r.extras.get('seg_ms', 0):.1f}, gen {r.extras.get('gen_ms', 0):.1f}, "
                  f"extract {r.extras.get('extract_ms', 0):.1f} ms)  -> {fig}")
    return 0


def _samples_demo(args) -> int:
    from ppnet.data.edage import EdageConfig
    from ppnet.data.registry import generate_sample
    from ppnet.figures import samples_figure
    from ppnet.geometry.validity import check_path

    print("no trained model is shipped in this installation: drawing EDaGe-PP samples instead")
    for c in (1.0, 3.0):
        samples = [generate_sample(args.seed, i, EdageConfig(clearance=c)) for i in range(args.count)]
        for s in samples:
            chk = check_path(s.problem, s.path)
            print(f"clearance {c:g}  sample {s.index}: {len(s.problem.circles)} circles, reference path "
                  f"cost {chk.cost:.2f}, {'valid' if chk.valid else 'INVALID: ' + chk.reason}")
        fig = args.out / f"edage_c{c:g}.png"
        samples_figure(samples, fig, f"EDaGe-PP samples, clearance {c:g}, seed {args.seed}")
        print(f"wrote {fig}")
    return 0
