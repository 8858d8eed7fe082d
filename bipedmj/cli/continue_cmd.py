"""``bipedmj continue``: a branch of fixed points followed in the leg angle or a leg parameter,
with its folds, flips and branch points."""

from __future__ import annotations

import argparse
import math
import os
from pathlib import Path

from .common import (
    UsageError,
    add_engine,
    add_model,
    add_set,
    dump_json,
    multiplier_list,
    params_from,
)

HELP = "follow a branch of fixed points in phi0 or a leg parameter; folds, flips, branch points"
DESCRIPTION = HELP + (
    ". From the stable fixed point at --from V0,PHI0 (the first one if none is stable), the "
    "branch is followed by pseudo-arclength continuation on the map of --engine within "
    "--range LO:HI (phi0: degrees, default PHI0 +-15 deg inside [0.5, 60]; a leg parameter: "
    "its unit in `bipedmj params MODEL`, default +-50 % of its value). Conservative legs "
    "(slip, segmented, a 1-D map) take --param phi0 or any leg parameter; legs with a 2-D "
    "map (muscle, damped) take --param phi0, continued in (phi0, ln v, delta) with folds, "
    "flips and Neimark-Sacker points located. The stable stretches are quoted between the "
    "located bifurcations that end them, not between sampled branch points.")

#: default phi0 range: PHI0 -+ this (deg), inside [PHI0_MIN, PHI0_MAX]
PHI0_SPAN, PHI0_MIN, PHI0_MAX = 15.0, 0.5, 60.0
#: default leg-parameter range: its value -+ this fraction of it
PARAM_SPAN = 0.5


def register(sub) -> None:
    p = sub.add_parser("continue", help=HELP, description=DESCRIPTION)
    add_model(p)
    p.add_argument("--from", dest="start", required=True, metavar="V0,PHI0",
                   help="touchdown speed (m/s) and leg angle (deg) of the start")
    p.add_argument("--param", required=True, metavar="NAME",
                   help="phi0 (deg) or a leg parameter as `bipedmj params MODEL` names it")
    p.add_argument("--range", dest="range", default=None, metavar="LO:HI",
                   help="the parameter's interval, in the units of --param")
    add_set(p)
    add_engine(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--out", default=None, metavar="FILE",
                   help="also write the JSON document to FILE")
    p.add_argument("--force", action="store_true", help="overwrite an existing --out")


def _finite(text: str) -> float:
    value = float(text)
    if not math.isfinite(value):
        raise ValueError(text)
    return value


def _start(text: str) -> tuple[float, float]:
    try:
        v0, phi0 = (_finite(x) for x in text.split(","))
    except ValueError:
        raise UsageError(f"--from expects V0,PHI0 (m/s, deg), got {text!r}") from None
    return v0, phi0


def _range(text: str) -> tuple[float, float]:
    try:
        lo, hi = (_finite(x) for x in text.split(":"))
    except ValueError:
        raise UsageError(f"--range expects LO:HI (two finite numbers), got {text!r}") from None
    if not lo < hi:
        raise UsageError(f"--range needs LO < HI, got {text!r}")
    return lo, hi


def _field(cls, name: str) -> tuple[str, bool]:
    """The dataclass field behind a CLI parameter name and whether it is in degrees."""
    if name == "phi0":
        return "phi0", True
    names = [r["name"] for r in cls.describe()]
    if name not in names:
        raise UsageError(f"--param {name}: unknown parameter for model {cls.model}; choose "
                         f"phi0 or one of {', '.join(names)}")
    deg = name.endswith("_deg")
    return (name[:-4] if deg else name), deg


def _check_out(out: str | None, force: bool) -> Path | None:
    if out is None:
        return None
    path = Path(out)
    if path.exists() and not force:
        raise UsageError(f"--out {out}: the file exists (use --force to overwrite it)")
    if path.is_dir():
        raise UsageError(f"--out {out}: is a directory")
    if not path.parent.resolve().is_dir():
        from ..files import missing_folder

        raise UsageError(f"--out {out}: {missing_folder(path.parent)}")
    return path


