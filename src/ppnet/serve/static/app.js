// ppnet planner playground: one page, no build step, nothing loaded from elsewhere.
// The world is a circle world ({circles}) or a square occupancy grid (n x n cells, 1 = blocked);
// problems go to the server as problems.jsonl records (a grid inline: grid_shape + grid_bits,
// numpy's packbits in base64), results come back as `ppnet plan` records.
"use strict";

const COLOURS = {ppnet: "#1f5fe0", ppnet_astar: "#00a3c4", astar: "#e0301f", bitstar: "#9b30d0",
                 mpnet: "#e08a00", optimum: "#222222"};
const EXTRA_COLOURS = ["#7a5230", "#d02090", "#4a7a00"];
const CANVAS = document.getElementById("canvas");
const CTX = CANVAS.getContext("2d");
const $ = (id) => document.getElementById(id);

const state = {
  info: null,
  world: null,      // {kind: "circles", S, circles} | {kind: "grid", S, n, grid: Uint8Array, bits: string|null}
  meta: {id: "page", extra: {}},  // problem id, kept extras (map_kind, map_frame, source ...)
  start: null, goal: null,
  results: {},      // planner -> result record (+ page_ms)
  order: [],        // planners in the order they answered
  overlays: null,   // {side, space: Image, prob: Image|null, planner}
  runId: 0, busy: false,
  drag: null,       // a circle / wall / eraser stroke in progress
  base: null,       // offscreen canvas of the obstacles
};
window.ppnetState = state;
window.ppnetTimings = [];  // one entry per drawn result: {planner, click_to_drawn_ms, time_ms, success}

// ---------------------------------------------------------------- messages

function showMessage(text, kind) {
  const m = $("message");
  m.textContent = text || "";
  m.className = "message " + (kind || "info");
}
const showError = (text) => showMessage(text, "error");

async function api(path, body, isForm) {
  let resp;
  try {
    resp = await fetch(path, isForm ? {method: "POST", body} :
      {method: "POST", headers: {"Content-Type": "application/json"}, body: JSON.stringify(body)});
  } catch (e) {
    throw new Error("the server cannot be reached (" + e.message + ")");
  }
  let data = null;
  try { data = await resp.json(); } catch (e) { /* not JSON */ }
  if (!resp.ok) {
    throw new Error((data && data.error) || ("the server answered " + resp.status));
  }
  return data;
}

// ---------------------------------------------------------------- grid bits (numpy packbits, big bit order)

function packBits(grid) {
  const out = new Uint8Array(Math.ceil(grid.length / 8));
  for (let i = 0; i < grid.length; i++) if (grid[i]) out[i >> 3] |= 0x80 >> (i & 7);
  let s = "";
  for (let i = 0; i < out.length; i += 0x8000) s += String.fromCharCode.apply(null, out.subarray(i, i + 0x8000));
  return btoa(s);
}

function unpackBits(b64, count) {
  const raw = atob(b64);
  const out = new Uint8Array(count);
  for (let i = 0; i < count; i++) out[i] = (raw.charCodeAt(i >> 3) >> (7 - (i & 7))) & 1;
  return out;
}

// ---------------------------------------------------------------- the world <-> records

function setWorldFromRecord(rec) {
  const extra = {};
  const skip = new Set(["id", "world_size", "start", "goal", "clearance", "circles", "map", "grid_shape",
                        "grid_bits", "results", "optimal_cost"]);
  for (const k of Object.keys(rec)) if (!skip.has(k)) extra[k] = rec[k];
  state.meta = {id: rec.id === undefined ? "page" : rec.id, extra, map: rec.map || null};
  if (rec.circles) {
    state.world = {kind: "circles", S: rec.world_size, circles: rec.circles.map((c) => c.slice())};
  } else {
    const [h, w] = rec.grid_shape;
    state.world = {kind: "grid", S: rec.world_size, n: w, h, grid: unpackBits(rec.grid_bits, h * w), bits: rec.grid_bits};
  }
  state.start = rec.start ? rec.start.slice() : null;
  state.goal = rec.goal ? rec.goal.slice() : null;
  if (rec.clearance) $("clearance").value = rec.clearance;
  clearResults();
  rebuildBase();
  draw();
}

