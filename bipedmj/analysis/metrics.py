"""Measures of a saved sweep (an xarray Dataset written by :mod:`bipedmj.sweep`).

Outcomes are compared by name through the dataset's own ``outcome_names`` table, never by
raw codes. "Stable" at a grid point means the paper's criterion: forward iteration converged
to a period-1 orbit (outcome PERIODIC).
"""

from __future__ import annotations

import json
import math

import numpy as np


def outcome_names(ds) -> dict[int, str]:
    """Outcome name by code, from the dataset's attributes."""
    return {int(k): v for k, v in json.loads(ds.attrs["outcome_names"]).items()}


def outcome_mask(ds, *names: str) -> np.ndarray:
    """Boolean array over the grid: the outcome is one of ``names``."""
    table = outcome_names(ds)
    unknown = set(names) - set(table.values())
    if unknown:
        raise ValueError(f"unknown outcome name(s) {sorted(unknown)}; the dataset has "
                         f"{sorted(table.values())}")
    codes = [k for k, v in table.items() if v in names]
    return np.isin(ds["outcome"].values, codes)


def periodic(ds) -> np.ndarray:
    """Grid points whose run converged to a stable period-1 orbit (the paper's "stable")."""
    return outcome_mask(ds, "PERIODIC")


def surviving(ds) -> np.ndarray:
    """Grid points whose run lasted the whole time span (PERIODIC or RUNNING)."""
    return outcome_mask(ds, "PERIODIC", "RUNNING")


#: a stable point's start was "accelerated towards a periodic solution" (paper, Sect. 3) if
#: its orbit is this much faster than its initial speed
ACCELERATED = 1.05


def is_near_orbit(running: np.ndarray, orbit_distance: np.ndarray) -> np.ndarray:
    """Runs that survived the time span next to a periodic orbit without converging: RUNNING,
    and the last touchdown within NEAR_ORBIT of the fixed point found from it (paper
    Fig. 5(f))."""
    from ..convergence import NEAR_ORBIT

    return running & (np.nan_to_num(orbit_distance, nan=np.inf) < NEAR_ORBIT)


def is_accelerated(stable: np.ndarray, v_td: np.ndarray, v0: np.ndarray) -> np.ndarray:
    """Stable runs whose orbit is faster than their start by ACCELERATED (v0 broadcast)."""
    return stable & (v_td > ACCELERATED * v0)


def near_orbit(ds) -> np.ndarray:
    """:func:`is_near_orbit` over a sweep's grid (none in files without ``step_last``)."""
    if "orbit_distance" not in ds:
        return np.zeros(ds["outcome"].shape, dtype=bool)
    return is_near_orbit(outcome_mask(ds, "RUNNING"), ds["orbit_distance"].values)


def accelerated(ds) -> np.ndarray:
    """:func:`is_accelerated` over a sweep's grid."""
    v0 = ds.v0.values.reshape((-1,) + (1,) * (ds["v_td"].ndim - 1))
    return is_accelerated(periodic(ds), ds["v_td"].values, v0)


def outcome_counts(ds) -> str:
    """"PERIODIC 12, STUMBLED 30, ..." for the whole dataset."""
    names = outcome_names(ds)
    codes, counts = np.unique(ds["outcome"].values, return_counts=True)
    return ", ".join(f"{names.get(int(c), c)} {n}" for c, n in zip(codes, counts))


def grid_spacing(ds) -> tuple[float, float]:
    """(dv0 [m/s], dphi0 [deg]) of the grid; 1 along an axis of one point."""
    dv = float(np.diff(ds.v0.values).mean()) if ds.sizes["v0"] > 1 else 1.0
    dp = float(np.diff(ds.phi0_deg.values).mean()) if ds.sizes["phi0_deg"] > 1 else 1.0
    return dv, dp


def single_grid(ds):
    """A (v0, phi0) grid: the middle mass of a mass sweep."""
    if "mass" in ds.dims:
        ds = ds.isel(mass=ds.sizes["mass"] // 2)
    return ds


def stable_area(ds) -> float:
    """Area of the stable region in the (v0, phi0) plane (m/s x deg): stable cells x cell area
    (the middle mass of a mass sweep)."""
    ds = single_grid(ds)
    dv, dp = grid_spacing(ds)
    return float(periodic(ds).sum()) * dv * dp


def stable_area_per_mass(ds) -> np.ndarray:
    """Stable area (m/s x deg) at every mass of a mass sweep."""
    dv, dp = grid_spacing(ds)
    return periodic(ds).sum(axis=(0, 1)) * dv * dp


def v_td_deviation(ds) -> tuple[int, float]:
    """(stable points, max |v_TD - v0| / v0 over them): eq. (16) for conservative legs."""
    st = periodic(ds)
    if not st.any():
        return 0, math.nan
    v0 = np.broadcast_to(ds.v0.values[:, None], st.shape)
    return int(st.sum()), float(np.max(np.abs(ds.v_td.values[st] - v0[st]) / v0[st]))


def stable_speed_range(ds) -> tuple[float, float]:
    """(slowest, fastest) initial speed v0 (m/s) with a stable grid point; NaN if none."""
    rows = np.flatnonzero(periodic(single_grid(ds)).any(axis=1))
    if not len(rows):
        return math.nan, math.nan
    return float(ds.v0.values[rows[0]]), float(ds.v0.values[rows[-1]])


def band(ds, v0: float) -> dict:
    """Stable phi0 values at one speed: width (deg, points x spacing), range, pieces."""
    row = ds.sel(v0=v0)
    st = periodic(row)
    phi = row.phi0_deg.values
    dphi = float(np.diff(phi).mean())
    if not st.any():
        return {"width": 0.0, "lo": math.nan, "hi": math.nan, "pieces": 0, "dphi": dphi}
    pieces = int(np.sum(np.diff(np.concatenate([[0], st.astype(int), [0]])) == 1))
    return {"width": float(st.sum()) * dphi, "lo": float(phi[st].min()),
            "hi": float(phi[st].max()), "pieces": pieces, "dphi": dphi}


def stable_multiplier(ds) -> np.ndarray:
    """Per grid point: the smallest max|lambda| over its stable fixed points (NaN if none)."""
    st = ds["fp_stable"].values == 1
    mag = np.where(st, ds["fp_mult_abs"].values, np.nan)
    with np.errstate(all="ignore"):
        out = np.nanmin(np.where(np.isnan(mag), np.inf, mag), axis=-1)
    out[~np.isfinite(out)] = np.nan
    return out
