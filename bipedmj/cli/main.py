"""The command line: builds the parser, runs one command, turns errors into exit statuses.

Each command lives in its own module (``register(subparsers)`` and ``run(args)``) and imports
the scientific stack only inside ``run``, so ``--help`` and ``--version`` stay fast.

Exit statuses: 0 success; 1 with one line on stderr: the run was stopped by its environment
(a worker that kept dying, a full disk, a lost scheduler; :class:`~bipedmj.errors.RunError`);
2 bad input (one line on stderr naming what was typed); 130 interrupted (Ctrl-C); 143
terminated (SIGTERM). Anything else is a bug and ends with its traceback (status 1). A
sweep's checkpoints survive 1, 130 and 143.
"""

from __future__ import annotations

import logging
import signal
import sys
from collections.abc import Sequence

from .. import __version__
from ..errors import InputError, RunError
from . import (
    figure,
    fixed_points,
    params_cmd,
    render,
    reproduce,
    robustness,
    simulate,
    sweep,
    tune,
)
from .common import Parser

#: command name -> module with register() and run()
COMMANDS = {"params": params_cmd, "fixed-points": fixed_points, "simulate": simulate,
            "sweep": sweep, "figure": figure, "reproduce": reproduce, "render": render,
            "tune": tune, "robustness": robustness}


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread so a run stops as cleanly as on Ctrl-C."""


def build_parser() -> Parser:
    ap = Parser(prog="bipedmj",
                description="Planar point-mass running models (SLIP, passive segmented leg, "
                            "muscle-driven segmented leg): return maps, periodic orbits, stability.")
    ap.add_argument("--version", action="version", version=f"bipedmj {__version__}")
    g = ap.add_mutually_exclusive_group()
    g.add_argument("-v", "--verbose", action="count", default=0,
                   help="more diagnostics on stderr (-vv: debug)")
    g.add_argument("-q", "--quiet", action="store_true",
                   help="errors only on stderr, no progress bars")
    sub = ap.add_subparsers(dest="command", required=True, parser_class=Parser)
    for module in COMMANDS.values():
        module.register(sub)
    return ap


def _logging(verbose: int, quiet: bool) -> None:
    level = logging.ERROR if quiet else (logging.WARNING, logging.INFO, logging.DEBUG)[min(verbose, 2)]
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(logging.Formatter("bipedmj: %(message)s"))
    root = logging.getLogger("bipedmj")
    root.handlers[:] = [handler]
    root.setLevel(level)
    root.propagate = False


def _on_sigterm(signum, frame):
    raise Terminated


def main(argv: Sequence[str] | None = None) -> int:
    previous = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        args = build_parser().parse_args(argv)
        _logging(args.verbose, args.quiet)
        return COMMANDS[args.command].run(args)
    except InputError as e:
        print(f"bipedmj: error: {e}", file=sys.stderr)
        return 2
    except RunError as e:
        print(f"bipedmj: error: {e}", file=sys.stderr)
        return 1
    except Terminated:
        print("bipedmj: terminated", file=sys.stderr)
        return 143
    except KeyboardInterrupt:
        print("bipedmj: interrupted", file=sys.stderr)
        return 130
    finally:
        signal.signal(signal.SIGTERM, previous)