function problemRecord() {
  const w = state.world;
  const rec = {id: state.meta.id, world_size: w.S, start: state.start, goal: state.goal,
               clearance: parseFloat($("clearance").value)};
  if (w.kind === "circles") {
    rec.circles = w.circles;
  } else {
    if (w.bits === null) w.bits = packBits(w.grid);
    rec.map = state.meta.map || "drawn.png";
    rec.grid_shape = [w.h, w.n];
    rec.grid_bits = w.bits;
  }
  Object.assign(rec, state.meta.extra);
  return rec;
}

function toGrid(side) {  // a circle world as a grid (cell centres inside a circle are blocked)
  const w = state.world;
  if (w.kind === "grid") return;
  const n = side, px = w.S / n, grid = new Uint8Array(n * n);
  for (const [cx, cy, r] of w.circles) {
    const c0 = Math.max(0, Math.floor((cx - r) / px)), c1 = Math.min(n - 1, Math.ceil((cx + r) / px));
    const r0 = Math.max(0, Math.floor((cy - r) / px)), r1 = Math.min(n - 1, Math.ceil((cy + r) / px));
    for (let rr = r0; rr <= r1; rr++) for (let cc = c0; cc <= c1; cc++) {
      const x = (cc + 0.5) * px - cx, y = (rr + 0.5) * px - cy;
      if (x * x + y * y <= r * r) grid[rr * n + cc] = 1;
    }
  }
  state.world = {kind: "grid", S: w.S, n, h: n, grid, bits: null};
  state.meta.map = "drawn.png";
  showMessage("the circle world is now a " + n + " x " + n + " map (walls and the eraser edit cells)");
}

// ---------------------------------------------------------------- drawing

const scale = () => CANVAS.width / state.world.S;

function rebuildBase() {
  const w = state.world;
  const off = document.createElement("canvas");
  if (w.kind === "grid") {
    off.width = w.n; off.height = w.h;
    const c = off.getContext("2d"), img = c.createImageData(w.n, w.h);
    for (let i = 0; i < w.grid.length; i++) {
      const v = w.grid[i] ? 0 : 255;
      img.data[4 * i] = v; img.data[4 * i + 1] = v; img.data[4 * i + 2] = v; img.data[4 * i + 3] = 255;
    }
    c.putImageData(img, 0, 0);
  } else {
    off.width = CANVAS.width; off.height = CANVAS.height;
    const c = off.getContext("2d"), s = off.width / w.S;
    c.fillStyle = "#fff"; c.fillRect(0, 0, off.width, off.height);
    c.fillStyle = "#000";
    for (const [x, y, r] of w.circles) { c.beginPath(); c.arc(x * s, y * s, r * s, 0, 2 * Math.PI); c.fill(); }
  }
  state.base = off;
}

