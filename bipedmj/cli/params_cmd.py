"""``bipedmj params MODEL``: a model's parameters, units, defaults and sources."""

from __future__ import annotations

import argparse
import json

from ..params import MODELS
from .common import add_model

HELP = "list a model's parameters, units, defaults and sources"


def register(sub) -> None:
    p = sub.add_parser("params", help=HELP, description=HELP)
    add_model(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")


def run(args: argparse.Namespace) -> int:
    rows = MODELS[args.model].describe()
    if args.json:
        print(json.dumps({"model": args.model, "params": rows}, indent=2))
        return 0
    w = max(len(r["name"]) for r in rows)
    print(f"{'name':<{w}}  {'default':>12}  {'unit':<8}  description [source]")
    for r in rows:
        print(f"{r['name']:<{w}}  {r['default']:>12.6g}  {r['unit']:<8}  {r['doc']} [{r['source']}]")
    return 0
