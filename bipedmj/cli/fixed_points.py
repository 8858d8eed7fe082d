"""``bipedmj fixed-points``: every fixed point of the return map with its Floquet multipliers."""

from __future__ import annotations

import argparse
import math

from .. import legs
from .common import UsageError, add_gait, add_model, dump_json, multipliers_json, params_from

HELP = "all fixed points of the touchdown return map, with their Floquet multipliers"
DESCRIPTION = HELP + (
    ". Conservative legs (slip, segmented) keep v = v0, so their map is searched in the "
    "direction alone (181 directions, close pairs of roots between them searched at every "
    "minimum of the residual). Legs with a 2-D map (the muscle, the damped leg) are scanned "
    "on rows of touchdown speeds over --v-range (default 0.3*v0 to 2.5*v0; 12 rows per "
    "default window, so the spacing does not depend on the window's width), and every zero "
    "curve of delta' - delta the rows meet is traced across the window, the fixed points "
    "solved for along it. The output says what was searched at which resolution, how many "
    "strides failed, and reports a curve of fixed points (a multiplier 1) as one family.")


def register(sub) -> None:
    p = sub.add_parser("fixed-points", help=HELP, description=DESCRIPTION)
    add_model(p)
    add_gait(p)
    p.add_argument("--v-range", default=None, metavar="LO:HI",
                   help="legs with a 2-D map (the muscle): touchdown speeds searched (m/s), default "
                        "0.3*v0:2.5*v0")


def _v_range(text: str | None, model: str) -> tuple[float, float] | None:
    if text is None:
        return None
    if legs.get(model).map_dim == 1:
        two_d = ", ".join(leg.name for leg in legs.legs() if leg.map_dim == 2)
        raise UsageError(f"--v-range applies to legs with a 2-D map only ({two_d}); the "
                         f"{model} leg conserves energy and keeps v = v0")
    try:
        lo, hi = (float(x) for x in text.split(":"))
    except ValueError:
        raise UsageError(f"--v-range expects LO:HI (m/s), got {text!r}") from None
    if not 0 < lo < hi or not math.isfinite(hi):
        raise UsageError(f"--v-range needs 0 < LO < HI, got {text!r}")
    return lo, hi


def run(args: argparse.Namespace) -> int:
    from ..analysis.fixed_points import default_v_range, search
    from ..params import check_gait

    params = params_from(args.model, args.sets, args.preset)
    phi0 = math.radians(args.phi0)
    check_gait(args.v0, phi0)
    v_range = _v_range(args.v_range, args.model)
    two_d = legs.get(args.model).map_dim == 2
    slow = args.engine == "mujoco" or two_d
    rec = search(params, args.v0, phi0, engine=args.engine, v_range=v_range,
                 progress=slow and not args.quiet)
    doc = {
        "model": args.model, "engine": args.engine, "v0": args.v0, "phi0_deg": args.phi0,
        "params": params.cli_dict(),
        "v_range": list(v_range or default_v_range(args.v0)) if two_d else None,
        "fixed_points": [{"v": fp.v, "delta_deg": fp.delta_deg, "multipliers": multipliers_json(fp),
                          "stable": fp.stable, "refined": fp.refined} for fp in rec.points],
        "families": [{"v": list(f.v), "delta_deg": list(f.delta_deg), "n_nodes": f.n_nodes,
                      "multipliers": [[complex(z).real, complex(z).imag] for z in f.multipliers]}
                     for f in rec.families],
        "coverage": rec.coverage.as_dict(),
        "summary": rec.describe(),
        "search": {"failed_brackets": rec.failed_brackets, "unrefined": rec.unrefined,
                   "abandoned_seeds": rec.abandoned_seeds, "rejected_roots": rec.rejected_roots},
    }
    if args.json:
        print(dump_json(doc))
        return 0
    _print(args, rec)
    return 0


def _print(args: argparse.Namespace, rec) -> None:
    fps = rec.points
    print(f"{args.model} ({args.engine}) at v0 = {args.v0:g} m/s, phi0 = {args.phi0:g} deg: "
          f"{rec.describe()}")
    if fps:
        print(f"{'v (m/s)':>12}  {'delta (deg)':>12}  {'|lambda|max':>11}  stable  multipliers")
        for fp in fps:
            mags = max(abs(z) for z in fp.multipliers)
            note = "" if fp.refined else "  (coarse root: refinement failed)"
            print(f"{fp.v:12.6f}  {fp.delta_deg:12.6f}  {mags:11.6f}  {str(fp.stable):>6}  "
                  f"{_multipliers(fp.multipliers)}{note}")
    for f in rec.families:
        print(f"family of fixed points (a multiplier 1): v {f.v[0]:.6g}-{f.v[1]:.6g} m/s, "
              f"delta {f.delta_deg[0]:.6g}-{f.delta_deg[1]:.6g} deg, {f.n_nodes} nodes; "
              f"multipliers at its middle {_multipliers(f.multipliers)}")


def _multipliers(zs) -> str:
    return ", ".join(f"{complex(z).real:.6g}" if abs(complex(z).imag) < 1e-12
                     else f"{complex(z).real:.5g}{complex(z).imag:+.5g}j" for z in zs)
