"""The edges of the stable region in the (v0, phi0) plane, located by continuation rather
than read off a grid (the conservative legs).

At a touchdown speed v (the energy level) the stable period-1 orbits of a conservative leg
form bands in phi0, each bounded by the codimension-one points of its branch of fixed points
where the stability changes: a fold (lambda = +1, the stable orbit meets the unstable one)
or a flip (lambda = -1, period doubling). :func:`stable_bands` continues the branch through
a seed orbit in phi0 (bipedmj.analysis.continuation) and returns the band around it, its
edges located to the continuation's tolerance (1e-8 in phi0); :func:`bands_from_sweep`
seeds one continuation per run of stable cells of each speed row of a Fig. 5 sweep, so the
curves are the band edges sampled at the grid's speeds (exact in phi0, the grid's in v).
:func:`band_area` integrates the band widths over v (trapezoid), the stable area to compare
with the grid's cell count.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..params import ModelParams
from .continuation import continue_fixed_points
from .fixed_points import is_conservative


@dataclass(frozen=True)
class Edge:
    """One end of a stable band: where (phi0, rad) and what ("fold", "flip",
    "branch-point"; "window": the band reaches the searched window's end; "unlocated": the
    continuation found the change of stability but could not locate it, phi0 is the middle
    of its bracketing step)."""

    phi0: float
    type: str
    residual: float      #: the test function's residual at the located point (nan: window)
    delta: float = math.nan  #: the orbit's touchdown direction there (rad)

    @property
    def phi0_deg(self) -> float:
        return math.degrees(self.phi0)


@dataclass(frozen=True)
class Band:
    """The stable orbits at speed v (m/s) for phi0 between its two edges."""

    v: float
    lower: Edge
    upper: Edge

    @property
    def width_deg(self) -> float:
        return self.upper.phi0_deg - self.lower.phi0_deg


def _edge(branch, toward: float, seed: int, stop: float) -> Edge:
    """The first change of stability from the seed point along the branch, forwards along
    its order (toward > 0) or backwards: the located bifurcation between the last stable and
    the first unstable point, or the window's end ``stop``."""
    pts = branch.points
    k = seed
    step = 1 if toward > 0 else -1
    while 0 <= k + step < len(pts) and pts[k + step].stable:
        k += step
    if not 0 <= k + step < len(pts):
        return Edge(stop, "window", math.nan, pts[k].delta)
    a, b = sorted((pts[k].param, pts[k + step].param))
    # a fold is the branch's turning point: it lies beyond both points of its step in phi0
    reach = 10.0 * (b - a) + 1e-9
    inside = [bif for bif in branch.bifurcations
              if max(a - bif.param_value, bif.param_value - b, 0.0) <= reach]
    if not inside:  # the continuation could not locate it (Branch.unlocated): the bracket
        return Edge(0.5 * (a + b), "unlocated", math.nan, pts[k].delta)
    bif = min(inside, key=lambda x: max(a - x.param_value, x.param_value - b, 0.0))
    return Edge(bif.param_value, bif.type, bif.residual, bif.delta)


def stable_bands(params: ModelParams, v: float, seed: tuple[float, float], lo: float,
                 hi: float) -> Band:
    """The stable band at speed v through the stable orbit ``seed`` = (phi0, delta) (rad),
    within lo <= phi0 <= hi (rad)."""
    if not is_conservative(params):
        raise InputError("stable bands by continuation in phi0 are for the conservative legs "
                         "(their 1-D map); the muscle's 2-D map is not continued here")
    branch = continue_fixed_points(params, v, start=seed, lo=lo, hi=hi)
    pts = branch.points
    seed_k = min(range(len(pts)), key=lambda i: abs(pts[i].param - seed[0])
                 + abs(pts[i].delta - seed[1]))
    if not pts[seed_k].stable:
        raise InputError(f"the seed at v = {v:g} m/s, phi0 = {math.degrees(seed[0]):g} deg is "
                         f"not a stable orbit")
    # the branch is ordered along its arclength; phi0 grows along it where its tangent does
    up = 1 if seed_k + 1 < len(pts) and pts[seed_k + 1].param > pts[seed_k].param else -1
    upper = _edge(branch, up, seed_k, hi)
    lower = _edge(branch, -up, seed_k, lo)
    return Band(float(v), lower, upper)


def bands_from_sweep(ds, params: ModelParams | None = None) -> list[Band]:
    """One band per run of stable cells (outcome PERIODIC) of each speed row of a sweep
    (``ds``: a Fig. 5 dataset of a conservative leg), its edges located by continuation from
    the run's middle cell's steady orbit, within the sweep's phi0 window; runs on one band
    give it once."""
    from .. import legs
    from ..section import Outcome

    if params is None:
        params = legs.saved_params(ds.attrs)
    phi = np.radians(ds.phi0_deg.values)
    lo, hi = float(phi.min()), float(phi.max())
    stable = ds.outcome.values == int(Outcome.PERIODIC)
    out: list[Band] = []
    for i, v in enumerate(ds.v0.values):
        j = 0
        while j < stable.shape[1]:
            if not stable[i, j]:
                j += 1
                continue
            k = j
            while k + 1 < stable.shape[1] and stable[i, k + 1]:
                k += 1
            mid = (j + k) // 2
            seed = (float(phi[mid]), math.radians(float(ds.delta_td_deg.values[i, mid])))
            band = stable_bands(params, float(v), seed, lo, hi)
            if not any(b.v == band.v and abs(b.lower.phi0 - band.lower.phi0) < 1e-9
                       for b in out):
                out.append(band)
            j = k + 1
    return out


def band_area(bands: list[Band], v_step: float) -> float:
    """The stable area (m/s x deg) of bands sampled every ``v_step`` m/s: the band widths
    summed over speeds, each times the step (the grid's cell rule in v, exact in phi0)."""
    return float(sum(b.width_deg for b in bands) * v_step)
