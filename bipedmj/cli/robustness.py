"""``bipedmj robustness``: the largest step down and up a gait survives (the paper's future
work: "the robustness of the models against single perturbations (i.e. obstacles)")."""

from __future__ import annotations

import argparse
import math

from ..params import TIME_SPAN
from .common import add_gait, add_model, dump_json, multipliers_json, params_from

HELP = "largest step down / up (or obstacle) survived from the stable orbit at (v0, phi0)"
DESCRIPTION = HELP + (
    ". Before the next touchdown the ground changes by h: for good (--kind step) or for that "
    "touchdown only (--kind obstacle). The gait survives if it keeps running for --time s. "
    "Scanned in 1 cm increments to the first failure, then bisected to 1 mm. In the MuJoCo "
    "engine the terrain really has the step.")


def register(sub) -> None:
    p = sub.add_parser("robustness", help=HELP, description=DESCRIPTION)
    add_model(p)
    add_gait(p)
    p.add_argument("--kind", choices=["step", "obstacle"], default="step",
                   help="a permanent change of ground level (default) or one touchdown only")
    p.add_argument("--time", type=float, default=TIME_SPAN,
                   help="time span the gait must survive (s), default 100")


def run(args: argparse.Namespace) -> int:
    from ..analysis.robustness import MAX_HEIGHT, height_text, robustness

    params = params_from(args.model, args.sets, args.preset)
    r = robustness(params, args.v0, math.radians(args.phi0), kind=args.kind,
                   engine=args.engine, time=args.time)
    doc = {"model": args.model, "engine": args.engine, "kind": args.kind, "v0": args.v0,
           "phi0_deg": args.phi0, "params": params.cli_dict(),
           "orbit": {"v": r.orbit.v, "delta_deg": r.orbit.delta_deg,
                     "multipliers": multipliers_json(r.orbit)},
           "max_step_down_m": r.max_step_down, "max_step_up_m": r.max_step_up,
           # a result at the scan's limit (MAX_HEIGHT) is a lower bound, not a measurement
           "max_step_down_at_limit": r.down_at_limit, "max_step_up_at_limit": r.up_at_limit,
           "scan_limit_m": MAX_HEIGHT,
           "probes": [{"h_m": h, "outcome": name} for h, name in r.probes]}
    if args.json:
        print(dump_json(doc))
        return 0
    print(f"{args.model} ({args.engine}) on its orbit at v0 = {args.v0:g} m/s, phi0 = "
          f"{args.phi0:g} deg (v = {r.orbit.v:.4g} m/s, delta = {r.orbit.delta_deg:.4g} deg), "
          f"{args.kind}:")
    print(f"  largest step down survived: {height_text(r.max_step_down)}")
    print(f"  largest step up survived:   {height_text(r.max_step_up)}")
    return 0
