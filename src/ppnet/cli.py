"""The ``ppnet`` command line. Each command module registers its own subcommands.

Command modules expose ``register(subparsers)``; each parser sets ``func`` to a callable
taking the parsed args and returning an exit code. Errors that are the user's (bad input)
are ``ValueError``s and are printed as one line, exit code 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys

# Modules that add subcommands, in --help order. Each owns its commands.
COMMAND_MODULES = (
    "ppnet.commands.data",  # generate, merge, verify, show
    "ppnet.commands.referee",  # plan, bench
    "ppnet.commands.nets",  # train, export, model-info
    "ppnet.commands.curves",  # curves (training runs' log.csv as a figure)
    "ppnet.commands.demo",  # demo
    "ppnet.commands.report",  # report
    "ppnet.commands.serve",  # serve (extra ppnet[serve])
    "ppnet.commands.ros2",  # ros2 (the ROS 2 node; the ros2 extra)
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="ppnet", description="PPNet: end-to-end 2D path planning with clearance.")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMAND_MODULES:
        try:
            mod = importlib.import_module(name)
        except ModuleNotFoundError as e:
            if e.name == name:
                continue  # command module not built yet
            raise
        mod.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 1
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        print("ppnet: interrupted", file=sys.stderr)
        return 130
    except (ValueError, FileNotFoundError, FileExistsError) as e:
        print(f"ppnet {args.command}: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
