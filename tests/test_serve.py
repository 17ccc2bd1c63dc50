"""``ppnet serve``: the request handlers (plain functions), the worker pool's time limit, and the
page end to end in Debian's headless chromium (Playwright's Python package pointed at the system
browser; no browser is downloaded). The browser tests skip, saying why, where chromium is missing.

Set ``PPNET_SERVE_SCREENSHOT=docs/serve.png`` to write the README's screenshot."""

from __future__ import annotations

import base64
import io
import json
import os
import shutil
import socket
import threading
import time
import urllib.error
import urllib.request
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("fastapi", reason="the serve extra is not installed (pip install 'ppnet[serve]')")

from ppnet.geometry.validity import check_path  # noqa: E402
from ppnet.maps import save_map_png  # noqa: E402
from ppnet.planners.base import NO_PATH  # noqa: E402
from ppnet.problem import Problem, ProblemError, problem_from_dict, read_problem  # noqa: E402
from ppnet.serve import handlers  # noqa: E402
from ppnet.serve.handlers import ServeConfig  # noqa: E402
from ppnet.serve.pool import PlannerPool  # noqa: E402

DATA = Path(__file__).parent / "data"
CFG = ServeConfig(workers=2, run_timeout_s=20.0)


@pytest.fixture(scope="module")
def pool():
    p = PlannerPool(2, ("ppnet", "astar"), wait_s=60, options_for=CFG.planner_options)
    yield p
    p.close()


def _png_bytes(grid: np.ndarray) -> bytes:
    from PIL import Image

    buf = io.BytesIO()
    Image.fromarray(np.where(grid, 0, 255).astype(np.uint8), "L").save(buf, format="PNG")
    return buf.getvalue()


def _map_record(grid: np.ndarray, start, goal, clearance=1.0, S=50.0) -> dict:
    p = Problem("t", S, start, goal, clearance, grid=grid, map_path="t.png")
    return p.to_dict(inline_grid=True)


# ----------------------------------------------------------------------------- handlers


def test_random_world_is_the_generators_sample_and_a_valid_record():
    a = handlers.random_world({"seed": 5, "clearance": 1.0}, CFG)["problem"]
    b = handlers.random_world({"seed": 5, "clearance": 1.0}, CFG)["problem"]
    assert a == b and "circles" in a and len(a["circles"]) > 0
    assert "path" not in a and "files" not in a  # the dataset's label is not shown to the planners
    p = problem_from_dict(a)  # start and goal clear of the circles by the clearance
    assert p.clearance == 1.0 and p.kind == "circles"
    assert handlers.random_world({"seed": 6, "clearance": 1.0}, CFG)["problem"]["circles"] != a["circles"]


@pytest.mark.parametrize("family", ["maze", "bugtrap", "narrow"])
def test_family_world_is_a_256px_map_with_valid_ends(family):
    rec = handlers.family_world({"family": family, "seed": 1, "clearance": 1.0}, CFG)["problem"]
    p = problem_from_dict(rec)
    assert p.grid.shape == (256, 256) and p.family == family
    assert np.hypot(*np.subtract(p.start, p.goal)) >= 0.4 * p.world_size


def test_family_world_rejects_an_unknown_family():
    with pytest.raises(ValueError, match="unknown map family 'castle'; valid: maze"):
        handlers.family_world({"family": "castle", "seed": 1, "clearance": 1.0}, CFG)


def test_plan_astar_and_ppnet(pool):
    rec = handlers.random_world({"seed": 3, "clearance": 1.0}, CFG)["problem"]
    p = problem_from_dict(rec)
    costs = {}
    for name in ("astar", "ppnet"):
        out = handlers.plan({"problem": rec, "planner": name}, CFG, pool)
        r = out["result"]
        assert r["planner"] == name and r["id"] == rec["id"] and r["frame"] == "world"
        assert r["success"] and r["verified"], r
        chk = check_path(p, np.asarray(r["path"]))
        assert chk.valid and abs(chk.cost - r["cost"]) < 1e-9
        assert r["path"][0] == list(p.start) and r["path"][-1] == list(p.goal)
        assert r["time_ms"] > 0
        costs[name] = r["cost"]
        if name == "ppnet":
            assert r["solved_by"] and r["model"].startswith("ppnet-")
            ov = out["overlays"]
            from PIL import Image

            for key in ("space", "prob"):
                head, data = ov[key].split(",", 1)
                assert head == "data:image/png;base64"
                im = Image.open(io.BytesIO(base64.b64decode(data)))
                assert im.size == (ov["side"], ov["side"]) and im.mode == "RGBA"
                assert np.asarray(im)[..., 3].max() > 0  # something is drawn
        else:
            assert out["overlays"] is None
    assert abs(costs["ppnet"] - costs["astar"]) / costs["astar"] < 0.2


