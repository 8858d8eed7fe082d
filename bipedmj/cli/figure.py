"""``bipedmj figure``: render a figure from saved sweep files."""

from __future__ import annotations

import argparse

NAMES = ("fig3", "fig4", "fig5", "multipliers", "sensitivity", "mass", "engines")
HELP = "render a figure from saved sweep data"


def register(sub) -> None:
    p = sub.add_parser("figure", help=HELP, description=HELP)
    p.add_argument("name", metavar="NAME", help=", ".join(NAMES))
    p.add_argument("--data", action="append", default=None, metavar="PATH",
                   help="sweep file(s), or a directory of them; fig5 takes one sweep per model "
                        "(slip/segmented/muscle) and refuses two of one model")
    p.add_argument("--out", required=True, help="image file (.png, .pdf, .svg)")


def run(args: argparse.Namespace) -> int:
    from ..errors import InputError
    from ..figures import make_figure

    if args.name not in NAMES:
        raise InputError(f"unknown figure {args.name!r}; choose one of {', '.join(NAMES)}")
    make_figure(args.name, args.data or [], args.out)
    print(args.out)
    return 0
