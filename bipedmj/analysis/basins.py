"""Basins of attraction: the touchdown states from which forward iteration reaches an orbit.

Floquet multipliers say how fast a gait returns after an infinitesimal disturbance; the basin
says from how far. For the conservative legs the map lives on the energy level of the orbit
(v = v*), so the basin is a set of directions delta; the muscle's map is 2-D, so its basin is
a set of (v, delta). A start is attracted if its run converges to the orbit, or, for the
slowly contracting muscle orbits, survives the time span next to it (within NEAR_ORBIT).
"""

from __future__ import annotations

import math

import numpy as np

from ..convergence import NEAR_ORBIT, distance
from ..params import TIME_SPAN, ModelParams
from ..section import Outcome
from .fixed_points import FixedPoint, is_conservative
from .iterate import simulate

#: the directions a basin is looked for in (rad): the descending section [0, 89.5] deg
DELTA_MAX = math.radians(89.5)
#: the muscle's basin window in speed, relative to the orbit's
V_WINDOW = (0.5, 1.5)


def attracted(params: ModelParams, phi0: float, orbit, v: float, delta: float, *,
              engine: str = "reference", time: float = TIME_SPAN) -> bool:
    """Does the run from the touchdown state (v, delta) reach ``orbit`` (v, delta)?"""
    res = simulate(params, v, phi0, delta0=delta, time=time, engine=engine)
    if res.outcome is Outcome.PERIODIC:
        vs, ds = res.steady
        return distance(orbit.v, orbit.delta, vs, ds) <= 1e-6
    if res.outcome is Outcome.RUNNING:
        td = res.touchdowns[-1]
        return distance(orbit.v, orbit.delta, float(td[1]), float(td[2])) <= NEAR_ORBIT
    return False


def basin_1d(params: ModelParams, phi0: float, orbit, *, n_delta: int = 91,
             engine: str = "reference", time: float = TIME_SPAN):
    """(directions [rad], attracted mask, size [deg]) on the orbit's energy level."""
    deltas = np.linspace(0.0, DELTA_MAX, n_delta)
    mask = np.array([attracted(params, phi0, orbit, orbit.v, d, engine=engine, time=time)
                     for d in deltas])
    return deltas, mask, float(mask.sum() * math.degrees(DELTA_MAX) / (n_delta - 1))


def basin_2d(params: ModelParams, phi0: float, orbit, *, n_v: int = 21, n_delta: int = 46,
             engine: str = "reference", time: float = TIME_SPAN):
    """(speeds [m/s], directions [rad], attracted mask (v x delta), size [m/s x deg])."""
    vs = orbit.v * np.linspace(*V_WINDOW, n_v)
    deltas = np.linspace(0.0, DELTA_MAX, n_delta)
    mask = np.array([[attracted(params, phi0, orbit, v, d, engine=engine, time=time)
                      for d in deltas] for v in vs])
    cell = (vs[1] - vs[0]) * math.degrees(deltas[1] - deltas[0])
    return vs, deltas, mask, float(mask.sum() * cell)


def basin_dataset(params: ModelParams, v0: float, phi0: float, orbit: FixedPoint, *,
                  engine: str = "reference", time: float = TIME_SPAN, n_delta: int | None = None,
                  n_v: int = 21):
    """The basin of ``orbit`` as an xarray Dataset (attrs: model, orbit, size)."""
    import xarray as xr

    attrs = {"model": params.model, "engine": engine, "v0": v0, "phi0_deg": math.degrees(phi0),
             "orbit_v": orbit.v, "orbit_delta_deg": orbit.delta_deg, "time_span_s": time,
             "orbit_max_abs_multiplier": max(abs(z) for z in orbit.multipliers),
             "near_orbit": NEAR_ORBIT}
    if is_conservative(params):
        d, mask, size = basin_1d(params, phi0, orbit, n_delta=n_delta or 91, engine=engine,
                                 time=time)
        return xr.Dataset({"attracted": (("delta_deg",), mask.astype("i1"))},
                          coords={"delta_deg": np.degrees(d)},
                          attrs={**attrs, "basin_size": size, "basin_units": "deg"})
    v, d, mask, size = basin_2d(params, phi0, orbit, n_v=n_v, n_delta=n_delta or 46,
                                engine=engine, time=time)
    # attracted starts on the window's first or last speed: the basin goes on beyond the
    # scan, so its size is a lower bound (the 1-D basin's window is the whole section)
    bound = int(bool(mask[0].any() or mask[-1].any()))
    return xr.Dataset({"attracted": (("v", "delta_deg"), mask.astype("i1"))},
                      coords={"v": v, "delta_deg": np.degrees(d)},
                      attrs={**attrs, "basin_size": size, "basin_units": "m/s x deg",
                             "basin_size_is_bound": bound})