def test_plan_on_a_map_with_no_path_says_so(pool):
    grid = np.zeros((128, 128), bool)
    grid[:, 60:68] = True  # a wall from top to bottom
    rec = _map_record(grid, (10.0, 25.0), (40.0, 25.0))
    r = handlers.plan({"problem": rec, "planner": "astar"}, CFG, pool)["result"]
    assert not r["success"] and r["reason"] == NO_PATH and r["no_path"] is True
    assert r["path"] == [] and r["cost"] is None and not r["verified"]


def test_start_inside_an_obstacle_is_a_clear_message(pool):
    rec = handlers.random_world({"seed": 3, "clearance": 1.0}, CFG)["problem"]
    x, y, _ = rec["circles"][0]
    rec["start"] = [x, y]
    with pytest.raises(ProblemError, match=r"field 'start': .* closer than the clearance 1"):
        handlers.plan({"problem": rec, "planner": "astar"}, CFG, pool)


def test_plan_rejects_unknown_planners_and_bad_time_limits(pool):
    rec = handlers.random_world({"seed": 3, "clearance": 1.0}, CFG)["problem"]
    with pytest.raises(ValueError, match="unknown planner 'mymodule:Evil'; the page runs: ppnet"):
        handlers.plan({"problem": rec, "planner": "mymodule:Evil"}, CFG, pool)
    with pytest.raises(ValueError, match=r"'time_limit' must be in \[0.01, 10.0\]"):
        handlers.plan({"problem": rec, "planner": "bitstar", "time_limit": 60}, CFG, pool)


def test_oversized_maps_are_refused_before_decoding():
    rec = {"id": "big", "world_size": 50.0, "start": [1, 1], "goal": [2, 2], "clearance": 1.0, "map": "x.png",
           "grid_shape": [4096, 4096], "grid_bits": ""}
    with pytest.raises(ValueError, match="4096 x 4096 cells: larger than the limit of 1024 cells per side"):
        handlers.check_record(rec, CFG)
    big = _png_bytes(np.zeros((1100, 1030), bool))
    with pytest.raises(ValueError, match="map image 'big.png' is 1030 x 1100 cells: larger than the limit of 1024"):
        handlers.upload_map([("big.png", big)], CFG)
    with pytest.raises(ValueError, match="upload of 9 bytes: larger than the limit of 8 bytes"):
        handlers.upload_map([("a.png", b"123456789")], ServeConfig(max_request_bytes=8))
    many = {"id": "c", "world_size": 50.0, "start": [1, 1], "goal": [2, 2], "clearance": 0.1,
            "circles": [[30.0, 30.0, 0.1]] * 6000}
    with pytest.raises(ValueError, match="6000 circles: more than the limit of 5000"):
        handlers.check_record(many, CFG)


def test_a_record_naming_a_map_file_asks_for_the_map_itself():
    rec = {"id": "f", "world_size": 50.0, "start": [1, 1], "goal": [2, 2], "clearance": 1.0, "map": "maps/a.png"}
    with pytest.raises(ValueError, match="names the file 'maps/a.png': the page needs the map itself"):
        handlers.check_record(rec, CFG)


@pytest.mark.parametrize("name,data,message", [
    ("broken.png", b"this is not a png", "cannot read map image 'broken.png': not an image format Pillow knows"),
    ("notes.txt", b"hello", "'notes.txt': not a map file"),
    ("empty.png", b"", "'empty.png' is empty"),
    ("bad.map", b"type octile\nmap\n..\n", "MovingAI map bad.map: missing or bad 'height'/'width' header"),
    ("floor.yaml", b"image: floor.pgm\nresolution: 0.05\n", "a ROS map is two files"),
])
def test_unreadable_uploads_are_one_line_messages(name, data, message):
    with pytest.raises(ValueError, match=message) as e:
        handlers.upload_map([(name, data)], CFG)
    assert "\n" not in str(e.value) and "/tmp" not in str(e.value)


def test_upload_refuses_a_map_without_a_free_cell():
    with pytest.raises(ValueError, match="has no free cell"):
        handlers.upload_map([("black.png", _png_bytes(np.ones((40, 40), bool)))], CFG)


