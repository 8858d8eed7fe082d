"""Command line: parses arguments and calls the library; nothing else lives here."""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Sequence
from typing import Any

from . import __version__
from .params import MODELS, ModelParams


class UsageError(Exception):
    """Bad input on the command line: reported in one line with exit status 2."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str) -> None:  # one line, no usage dump
        raise UsageError(message)


def _kv(text: str) -> tuple[str, str]:
    if "=" not in text:
        raise argparse.ArgumentTypeError(f"--set expects NAME=VALUE, got {text!r}")
    k, v = text.split("=", 1)
    return k.strip(), v.strip()


def _params(model: str, sets: list[tuple[str, str]] | None) -> ModelParams:
    cls = MODELS[model]
    values = dict(sets or [])
    return cls.from_cli(values)


def _add_model(p: argparse.ArgumentParser) -> None:
    p.add_argument("model", choices=list(MODELS), metavar="MODEL",
                   help="one of: " + ", ".join(MODELS))


def _add_gait(p: argparse.ArgumentParser, delta: bool = False) -> None:
    p.add_argument("--v0", type=float, required=True, help="touchdown speed (m/s)")
    p.add_argument("--phi0", type=float, required=True,
                   help="leg angle to the vertical at touchdown (deg)")
    if delta:
        p.add_argument("--delta0", type=float, default=0.0,
                       help="initial touchdown velocity direction below horizontal (deg), default 0")
    p.add_argument("--set", dest="sets", type=_kv, action="append", metavar="NAME=VALUE",
                   help="override a model parameter (see `bipedmj params MODEL`); repeatable")
    p.add_argument("--engine", choices=["reference", "mujoco"], default="reference",
                   help="reference ODE (default) or the MuJoCo engine")
    p.add_argument("--json", action="store_true", help="print one JSON object")


def build_parser() -> argparse.ArgumentParser:
    ap = _Parser(prog="bipedmj",
                 description="Planar point-mass running models (SLIP, passive segmented leg, "
                             "muscle-driven segmented leg): return maps, periodic orbits, stability.")
    ap.add_argument("--version", action="version", version=f"bipedmj {__version__}")
    sub = ap.add_subparsers(dest="command", required=True, parser_class=_Parser)

    p = sub.add_parser("params", help="list a model's parameters, units, defaults and sources")
    _add_model(p)
    p.add_argument("--json", action="store_true")

    p = sub.add_parser("fixed-points", help="all fixed points of the touchdown return map")
    _add_model(p)
    _add_gait(p)

    p = sub.add_parser("simulate", help="iterate the return map from a touchdown state")
    _add_model(p)
    _add_gait(p, delta=True)
    g = p.add_mutually_exclusive_group()
    g.add_argument("--time", type=float, default=None, help="time span (s), default 100")
    g.add_argument("--strides", type=int, default=None, help="number of strides")

    from . import cli_more  # sweep, figure, reproduce, render
    cli_more.add_commands(sub)
    return ap


def _jsonable(x: Any) -> Any:
    if isinstance(x, float) and not math.isfinite(x):
        return None
    return x


def _multipliers(fp) -> list[Any]:
    out = []
    for z in fp.multipliers:
        z = complex(z)
        out.append(z.real if abs(z.imag) < 1e-12 else {"re": z.real, "im": z.imag, "abs": abs(z)})
    return out


def cmd_params(args: argparse.Namespace) -> int:
    rows = MODELS[args.model].describe()
    if args.json:
        print(json.dumps({"model": args.model, "params": rows}, indent=2))
        return 0
    w = max(len(r["name"]) for r in rows)
    print(f"{'name':<{w}}  {'default':>12}  {'unit':<8}  description [source]")
    for r in rows:
        print(f"{r['name']:<{w}}  {r['default']:>12.6g}  {r['unit']:<8}  {r['doc']} [{r['source']}]")
    return 0


def cmd_fixed_points(args: argparse.Namespace) -> int:
    from .params import check_gait
    from .poincare import fixed_points

    params = _params(args.model, args.sets)
    phi0 = math.radians(args.phi0)
    check_gait(args.v0, phi0)
    fps = fixed_points(params, args.v0, phi0, engine=args.engine)
    doc = {
        "model": args.model, "engine": args.engine, "v0": args.v0, "phi0_deg": args.phi0,
        "params": params.cli_dict(),
        "fixed_points": [{"v": fp.v, "delta_deg": fp.delta_deg, "multipliers": _multipliers(fp),
                          "stable": fp.stable} for fp in fps],
    }
    if args.json:
        print(json.dumps(doc, indent=2))
        return 0
    print(f"{args.model} ({args.engine}) at v0 = {args.v0:g} m/s, phi0 = {args.phi0:g} deg: "
          f"{len(fps)} fixed point(s)")
    if fps:
        print(f"{'v (m/s)':>12}  {'delta (deg)':>12}  {'|lambda|max':>11}  stable  multipliers")
        for fp in fps:
            mags = max(abs(z) for z in fp.multipliers)
            ms = ", ".join(f"{complex(z).real:.6g}" if abs(complex(z).imag) < 1e-12
                           else f"{complex(z).real:.5g}{complex(z).imag:+.5g}j" for z in fp.multipliers)
            print(f"{fp.v:12.6f}  {fp.delta_deg:12.6f}  {mags:11.6f}  {str(fp.stable):>6}  {ms}")
    return 0


def cmd_simulate(args: argparse.Namespace) -> int:
    from .params import check_gait
    from .poincare import simulate

    params = _params(args.model, args.sets)
    phi0, delta0 = math.radians(args.phi0), math.radians(args.delta0)
    check_gait(args.v0, phi0, delta0)
    time = 100.0 if args.time is None else args.time
    res = simulate(params, args.v0, phi0, delta0=delta0, time=time, strides=args.strides,
                   engine=args.engine)
    steady = res.steady
    doc = {
        "model": args.model, "engine": res.engine, "outcome": res.outcome.name,
        "strides": res.strides, "time": res.time,
        "touchdowns": [{"t": float(t), "v": _jsonable(float(v)), "delta_deg": math.degrees(d)}
                       for t, v, d in res.touchdowns],
        "steady": None if steady is None else {"v": steady[0], "delta_deg": math.degrees(steady[1])},
        "period": res.period,
    }
    if args.json:
        print(json.dumps(doc, indent=2))
        return 0
    print(f"{args.model} ({res.engine}): {res.outcome.name} after {res.strides} strides, "
          f"{res.time:.3f} s" + (f", period {res.period}" if res.period > 1 else ""))
    if steady is not None:
        print(f"steady touchdown: v = {steady[0]:.9g} m/s, delta = {math.degrees(steady[1]):.9g} deg")
    rows = res.touchdowns
    show = list(range(min(len(rows), 8))) + list(range(max(8, len(rows) - 3), len(rows)))
    print(f"{'stride':>6}  {'t (s)':>10}  {'v (m/s)':>12}  {'delta (deg)':>12}")
    last = -1
    for i in show:
        if i != last + 1:
            print(f"{'...':>6}")
        t, v, d = rows[i]
        print(f"{i:6d}  {t:10.4f}  {v:12.8f}  {math.degrees(d):12.8f}")
        last = i
    return 0


COMMANDS = {"params": cmd_params, "fixed-points": cmd_fixed_points, "simulate": cmd_simulate}


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        from . import cli_more

        handler = COMMANDS.get(args.command) or cli_more.COMMANDS[args.command]
        return handler(args)
    except UsageError as e:
        print(f"bipedmj: error: {e}", file=sys.stderr)
        return 2
    except ValueError as e:
        print(f"bipedmj: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("bipedmj: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
