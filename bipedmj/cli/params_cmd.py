"""``bipedmj params MODEL``: a model's parameters, units, defaults, sources and presets."""

from __future__ import annotations

import argparse
import math

from .. import legs
from ..legs import preset_values
from .common import add_model, dump_json, params_from

HELP = "list a model's parameters, units, defaults, sources and named presets"


def register(sub) -> None:
    p = sub.add_parser("params", help=HELP, description=HELP)
    add_model(p)
    p.add_argument("--preset", default=None, metavar="NAME",
                   help="show the values of a named preset instead of the defaults")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def _derived(params) -> dict[str, float]:
    """Values of the derived (nan-default) parameters as this parameter set resolves them."""
    out = {}
    if hasattr(params, "reference_knee_angle"):
        out["knee_ref_angle_deg"] = math.degrees(params.reference_knee_angle)
    return out


def _shortest(x: float) -> str:
    """The shortest text that reads back as exactly ``x`` (a printed value reproduces)."""
    text = repr(float(x))
    return text[:-2] if text.endswith(".0") else text


def run(args: argparse.Namespace) -> int:
    cls = legs.get(args.model).params
    params = params_from(args.model, None, args.preset)
    values = params.cli_dict()
    derived = _derived(params)
    rows = cls.describe()
    preset = ({cls.cli_name(k) for k in preset_values(args.model, args.preset)}
              if args.preset else set())
    for r in rows:
        r["value"] = values[r["name"]]
        if r["name"] in derived and not math.isfinite(r["value"]):
            r["value"], r["derived"] = derived[r["name"]], True
        if r["name"] in preset:  # the preset's value, not the default's source
            r["source"] = f"preset {args.preset}"
    presets = {name: {"description": desc, "values": cls().with_values(**vals).cli_dict()}
               for name, (desc, vals) in legs.get(args.model).presets.items()}
    if args.json:
        print(dump_json({"model": args.model, "preset": args.preset, "params": rows,
                         "presets": presets}))
        return 0
    w = max(len(r["name"]) for r in rows)
    head = "value" if args.preset else "default"
    texts = [_shortest(r["value"]) + ("*" if r.get("derived") else "") for r in rows]
    wv = max([12] + [len(t) for t in texts])
    print(f"{'name':<{w}}  {head:>{wv}}  {'unit':<8}  description [source]")
    for r, value in zip(rows, texts):
        print(f"{r['name']:<{w}}  {value:>{wv}}  {r['unit']:<8}  {r['doc']} [{r['source']}]")
    if any(r.get("derived") for r in rows):
        print("* derived from the other parameters (give a value to fix it)")
    if presets:
        print("\npresets (--preset NAME):")
        for name, p in presets.items():
            print(f"  {name:<22} {p['description']}")
    return 0