def test_upload_png_movingai_and_ros_maps(tmp_path):
    grid = np.zeros((64, 80), bool)
    grid[20:30, 10:50] = True
    m = handlers.upload_map([("walls.png", _png_bytes(grid))], CFG, world_size=40.0)["map"]
    assert m["grid_shape"] == [80, 80] and m["world_size"] == 40.0 and m["map"] == "walls.png"
    p = problem_from_dict({**m, "start": [2.0, 2.0], "goal": [35.0, 2.0], "clearance": 0.5})
    assert p.grid[25, 30] and not p.grid[5, 5] and p.grid[70, 5]  # padded with blocked rows

    arena = (DATA / "movingai" / "arena.map").read_bytes()
    m = handlers.upload_map([("arena.map", arena)], CFG, world_size=49.0)["map"]
    assert m["grid_shape"][0] == m["grid_shape"][1] and m["world_size"] == 49.0

    save_map_png(tmp_path / "floor.png", grid)  # ROS: the YAML names the image; uploaded under any name
    yaml_text = b"image: maps/floor.png\nresolution: 0.1\norigin: [-1.0, -2.0, 0.0]\n"  # in a folder there
    m = handlers.upload_map([("floor.yaml", yaml_text), ("upload-1.png", (tmp_path / "floor.png").read_bytes())],
                            CFG)["map"]
    assert m["world_size"] == pytest.approx(8.0) and m["map_frame"]["resolution"] == 0.1
    with pytest.raises(ValueError, match="field 'image'"):
        handlers.upload_map([("floor.yaml", b"resolution: 0.1\n"), ("f.png", (tmp_path / "floor.png").read_bytes())],
                            CFG)


def test_plan_on_an_uploaded_ros_map_answers_in_its_frame(pool, tmp_path):
    grid = np.zeros((60, 100), bool)
    grid[10:50, 45:55] = True
    save_map_png(tmp_path / "floor.png", grid)
    yaml_text = b"image: floor.png\nresolution: 0.1\norigin: [-1.0, -2.0, 0.0]\n"
    m = handlers.upload_map([("floor.yaml", yaml_text), ("floor.png", (tmp_path / "floor.png").read_bytes())],
                            CFG)["map"]
    rec = {**m, "start": [1.0, 3.0], "goal": [9.0, 3.0], "clearance": 0.3}  # world units, as the page clicks
    r = handlers.plan({"problem": rec, "planner": "astar"}, CFG, pool)["result"]
    assert r["success"] and r["verified"] and r["frame"] == "map" and r["units"] == "m"
    assert np.allclose(r["path_world"][0], [1.0, 3.0])
    assert np.allclose(r["path"][0], [1.0 - 1.0, (6.0 - 3.0) - 2.0])  # the lower-left corner at (-1, -2), y up
    back = handlers.load_case({**rec, "results": [r]}, CFG)
    assert back["results"][0]["path"] == r["path"] and back["problem"]["map_frame"] == m["map_frame"]


def test_a_saved_case_is_a_problems_jsonl_line_and_loads_back(pool, tmp_path):
    rec = handlers.family_world({"family": "rooms", "seed": 2, "clearance": 1.0}, CFG)["problem"]
    res = handlers.plan({"problem": rec, "planner": "astar"}, CFG, pool)["result"]
    case = {**rec, "results": [res]}  # what the page's "save case" writes
    f = tmp_path / "case.json"
    f.write_text(json.dumps(case) + "\n")
    p = read_problem(f)  # ppnet plan --problem reads it as it is
    assert p.grid.shape == (256, 256) and p.extra["results"][0]["cost"] == res["cost"]
    back = handlers.load_case(json.loads(f.read_text()), CFG)
    assert back["problem"]["grid_bits"] == rec["grid_bits"] and back["results"][0]["path"] == res["path"]
    with pytest.raises(ValueError, match="'results' must be a list"):
        handlers.load_case({**rec, "results": 3}, CFG)
    with pytest.raises(ProblemError, match="field 'clearance': missing"):
        handlers.load_case({k: v for k, v in rec.items() if k != "clearance"}, CFG)


