"""``bipedmj reproduce``: run the paper's studies, draw the figures, write REPRODUCTION.md."""

from __future__ import annotations

import argparse

from .common import add_engine, add_workers, check_workers

HELP = "run the paper's studies and write REPRODUCTION.md with every figure"
DEFAULT_OUT = "reproduction"


def register(sub) -> None:
    p = sub.add_parser("reproduce", help=HELP, description=HELP)
    p.add_argument("--quick", action="store_true",
                   help="coarse grids and short muscle runs (about 30 s on 2 cores)")
    p.add_argument("--out", default=DEFAULT_OUT,
                   help=f"output directory (default ./{DEFAULT_OUT}/); datasets go to OUT/data")
    add_engine(p)
    add_workers(p)
    p.add_argument("--force", action="store_true",
                   help="replace an existing report (datasets whose sweep key matches are reused)")


def run(args: argparse.Namespace) -> int:
    from ..reproduce import reproduce

    check_workers(args.workers)
    result = reproduce(args.out, quick=args.quick, workers=args.workers,
                       scheduler=args.scheduler, force=args.force, progress=not args.quiet,
                       engine=args.engine)
    width = max(len(c) for c, _, _ in result.verdicts)
    for claim, _, verdict in result.verdicts:
        print(f"{claim:<{width}}  {verdict}")
    print(f"{result.path} ({result.wall:.0f} s)")
    return 0
