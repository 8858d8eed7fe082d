"""``bipedmj simulate``: iterate the return map from a touchdown state and classify the run."""

from __future__ import annotations

import argparse
import math

from ..params import TIME_SPAN
from .common import UsageError, add_gait, add_model, dump_json, jsonable, params_from

HELP = "iterate the return map from a touchdown state (100 s or --strides)"


def register(sub) -> None:
    p = sub.add_parser("simulate", help=HELP, description=HELP)
    add_model(p)
    add_gait(p, delta=True)
    g = p.add_mutually_exclusive_group()
    g.add_argument("--time", type=float, default=None, help="time span (s), default 100")
    g.add_argument("--strides", type=int, default=None, help="number of strides")
    p.add_argument("--controller", choices=("lqr", "deadbeat"), default=None,
                   help="run under a stride-to-stride controller of STIM0 (the muscle leg), "
                        "designed by this method on the touchdown map's linearisation about "
                        "the fixed point next to the start (bipedmj.analysis.control)")
    p.add_argument("--grf", action="store_true",
                   help="the ground-reaction force of each stance, on the engine's solution "
                        "(touchdown jump, peak, impulse; with --json also the last stance's "
                        "profile)")


def stride_events(res) -> list[dict]:
    """One record per attempted stride, the failing one included."""
    from ..section import Outcome

    rows = []
    for t_td, t_lo, stance, flight, code in res.events:
        rows.append({"t_touchdown": float(t_td), "t_liftoff": jsonable(float(t_lo)),
                     "stance_time": float(stance), "flight_time": jsonable(float(flight)),
                     "outcome": Outcome(int(code)).name})
    return rows


def document(args, params, res) -> dict:
    """The JSON record of a run: its inputs, parameters and result."""
    steady = res.steady
    return {
        "model": args.model, "engine": res.engine, "v0": args.v0, "phi0_deg": args.phi0,
        "delta0_deg": args.delta0, "time_span": TIME_SPAN if args.time is None else args.time,
        "max_strides": args.strides, "params": params.cli_dict(),
        "outcome": res.outcome.name, "reason": res.reason.name,
        "strides": res.strides, "time": res.time,
        "touchdowns": [{"t": float(t), "v": jsonable(float(v)), "delta_deg": math.degrees(d)}
                       for t, v, d in res.touchdowns],
        "steady": None if steady is None else {"v": steady[0],
                                               "delta_deg": math.degrees(steady[1])},
        "period": res.period,
        "stride_events": stride_events(res),
    }


#: samples of the last stance's GRF profile in the JSON document
PROFILE_SAMPLES = 101


def grf_records(params, res, phi0, engine: str = "reference", params_at=None
                ) -> tuple[list[dict], dict | None]:
    """One GRF summary per stance that lifted off (N, BW, s from its touchdown), and the
    last one's profile: on the reference's stance solution, or at the MuJoCo engine's
    steps. ``params_at(v, delta)``: the leg of the stride from that touchdown (a
    controller's), else ``params`` for every stride."""
    from ..analysis.grf import engine_stance_grf, stance_grf

    rows, profile = [], None
    n_lifted = sum(1 for ev in res.events if math.isfinite(float(ev[1])))
    for k, (t, v, d) in enumerate(res.touchdowns[:n_lifted]):
        last = k == n_lifted - 1
        leg = params if params_at is None else params_at(float(v), float(d))
        if engine == "reference":
            g = stance_grf(leg, float(v), float(d), phi0, n=PROFILE_SAMPLES if last else 201)
        else:
            g = engine_stance_grf(leg, float(v), float(d), phi0)
        jx, jz = g.impulse()
        rows.append({"t_touchdown": float(t), "stance_time": g.stance_time,
                     "touchdown_bw": g.touchdown_bw, "peak_bw": g.peak_bw,
                     "t_peak": g.t_peak, "impulse_ns": [jx, jz]})
        if last:
            profile = {"t_touchdown": float(t), "t": g.t.tolist(), "fx_n": g.fx.tolist(),
                       "fz_n": g.fz.tolist(), "fx_bw": g.fx_bw.tolist(),
                       "fz_bw": g.fz_bw.tolist(), "weight_n": g.weight}
    return rows, profile