function draw() {
  const w = state.world;
  CTX.imageSmoothingEnabled = false;
  CTX.fillStyle = "#fff"; CTX.fillRect(0, 0, CANVAS.width, CANVAS.height);
  if (!w) return;
  const s = scale();
  if (w.kind === "grid") CTX.drawImage(state.base, 0, 0, w.n * s * w.S / w.n, w.h * s * w.S / w.n);
  else CTX.drawImage(state.base, 0, 0);
  const ov = state.overlays;
  if (ov) {
    if ($("ov-prob").checked && ov.prob) CTX.drawImage(ov.prob, 0, 0, CANVAS.width, CANVAS.height);
    if ($("ov-space").checked && ov.space) CTX.drawImage(ov.space, 0, 0, CANVAS.width, CANVAS.height);
  }
  state.order.forEach((name, k) => {  // earlier paths wider: a path under a later one stays visible
    const r = state.results[name];
    const path = r && (r.frame === "map" ? r.path_world : r.path);  // a ROS map's path is in its frame
    if (!path || path.length < 2) return;
    CTX.strokeStyle = colour(name);
    CTX.lineWidth = 3 + 1.5 * Math.min(state.order.length - 1 - k, 5);
    CTX.setLineDash(r.success ? [] : [6, 4]);
    CTX.beginPath();
    path.forEach(([x, y], i) => (i ? CTX.lineTo(x * s, y * s) : CTX.moveTo(x * s, y * s)));
    CTX.stroke();
  });
  CTX.setLineDash([]);
  const c = parseFloat($("clearance").value) || 0;
  marker(state.start, "#0a9b3a", c, s);
  marker(state.goal, "#d0002a", c, s);
  const d = state.drag;
  if (d && d.tool === "circle") {
    CTX.strokeStyle = "#555"; CTX.lineWidth = 1;
    CTX.beginPath(); CTX.arc(d.x0 * s, d.y0 * s, d.r * s, 0, 2 * Math.PI); CTX.stroke();
  } else if (d && d.tool === "wall") {
    CTX.strokeStyle = "rgba(0,0,0,0.5)"; CTX.lineWidth = Math.max(1, brush() * s); CTX.lineCap = "round";
    CTX.beginPath(); CTX.moveTo(d.x0 * s, d.y0 * s); CTX.lineTo(d.x1 * s, d.y1 * s); CTX.stroke();
    CTX.lineCap = "butt";
  }
}

function marker(pt, col, c, s) {
  if (!pt) return;
  CTX.fillStyle = col; CTX.strokeStyle = col; CTX.lineWidth = 1.5;
  CTX.beginPath(); CTX.arc(pt[0] * s, pt[1] * s, Math.max(4, c * s), 0, 2 * Math.PI); CTX.stroke();
  CTX.beginPath(); CTX.arc(pt[0] * s, pt[1] * s, 3, 0, 2 * Math.PI); CTX.fill();
}

function colour(name) {
  if (COLOURS[name]) return COLOURS[name];
  const extra = state.info ? state.info.planners.filter((p) => !COLOURS[p]) : [];
  return EXTRA_COLOURS[Math.max(0, extra.indexOf(name)) % EXTRA_COLOURS.length];
}

// ---------------------------------------------------------------- results

function clearResults() {
  state.results = {}; state.order = []; state.overlays = null;
  renderTable();
}

const fmt = (v, nd) => (v === null || v === undefined || !isFinite(v) ? "–" : Number(v).toFixed(nd));

function renderTable() {
  const body = $("results").querySelector("tbody");
  body.innerHTML = "";
  const opt = state.results.optimum && state.results.optimum.success ? state.results.optimum.cost : null;
  for (const name of state.order) {
    const r = state.results[name];
    const tr = document.createElement("tr");
    tr.dataset.planner = name;
    tr.dataset.success = String(!!r.success);
    const cells = [
      ["swatch", `<span class="swatch" style="background:${colour(name)}"></span>`],
      ["name", name],
      [r.success ? "ok" : "fail", r.success ? (r.verified ? "✓ verified" : "✓ (not re-verified)") : "✗"],
      ["cost", fmt(r.cost, 3)],
      ["ratio", opt && r.success ? fmt(r.cost / opt, 3) : "–"],
      ["time", fmt(r.time_ms, 1)],
      ["page", fmt(r.page_ms, 1)],
      ["stage", r.solved_by || (r.no_path ? "no-path proof" : "")],
      ["model", r.model || ""],
      ["reason", r.error || r.reason || ""],
    ];
    for (const [cls, html] of cells) {
      const td = document.createElement("td");
      td.className = cls;
      if (cls === "swatch") td.innerHTML = html; else td.textContent = html;
      tr.appendChild(td);
    }
    body.appendChild(tr);
  }
}

function loadOverlays(ov, planner) {
  if (!ov) return Promise.resolve();
  const load = (url) => new Promise((resolve) => {
    if (!url) return resolve(null);
    const im = new Image();
    im.onload = () => resolve(im);
    im.onerror = () => resolve(null);
    im.src = url;
  });
  return Promise.all([load(ov.space), load(ov.prob)]).then(([space, prob]) => {
    state.overlays = {side: ov.side, space, prob, planner};
  });
}

