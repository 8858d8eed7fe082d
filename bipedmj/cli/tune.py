"""``bipedmj tune muscle``: the optimisation the paper calls for (activation parameters and
the CE's touchdown operating point), resumable, parallel."""

from __future__ import annotations

import argparse
import os

from .common import UsageError, add_set, add_workers, check_workers, dump_json, params_from

HELP = "search the muscle's activation parameters for the largest stable region (resumable)"


def register(sub) -> None:
    from ..tune import OBJECTIVES

    p = sub.add_parser("tune", help=HELP, description=HELP)
    p.add_argument("model", choices=["muscle"], metavar="MODEL", help="muscle (the only one "
                   "with activation parameters)")
    p.add_argument("--objective", choices=list(OBJECTIVES), default="area",
                   help="; ".join(f"{k}: {v}" for k, v in OBJECTIVES.items()))
    p.add_argument("--budget", type=int, default=200,
                   help="evaluations (coarse Fig. 5 grids of 120 runs each), default 200")
    p.add_argument("--seed", type=int, default=0, help="seed of the search (default 0)")
    p.add_argument("--out", default="tune-muscle", help="output directory (default tune-muscle)")
    p.add_argument("--force", action="store_true",
                   help="start afresh in an --out that holds a search with other settings")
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
               force=args.force)
    best = res.best_params(base)
    doc = {"objective": res.objective, "value": res.best.score(res.objective),
           "default_value": res.default.score(res.objective),
           "params": {n: getattr(best, n) for n in NAMES}, "best": res.best.as_dict(),
           "default": res.default.as_dict(), "evaluations": res.evaluations, "files": res.files}
    if args.json:
        print(dump_json(doc))
    else:
        print(f"best {res.objective} = {doc['value']:g} (default {doc['default_value']:g}) "
              f"after {res.evaluations} evaluations")
        print("  " + ", ".join(f"{n} = {v:.4g}" for n, v in doc["params"].items()))
        for f in res.files.values():
            print(f)
    return 0
