"""The project's command line: ``./rths <command>`` (setup, demo and test live in the ./rths script).

Each sub-command is a module in :mod:`rths_system.commands` with ``NAME`` (the command word),
``HELP`` (one line), ``add_arguments(parser)`` and ``run(args) -> int``.  Commands are imported
lazily so that ``./rths --help`` stays fast and a command's heavy imports only load when used.
"""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys

from rths_system import commands as _commands_pkg


def _command_modules():
    for info in sorted(pkgutil.iter_modules(_commands_pkg.__path__), key=lambda i: i.name):
        if not info.name.startswith("_"):
            yield info.name


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="rths",
        description="Real-time hybrid simulation of highway bridges with MR dampers (ROS 2 Jazzy).",
        epilog="Also: ./rths setup | demo | test (handled by the ./rths script itself).",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for modname in _command_modules():
        mod = importlib.import_module(f"rths_system.commands.{modname}")
        p = sub.add_parser(mod.NAME, help=mod.HELP, description=mod.HELP)
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "_run", None):
        parser.print_help()
        return 2
    try:
        return int(args._run(args) or 0)
    except (ValueError, KeyError, FileNotFoundError) as exc:
        # Bad input: one clear line naming the problem, no traceback.
        print(f"rths {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