const nextFrame = () => new Promise((resolve) => requestAnimationFrame(() => resolve()));

function selectedPlanners() {
  return [...document.querySelectorAll("#planners input:checked")].map((el) => el.value);
}

async function run(t0) {
  t0 = t0 === undefined ? performance.now() : t0;
  if (!state.world) return showError("load, draw or upload a map first");
  if (!state.start || !state.goal) return showError("click a start and a goal first (tools: start, goal)");
  const planners = selectedPlanners();
  if (!planners.length) return showError("choose at least one planner");
  const id = ++state.runId;
  clearResults();
  draw();
  const rec = problemRecord();
  showMessage("planning with " + planners.join(", ") + " …");
  const failures = [];
  for (const name of planners) {
    const tReq = performance.now();
    let data;
    try {
      data = await api("/api/plan", {problem: rec, planner: name, time_limit: parseFloat($("ompl-limit").value),
                                     overlays: true});
    } catch (e) {
      if (id !== state.runId) return;
      showError(e.message);
      return;
    }
    if (id !== state.runId) return;  // a newer click took over
    const r = data.result;
    if (data.overlays && (!state.overlays || name === "ppnet")) await loadOverlays(data.overlays, name);
    state.results[name] = r;
    state.order.push(name);
    draw();
    await nextFrame();
    r.page_ms = performance.now() - t0;
    window.ppnetTimings.push({planner: name, click_to_drawn_ms: r.page_ms, request_to_drawn_ms: performance.now() - tReq,
                              time_ms: r.time_ms, server_ms: r.server_ms, success: r.success});
    renderTable();
    if (!r.success) failures.push(name + ": " + (r.error || r.reason));
  }
  if (id !== state.runId) return;
  if (failures.length) showError("not solved: " + failures.join("; "));
  else showMessage("solved by " + planners.join(", "));
}

// ---------------------------------------------------------------- editing

const brush = () => Math.max(0.05, parseFloat($("brush").value) || 1);
const tool = () => document.querySelector("input[name=tool]:checked").value;

function worldXY(ev) {
  const rect = CANVAS.getBoundingClientRect();  // the canvas' pixels start inside its border
  const s = state.world.S / CANVAS.clientWidth;
  const x = (ev.clientX - rect.left - CANVAS.clientLeft) * s, y = (ev.clientY - rect.top - CANVAS.clientTop) * s;
  return [Math.min(Math.max(x, 0), state.world.S), Math.min(Math.max(y, 0), state.world.S)];
}

function paintDisc(x, y, r, v) {  // grid cells whose centre is within r of (x, y) set to v
  const w = state.world, px = w.S / w.n;
  const c0 = Math.max(0, Math.floor((x - r) / px)), c1 = Math.min(w.n - 1, Math.ceil((x + r) / px));
  const r0 = Math.max(0, Math.floor((y - r) / px)), r1 = Math.min(w.h - 1, Math.ceil((y + r) / px));
  for (let rr = r0; rr <= r1; rr++) for (let cc = c0; cc <= c1; cc++) {
    const dx = (cc + 0.5) * px - x, dy = (rr + 0.5) * px - y;
    if (dx * dx + dy * dy <= r * r) w.grid[rr * w.n + cc] = v;
  }
  w.bits = null;
}

function paintSegment(x0, y0, x1, y1, r, v) {
  const w = state.world, px = w.S / w.n;
  const steps = Math.max(1, Math.ceil(Math.hypot(x1 - x0, y1 - y0) / (px / 2)));
  for (let i = 0; i <= steps; i++) paintDisc(x0 + (x1 - x0) * i / steps, y0 + (y1 - y0) * i / steps, r, v);
}

function edited() {
  clearResults();
  rebuildBase();
  draw();
}