def _write(path: Path, text: str) -> None:
    """Write under a temporary name in the same directory, then rename (atomic)."""
    from ..files import temp_beside

    try:
        tmp = temp_beside(path.parent.resolve() / path.name)
    except OSError as e:
        raise UsageError(f"--out {path}: cannot write there ({e.strerror})") from None
    try:
        with open(tmp, "w") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def _pick(points):
    """The stable fixed point, else the first; None if there is none."""
    if not points:
        return None
    return next((fp for fp in points if fp.stable), points[0])


def _bounds(args: argparse.Namespace, field: str, params, phi0_deg: float
            ) -> tuple[float, float, float]:
    """The parameter's start value and range in CLI units (deg where the CLI takes deg)."""
    if field == "phi0":
        p0_cli = phi0_deg
        default = (max(PHI0_MIN, phi0_deg - PHI0_SPAN), min(PHI0_MAX, phi0_deg + PHI0_SPAN))
    else:
        p0_cli = params.cli_dict()[args.param]
        default = (p0_cli - PARAM_SPAN * abs(p0_cli), p0_cli + PARAM_SPAN * abs(p0_cli))
    if args.range is not None:
        lo_cli, hi_cli = _range(args.range)
    else:
        lo_cli, hi_cli = default
        if not lo_cli < hi_cli:
            raise UsageError(f"--param {args.param}: no default range around {p0_cli:g}; "
                             f"give --range LO:HI")
    if not lo_cli <= p0_cli <= hi_cli:
        raise UsageError(f"the start {args.param} = {p0_cli:g} lies outside the range "
                         f"[{lo_cli:g}, {hi_cli:g}]")
    return p0_cli, lo_cli, hi_cli


def run(args: argparse.Namespace) -> int:
    from .. import legs
    from ..analysis.continuation import continue_fixed_points
    from ..analysis.fixed_points import search
    from ..params import check_gait

    if legs.get(args.model).map_dim != 1:
        if args.param != "phi0":
            raise UsageError(f"continue: the {args.model} leg's map is 2-D (speed and "
                             "direction); its continuation covers --param phi0 only")
        return _run_2d(args)
    v0, phi0_deg = _start(args.start)
    field, deg = _field(legs.get(args.model).params, args.param)
    params = params_from(args.model, args.sets, args.preset)
    phi0 = math.radians(phi0_deg)
    check_gait(v0, phi0)

    p0_cli, lo_cli, hi_cli = _bounds(args, field, params, phi0_deg)
    out = _check_out(args.out, args.force)

    to_lib = math.radians if deg else float
    to_cli = math.degrees if deg else float
    fp = _pick(search(params, v0, phi0).points)
    if fp is None:
        raise UsageError(f"no fixed point at --from {args.start} (v0 = {v0:g} m/s, phi0 = "
                         f"{phi0_deg:g} deg): nothing to continue")
    branch = continue_fixed_points(
        params, v0, start=(to_lib(p0_cli), fp.delta), lo=to_lib(lo_cli), hi=to_lib(hi_cli),
        param=field, phi0=None if field == "phi0" else phi0, engine=args.engine)

    key = args.param
    classes = _flip_classes(params, branch.bifurcations,
                            ([p.param for p in branch.points], [p.stable for p in branch.points]),
                            (field, None if field == "phi0" else phi0, to_cli), args.engine)
    doc = {
        "model": args.model, "engine": args.engine, "param": key,
        "params": params.cli_dict(),
        "branch": [{key: to_cli(p.param), "v": p.v, "delta_deg": p.delta_deg,
                    "multipliers": [p.multiplier], "stable": p.stable} for p in branch.points],
        "bifurcations": [{"type": b.type, "param_value": to_cli(b.param_value), "v": b.v,
                          "delta_deg": math.degrees(b.delta), "multipliers": [b.multiplier],
                          "residual": b.residual, **classes.get(i, {})}
                         for i, b in enumerate(branch.bifurcations)],
    }
    text = dump_json(doc)
    if out is not None:
        _write(out, text + "\n")
    if args.json:
        print(text)
        return 0
    _print_text(args, branch, v0, phi0_deg, fp, to_cli, field, classes)
    return 0


