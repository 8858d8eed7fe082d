"""The command line: builds the parser, runs one command, turns errors into exit statuses.

Each command lives in its own module (``register(subparsers)`` and ``run(args)``) and imports
the scientific stack only inside ``run``, so ``--help`` and ``--version`` stay fast.

Exit statuses: 0 success; 1 with one line on stderr: the run was stopped by its environment
(a worker that kept dying, a full disk, a lost scheduler; :class:`~bipedmj.errors.RunError`);
2 bad input (one line on stderr naming what was typed); 1 also for a write the environment
refused (a full or read-only disk, a name too long: one line); 130 interrupted (Ctrl-C); 141 the
reader of stdout went away (``bipedmj ... | head``: a quiet stop, as Unix tools end on
SIGPIPE); 143 terminated (SIGTERM). Anything else is a bug and ends with its traceback
(status 1). A sweep's checkpoints survive 1, 130 and 143.

``-v``/``-q`` are accepted before the command and after it (``bipedmj sweep ... -q``).
"""

from __future__ import annotations

import argparse
import errno
import logging
import os
import signal
import sys
from collections.abc import Sequence

from .. import __version__
from ..errors import InputError, RunError
from . import (
    continue_cmd,
    figure,
    fixed_points,
    params_cmd,
    render,
    reproduce,
    robustness,
    simulate,
    sweep,
    tune,
    view,
)
from .common import Parser, UsageError

#: command name -> module with register() and run()
COMMANDS = {"params": params_cmd, "fixed-points": fixed_points, "simulate": simulate,
            "sweep": sweep, "figure": figure, "reproduce": reproduce, "render": render,
            "tune": tune, "robustness": robustness, "continue": continue_cmd,
            "view": view}


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread so a run stops as cleanly as on Ctrl-C."""


def _add_verbosity(p: argparse.ArgumentParser, *, sub: bool) -> None:
    """-v/-q on the top-level parser (``dest`` verbose, quiet) or on a command's (``dest``
    sub_verbose, sub_quiet, absent unless given: merged by :func:`_verbosity`)."""
    dv, dq = ("sub_verbose", "sub_quiet") if sub else ("verbose", "quiet")
    g = p.add_mutually_exclusive_group()
    g.add_argument("-v", "--verbose", dest=dv, action="count",
                   default=argparse.SUPPRESS if sub else 0,
                   help="more diagnostics on stderr (-vv: debug)")
    g.add_argument("-q", "--quiet", dest=dq, action="store_true",
                   default=argparse.SUPPRESS if sub else False,
                   help="errors only on stderr, no progress bars")


def build_parser() -> Parser:
    ap = Parser(prog="bipedmj",
                description="Planar point-mass running models (SLIP, passive segmented leg, "
                            "muscle-driven segmented leg): return maps, periodic orbits, stability.")
    ap.add_argument("--version", action="version", version=f"bipedmj {__version__}")
    _add_verbosity(ap, sub=False)
    sub = ap.add_subparsers(dest="command", required=True, parser_class=Parser)
    for module in COMMANDS.values():
        module.register(sub)
    for p in sub.choices.values():
        _add_verbosity(p, sub=True)
    return ap


def _verbosity(args: argparse.Namespace) -> None:
    """Merge -v/-q given after the command into ``args.verbose``/``args.quiet``; -q and -v
    exclude each other wherever they stand."""
    extra = vars(args)
    args.verbose += extra.pop("sub_verbose", 0)
    args.quiet = bool(args.quiet or extra.pop("sub_quiet", False))
    if args.quiet and args.verbose:
        raise UsageError("argument -q/--quiet: not allowed with argument -v/--verbose")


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


def _stdout_gone() -> bool:
    """Is stdout a pipe whose reader has closed it? (POLLERR on the write end; where poll
    can't tell, a BrokenPipeError that reached main is taken to be stdout's.)"""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):
        return True
    import select

    if not hasattr(select, "poll"):
        return True
    poller = select.poll()
    poller.register(fd, 0)
    return any(ev & (select.POLLERR | select.POLLHUP) for _, ev in poller.poll(0))


def _silence_stdout() -> None:
    """Point stdout at /dev/null so that the interpreter's flush at exit does not fail on
    the closed pipe again ("Exception ignored ... BrokenPipeError")."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    try:
        os.dup2(devnull, fd)
    finally:
        os.close(devnull)


#: write failures of the environment (a full or read-only disk, a quota, a name too long for
#: the file system, an I/O error): one line and exit 1, as a sweep's full disk
WRITE_ERRNOS = frozenset(getattr(errno, n) for n in (
    "ENOSPC", "EDQUOT", "EROFS", "EIO", "ENAMETOOLONG", "EFBIG", "EACCES", "EPERM", "EBADF")
    if hasattr(errno, n))


def _streams() -> bool:
    """Make stdout and stderr unable to fail on a character their encoding lacks (an ASCII
    locale, PYTHONIOENCODING=ascii): backslash escapes instead of a traceback after the
    work is done. False if stdout is closed (``>&-``)."""
    for stream in (sys.stdout, sys.stderr):
        if stream is not None and hasattr(stream, "reconfigure"):
            stream.reconfigure(errors="backslashreplace")
    return sys.stdout is not None


def main(argv: Sequence[str] | None = None) -> int:
    if not _streams():
        print("bipedmj: error: standard output is closed; nothing was run", file=sys.stderr)
        return 1
    previous = signal.signal(signal.SIGTERM, _on_sigterm)
    try:
        args = build_parser().parse_args(argv)
        _verbosity(args)
        _logging(args.verbose, args.quiet)
        code = COMMANDS[args.command].run(args)
        sys.stdout.flush()  # a closed pipe is found here, not in the interpreter's exit
        return code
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
    except BrokenPipeError:
        if not _stdout_gone():
            raise  # some other pipe (a bug or a dead worker's): its traceback
        _silence_stdout()
        return 128 + signal.SIGPIPE
    except OSError as e:
        if e.errno not in WRITE_ERRNOS:
            raise  # not the environment's: a bug, with its traceback
        where = f": {e.filename}" if e.filename else " (standard output)" if e.errno in (
            errno.ENOSPC, errno.EBADF, errno.EIO) else ""
        print(f"bipedmj: error: {e.strerror}{where}", file=sys.stderr)
        _silence_stdout()
        return 1
    finally:
        signal.signal(signal.SIGTERM, previous)