CANVAS.addEventListener("mousedown", (ev) => {
  if (!state.world) return;
  const t0 = performance.now();
  const [x, y] = worldXY(ev);
  const t = tool();
  if (t === "start") {
    state.start = [x, y];
    document.querySelector("input[name=tool][value=goal]").checked = true;
    clearResults(); draw();
  } else if (t === "goal") {
    state.goal = [x, y];
    clearResults(); draw();
    if ($("auto-run").checked && state.start) run(t0);
  } else if (t === "circle") {
    state.drag = {tool: t, x0: x, y0: y, r: 0};
  } else if (t === "wall") {
    state.drag = {tool: t, x0: x, y0: y, x1: x, y1: y};
  } else if (t === "eraser") {
    state.drag = {tool: t, x: x, y: y};
    erase(x, y, x, y);
  }
});

CANVAS.addEventListener("mousemove", (ev) => {
  if (!state.world) return;
  const [x, y] = worldXY(ev);
  $("coords").textContent = `x ${x.toFixed(2)}, y ${y.toFixed(2)}`;
  const d = state.drag;
  if (!d) return;
  if (d.tool === "circle") d.r = Math.hypot(x - d.x0, y - d.y0);
  else if (d.tool === "wall") { d.x1 = x; d.y1 = y; }
  else if (d.tool === "eraser") { erase(d.x, d.y, x, y); d.x = x; d.y = y; return; }
  draw();
});

window.addEventListener("mouseup", () => {
  const d = state.drag;
  state.drag = null;
  if (!d || !state.world) return;
  if (d.tool === "circle" && d.r > 0.05) {
    if (state.world.kind === "circles") state.world.circles.push([d.x0, d.y0, d.r]);
    else paintDisc(d.x0, d.y0, d.r, 1);
    edited();
  } else if (d.tool === "wall") {
    toGrid(256);
    paintSegment(d.x0, d.y0, d.x1, d.y1, brush() / 2, 1);
    edited();
  } else {
    draw();
  }
});

function erase(xa, ya, xb, yb) {
  const w = state.world;
  if (w.kind === "circles") {
    const before = w.circles.length;
    w.circles = w.circles.filter(([cx, cy, r]) => Math.hypot(cx - xb, cy - yb) > r + brush() / 2);
    if (w.circles.length === before) return;
  } else {
    paintSegment(xa, ya, xb, yb, brush() / 2, 0);
  }
  edited();
}

// ---------------------------------------------------------------- world buttons

let worldReq = 0;  // the latest world request wins (an older answer arriving later is dropped)
async function worldApi(path, body, isForm) {
  const id = ++worldReq;
  const data = await api(path, body, isForm);
  if (id !== worldReq) throw new Error("superseded");
  return data;
}

async function withMessage(fn) {
  try { await fn(); } catch (e) { if (e.message !== "superseded") showError(e.message); }
}

const loadRandom = () => withMessage(async () => {
  const data = await worldApi("/api/random", {seed: parseInt($("seed").value || "0", 10),
                                             clearance: parseFloat($("clearance").value)});
  setWorldFromRecord(data.problem);
  showMessage("EDaGe-PP world, seed " + $("seed").value + ": click a start and a goal, or press run");
});
$("btn-random").addEventListener("click", loadRandom);

$("btn-family").addEventListener("click", () => withMessage(async () => {
  const data = await worldApi("/api/family", {family: $("family").value, seed: parseInt($("seed").value || "0", 10),
                                        clearance: parseFloat($("clearance").value)});
  setWorldFromRecord(data.problem);
  showMessage("map-suite " + $("family").value + " map, seed " + $("seed").value);
}));

$("btn-upload").addEventListener("click", () => withMessage(async () => {
  const files = $("upload-files").files;
  if (!files.length) throw new Error("choose a map file first (PNG, .map, or a ROS .yaml with its image)");
  const form = new FormData();
  for (const f of files) form.append("files", f, f.name);
  form.append("world_size", $("world-size").value);
  const data = await worldApi("/api/upload", form, true);
  const rec = Object.assign({}, data.map, {start: null, goal: null});
  setWorldFromRecord(rec);
  state.meta.map = data.map.map;
  showMessage("map " + data.map.map + " (" + data.map.grid_shape[1] + " x " + data.map.grid_shape[0] +
              " cells, world " + data.map.world_size + "): click a start and a goal");
}));