def _controlled(args, params, phi0, delta0, time):
    """The run under the stride-to-stride controller about the fixed point next to the start,
    the controller's record (with u at every touchdown) and the closed-loop map."""
    from ..analysis.control import ControlledMap, design
    from ..analysis.fixed_points import nearest_fixed_point
    from ..analysis.iterate import simulate_map

    fp = nearest_fixed_point(params, phi0, args.v0, delta0, engine=args.engine)
    if fp is None:
        raise UsageError(f"--controller: no fixed point next to v0 = {args.v0:g} m/s, delta0 = "
                         f"{math.degrees(delta0):g} deg at phi0 = {args.phi0:g} deg to control "
                         "about")
    c = design(params, phi0, fp.v, fp.delta, method=args.controller, engine=args.engine)
    cmap = ControlledMap(params, phi0, c, engine=args.engine)
    res = simulate_map(cmap, args.v0, delta0, time=time, strides=args.strides or 1_000_000)
    return res, {"method": args.controller, "param": c.param, "u0": c.u0,
                 "orbit": {"v": fp.v, "delta_deg": fp.delta_deg}, "gain": list(c.gain),
                 "bounds": list(c.bounds),
                 "u": [c.u(float(v), float(d)) for _, v, d in res.touchdowns]}, cmap


def run(args: argparse.Namespace) -> int:
    from ..analysis.iterate import simulate
    from ..params import check_gait

    params = params_from(args.model, args.sets, args.preset)
    phi0, delta0 = math.radians(args.phi0), math.radians(args.delta0)
    check_gait(args.v0, phi0, delta0)
    if args.time is not None and not args.time > 0:
        raise UsageError(f"--time must be > 0 s, got {args.time:g}")
    time = TIME_SPAN if args.time is None else args.time
    cmap = None
    if args.controller is not None:
        res, ctl, cmap = _controlled(args, params, phi0, delta0, time)
    else:
        res, ctl = simulate(params, args.v0, phi0, delta0=delta0, time=time,
                            strides=args.strides, engine=args.engine), None
    grf = grf_records(params, res, phi0, args.engine,
                      params_at=cmap.params_at if cmap else None) if args.grf else None
    if args.json:
        doc = document(args, params, res)
        if ctl is not None:
            doc["controller"] = ctl
        if grf is not None:
            doc["grf"], doc["grf_profile"] = grf
        print(dump_json(doc))
        return 0
    _table(args, res)
    if grf is not None and grf[0]:
        last = grf[0][-1]
        print(f"ground reaction, last stance: {last['touchdown_bw']:.3f} BW at touchdown, "
              f"peak {last['peak_bw']:.3f} BW at {last['t_peak'] * 1e3:.1f} ms of "
              f"{last['stance_time'] * 1e3:.1f} ms ({len(grf[0])} stances)")
    return 0


def _table(args, res) -> None:
    steady = res.steady
    print(f"{args.model} ({res.engine}): {res.outcome.name} ({res.reason.name}) after "
          f"{res.strides} strides, {res.time:.3f} s"
          + (f", period {res.period}" if res.period > 1 else ""))
    ev = res.events
    if len(ev) and int(ev[-1, 4]) not in (0,):  # the failing stride: when it failed
        t_td, t_lo, stance = ev[-1, :3]
        where = (f"in flight after lifting off at t = {t_lo:.4f} s" if math.isfinite(t_lo)
                 else f"in stance, {stance:.4f} s after touching down at t = {t_td:.4f} s")
        print(f"stride {len(ev)} failed {where}")
    if steady is not None:
        print(f"steady touchdown: v = {steady[0]:.9g} m/s, delta = "
              f"{math.degrees(steady[1]):.9g} deg")
    rows = res.touchdowns
    show = list(range(min(len(rows), 8))) + list(range(max(8, len(rows) - 3), len(rows)))
    print(f"{'stride':>6}  {'t (s)':>10}  {'v (m/s)':>12}  {'delta (deg)':>12}")
    last = -1
    for i in show:
        if i != last + 1:
            print(f"{'...':>6}")
        t, v, d = rows[i]
        speed = f"{v:12.8f}" if abs(v) < 1e6 else f"{v:12.6e}"  # 1e300 m/s: one column
        print(f"{i:6d}  {t:10.4f}  {speed}  {math.degrees(d):12.8f}")
        last = i
