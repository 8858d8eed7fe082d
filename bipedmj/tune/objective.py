"""One tuning candidate: the muscle's coarse Fig. 5 grid (v0 x phi0, 100 s runs) and the
scores a search can maximise. Pure functions of the parameters: deterministic, so a resumed
search replays the same candidates.

The muscle's stable bands are narrow in phi0 (about 1 deg), so the grid is coarse in v0 and
fine in phi0. Like the paper's Fig. 5(e, f), the area counts runs that end on a periodic
orbit (stable: converged) or next to one after the 100 s (a survivor within 1 % of a fixed
point of the map: analysis.metrics.is_near_orbit). The fastest stable orbit counts both kinds
of stable orbit: those a run converged to, and Floquet-stable fixed points a survivor ends
next to (multipliers of 0.99x: real, stable gaits that 100 s do not resolve to 1e-8).
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass

import numpy as np

from ..analysis.metrics import is_accelerated, is_near_orbit
from ..legs.muscle import MuscleParams
from ..params import TIME_SPAN
from ..section import Outcome
from ..sweep.point import evaluate_point
from . import OBJECTIVES  # noqa: F401 (re-exported: the scores by name)

#: the grid the scores are taken on: the paper's Fig. 5 speeds (1-12 m/s) in 1.5 m/s steps;
#: leg angles 0-25 deg in 0.25 deg steps, since the muscle's bands are about 1 deg wide and
#: lie at 6-13 deg (a first search on 1 deg steps over 0-45 deg found none beyond 15 deg)
GRID_V0 = tuple(float(v) for v in np.arange(1.0, 12.1, 1.5))
GRID_PHI0 = tuple(float(p) for p in np.arange(0.0, 25.01, 0.25))
#: two runs reach the same orbit if their steady touchdown states agree this closely
SAME_ORBIT = 1e-4
#: version of the scores: a search log written under other definitions is not resumed
SCORES_VERSION = 2


@dataclass(frozen=True)
class Candidate:
    """The scores of one parameter set on the grid."""

    area: float          # m/s x deg: cells stable or next to a periodic orbit at 100 s
    stable_area: float   # m/s x deg: cells whose run converged to a period-1 orbit
    vmax: float          # m/s: fastest Floquet-stable orbit reached (0: none)
    vmax_lambda: float   # max |multiplier| of that orbit (nan: none)
    vmax_converged: float  # m/s: fastest orbit a run converged to (0: none)
    vmax_near: float     # m/s: fastest last touchdown of a survivor next to an orbit
    basin: float         # m/s: most initial speeds at one phi0 reaching one orbit x dv
    n_periodic: int
    n_near: int
    n_running: int
    n_accelerated: int
    seconds: float

    def score(self, objective: str) -> float:
        return float(getattr(self, objective))

    def as_dict(self) -> dict:
        return asdict(self)


def run_grid(params: MuscleParams, v0=GRID_V0, phi0=GRID_PHI0, span: float = TIME_SPAN):
    """Arrays over the grid (v0 x phi0) of the sweep variables outcome, v_td, delta_td_deg,
    v_last, step_last."""
    names = ("outcome", "v_td", "delta_td_deg", "v_last", "orbit_distance", "orbit_v",
             "orbit_delta_deg", "orbit_stable")
    out = {k: np.zeros((len(v0), len(phi0))) for k in names}
    for i, v in enumerate(v0):
        for j, phi in enumerate(phi0):
            row = evaluate_point(params, v, phi, delta0=0.0, time=span, engine="reference")
            for k in names:
                out[k][i, j] = row[k]
    return out


def widest_basin(periodic: np.ndarray, v_td: np.ndarray, d_td: np.ndarray) -> int:
    """Most grid points of one phi0 column that converge to the same orbit."""
    best = 0
    for j in range(periodic.shape[1]):
        rows = np.flatnonzero(periodic[:, j])
        for i in rows:
            same = [k for k in rows if abs(v_td[k, j] - v_td[i, j]) <= SAME_ORBIT * v_td[i, j]
                    and abs(d_td[k, j] - d_td[i, j]) <= np.degrees(SAME_ORBIT)]
            best = max(best, len(same))
    return best


def fastest_stable_orbit(params: MuscleParams, g: dict, phi0, stable, near
                         ) -> tuple[float, float]:
    """(v, max |multiplier|) of the fastest Floquet-stable orbit on the grid: one a run
    converged to (its steady touchdown state) or one a survivor ends next to (the fixed point
    found from its last touchdown, if stable); (0, nan) if there is none."""
    from ..analysis.fixed_points import nearest_fixed_point

    v = np.where(stable, g["v_td"], 0.0)
    d = g["delta_td_deg"]
    orbit = near & (g["orbit_stable"] == 1) & (g["orbit_v"] > v)
    v = np.where(orbit, g["orbit_v"], v)
    d = np.where(orbit, g["orbit_delta_deg"], d)
    if not (v > 0).any():
        return 0.0, math.nan
    i, j = np.unravel_index(int(np.argmax(v)), v.shape)
    fp = nearest_fixed_point(params, math.radians(phi0[j]), float(v[i, j]),
                             math.radians(float(d[i, j])))
    lam = max(abs(m) for m in fp.multipliers) if fp is not None else math.nan
    return float(v[i, j]), float(lam)


def evaluate(params: MuscleParams, v0=GRID_V0, phi0=GRID_PHI0, span: float = TIME_SPAN
             ) -> Candidate:
    t = time.perf_counter()
    g = run_grid(params, v0, phi0, span)
    stable = g["outcome"] == int(Outcome.PERIODIC)
    running = g["outcome"] == int(Outcome.RUNNING)
    near = is_near_orbit(running, g["orbit_distance"])
    vmax, lam = fastest_stable_orbit(params, g, phi0, stable, near)
    cell = (v0[1] - v0[0] if len(v0) > 1 else 1.0) * (phi0[1] - phi0[0] if len(phi0) > 1 else 1.0)
    return Candidate(
        area=float((stable | near).sum() * cell),
        stable_area=float(stable.sum() * cell),
        vmax=vmax, vmax_lambda=lam,
        vmax_converged=float(g["v_td"][stable].max()) if stable.any() else 0.0,
        vmax_near=float(g["v_last"][near].max()) if near.any() else 0.0,
        basin=float(widest_basin(stable, g["v_td"], g["delta_td_deg"])
                    * (v0[1] - v0[0] if len(v0) > 1 else 1.0)),
        n_periodic=int(stable.sum()), n_near=int(near.sum()), n_running=int(running.sum()),
        n_accelerated=int(is_accelerated(stable, g["v_td"], np.asarray(v0)[:, None]).sum()),
        seconds=time.perf_counter() - t)