def test_a_slow_run_is_stopped_and_does_not_block_another(pool):
    pytest.importorskip("ompl")
    rec = handlers.random_world({"seed": 3, "clearance": 1.0}, CFG)["problem"]
    rec_p = problem_from_dict(rec).to_dict()
    for _ in range(2):
        pool.run("astar", {}, rec_p, False, 20.0)  # both workers warm
    with ThreadPoolExecutor(2) as ex:
        t0 = time.monotonic()
        slow = ex.submit(pool.run, "bitstar", {"time_limit": 30.0}, rec_p, False, 2.0)  # BIT* would take 30 s
        time.sleep(0.3)
        fast = ex.submit(pool.run, "astar", {}, rec_p, False, 20.0)
        a = fast.result()
        t_fast = time.monotonic() - t0
        s = slow.result()
        t_slow = time.monotonic() - t0
    assert a.result["success"] and t_fast < 2.0, (a, t_fast)
    assert s.timed_out and "timed out after 2 s" in s.error and 2.0 <= t_slow < 10.0
    again = pool.run("astar", {}, rec_p, False, 60.0)  # the replaced worker serves
    assert again.result["success"] and pool.replaced >= 1


def test_serve_without_the_extra_is_one_line(monkeypatch):
    import argparse
    import sys

    from ppnet.commands.serve import cmd_serve, register

    sub = argparse.ArgumentParser().add_subparsers()
    register(sub)  # registering imports nothing of the extra
    monkeypatch.setitem(sys.modules, "uvicorn", None)
    with pytest.raises(ValueError) as e:  # ppnet.cli prints it as one line, exit code 2
        cmd_serve(argparse.Namespace(port=8000, host="127.0.0.1", workers=1, run_timeout=30.0))
    assert str(e.value) == "ppnet serve needs the 'serve' extra (uvicorn is missing): pip install 'ppnet[serve]'"


# ----------------------------------------------------------------------------- the page in chromium

CHROMIUM = shutil.which("chromium") or ("/usr/bin/chromium" if os.path.exists("/usr/bin/chromium") else None)
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]
browser_only = pytest.mark.skipif(CHROMIUM is None, reason="Debian's chromium is not installed "
                                  "(apt-get install chromium chromium-driver; .ci/run does)")


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def server(pool):
    import uvicorn

    from ppnet.serve.app import create_app

    port = _free_port()
    srv = uvicorn.Server(uvicorn.Config(create_app(CFG, pool=pool), host="127.0.0.1", port=port, log_level="warning"))
    th = threading.Thread(target=srv.run, daemon=True)
    th.start()
    for _ in range(200):
        if srv.started:
            break
        time.sleep(0.05)
    assert srv.started
    yield f"http://127.0.0.1:{port}"
    srv.should_exit = True
    th.join(10)


@pytest.fixture(scope="module")
def browser():
    if CHROMIUM is None:
        pytest.skip("Debian's chromium is not installed")
    sync_api = pytest.importorskip("playwright.sync_api", reason="playwright (extra serve-test) is not installed")
    with sync_api.sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS)
        yield b
        b.close()


@pytest.fixture
def page(browser, server):
    ctx = browser.new_context(viewport={"width": 1280, "height": 1000}, accept_downloads=True)
    pg = ctx.new_page()
    errors = []
    pg.on("pageerror", lambda e: errors.append(str(e)))
    pg.goto(server + "/")
    pg.wait_for_selector("body[data-ready='1']")
    pg.wait_for_function("window.ppnetState.world !== null")
    yield pg
    ctx.close()
    assert not errors, errors  # no script error in the page


def _canvas_xy(page, xy):
    S = page.evaluate("window.ppnetState.world.S")
    box = page.locator("#canvas").bounding_box()
    return {"x": 1 + xy[0] / S * (box["width"] - 2), "y": 1 + xy[1] / S * (box["height"] - 2)}  # 1 px border


def _colour_pixels(page, hex_colour: str) -> int:
    return page.evaluate("""(hex) => {
        const c = document.getElementById('canvas'), d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
        const r = parseInt(hex.slice(1, 3), 16), g = parseInt(hex.slice(3, 5), 16), b = parseInt(hex.slice(5, 7), 16);
        let k = 0;
        for (let i = 0; i < d.length; i += 4) if (d[i] === r && d[i + 1] === g && d[i + 2] === b) k++;
        return k; }""", hex_colour)


def _canvas_hash(page) -> int:
    return page.evaluate("""() => { const c = document.getElementById('canvas');
        const d = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
        let h = 0; for (let i = 0; i < d.length; i++) h = (h * 31 + d[i]) | 0; return h; }""")


