"""Commands ``sweep``, ``figure`` and ``reproduce``: parse arguments, call the library."""

from __future__ import annotations

import argparse
import os
import shlex
import sys

from .cli import _add_model, _kv, _params


def register(sub) -> None:
    p = sub.add_parser("sweep", help="parameter study over v0 x phi0 [x mass] (paper Fig. 5)")
    _add_model(p)
    p.add_argument("--v0", required=True, metavar="START:STOP:N",
                   help="touchdown speeds (m/s), N evenly spaced values START..STOP")
    p.add_argument("--phi0", required=True, metavar="START:STOP:N",
                   help="leg angles to the vertical (deg), in [0, 90)")
    p.add_argument("--mass", metavar="START:STOP:N", default=None,
                   help="body masses (kg); adds a mass dimension")
    p.add_argument("--delta0", type=float, default=0.0,
                   help="initial touchdown velocity direction below horizontal (deg), default 0")
    p.add_argument("--time", type=float, default=100.0, help="time span per point (s), default 100")
    p.add_argument("--engine", choices=["reference", "mujoco"], default="reference")
    p.add_argument("--fixed-points", action="store_true",
                   help="also record every fixed point and its Floquet multipliers")
    p.add_argument("--set", dest="sets", type=_kv, action="append", metavar="NAME=VALUE",
                   help="override a model parameter (see `bipedmj params MODEL`); repeatable")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--workers", type=int, default=None,
                   help="local worker processes (default: all cores)")
    g.add_argument("--scheduler", default=None, metavar="ADDRESS|local",
                   help="run on a Dask cluster (tcp://HOST:PORT) or a new LocalCluster (local)")
    p.add_argument("--out", default=None, help="output netCDF file (default MODEL-sweep.nc)")
    p.add_argument("--force", action="store_true", help="overwrite a finished output")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")

    p = sub.add_parser("figure", help="render a figure from saved sweep data")
    p.add_argument("name", metavar="NAME",
                   help="fig3, fig4, fig5, multipliers, sensitivity, mass")
    p.add_argument("--data", action="append", default=None, metavar="PATH",
                   help="sweep file(s) or a directory of them (fig5: slip/segmented/muscle)")
    p.add_argument("--out", required=True, help="image file (.png, .pdf, .svg)")

    p = sub.add_parser("reproduce", help="run the paper's studies and write REPRODUCTION.md")
    p.add_argument("--quick", action="store_true", help="coarse grids, short runs (< 3 min)")
    p.add_argument("--out", default="renders", help="output directory (default renders/)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--workers", type=int, default=None)
    g.add_argument("--scheduler", default=None, metavar="ADDRESS|local")
    p.add_argument("--force", action="store_true", help="recompute sweeps that exist")


def cmd_sweep(args: argparse.Namespace) -> int:
    from .sweep import run_sweep, spec_from_args

    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    params = _params(args.model, args.sets)
    spec = spec_from_args(args.model, params, v0=args.v0, phi0=args.phi0, mass=args.mass,
                          delta0_deg=args.delta0, time=args.time, engine=args.engine,
                          fixed_points=args.fixed_points)
    out = args.out or f"{args.model}-sweep.nc"
    command = shlex.join(["bipedmj"] + sys.argv[1:]) if sys.argv else None
    run_sweep(spec, out, workers=args.workers, scheduler=args.scheduler, force=args.force,
              progress=not args.no_progress, command=command)
    print(out)
    return 0


def cmd_figure(args: argparse.Namespace) -> int:
    from .figures import FIGURES, make_figure

    if args.name not in FIGURES:
        raise ValueError(f"unknown figure {args.name!r}; choose one of {', '.join(FIGURES)}")
    make_figure(args.name, args.data or [], args.out)
    print(args.out)
    return 0


def cmd_reproduce(args: argparse.Namespace) -> int:
    from .reproduce import reproduce

    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers must be >= 1, got {args.workers}")
    if not os.path.isdir(args.out):
        os.makedirs(args.out)
    path = reproduce(args.out, quick=args.quick, workers=args.workers,
                     scheduler=args.scheduler, force=args.force)
    print(path)
    return 0


COMMANDS = {"sweep": cmd_sweep, "figure": cmd_figure, "reproduce": cmd_reproduce}
