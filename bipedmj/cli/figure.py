"""``bipedmj figure``: render a figure from saved sweep files."""

from __future__ import annotations

import argparse

#: every figure of bipedmj.figures.FIGURES (named here so that --help imports no plotting)
NAMES = ("fig3", "fig4", "fig5", "multipliers", "sensitivity", "mass", "engines", "nu",
         "robustness", "basins", "grf", "bifurcation")
HELP = "render a figure from saved sweep data"


def register(sub) -> None:
    p = sub.add_parser("figure", help=HELP, description=HELP)
    p.add_argument("name", metavar="NAME", help=", ".join(NAMES))
    p.add_argument("--data", action="append", default=None, metavar="PATH",
                   help="sweep file(s), or a directory of them; fig5 takes one sweep per model "
                        "(slip/segmented/muscle) and refuses two of one model; basins takes "
                        "the basin files of reproduce (DIR/data/basin-MODEL.nc)")
    p.add_argument("--boundaries", action="store_true",
                   help="fig5: draw the stability boundaries by continuation: the passive "
                        "legs' flip and fold curves in (v0, phi0), the muscle's branch of "
                        "orbits with its bifurcations")
    p.add_argument("--out", required=True,
                   help="image file (.png, .pdf, .svg, ...; no extension: .png is added)")


def run(args: argparse.Namespace) -> int:
    from ..errors import InputError

    if args.name not in NAMES:
        raise InputError(f"unknown figure {args.name!r}; choose one of {', '.join(NAMES)}")
    from ..figures import make_figure

    # make_figure refuses a bad output before reading any data; it returns the file written
    if args.boundaries and args.name != "fig5":
        raise InputError("--boundaries is an option of fig5")
    options = {"boundaries": True} if args.boundaries else None
    print(make_figure(args.name, args.data or [], args.out, options=options))
    return 0