@browser_only
def test_page_random_world_click_start_goal_runs_ppnet_and_astar(page, tmp_path):
    page.fill("#seed", "7")
    page.click("#btn-random")
    page.wait_for_function("window.ppnetState.meta.id === 'edage_s7_c1'")
    rec = page.evaluate("window.ppnetState.world.circles.length")
    assert rec > 0
    start, goal = page.evaluate("[window.ppnetState.start, window.ppnetState.goal]")
    page.check("input[name=tool][value=start]")
    page.click("#canvas", position=_canvas_xy(page, start))
    assert page.is_checked("input[name=tool][value=goal]")  # the next click is the goal
    page.click("#canvas", position=_canvas_xy(page, goal))  # runs the chosen planners (ppnet, astar)
    page.wait_for_function("window.ppnetState.order.length === 2", timeout=120_000)
    rows = page.locator("#results tbody tr")
    assert rows.count() == 2
    for i, name in enumerate(("ppnet", "astar")):
        row = rows.nth(i)
        assert row.get_attribute("data-planner") == name and row.get_attribute("data-success") == "true"
        assert row.locator("td.ok").inner_text() == "✓ verified"
        cost = float(row.locator("td.cost").inner_text())
        assert 0 < cost < 200
        assert float(row.locator("td.time").inner_text()) > 0
        assert float(row.locator("td.page").inner_text()) > 0
    assert rows.nth(0).locator("td.stage").inner_text() != ""  # PPNet's solving stage
    # both paths are on the canvas, each in its colour
    assert _colour_pixels(page, "#e0301f") > 30  # astar, drawn last
    assert _colour_pixels(page, "#1f5fe0") > 5  # ppnet, partly under astar's
    # PPNet's overlays: loaded, and switching them changes the picture
    side = page.evaluate("window.ppnetState.overlays.side")
    assert side >= 32 and page.evaluate("window.ppnetState.overlays.space.naturalWidth") == side
    assert page.evaluate("window.ppnetState.overlays.prob.naturalWidth") == side
    with_space = _canvas_hash(page)
    page.uncheck("#ov-space")
    without = _canvas_hash(page)
    page.check("#ov-prob")
    with_prob = _canvas_hash(page)
    assert len({with_space, without, with_prob}) == 3
    page.uncheck("#ov-prob")
    page.check("#ov-space")
    assert page.locator("#message").inner_text() == "solved by ppnet, astar"
    # again with the optimum: cost / optimum in the table (the picture for the README: warm runs)
    page.check("#planners input[value=optimum]")
    page.click("#canvas", position=_canvas_xy(page, goal))
    page.wait_for_function("window.ppnetState.order.length === 3", timeout=120_000)
    ratios = [float(rows.nth(i).locator("td.ratio").inner_text()) for i in range(3)]
    assert ratios[2] == 1.0 and all(0.999 <= v < 1.2 for v in ratios), ratios
    shot = tmp_path / "serve.png"
    page.screenshot(path=str(shot), full_page=True)
    assert shot.stat().st_size > 10_000
    if os.environ.get("PPNET_SERVE_SCREENSHOT"):
        shutil.copy(shot, os.environ["PPNET_SERVE_SCREENSHOT"])


@browser_only
def test_page_bad_upload_and_bad_start_show_messages(page, server):
    page.set_input_files("#upload-files", files=[{"name": "broken.png", "mimeType": "image/png",
                                                  "buffer": b"not an image at all"}])
    page.click("#btn-upload")
    page.wait_for_function("document.getElementById('message').className.includes('error')")
    msg = page.locator("#message").inner_text()
    assert msg.startswith("cannot read map image 'broken.png'") and "Traceback" not in msg
    # a start inside an obstacle
    page.click("#btn-random")
    page.wait_for_function("!document.getElementById('message').className.includes('error')")
    x, y, _ = page.evaluate("window.ppnetState.world.circles[0]")
    page.check("input[name=tool][value=start]")
    page.click("#canvas", position=_canvas_xy(page, (x, y)))
    page.click("#btn-run")
    page.wait_for_function("document.getElementById('message').className.includes('error')")
    assert "closer than the clearance" in page.locator("#message").inner_text()
    # the server keeps serving
    with urllib.request.urlopen(server + "/api/info") as r:
        assert json.load(r)["planners"][0] == "ppnet"


