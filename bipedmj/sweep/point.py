"""One grid point of a sweep, and one chunk of them: simulate, classify, record.

A grid point's result is its forward simulation's classified outcome and reason (never an
exception); an unexpected exception is a bug and is raised as a
:class:`~bipedmj.errors.GridPointError` naming the grid point.
"""

from __future__ import annotations

import math
import traceback
from collections.abc import Sequence

import numpy as np

from ..analysis.fixed_points import FixedPointSearch, nearest_fixed_point, search
from ..analysis.iterate import simulate
from ..convergence import distance
from ..errors import GridPointError
from ..params import ModelParams
from ..section import Outcome
from .spec import SweepSpec

#: largest number of fixed points stored per grid point (the fp dimension is padded to the
#: largest number found, at most this)
MAX_FIXED_POINTS = 16
#: the muscle model's 2-D map has two multipliers, the conservative models one
N_MULT = 2

#: per-point scalar variables: name -> (dtype, fill, units, description)
POINT_VARS: dict[str, tuple[str, float, str, str]] = {
    "delta_td_deg": ("f8", 0.0, "deg", "steady-state touchdown velocity direction below the "
                     "horizontal; 0 where there is no stable periodic solution (paper, Fig. 5)"),
    "v_td": ("f8", 0.0, "m/s", "steady-state touchdown speed; 0 where there is no stable "
             "periodic solution (paper, Fig. 5)"),
    "outcome": ("i1", -1, "1", "classified outcome of the simulation, see attrs outcome_names"),
    "reason": ("i1", -1, "1", "why the simulation ended, see attrs reason_names"),
    "strides": ("i4", 0, "1", "strides simulated"),
    "sim_time": ("f8", 0.0, "s", "simulated time until convergence, failure or the time span"),
    "period": ("i1", 0, "1", "1 for a period-1 orbit, k for a detected period-k cycle, else 0"),
    "v_last": ("f8", math.nan, "m/s", "touchdown speed at the last touchdown reached"),
    "delta_last_deg": ("f8", math.nan, "deg", "touchdown direction at the last touchdown reached"),
    "step_last": ("f8", math.nan, "1", "distance max(|dv|/v, |d delta| [rad]) of the last two "
                  "touchdowns: how far the run still moved per stride when it ended"),
    "orbit_distance": ("f8", math.nan, "1", "runs that survived the time span: distance "
                       "max(|dv|/v, |d delta| [rad]) of the last touchdown from the fixed point "
                       "found from it (nan: none found, or the run ended otherwise)"),
    "orbit_v": ("f8", math.nan, "m/s", "speed of that fixed point"),
    "orbit_delta_deg": ("f8", math.nan, "deg", "direction of that fixed point"),
    "orbit_stable": ("i1", -1, "1", "1 if that fixed point is stable, 0 unstable, -1 none"),
}
#: at the stable points of sweeps run with ``robustness`` / ``basins``
EXTRA_VARS: dict[str, tuple[str, float, str, str]] = {
    "max_step_down": ("f8", math.nan, "m", "largest step down survived from the stable orbit "
                      "(analysis.robustness, kind step, the sweep's time span)"),
    "max_step_up": ("f8", math.nan, "m", "largest step up survived from the stable orbit"),
    "max_step_down_at_limit": ("i1", -1, "1", "1: max_step_down is the scan's limit "
                               "(analysis.robustness.MAX_HEIGHT), a lower bound; 0: measured; "
                               "-1: none"),
    "max_step_up_at_limit": ("i1", -1, "1", "1: max_step_up is the scan's limit, a lower "
                             "bound; 0: measured; -1: none"),
    "basin_deg": ("f8", math.nan, "deg", "conservative legs: directions delta on the orbit's "
                  "energy level from which forward iteration reaches it (46 starts in "
                  "0-89.5 deg)"),
    "grf_touchdown_bw": ("f8", math.nan, "BW", "the stable orbit's vertical ground-reaction "
                         "force at the instant of touchdown, in body weights "
                         "(analysis.grf, the reference's stance)"),
    "grf_peak_bw": ("f8", math.nan, "BW", "the stable orbit's largest vertical ground-reaction "
                    "force over its stance, in body weights"),
}
#: per-fixed-point variables (dims grid + fp [+ mult])
FP_VARS: dict[str, tuple[str, float, str, str]] = {
    "fp_v": ("f8", math.nan, "m/s", "touchdown speed of the fixed point"),
    "fp_delta_deg": ("f8", math.nan, "deg", "touchdown direction of the fixed point"),
    "fp_stable": ("i1", -1, "1", "1 stable (all |lambda| < 1), 0 unstable, -1 padding"),
    "fp_refined": ("i1", -1, "1", "1 refined on the fine map, 0 the coarse root (refinement "
                   "failed), -1 padding"),
    "fp_mult_abs": ("f8", math.nan, "1", "largest Floquet multiplier magnitude max |lambda|"),
    "fp_mult_re": ("f8", math.nan, "1", "real parts of the non-trivial Floquet multipliers"),
    "fp_mult_im": ("f8", math.nan, "1", "imaginary parts of the non-trivial Floquet multipliers"),
}
#: per-point counters of the fixed-point search (see analysis.fixed_points.FixedPointSearch)
FP_SEARCH_VARS: dict[str, tuple[str, float, str, str]] = {
    "n_fp": ("i1", 0, "1", "number of fixed points found"),
    "fp_failed_brackets": ("i2", 0, "1", "residual sign changes whose root search hit a failed "
                           "stride"),
    "fp_unrefined": ("i2", 0, "1", "roots kept unrefined (refinement on the fine map failed)"),
    "fp_abandoned_seeds": ("i2", 0, "1", "2-D Newton seeds abandoned"),
    "fp_rejected_roots": ("i2", 0, "1", "roots dropped as jumps of the map"),
    "fp_families": ("i2", 0, "1", "families of fixed points found (curves with a multiplier "
                    "1, not listed as fixed points)"),
    "fp_strides": ("i4", 0, "1", "strides the search took (its coverage)"),
    "fp_failed_strides": ("i4", 0, "1", "of them failed: equal to fp_strides, nothing could "
                          "be searched"),
}
MULT_VARS = ("fp_mult_re", "fp_mult_im")


