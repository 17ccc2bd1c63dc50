"""The FastAPI app of ``ppnet serve``: one static page and a small JSON API over
:mod:`ppnet.serve.handlers`.

Routes: ``GET /`` the page (``static/index.html``, its script and style under ``/static``; nothing
is fetched from elsewhere, the page works offline); ``GET /api/info``; ``POST /api/random``,
``/api/family``, ``/api/plan``, ``/api/load`` (JSON bodies); ``POST /api/upload`` (multipart, field
``files``, one map file or a ROS YAML + its image; optional ``world_size``).

Errors: a handler's ``ValueError`` is ``400 {"error": message}``; a body over
``ServeConfig.max_request_bytes`` is ``413 {"error": ...}`` (checked as it arrives, before it is
read whole); anything unexpected is ``500 {"error": "internal error: ..."}`` with the traceback on
the server's log only. The server keeps serving after each.
"""

from __future__ import annotations

import json
import logging
from pathlib import Path

from fastapi import FastAPI, Request
from fastapi.responses import FileResponse, JSONResponse
from fastapi.staticfiles import StaticFiles
from starlette.concurrency import run_in_threadpool

from ppnet.serve import handlers
from ppnet.serve.handlers import ServeConfig

STATIC = Path(__file__).parent / "static"
log = logging.getLogger("ppnet.serve")


class _TooLarge(Exception):
    pass


class BodyLimit:
    """ASGI middleware: a request body over ``limit`` bytes gets 413 before the app reads it all
    (by its Content-Length, or counted as it streams in)."""

    def __init__(self, app, limit: int):
        self.app, self.limit = app, int(limit)

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        for k, v in scope.get("headers", []):
            if k == b"content-length" and v.isdigit() and int(v) > self.limit:
                return await self._reject(send)
        seen = 0
        started = False

        async def counted():
            nonlocal seen
            msg = await receive()
            if msg["type"] == "http.request":
                seen += len(msg.get("body", b""))
                if seen > self.limit:
                    raise _TooLarge
            return msg

        async def tracked(msg):
            nonlocal started
            if msg["type"] == "http.response.start":
                started = True
            await send(msg)

        try:
            await self.app(scope, counted, tracked)
        except _TooLarge:
            if not started:
                await self._reject(send)

    async def _reject(self, send):
        body = json.dumps({"error": f"request larger than the limit of {self.limit} bytes"}).encode()
        await send({"type": "http.response.start", "status": 413,
                    "headers": [(b"content-type", b"application/json"), (b"content-length", str(len(body)).encode())]})
        await send({"type": "http.response.body", "body": body})


def create_app(cfg: ServeConfig | None = None, pool=None) -> FastAPI:
    """The app; ``pool``: a :class:`ppnet.serve.pool.PlannerPool` (made from ``cfg`` when None,
    closed at shutdown)."""
    cfg = cfg or ServeConfig()
    own_pool = pool is None
    if own_pool:
        from ppnet.serve.pool import PlannerPool

        pool = PlannerPool(cfg.workers, cfg.preload, wait_s=2 * cfg.run_timeout_s, options_for=cfg.planner_options)

    from contextlib import asynccontextmanager

    @asynccontextmanager
    async def lifespan(_app):
        yield
        if own_pool:
            pool.close()

    app = FastAPI(title="ppnet serve", docs_url=None, redoc_url=None, openapi_url=None, lifespan=lifespan)
    app.state.cfg, app.state.pool = cfg, pool

    async def _json(request: Request):
        raw = await request.body()
        try:
            return json.loads(raw or b"null")
        except (json.JSONDecodeError, UnicodeDecodeError) as e:
            raise ValueError(f"the request is not JSON ({e})") from None

    async def _answer(fn, *args):
        try:
            return JSONResponse(await run_in_threadpool(fn, *args))
        except ValueError as e:
            return JSONResponse({"error": str(e)}, status_code=400)

    async def _answer_body(request: Request, fn, *args, bad: str = ""):
        """``fn(body, *args)`` for a JSON request body; a body that is not JSON is a 400."""
        try:
            body = await _json(request)
        except ValueError as e:
            return JSONResponse({"error": f"{bad}{e}"}, status_code=400)
        return await _answer(fn, body, *args)

    @app.exception_handler(Exception)
    async def _internal(_request, exc):  # the traceback goes to the server's log, never to the page
        log.exception("internal error")
        return JSONResponse({"error": f"internal error: {type(exc).__name__}: {exc}"}, status_code=500)

    @app.get("/")
    async def index():
        return FileResponse(STATIC / "index.html")

    @app.get("/api/info")
    async def api_info():
        return await _answer(handlers.info, cfg)

    @app.post("/api/random")
    async def api_random(request: Request):
        return await _answer_body(request, handlers.random_world, cfg)

    @app.post("/api/family")
    async def api_family(request: Request):
        return await _answer_body(request, handlers.family_world, cfg)

    @app.post("/api/plan")
    async def api_plan(request: Request):
        return await _answer_body(request, handlers.plan, cfg, pool)

    @app.post("/api/load")
    async def api_load(request: Request):
        return await _answer_body(request, handlers.load_case, cfg, bad="not a saved case: ")

    @app.post("/api/upload")
    async def api_upload(request: Request):
        try:
            form = await request.form(max_files=4, max_fields=8, max_part_size=cfg.max_request_bytes)
        except Exception as e:  # noqa: BLE001 - a malformed multipart body
            return JSONResponse({"error": f"bad upload: {e}"}, status_code=400)
        files = []
        for f in form.getlist("files"):
            if isinstance(f, str):
                return JSONResponse({"error": "bad upload: 'files' must be files"}, status_code=400)
            files.append((f.filename or "upload", await f.read()))
        ws = form.get("world_size") or "50"
        try:
            world = float(ws)
        except ValueError:
            return JSONResponse({"error": f"'world_size' must be a number, got {ws!r}"}, status_code=400)
        return await _answer(handlers.upload_map, files, cfg, world)

    app.mount("/static", StaticFiles(directory=STATIC), name="static")
    app.add_middleware(BodyLimit, limit=cfg.max_request_bytes)
    return app


def serve(cfg: ServeConfig) -> None:
    """Run the app with uvicorn until interrupted."""
    import uvicorn

    app = create_app(cfg)
    print(f"ppnet serve: http://{cfg.host}:{cfg.port}/  (planner workers warming up; Ctrl-C stops)", flush=True)
    uvicorn.run(app, host=cfg.host, port=cfg.port, log_level="warning")
