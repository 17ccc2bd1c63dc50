"""``ppnet serve``: the planner playground in the browser (extra ``ppnet[serve]``; :mod:`ppnet.serve`)."""

from __future__ import annotations


def register(sub) -> None:
    p = sub.add_parser("serve", help="a local web page: draw or load a map, click start and goal, compare planners",
                       description="Start a local web server with the planner playground: upload a map (PNG, "
                                   "MovingAI .map, ROS YAML + image) or draw one, or take a random EDaGe-PP world "
                                   "or a map-suite map; click start and goal; run PPNet, grid A*, BIT*, MPNet "
                                   "and the optimum side by side; save the case as a problems.jsonl record. "
                                   "Needs the extra: pip install 'ppnet[serve]'.")
    p.add_argument("--port", type=int, default=8000, help="port (default 8000)")
    p.add_argument("--host", default="127.0.0.1", help="address to listen on (default 127.0.0.1: this machine only)")
    p.add_argument("--workers", type=int, default=2, help="planner worker processes, i.e. runs at once (default 2)")
    p.add_argument("--run-timeout", type=float, default=30.0,
                   help="seconds one planner run may take before it is stopped (default 30)")
    p.set_defaults(func=cmd_serve)


def cmd_serve(args) -> int:
    try:
        import fastapi  # noqa: F401
        import uvicorn  # noqa: F401
        import python_multipart  # noqa: F401
    except ImportError as e:
        raise ValueError(f"ppnet serve needs the 'serve' extra ({e.name} is missing): "
                         f"pip install 'ppnet[serve]'") from None
    from ppnet.serve.app import serve
    from ppnet.serve.handlers import ServeConfig

    if not 0 <= args.port <= 65535:
        raise ValueError(f"--port must be in 0..65535, got {args.port}")
    if not args.run_timeout > 0:
        raise ValueError(f"--run-timeout must be > 0 seconds, got {args.run_timeout}")
    serve(ServeConfig(host=args.host, port=args.port, workers=args.workers, run_timeout_s=args.run_timeout))
    return 0
