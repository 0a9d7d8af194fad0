"""The ``fxtsym`` command line: the parser, and one module per subcommand.

Each subcommand lives in its own module ``fxtsym.cli.<name>`` that defines ``HELP`` (one line),
``configure(parser)`` and ``run(args) -> int``.  Those modules import only the standard library
at the top; what a subcommand needs is imported when it runs, so ``fxtsym --help`` and
``fxtsym --version`` start without CasADi, SymPy, SciPy or matplotlib.  Bad input
(:class:`fxtsym.core.errors.FxtError`) is reported as one line on stderr with exit status 2,
never as a traceback.  Ctrl-C (SIGINT) stops a command at its next safe point (a chunk of the
simulation), keeps what is finished (marked partial), prints one line and exits with 130
(:mod:`fxtsym.core.interrupt`); an error of the operating system (a full disk, say) is one line
with exit status 1.
"""
from __future__ import annotations

import argparse
import importlib
import sys

#: subcommands, in the order of the pipeline
SUBCOMMANDS = ("design", "run", "generate", "verify", "simulate", "campaign")


def _modules():
    for name in SUBCOMMANDS:
        yield name, importlib.import_module(f"fxtsym.cli.{name}")


def build_parser() -> argparse.ArgumentParser:
    from ..core.version import __version__
    parser = argparse.ArgumentParser(
        prog="fxtsym",
        description="Fixed-time sliding-mode quadrotor control (the paper's laws) as checked "
        "mathematics, embedded C and simulation.",
    )
    parser.add_argument("--version", action="version", version=f"fxtsym {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, mod in _modules():
        p = sub.add_parser(name, help=mod.HELP, description=mod.HELP)
        mod.configure(p)
        p.set_defaults(_run=mod.run)
    return parser


def _interrupted_exit() -> int:
    # CPython marks a KeyboardInterrupt that crossed an exec() of a string (dataclasses, SymPy's
    # lambdify) as unhandled, and would then kill the process with SIGINT at exit (status -2)
    # although it was handled here; evaluating a string resets that mark, so the status is 130.
    exec("None")
    from ..core import interrupt
    return interrupt.EXIT_STATUS


def _one_line_warnings(command: str):
    """fxtsym's own warnings (FxtWarning) as one line each on stderr, each message once."""
    import warnings
    from ..core.errors import FxtWarning
    seen = set()
    show = warnings.showwarning

    def showwarning(message, category, filename, lineno, file=None, line=None):
        if not issubclass(category, FxtWarning):
            return show(message, category, filename, lineno, file, line)
        if str(message) not in seen:
            seen.add(str(message))
            print(f"fxtsym {command}: warning: {message}", file=sys.stderr)

    warnings.simplefilter("always", FxtWarning)
    warnings.showwarning = showwarning


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "_run", None):
        parser.print_help()
        return 0
    from ..core import interrupt
    from ..core.errors import FxtError
    previous = interrupt.install()
    import warnings
    try:
        with warnings.catch_warnings():
            _one_line_warnings(args.command)
            return int(args._run(args) or 0)
    except FxtError as exc:
        print(f"fxtsym {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except interrupt.Interrupted as exc:
        print(f"fxtsym {args.command}: {exc.message}", file=sys.stderr)
        return _interrupted_exit()
    except KeyboardInterrupt:
        print(f"fxtsym {args.command}: interrupted; nothing was finished (no output file has a partial content)",
              file=sys.stderr)
        return _interrupted_exit()
    except OSError as exc:
        where = f" ({exc.filename})" if getattr(exc, "filename", None) else ""
        print(f"fxtsym {args.command}: error: {exc.strerror or exc}{where}", file=sys.stderr)
        return 1
    finally:
        if previous is not None:
            import signal
            signal.signal(signal.SIGINT, previous)