def evaluate_point(params: ModelParams, v0: float, phi0_deg: float, *, delta0: float,
                   time: float, engine: str) -> dict[str, float]:
    """One grid point: simulate and classify (the outcome and reason of the run)."""
    res = simulate(params, v0, math.radians(phi0_deg), delta0=delta0, time=time, engine=engine)
    td = res.touchdowns
    out = {k: spec[1] for k, spec in POINT_VARS.items()}
    out.update(outcome=int(res.outcome), reason=int(res.reason), strides=res.strides,
               sim_time=res.time, period=res.period, v_last=float(td[-1, 1]),
               delta_last_deg=math.degrees(float(td[-1, 2])))
    if len(td) >= 2:
        out["step_last"] = distance(float(td[-2, 1]), float(td[-2, 2]), float(td[-1, 1]),
                                    float(td[-1, 2]))
    if res.outcome is Outcome.PERIODIC:
        v, d = res.steady
        out["v_td"], out["delta_td_deg"] = v, math.degrees(d)
    elif res.outcome is Outcome.RUNNING:
        out.update(_orbit_next_to(params, math.radians(phi0_deg), float(td[-1, 1]),
                                  float(td[-1, 2]), engine))
    return out


def _orbit_next_to(params: ModelParams, phi0: float, v: float, delta: float, engine: str
                   ) -> dict[str, float]:
    """The fixed point next to a survivor's last touchdown and its distance from it."""
    fp = nearest_fixed_point(params, phi0, v, delta, engine=engine)
    if fp is None:
        return {}
    return {"orbit_distance": distance(v, delta, fp.v, fp.delta), "orbit_v": fp.v,
            "orbit_delta_deg": fp.delta_deg, "orbit_stable": int(fp.stable)}


def evaluate_fixed_points(params: ModelParams, v0: float, phi0_deg: float, *, engine: str,
                          grid: tuple[int, int] | None = None) -> FixedPointSearch:
    kw = {} if grid is None else {"n_v": grid[0], "n_delta": grid[1]}
    rec = search(params, v0, math.radians(phi0_deg), engine=engine, **kw)
    rec.points = rec.points[:MAX_FIXED_POINTS]
    return rec


def _point(spec: SweepSpec, i: int) -> tuple[dict, FixedPointSearch | None]:
    v0, phi0_deg, mass = spec.point(i)
    params = spec.params if spec.mass is None else spec.params.with_values(mass=mass)
    row = evaluate_point(params, v0, phi0_deg, delta0=spec.delta0, time=spec.time,
                         engine=spec.engine)
    if row["outcome"] == int(Outcome.PERIODIC) and (spec.robustness or spec.basins
                                                    or spec.grf):
        row.update(_around_orbit(spec, params, v0, phi0_deg, row))
    fps = None
    if spec.fixed_points:
        fps = evaluate_fixed_points(params, v0, phi0_deg, engine=spec.engine, grid=spec.fp_grid)
    return row, fps


