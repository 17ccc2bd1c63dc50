"""The page's overhead: time from a goal click to the drawn path, in the browser, beside the
planner's own ``time_ms``, on a 256 px map-suite map (``ppnet serve``'s defaults: onnxruntime
backend, 2 planner workers).

Starts the server in this process (uvicorn in a thread, a free 127.0.0.1 port), opens the page in
Debian's headless chromium (Playwright's Python package pointed at /usr/bin/chromium), loads a map
of the family, clicks its start, then for each planner alone clicks ``--clicks`` goals (random
points clear of the obstacles by the clearance and reachable, by grid A*; a few untimed warm-up clicks first) and reads the
page's own timings (``window.ppnetTimings``: mousedown -> the frame with the path drawn).

    .venv/bin/python benchmarks/bench_serve.py --clicks 50 --planners ppnet,astar --out out/bench_serve.json
"""

from __future__ import annotations

import argparse
import json
import socket
import subprocess
import threading
import time
from pathlib import Path

import numpy as np

CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def _uptime() -> str:
    return subprocess.run(["uptime"], capture_output=True, text=True).stdout.strip()


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _goals(rec: dict, k: int, seed: int) -> list[tuple[float, float]]:
    from ppnet.geometry.validity import make_checker
    from ppnet.planners import make_planner_local
    from ppnet.problem import Problem, problem_from_dict

    p = problem_from_dict(rec)
    chk = make_checker(p)
    rng = np.random.default_rng(seed)
    pts = rng.uniform(0, p.world_size, (20 * k, 2))
    pts = pts[chk.points_valid(pts)]
    far = np.hypot(*(pts - np.asarray(p.start)).T) >= 0.25 * p.world_size
    astar = make_planner_local("astar")
    out = []
    for v in pts[far]:  # reachable goals only: grid A* finds a path from the start
        if astar.plan(Problem("goal", p.world_size, p.start, tuple(map(float, v)), p.clearance, grid=p.grid)).success:
            out.append(tuple(map(float, v)))
            if len(out) == k:
                break
    return out


def _stats(v) -> dict:
    v = np.asarray(v, dtype=np.float64)
    return {"median": float(np.median(v)), "p90": float(np.percentile(v, 90)), "min": float(v.min()),
            "max": float(v.max())}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--clicks", type=int, default=50)
    ap.add_argument("--warmup", type=int, default=3, help="untimed clicks per planner first")
    ap.add_argument("--planners", default="ppnet,astar")
    ap.add_argument("--family", default="rooms", help="map-suite family of the 256 px map")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--chromium", default="/usr/bin/chromium")
    ap.add_argument("--out", type=Path, default=None, help="JSON with every timing")
    args = ap.parse_args()

    import uvicorn
    from playwright.sync_api import sync_playwright

    from ppnet.serve.app import create_app
    from ppnet.serve.handlers import ServeConfig, family_world

    load_start = _uptime()
    cfg = ServeConfig(workers=args.workers)
    port = _free_port()
    srv = uvicorn.Server(uvicorn.Config(create_app(cfg), host="127.0.0.1", port=port, log_level="warning"))
    th = threading.Thread(target=srv.run, daemon=True)
    th.start()
    while not srv.started:
        time.sleep(0.05)
    rec = family_world({"family": args.family, "seed": args.seed, "clearance": 1.0}, cfg)["problem"]
    goals = _goals(rec, args.clicks + args.warmup, args.seed)
    out = {"family": args.family, "seed": args.seed, "side": rec["grid_shape"][0], "clicks": args.clicks,
           "workers": args.workers, "uptime_start": load_start, "planners": {}}
    try:
        with sync_playwright() as pw:
            browser = pw.chromium.launch(executable_path=args.chromium, args=CHROMIUM_ARGS)
            page = browser.new_page(viewport={"width": 1280, "height": 1000})
            page.goto(f"http://127.0.0.1:{port}/")
            page.wait_for_selector("body[data-ready='1']")
            page.select_option("#family", args.family)
            page.fill("#seed", str(args.seed))
            page.click("#btn-family")
            page.wait_for_function(f"window.ppnetState.meta.id === '{args.family}_s{args.seed}'")
            box = page.locator("#canvas").bounding_box()
            S = rec["world_size"]

            def at(xy):  # world -> the canvas' pixels, inside its 1 px border
                return {"x": 1 + xy[0] / S * (box["width"] - 2), "y": 1 + xy[1] / S * (box["height"] - 2)}

            for name in args.planners.split(","):
                for el in page.locator("#planners input").all():
                    el.set_checked(el.get_attribute("value") == name)
                page.check("input[name=tool][value=start]")
                page.click("#canvas", position=at(rec["start"]))
                rows = []
                for i, g in enumerate(goals):
                    before = page.evaluate("window.ppnetTimings.length")
                    page.check("input[name=tool][value=goal]")
                    try:
                        page.click("#canvas", position=at(g), timeout=10_000)
                    except Exception:
                        page.screenshot(path="/tmp/pw/bench_fail.png")
                        raise SystemExit(f"{name}: cannot click goal {g} at {at(g)}; canvas {page.locator('#canvas').bounding_box()}")
                    try:
                        page.wait_for_function(f"window.ppnetTimings.length > {before}", timeout=120_000)
                    except Exception:
                        raise SystemExit(f"{name}: no result drawn for goal {g}: the page says "
                                         f"{page.locator('#message').inner_text()!r}") from None
                    t = page.evaluate("window.ppnetTimings[window.ppnetTimings.length - 1]")
                    if i >= args.warmup:
                        rows.append(t)
                page_ms = [r["click_to_drawn_ms"] for r in rows]
                plan_ms = [r["time_ms"] for r in rows]
                over = [a - b for a, b in zip(page_ms, plan_ms)]
                server = [r["server_ms"] - r["time_ms"] for r in rows]  # the handler, less the run
                out["planners"][name] = {"click_to_drawn_ms": _stats(page_ms), "time_ms": _stats(plan_ms),
                                         "server_overhead_ms": _stats(server),
                                         "overhead_ms": _stats(over), "solved": sum(r["success"] for r in rows),
                                         "runs": rows}
            browser.close()
    finally:
        srv.should_exit = True
        th.join(10)
    out["uptime_end"] = _uptime()
    print(f"{args.family} map, {out['side']} px, seed {args.seed}; {args.clicks} goal clicks per planner "
          f"(+{args.warmup} warm-up); load at start: {load_start}")
    print("| planner | solved | click -> drawn, median (p90) ms | planner time_ms, median | page overhead, median (p90) ms "
          "| of which in the server's handler (less time_ms), median |")
    print("|---|---|---|---|---|---|")
    for name, d in out["planners"].items():
        print(f"| {name} | {d['solved']}/{args.clicks} | {d['click_to_drawn_ms']['median']:.1f} "
              f"({d['click_to_drawn_ms']['p90']:.1f}) | {d['time_ms']['median']:.1f} | "
              f"{d['overhead_ms']['median']:.1f} ({d['overhead_ms']['p90']:.1f}) | "
              f"{d['server_overhead_ms']['median']:.1f} |")
    print(f"load at end: {out['uptime_end']}")
    if args.out is not None:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