def _flip_classes(params, bifs, points, how, engine, two_d: bool = False) -> dict[int, dict]:
    """{index: {"class": ...}} of the flips among ``bifs`` (analysis.flips; the reference
    map): ``points`` = (parameter values, stable flags) of the branch, ``how`` = (the
    parameter's field, the fixed phi0 or None, its conversion to the command line's unit)."""
    from ..analysis.flips import classify_flip, flip_record, unstable_side
    from ..errors import InputError

    if engine != "reference":
        return {}
    field, phi0, to_cli = how
    out = {}
    for i, b in enumerate(bifs):
        if b.type != "flip":
            continue
        at = b.phi0 if two_d else b.param_value
        try:
            fc = classify_flip(params, b.v, b.delta, at, param=field, phi0=phi0,
                               unstable_side=unstable_side(*points, at), two_d=two_d)
        except InputError as e:
            out[i] = {"class": {"kind": "unclassified", "why": str(e)}}
            continue
        out[i] = {"class": {**flip_record(fc), "checked_at": to_cli(fc.param_past)}}
    return out


def _run_2d(args: argparse.Namespace) -> int:
    """A 2-D map (the muscle) continued in phi0 (bipedmj.analysis.continuation2d) from the
    stable fixed point at --from V0,PHI0."""
    from ..analysis.continuation2d import continue_2d
    from ..analysis.fixed_points import search
    from ..params import check_gait

    v0, phi0_deg = _start(args.start)
    params = params_from(args.model, args.sets, args.preset)
    check_gait(v0, math.radians(phi0_deg))
    _, lo, hi = _bounds(args, "phi0", params, phi0_deg)
    out = _check_out(args.out, args.force)
    fp = _pick(search(params, v0, math.radians(phi0_deg), engine=args.engine).points)
    if fp is None:
        raise UsageError(f"no fixed point at --from {args.start} (v0 = {v0:g} m/s, phi0 = "
                         f"{phi0_deg:g} deg): nothing to continue")
    pts, bifs = continue_2d(params, math.radians(phi0_deg), fp.v, fp.delta,
                            lo=math.radians(lo), hi=math.radians(hi), engine=args.engine)
    classes = _flip_classes(params, bifs, ([p.phi0 for p in pts], [p.stable for p in pts]),
                            ("phi0", None, math.degrees), args.engine, two_d=True)
    doc = {"model": args.model, "engine": args.engine, "param": "phi0",
           "params": params.cli_dict(),
           "branch": [{"phi0": math.degrees(p.phi0), "v": p.v, "delta_deg": math.degrees(p.delta),
                       "multipliers": multiplier_list(p.multipliers), "stable": p.stable} for p in pts],
           "bifurcations": [{"type": b.type, "param_value": math.degrees(b.phi0), "v": b.v,
                             "delta_deg": math.degrees(b.delta),
                             "multipliers": multiplier_list(b.multipliers), "residual": b.residual,
                             **classes.get(i, {})}
                            for i, b in enumerate(bifs)]}
    text = dump_json(doc)
    if out is not None:
        _write(out, text + "\n")
    if args.json:
        print(text)
        return 0
    print(f"{args.model} ({args.engine}): branch in phi0 from the fixed point v = {fp.v:.6f} "
          f"m/s, delta = {fp.delta_deg:.6f} deg at {phi0_deg:g} deg")
    for i, b in enumerate(bifs):
        kind = classes.get(i, {}).get("class", {}).get("kind", "")
        print(f"{b.type:<15} phi0 {math.degrees(b.phi0):12.6f} deg  v {b.v:10.6f} m/s  delta "
              f"{math.degrees(b.delta):10.6f} deg  |lambda| "
              f"{', '.join(f'{abs(z):.6f}' for z in b.multipliers)}  residual {b.residual:.2g}"
              f"  {kind}".rstrip())
    _print_stable_2d(pts, bifs)
    return 0


def _print_stable_2d(pts, bifs) -> None:
    """The stable stretches in phi0 between their located ends, and the fastest stable
    orbit, a located end included (the flip that ends a band is its fastest orbit)."""
    ends = [(math.degrees(b.phi0), b.type, b.v) for b in bifs]
    stretches = _located_stretches([math.degrees(p.phi0) for p in pts],
                                   [p.stable for p in pts], ends,
                                   [math.degrees(p.delta) for p in pts],
                                   [math.degrees(b.delta) for b in bifs])
    if not stretches:
        print("stable: nowhere on the branch")
        return
    for lo, hi in stretches:
        print(f"stable: phi0 {_end(lo)} to {_end(hi)} deg")
    cands = [(p.v, math.degrees(p.phi0), "a branch point") for p in pts if p.stable]
    cands += [(e[2], e[0], f"the located {e[1]}") for lo, hi in stretches for e in (lo, hi)
              if e[1] != "branch point"]
    v, phi, what = max(cands)
    print(f"fastest stable orbit: {v:.6f} m/s at phi0 {phi:.6g} deg ({what})")


