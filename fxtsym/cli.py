"""The ``fxtsym`` command line.

Each subcommand lives in its own module ``fxtsym.cmd_<name>`` that defines
``HELP`` (one line), ``configure(parser)`` and ``run(args) -> int``.  Bad input
(:class:`fxtsym.errors.FxtError`) is reported as one line on stderr with exit
status 2, never as a traceback.
"""
from __future__ import annotations

import argparse
import importlib
import sys

from . import __version__
from .errors import FxtError

#: subcommands, in the order of the pipeline
SUBCOMMANDS = ("run", "generate", "verify", "simulate")


def _available():
    for name in SUBCOMMANDS:
        try:
            yield name, importlib.import_module(f"fxtsym.cmd_{name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"fxtsym.cmd_{name}":
                raise


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="fxtsym",
        description="Fixed-time sliding-mode quadrotor control (the paper's laws) as checked "
        "mathematics, embedded C and simulation.",
    )
    parser.add_argument("--version", action="version", version=f"fxtsym {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, mod in _available():
        p = sub.add_parser(name, help=mod.HELP, description=mod.HELP)
        mod.configure(p)
        p.set_defaults(_run=mod.run)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "_run", None):
        parser.print_help()
        return 0
    try:
        return int(args._run(args) or 0)
    except FxtError as exc:
        print(f"fxtsym {args.command}: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