def _around_orbit(spec: SweepSpec, params: ModelParams, v0: float, phi0_deg: float,
                  row: dict) -> dict[str, float]:
    """Robustness and basin size of the stable orbit the point's run converged to."""
    from types import SimpleNamespace

    from ..analysis.basins import basin_1d
    from ..analysis.fixed_points import is_conservative
    from ..analysis.robustness import at_limit, largest_step

    phi0 = math.radians(phi0_deg)
    orbit = SimpleNamespace(v=row["v_td"], delta=math.radians(row["delta_td_deg"]))
    out = {}
    if spec.robustness:
        for key, sign in (("max_step_down", -1), ("max_step_up", +1)):
            out[key] = largest_step(params, phi0, orbit, sign, kind="step", engine=spec.engine,
                                    time=spec.time, probes=[])
            out[key + "_at_limit"] = int(at_limit(out[key]))
    if spec.basins and is_conservative(params):
        out["basin_deg"] = basin_1d(params, phi0, orbit, n_delta=46, engine=spec.engine,
                                    time=spec.time)[2]
    if spec.grf:
        from ..analysis.grf import stance_grf

        g = stance_grf(params, orbit.v, orbit.delta, phi0)
        out["grf_touchdown_bw"], out["grf_peak_bw"] = g.touchdown_bw, g.peak_bw
    return out


def point_variables(spec: SweepSpec) -> dict[str, tuple[str, float, str, str]]:
    """The per-point scalar variables a sweep of ``spec`` records (name -> spec)."""
    names = dict(POINT_VARS)
    if spec.robustness:
        names.update({k: EXTRA_VARS[k] for k in ("max_step_down", "max_step_up",
                                                 "max_step_down_at_limit",
                                                 "max_step_up_at_limit")})
    if spec.basins:
        names["basin_deg"] = EXTRA_VARS["basin_deg"]
    if spec.grf:
        names.update({k: EXTRA_VARS[k] for k in ("grf_touchdown_bw", "grf_peak_bw")})
    return names


def chunk_variables(spec: SweepSpec) -> set[str]:
    """Every array a finished chunk of ``spec`` holds (``index`` included)."""
    names = set(point_variables(spec)) | {"index"}
    if spec.fixed_points:
        names |= set(FP_VARS) | set(FP_SEARCH_VARS)
    return names


def run_chunk(spec: SweepSpec, indices: Sequence[int]) -> dict[str, np.ndarray]:
    """Evaluate the flat grid indices; returns arrays keyed by variable (plus ``index``).

    Raises GridPointError, naming the grid point, for any unexpected exception.
    """
    idx = np.asarray(indices, dtype=np.int64)
    out = {k: np.full(len(idx), s[1], dtype=s[0]) for k, s in point_variables(spec).items()}
    searches: list[FixedPointSearch] = []
    for j, i in enumerate(idx):
        try:
            row, fps = _point(spec, int(i))
        except Exception as e:  # a bug, never an outcome: fail loudly, naming the point
            detail = "".join(traceback.format_exception(e)).rstrip()
            raise GridPointError(f"unexpected error at {spec.describe_point(int(i))}: "
                                 f"{type(e).__name__}: {e}\n{detail}") from e
        for k, value in row.items():
            out[k][j] = value
        if fps is not None:
            searches.append(fps)
    out["index"] = idx
    if spec.fixed_points:
        out.update(_fixed_point_arrays(searches))
    return out


def _fixed_point_arrays(searches: list[FixedPointSearch]) -> dict[str, np.ndarray]:
    n = len(searches)
    nfp = max([len(r.points) for r in searches] + [1])
    fp = {k: np.full((n, nfp) + ((N_MULT,) if k in MULT_VARS else ()), s[1], dtype=s[0])
          for k, s in FP_VARS.items()}
    for j, rec in enumerate(searches):
        for q, p in enumerate(rec.points):
            fp["fp_v"][j, q] = p.v
            fp["fp_delta_deg"][j, q] = p.delta_deg
            fp["fp_stable"][j, q] = int(p.stable)
            fp["fp_refined"][j, q] = int(p.refined)
            mult = [complex(z) for z in p.multipliers][:N_MULT]
            fp["fp_mult_abs"][j, q] = max(abs(z) for z in mult) if mult else math.nan
            for r, z in enumerate(mult):
                fp["fp_mult_re"][j, q, r] = z.real
                fp["fp_mult_im"][j, q, r] = z.imag
    counts = {"n_fp": [len(r.points) for r in searches],
              "fp_failed_brackets": [r.failed_brackets for r in searches],
              "fp_unrefined": [r.unrefined for r in searches],
              "fp_abandoned_seeds": [r.abandoned_seeds for r in searches],
              "fp_rejected_roots": [r.rejected_roots for r in searches],
              "fp_families": [len(r.families) for r in searches],
              "fp_strides": [r.coverage.strides if r.coverage else 0 for r in searches],
              "fp_failed_strides": [r.coverage.failed_strides if r.coverage else 0
                                    for r in searches]}
    for k, values in counts.items():
        fp[k] = np.array(values, dtype=FP_SEARCH_VARS[k][0])
    return fp