def _end(e) -> str:
    return f"{e[0]:.6g} ({'the branch point' if e[1] == 'branch point' else 'located ' + e[1]})"


def _located_stretches(values, stable, ends, deltas, end_deltas):
    """The stable runs along a branch (parameter ``values`` in order, ``stable`` flags,
    ``deltas`` the points' directions, deg), each end replaced by the located bifurcation
    (value, type, v; at direction ``end_deltas``) next to the step from it to the unstable
    neighbour beyond it, if one lies there (within that step's length of its middle, in
    (parameter, delta): a fold lies beyond both points in the parameter); else the branch
    point itself (value, "branch point", None): the branch's or the range's end, or a change
    not located."""
    pts = list(zip(values, deltas))
    marks = [(e, (e[0], d)) for e, d in zip(ends, end_deltas)]
    out, i, n = [], 0, len(values)
    while i < n:
        if not stable[i]:
            i += 1
            continue
        j = i
        while j + 1 < n and stable[j + 1]:
            j += 1
        out.append((_locate(pts, marks, i, i - 1), _locate(pts, marks, j, j + 1)))
        i = j + 1
    return out


def _locate(pts, marks, k, beyond):
    if 0 <= beyond < len(pts):
        (a0, a1), (b0, b1) = pts[k], pts[beyond]
        mid, step = ((a0 + b0) / 2, (a1 + b1) / 2), math.hypot(a0 - b0, a1 - b1)
        near = [(math.hypot(x - mid[0], y - mid[1]), e) for e, (x, y) in marks]
        near = [(d, e) for d, e in near if d <= step]
        if near:
            return min(near, key=lambda t: t[0])[1]
    return (pts[k][0], "branch point", None)


def _print_text(args, branch, v0, phi0_deg, fp, to_cli, field, classes) -> None:
    unit = "deg" if field == "phi0" or args.param.endswith("_deg") else ""
    u = f" {unit}" if unit else ""
    held = "" if field == "phi0" else f", phi0 = {phi0_deg:g} deg"
    print(f"{args.model} (reference) at v = {v0:g} m/s{held}: branch in {args.param} from the "
          f"{'stable' if fp.stable else 'unstable'} fixed point delta = {fp.delta_deg:.6f} deg")
    bifs = branch.bifurcations
    if bifs:
        print(f"{'type':<12}  {args.param + u:>16}  {'delta (deg)':>12}  {'multiplier':>11}  "
              f"residual  class")
        for i, b in enumerate(bifs):
            c = classes.get(i, {}).get("class", {})
            kind = c.get("kind", "") + ("" if c.get("confirmed", True) else " (not confirmed)")
            print(f"{b.type:<12}  {to_cli(b.param_value):16.6f}  {math.degrees(b.delta):12.6f}  "
                  f"{b.multiplier:11.6f}  {b.residual:.2g}  {kind}")
    else:
        print("no fold, flip or branch point on the branch")
    if branch.unlocated:
        print(f"{branch.unlocated} stability change(s) between branch points could not be "
              f"located")
    pts = branch.points
    ps = [to_cli(p.param) for p in pts]
    ds = [p.delta_deg for p in pts]
    print(f"branch: {len(pts)} points, {args.param} {min(ps):.6g} to {max(ps):.6g}{u}, delta "
          f"{min(ds):.6g} to {max(ds):.6g} deg; ends: {branch.ends[0]}; {branch.ends[1]}")
    ends = [(to_cli(b.param_value), b.type, None) for b in bifs]
    stretches = _located_stretches([to_cli(p.param) for p in pts], [p.stable for p in pts], ends,
                                   [p.delta_deg for p in pts],
                                   [math.degrees(b.delta) for b in bifs])
    if stretches:
        for a, b in stretches:
            lo, hi = sorted((a, b))
            print(f"stable: {args.param} {_end(lo)} to {_end(hi)}{u}")
    else:
        print("stable: nowhere on the branch")