$("btn-blank").addEventListener("click", () => {
  const n = Math.max(16, Math.min(parseInt($("blank-side").value || "256", 10),
                                  state.info ? state.info.limits.max_map_side : 1024));
  setWorldFromRecord({id: "drawn", world_size: parseFloat($("world-size").value) || 50, map: "drawn.png",
                      grid_shape: [n, n], grid_bits: packBits(new Uint8Array(n * n))});
  showMessage("blank " + n + " x " + n + " map: draw walls and circles, then click a start and a goal");
});

$("btn-run").addEventListener("click", () => run());

$("btn-save").addEventListener("click", () => {
  if (!state.world || !state.start || !state.goal) return showError("nothing to save: make a problem first");
  const rec = problemRecord();
  const opt = state.results.optimum;
  if (opt && opt.success) rec.optimal_cost = opt.cost;
  rec.results = state.order.map((n) => {
    const r = Object.assign({}, state.results[n]);
    delete r.page_ms;
    delete r.server_ms;
    return r;
  });
  const blob = new Blob([JSON.stringify(rec) + "\n"], {type: "application/json"});
  const a = document.createElement("a");
  a.href = URL.createObjectURL(blob);
  a.download = "ppnet_case_" + String(rec.id).replace(/[^A-Za-z0-9_.-]/g, "_") + ".json";
  document.body.appendChild(a);
  a.click();
  a.remove();
  showMessage("saved " + a.download + ": a problems.jsonl line (ppnet plan --problem reads it), results under 'results'");
});

$("load-file").addEventListener("change", () => withMessage(async () => {
  const f = $("load-file").files[0];
  if (!f) return;
  const text = await f.text();
  const lines = text.split("\n").filter((l) => l.trim());
  let rec;
  try { rec = JSON.parse(lines.length === 1 ? lines[0] : text); } catch (e) {
    throw new Error(f.name + ": not a JSON case (" + e.message + ")");
  }
  const data = await worldApi("/api/load", rec);
  setWorldFromRecord(data.problem);
  for (const r of data.results) {
    state.results[r.planner] = r;
    state.order.push(r.planner);
  }
  renderTable();
  draw();
  showMessage("loaded " + f.name + (data.results.length ? " with " + data.results.length + " results" : ""));
  $("load-file").value = "";
}));

for (const id of ["ov-space", "ov-prob"]) $(id).addEventListener("change", draw);
$("clearance").addEventListener("change", () => { clearResults(); draw(); });

// ---------------------------------------------------------------- start

async function init() {
  try {
    const resp = await fetch("/api/info");
    state.info = await resp.json();
  } catch (e) {
    $("status").textContent = "server not reachable";
    return showError("the server cannot be reached");
  }
  const box = $("planners");
  for (const name of state.info.planners) {
    const lab = document.createElement("label");
    lab.className = "planner";
    const checked = name === "ppnet" || name === "astar" ? "checked" : "";
    lab.innerHTML = `<input type="checkbox" value="${name}" ${checked}> <span class="swatch" ` +
                    `style="background:${colour(name)}"></span> ${name}`;
    box.appendChild(lab);
  }
  const fam = $("family");
  for (const k of state.info.families) {
    const o = document.createElement("option");
    o.value = k; o.textContent = k;
    fam.appendChild(o);
  }
  const L = state.info.limits;
  $("limits").textContent = `Limits: request ${(L.max_request_bytes / 2 ** 20).toFixed(0)} MiB, map side ` +
    `${L.max_map_side} cells, ${L.max_circles} circles, ${L.run_timeout_s} s per planner run.`;
  await loadRandom();
  $("status").textContent = "ready";
  document.body.dataset.ready = "1";
}

init();