@browser_only
def test_page_saves_a_case_and_loads_it_back(page, tmp_path):
    page.select_option("#family", "maze")
    page.click("#btn-family")
    page.wait_for_function("window.ppnetState.meta.id === 'maze_s1'")
    page.uncheck("#planners input[value=ppnet]")
    page.click("#btn-run")
    page.wait_for_function("window.ppnetState.order.length === 1", timeout=60_000)
    with page.expect_download() as dl:
        page.click("#btn-save")
    f = tmp_path / "case.json"
    dl.value.save_as(f)
    p = read_problem(f)  # a problems.jsonl record with its map inline
    assert p.grid.shape == (256, 256) and p.extra["results"][0]["planner"] == "astar"
    page.click("#btn-random")
    page.wait_for_function("window.ppnetState.world.kind === 'circles'")
    page.set_input_files("#load-file", str(f))
    page.wait_for_function("window.ppnetState.world.kind === 'grid' && window.ppnetState.order.length === 1")
    assert page.locator("#results tbody tr").get_attribute("data-planner") == "astar"
    assert page.evaluate("window.ppnetState.meta.id") == "maze_s1"


@browser_only
def test_page_draws_walls_and_circles(page):
    page.click("#btn-blank")
    page.wait_for_function("window.ppnetState.world.kind === 'grid'")
    before = page.evaluate("window.ppnetState.world.grid.reduce((a, b) => a + b, 0)")
    assert before == 0
    page.check("input[name=tool][value=wall]")
    box = page.locator("#canvas").bounding_box()
    page.mouse.move(box["x"] + box["width"] / 2, box["y"] + 5)
    page.mouse.down()
    page.mouse.move(box["x"] + box["width"] / 2, box["y"] + box["height"] - 5, steps=5)
    page.mouse.up()
    walls = page.evaluate("window.ppnetState.world.grid.reduce((a, b) => a + b, 0)")
    assert walls > 256  # a wall top to bottom, 1.5 units thick
    page.check("input[name=tool][value=eraser]")
    page.mouse.move(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2)
    page.mouse.down()
    page.mouse.move(box["x"] + box["width"] / 2, box["y"] + box["height"] / 2 + 60, steps=5)
    page.mouse.up()
    assert page.evaluate("window.ppnetState.world.grid.reduce((a, b) => a + b, 0)") < walls
    page.check("input[name=tool][value=start]")
    page.click("#canvas", position={"x": 60, "y": box["height"] / 2})
    page.click("#canvas", position={"x": box["width"] - 60, "y": box["height"] / 2})
    page.wait_for_function("window.ppnetState.order.length === 2", timeout=120_000)
    r = page.evaluate("window.ppnetState.results.astar")
    assert r["success"] and len(r["path"]) >= 3  # through the gap the eraser made


def test_http_limits_and_bad_json(server):
    import http.client

    host, port = server.removeprefix("http://").split(":")
    conn = http.client.HTTPConnection(host, int(port), timeout=10)
    conn.putrequest("POST", "/api/upload")
    conn.putheader("Content-Length", str(CFG.max_request_bytes + 1))
    conn.endheaders()  # the answer comes before the body is sent
    r = conn.getresponse()
    assert r.status == 413 and json.load(r)["error"] == "request larger than the limit of 8388608 bytes"
    conn.close()
    req = urllib.request.Request(server + "/api/plan", data=b"{not json", method="POST")
    with pytest.raises(urllib.error.HTTPError) as e:
        urllib.request.urlopen(req)
    assert e.value.code == 400 and json.load(e.value)["error"].startswith("the request is not JSON")
    with urllib.request.urlopen(server + "/static/app.js") as r:
        js = r.read().decode()
    assert "http://" not in js and "https://" not in js  # nothing fetched from elsewhere


def test_body_limit_counts_a_streamed_body():
    """A chunked body (no Content-Length) is counted as it arrives: 413 past the limit."""
    import http.client

    import uvicorn

    from ppnet.serve.app import create_app

    port = _free_port()
    app = create_app(ServeConfig(max_request_bytes=1000), pool=object())  # no planner runs here
    srv = uvicorn.Server(uvicorn.Config(app, host="127.0.0.1", port=port, log_level="warning"))
    th = threading.Thread(target=srv.run, daemon=True)
    th.start()
    try:
        for _ in range(200):
            if srv.started:
                break
            time.sleep(0.05)
        conn = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
        conn.request("POST", "/api/load", body=(b"x" * 500 for _ in range(10)), encode_chunked=True,
                     headers={"Transfer-Encoding": "chunked"})
        r = conn.getresponse()
        assert r.status == 413 and json.load(r)["error"] == "request larger than the limit of 1000 bytes"
        conn = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
        conn.request("POST", "/api/load", body=b'{"id": 1}')  # under the limit: the handler's own message
        r = conn.getresponse()
        assert r.status == 400 and json.load(r)["error"] == "problem 1: field 'world_size': missing"
    finally:
        srv.should_exit = True
        th.join(10)
