"""``bipedmj tune muscle``: the optimisation the paper calls for (activation parameters and
the CE's touchdown operating point), resumable, parallel."""

from __future__ import annotations

import argparse
import os

from .common import UsageError, add_set, add_workers, check_workers, dump_json, params_from

HELP = "search the muscle's activation parameters for the largest stable region (resumable)"
#: the physiological limits' defaults (body weights; reasons in --help)
TOUCHDOWN_BW, PEAK_BW = 0.5, 4.0


def limits_of(args: argparse.Namespace):
    """The search's physiological limits from the options (None: none)."""
    from ..tune.objective import Limits

    td = args.max_touchdown_bw if args.max_touchdown_bw is not None else (
        TOUCHDOWN_BW if args.physiological else None)
    peak = args.max_peak_bw if args.max_peak_bw is not None else (
        PEAK_BW if args.physiological else None)
    for name, v in (("--max-touchdown-bw", td), ("--max-peak-bw", peak)):
        if v is not None and not (v == v and 0 < v < 100):
            raise UsageError(f"{name} must lie in (0, 100) body weights, got {v:g}")
    return None if td is None and peak is None else Limits(td, peak)


def _at_bound(best, base, limits) -> list[str]:
    """The searched parameters whose best value lies within 1e-3 of its range from a bound
    (the STIM0 bound lowered under a touchdown-force limit included)."""
    from ..tune.search import limited_bounds
    from ..tune.space import NAMES

    out = []
    for name, (lo, hi) in zip(NAMES, limited_bounds(base, limits)):
        x = getattr(best, name)
        if min(x - lo, hi - x) <= 1e-3 * (hi - lo):
            out.append(name)
    return out


def register(sub) -> None:
    from ..tune import OBJECTIVES

    p = sub.add_parser("tune", help=HELP, description=HELP)
    p.add_argument("model", choices=["muscle"], metavar="MODEL", help="muscle (the only one "
                   "with activation parameters)")
    p.add_argument("--objective", choices=list(OBJECTIVES), default="area",
                   help="; ".join(f"{k}: {v}" for k, v in OBJECTIVES.items()))
    p.add_argument("--budget", type=int, default=200,
                   help="evaluations (coarse Fig. 5 grids of 808 runs each), default 200")
    p.add_argument("--seed", type=int, default=0, help="seed of the search (default 0)")
    p.add_argument("--out", default="tune-muscle", help="output directory (default tune-muscle)")
    p.add_argument("--force", action="store_true",
                   help="start afresh in an --out that holds a search with other settings")
    g = p.add_argument_group("physiological limits (default: none)")
    g.add_argument("--physiological", action="store_true",
                   help=f"apply both limits at their defaults: the leg force at touchdown <= "
                        f"{TOUCHDOWN_BW:g} BW (a runner's vertical GRF rises from about zero), "
                        f"each counted orbit's vertical GRF peak <= {PEAK_BW:g} BW (a third "
                        f"above the ~3 BW of human running at 4.5 m/s, Cavanagh & Lafortune "
                        f"1980)")
    g.add_argument("--max-touchdown-bw", type=float, default=None, metavar="BW",
                   help="the leg force at the instant of touchdown at most BW body weights")
    g.add_argument("--max-peak-bw", type=float, default=None, metavar="BW",
                   help="count only orbits whose vertical GRF peaks at most BW body weights")
    add_set(p)
    add_workers(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> int:
    from ..tune.search import tune
    from ..tune.space import NAMES

    check_workers(args.workers)
    if args.budget < 1:
        raise UsageError(f"--budget must be >= 1, got {args.budget}")
    base = params_from(args.model, args.sets, args.preset)
    res = tune(args.objective, budget=args.budget, seed=args.seed, out=args.out,
               workers=args.workers or os.cpu_count() or 1, scheduler=args.scheduler,
               base=base, progress=not (args.no_progress or args.quiet or args.json),
               force=args.force, limits=limits_of(args))
    best = res.best_params(base)
    lim = limits_of(args)
    edge = _at_bound(best, base, lim)
    doc = {"objective": res.objective, "limits": lim.as_dict() if lim else None,
           "value": res.best.score(res.objective),
           "default_value": res.default.score(res.objective),
           "params": {n: getattr(best, n) for n in NAMES}, "best": res.best.as_dict(),
           "default": res.default.as_dict(), "evaluations": res.evaluations, "files": res.files,
           # parameters of the best set at the search's bound: the optimum may lie beyond it
           "at_bound": edge}
    if args.json:
        print(dump_json(doc))
    else:
        print(f"best {res.objective} = {doc['value']:g} (default {doc['default_value']:g}) "
              f"after {res.evaluations} evaluations")
        print("  " + ", ".join(f"{n} = {v:.4g}" + (" (the search's bound)" if n in edge else "")
                               for n, v in doc["params"].items()))
        if edge:
            print(f"  {', '.join(edge)} at the search's bound: the best set there is a bound "
                  f"of the search, not an optimum inside it")
        for f in res.files.values():
            print(f)
    return 0
