"""Fixed points of the touchdown return map and their Floquet multipliers.

Conservative legs (slip, segmented): v_TD = v0 on the energy level (eq. 16), so P reduces to
a 1-D map delta -> delta'; its roots on a grid of directions are bracketed and refined by
Brent's method, the multiplier dP/ddelta is a central difference at a tighter tolerance.
The muscle leg's map is 2-D in (v, delta): the zero curves of delta' - delta are traced over
a grid of speeds, sign changes of v' - v along them seed a damped 2-D Newton iteration with
a finite-difference Jacobian, whose eigenvalues are the multipliers. Vertical hopping
(phi0 = 0) adds the invariant line delta = 90 deg.

Nothing is swallowed: a bracket that a failed stride interrupts, a root whose refinement on
the fine map fails, a Newton seed that is abandoned -- each is counted in the
:class:`FixedPointSearch` record (and a fixed point that kept its coarse root says so,
``refined=False``). Exceptions other than these classified events propagate.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq

from .. import legs
from ..errors import InputError
from ..maps import make_map
from ..params import ModelParams, check_gait, is_whole
from ..section import OK, ReturnMap

#: finite-difference step of the Jacobian (rad for delta; relative for v). With the map
#: evaluated at rtol = 1e-12 the rounding part of the error is ~1e-12/h = 1e-8 and the
#: truncation part h^2 |P'''|/6 ~ 1e-8 |P'''|; tests/test_fixed_points.py checks the result
#: against the contraction rate of forward iteration.
FD_STEP = 1e-4
FD_RTOL = 1e-12
#: a root whose residual |P(x) - x| exceeds this is a jump of the map, not a fixed point
JUMP_RESIDUAL = 1e-7
#: half-width (rad) of the bracket in which a coarse root is refined on the fine map
REFINE_BRACKET = 1e-7
#: the speeds a 2-D map's search covers by default, as factors of its v0
V_RANGE_FACTORS = (0.3, 2.5)


def default_v_range(v0: float) -> tuple[float, float]:
    """The speeds (m/s) a 2-D map's search covers around ``v0`` unless told otherwise."""
    return V_RANGE_FACTORS[0] * v0, V_RANGE_FACTORS[1] * v0


@dataclass(frozen=True)
class FixedPoint:
    v: float                      #: touchdown speed (m/s)
    delta: float                  #: touchdown direction (rad)
    multipliers: tuple[complex, ...]  #: non-trivial Floquet multipliers (eigenvalues of DP)
    stable: bool                  #: all |lambda| < 1
    residual: float               #: |P(x) - x| at the reported point (m/s and rad)
    refined: bool = True          #: False: refinement on the fine map failed, coarse root kept

    @property
    def delta_deg(self) -> float:
        return math.degrees(self.delta)


@dataclass
class FixedPointSearch:
    """The fixed points found and what the search could not use, counted."""

    points: list[FixedPoint] = field(default_factory=list)
    #: sign changes of the residual whose Brent iteration hit a failed stride (a jump into a
    #: failure region, or a root next to one)
    failed_brackets: int = 0
    #: roots refined on the fine map without success (kept with refined=False)
    unrefined: int = 0
    #: 2-D Newton seeds abandoned (a failed stride, a singular J - I, divergence)
    abandoned_seeds: int = 0
    #: roots dropped because the map jumps there (residual > JUMP_RESIDUAL) or because the
    #: multiplier's difference points fail
    rejected_roots: int = 0


class _MapFailed(Exception):
    """A stride failed inside a root search (a classified outcome, not a bug)."""


def is_conservative(params: ModelParams) -> bool:
    """Does the leg conserve energy (its touchdown map 1-D, the speed kept)? Its leg module
    says so (:attr:`bipedmj.legs.Leg.conservative`)."""
    return legs.of(params).conservative


def fixed_points(params: ModelParams, v0: float, phi0: float, **options) -> list[FixedPoint]:
    """All fixed points of P at leg angle phi0, sorted by delta (see :func:`search`)."""
    return search(params, v0, phi0, **options).points


def nearest_fixed_point(params: ModelParams, phi0: float, v: float, delta: float, *,
                        engine: str = "reference", **engine_options) -> FixedPoint | None:
    """The fixed point next to the touchdown state (v, delta): found from that state by
    Powell's hybrid method (the muscle's 2-D map) or by the secant method in delta on the
    energy level (the conservative legs), with its multipliers; None if there is none
    within reach (the iteration fails or leaves the section)."""
    check_gait(v, phi0, min(max(delta, 0.0), 0.5 * math.pi))
    if engine == "reference":  # the options (rtol, atol) tune the coarse map
        coarse = make_map(params, phi0, v_scale=v, **engine_options)
        fine = make_map(params, phi0, v_scale=v, rtol=FD_RTOL)
    else:
        coarse = fine = make_map(params, phi0, engine=engine, v_scale=v, **engine_options)
    if not is_conservative(params):
        return _root_2d(coarse, fine, v, delta)
    from scipy.optimize import root_scalar

    def g(d):
        ok, _, d1 = _eval(coarse, v, d)
        return d1 - d if ok else math.nan

    try:
        sol = root_scalar(_strict(g), x0=delta, x1=delta + FD_STEP, method="secant",
                          xtol=1e-12, maxiter=50)
    except (_MapFailed, OverflowError):
        return None
    if not (sol.converged and 0.0 <= sol.root <= 0.5 * math.pi):
        return None
    found = _fixed_points_1d_at(fine, v, sol.root, FixedPointSearch())
    return found[0] if found else None


class _Progress:
    """A return map that advances a progress bar at every stride of the coarse grid."""

    def __init__(self, rmap: ReturnMap, bar) -> None:
        self._rmap, self._bar = rmap, bar
        self.params, self.phi0, self.engine = rmap.params, rmap.phi0, rmap.engine

    def step(self, v: float, delta: float):
        return self._rmap.step(v, delta)

    def __call__(self, v: float, delta: float):
        # the grid's strides; the roots' refinement after it calls the map too, uncounted
        if self._bar.n < self._bar.total:
            self._bar.update(1)
        return self._rmap(v, delta)


#: default resolution (directions) of the 1-D search of the conservative legs
N_DELTA_1D = 181
#: default resolution (speeds, directions) of the muscle's 2-D seeding: the coarsest that
#: finds every fixed point of the report's cases (16 x 46 loses the unstable running orbit)
GRID_2D = (24, 61)


def search(params: ModelParams, v0: float, phi0: float, *, engine: str = "reference",
           n_delta: int | None = None, v_range: tuple[float, float] | None = None,
           n_v: int | None = None, progress: bool = False, **engine_options
           ) -> FixedPointSearch:
    """Search the fixed points of P at leg angle phi0 (rad).

    ``n_delta`` directions in [0, 89.5 deg] bracket the roots (default N_DELTA_1D, or
    GRID_2D[1] for the muscle); the muscle's 2-D search traces them over ``n_v`` speeds in
    ``v_range`` (default GRID_2D[0] in [0.3 v0, 2.5 v0], m/s) and solves from every sign
    change of v' - v along them. ``progress`` shows a bar (stderr) over the coarse search's
    strides.
    """
    two_d = not is_conservative(params)
    n_delta = n_delta if n_delta is not None else GRID_2D[1] if two_d else N_DELTA_1D
    n_v = n_v if n_v is not None else GRID_2D[0]
    if not progress:
        return _search(params, v0, phi0, engine, n_delta, v_range, n_v, None, engine_options)
    import sys

    from tqdm import tqdm

    total = n_delta * (1 if is_conservative(params) else n_v)
    # one stride first: it loads (or compiles, once per install) the kernels, which would
    # otherwise count as the first stride's time and give the bar a nonsense ETA
    make_map(params, phi0, engine=engine, v_scale=v0, **engine_options)(v0, 0.0)
    with tqdm(total=total, unit="stride", desc=f"{params.model} fixed points ({engine})",
              file=sys.stderr, dynamic_ncols=True) as bar:
        return _search(params, v0, phi0, engine, n_delta, v_range, n_v, bar, engine_options)


def check_grid(n_v: int, n_delta: int) -> None:
    """InputError unless the search grid is usable: ``n_v`` >= 1 speeds (the muscle's 2-D
    search) and ``n_delta`` >= 3 directions, whole numbers."""
    for name, n, least in (("n_v", n_v, 1), ("n_delta", n_delta, 3)):
        if not (is_whole(n) and n >= least):
            raise InputError(f"{name} must be a whole number >= {least}, got {n!r}")


def _search(params, v0, phi0, engine, n_delta, v_range, n_v, bar, engine_options
            ) -> FixedPointSearch:
    check_gait(v0, phi0)
    check_grid(n_v, n_delta)
    lo, hi = v_range if v_range is not None else default_v_range(v0)
    if not 0 < lo < hi:
        raise InputError(f"v_range must satisfy 0 < lo < hi, got {v_range!r}")
    if engine == "reference":  # the options (rtol, atol) tune the coarse map
        coarse = make_map(params, phi0, v_scale=v0, **engine_options)
        fine = make_map(params, phi0, v_scale=v0, rtol=FD_RTOL)
    else:
        coarse = fine = make_map(params, phi0, engine=engine, v_scale=v0, **engine_options)
    if bar is not None:
        coarse = _Progress(coarse, bar)
    rec = FixedPointSearch()
    hops: list[FixedPoint] = []
    if phi0 == 0.0:  # vertical hopping: delta = 90 deg is invariant
        hops = _hop_fixed_points(coarse, fine, [v0] if is_conservative(params)
                                 else list(np.linspace(lo, hi, n_v)), rec)
    if is_conservative(params):
        found = _fixed_points_1d(coarse, fine, v0, n_delta, rec)
    else:
        found = _fixed_points_2d(coarse, fine, np.linspace(lo, hi, n_v), n_delta, rec)
    rec.points = _dedupe(found + hops)
    return rec


def _eval(rmap: ReturnMap, v: float, d: float) -> tuple[bool, float, float]:
    code, v1, d1 = rmap(v, d)
    return code == OK, v1, d1


def _delta_grid(n: int) -> np.ndarray:
    return np.linspace(0.0, math.radians(89.5), n)


def _strict(fun):
    """``fun`` with a failed stride (NaN) raised as _MapFailed, for use inside Brent."""
    def f(x):
        y = fun(x)
        if not math.isfinite(y):
            raise _MapFailed
        return y
    return f


def _brent(fun, a: float, b: float, xtol: float) -> float | None:
    """Root of ``fun`` in [a, b] (a sign change), or None if a stride failed on the way or
    Brent's method did not converge."""
    try:
        root, info = brentq(_strict(fun), a, b, xtol=xtol, rtol=1e-15, maxiter=200,
                            full_output=True, disp=False)
    except _MapFailed:
        return None
    return root if info.converged else None


def _roots_1d(fun, grid: np.ndarray, xtol: float, rec: FixedPointSearch) -> list[float]:
    vals = [fun(x) for x in grid]
    roots = []
    for a, b, fa, fb in zip(grid[:-1], grid[1:], vals[:-1], vals[1:]):
        if not (math.isfinite(fa) and math.isfinite(fb)):
            continue
        if fa == 0.0:
            roots.append(a)
        elif fa * fb < 0.0:
            r = _brent(fun, a, b, xtol)
            if r is None:
                rec.failed_brackets += 1
            else:
                roots.append(r)
    return roots


def _refine(fun, root: float, half: float, xtol: float, rec: FixedPointSearch
            ) -> tuple[float, bool]:
    """The root of the fine map within root +- half, or the coarse root, flagged unrefined."""
    a, b = root - half, root + half
    fa, fb = fun(a), fun(b)
    if math.isfinite(fa) and math.isfinite(fb) and fa * fb <= 0.0:
        r = a if fa == 0.0 else b if fb == 0.0 else _brent(fun, a, b, xtol)
        if r is not None:
            return r, True
    rec.unrefined += 1
    return root, False


def _fixed_points_1d(coarse: ReturnMap, fine: ReturnMap, v0: float, n: int,
                     rec: FixedPointSearch) -> list[FixedPoint]:
    def g(rmap):
        def fun(d):
            ok, _, d1 = _eval(rmap, v0, d)
            return d1 - d if ok else math.nan
        return fun

    result = []
    for root in _roots_1d(g(coarse), _delta_grid(n), 1e-10, rec):
        result += _fixed_points_1d_at(fine, v0, root, rec)
    return _dedupe(result)


def _fixed_points_1d_at(fine: ReturnMap, v0: float, root: float, rec: FixedPointSearch
                        ) -> list[FixedPoint]:
    """The fixed point at a coarse root in delta, refined on the fine map, with its
    multiplier; [] if the root is a jump of the map."""
    def fun(d):
        ok, _, d1 = _eval(fine, v0, d)
        return d1 - d if ok else math.nan

    root, refined = _refine(fun, root, REFINE_BRACKET, 1e-14, rec)
    ok, v1, d1 = _eval(fine, v0, root)
    residual = abs(d1 - root) if ok else math.inf
    h = FD_STEP
    okp, _, dp = _eval(fine, v0, root + h)
    okm, _, dm = _eval(fine, v0, root - h)
    if residual > JUMP_RESIDUAL or not (okp and okm):
        rec.rejected_roots += 1
        return []
    lam = (dp - dm) / (2 * h)
    return [FixedPoint(v=v0, delta=root, multipliers=(complex(lam),), stable=abs(lam) < 1.0,
                       residual=max(residual, abs(v1 - v0) / v0), refined=refined)]


def jacobian(rmap: ReturnMap, v: float, d: float, h: float | None = None) -> np.ndarray | None:
    """Central-difference Jacobian of P in (ln v, delta) coordinates (None off the domain)."""
    h = FD_STEP if h is None else h
    J = np.zeros((2, 2))
    for j, (dv, dd) in enumerate(((v * h, 0.0), (0.0, h))):
        okp, vp, dp = _eval(rmap, v + dv, d + dd)
        okm, vm, dm = _eval(rmap, v - dv, d - dd)
        if not (okp and okm):
            return None
        J[0, j] = (math.log(vp) - math.log(vm)) / (2 * h)
        J[1, j] = (dp - dm) / (2 * h)
    return J


def _root_2d(coarse: ReturnMap, fine: ReturnMap, v: float, d: float) -> FixedPoint | None:
    """The fixed point near a seed: Powell's hybrid method (MINPACK hybrj via
    scipy.optimize.root) on the coarse map with a central-difference Jacobian, polished by
    Newton steps on the fine map, whose Jacobian gives the multipliers. None if the seed
    must be abandoned (a failed stride on the way, no convergence)."""
    from scipy.optimize import root

    def residual(x):
        if not (-7.0 < x[0] < 7.0 and -0.5 * math.pi < x[1] < 0.5 * math.pi):
            raise _MapFailed  # off the section: speeds outside 1e-3..1e3 m/s
        ok, v1, d1 = _eval(coarse, math.exp(x[0]), x[1])
        if not ok:
            raise _MapFailed
        return np.array([math.log(v1) - x[0], d1 - x[1]])

    def jac(x):
        J = jacobian(coarse, math.exp(x[0]), x[1])
        if J is None:
            raise _MapFailed
        return J - np.eye(2)

    try:
        sol = root(residual, [math.log(v), d], jac=jac, method="hybr", options={"xtol": 1e-10})
    except _MapFailed:
        return None
    if not sol.success:
        return None
    return _polish(fine, math.exp(sol.x[0]), float(sol.x[1]))


def _polish(fine: ReturnMap, v: float, d: float, steps: int = 3) -> FixedPoint | None:
    """Newton steps on the fine map from a root of the coarse one; the multipliers are the
    eigenvalues of the fine map's Jacobian at the result."""
    for i in range(steps + 1):
        ok, v1, d1 = _eval(fine, v, d)
        J = jacobian(fine, v, d) if ok else None
        if J is None:
            return None
        r = np.array([math.log(v1) - math.log(v), d1 - d])
        if max(abs(r)) <= 1e-12 or i == steps:
            break
        try:
            dx = np.linalg.solve(J - np.eye(2), -r)
        except np.linalg.LinAlgError:  # a multiplier of exactly 1: no Newton step
            return None
        v *= math.exp(dx[0])
        d += dx[1]
    residual = max(abs(v1 - v) / v, abs(d1 - d))
    if residual > 1e-8:
        return None
    lam = tuple(sorted((complex(x) for x in np.linalg.eigvals(J)), key=lambda z: -abs(z)))
    return FixedPoint(v=v, delta=d, multipliers=lam, stable=all(abs(z) < 1 for z in lam),
                      residual=residual)


def _seeds_2d(coarse: ReturnMap, vgrid: np.ndarray, n_delta: int, rec: FixedPointSearch
              ) -> list[tuple[float, float]]:
    """Where v' - v changes sign along the traced zero curves of delta' - delta."""
    grid = _delta_grid(n_delta)
    per_v = []  # per v: [(v, delta_root, v' - v)]
    for v in vgrid:
        def fun(d, v=v):
            ok, _, d1 = _eval(coarse, v, d)
            return d1 - d if ok else math.nan
        rows = []
        for r in _roots_1d(fun, grid, 1e-9, rec):
            ok, v1, _ = _eval(coarse, v, r)
            if ok:
                rows.append((v, r, v1 - v))
        per_v.append(rows)
    seeds = []
    for rows_a, rows_b in zip(per_v[:-1], per_v[1:]):
        for va, da, ha in rows_a:
            if not rows_b:
                continue
            vb, db, hb = min(rows_b, key=lambda r: abs(r[1] - da))
            if abs(db - da) > math.radians(5.0):
                continue
            if ha == 0.0 or ha * hb < 0.0:
                w = ha / (ha - hb) if ha != hb else 0.5
                seeds.append((va + w * (vb - va), da + w * (db - da)))
    return seeds


def _fixed_points_2d(coarse: ReturnMap, fine: ReturnMap, vgrid: np.ndarray, n_delta: int,
                     rec: FixedPointSearch) -> list[FixedPoint]:
    found = []
    for v, d in _seeds_2d(coarse, vgrid, n_delta, rec):
        fp = _root_2d(coarse, fine, v, d)
        if fp is None:
            rec.abandoned_seeds += 1
        else:
            found.append(fp)
    return _dedupe(found)


def _hop_fixed_points(coarse: ReturnMap, fine: ReturnMap, vgrid: list[float],
                      rec: FixedPointSearch) -> list[FixedPoint]:
    """Fixed points on the invariant line delta = 90 deg of a vertical leg (phi0 = 0).

    The map is mirror-symmetric about delta = 90 deg (a backward hop is the mirror image of a
    forward one), so d delta'/d delta is the one-sided difference from below, and by the
    same symmetry the speed and direction perturbations decouple: the multipliers are
    dv'/dv and d delta'/d delta.
    """
    half = 0.5 * math.pi
    h = FD_STEP

    def g(rmap):
        def fun(v):
            ok, v1, _ = _eval(rmap, v, half)
            return v1 - v if ok else math.nan
        return fun

    conservative = len(vgrid) == 1  # every hop is periodic (v' = v)
    refined = {}
    if conservative:
        roots = list(vgrid)
    else:
        roots = []
        for r in _roots_1d(g(coarse), np.asarray(vgrid), 1e-10, rec):
            r, refined[len(roots)] = _refine(g(fine), r, r * 1e-6, 1e-13, rec)
            roots.append(r)
    out = []
    for i, v in enumerate(roots):
        mult = _hop_multipliers(fine, v, h, conservative)
        ok, v1, d1 = _eval(fine, v, half)
        residual = max(abs(v1 - v) / v, abs(d1 - half)) if ok else math.inf
        if mult is None or residual > JUMP_RESIDUAL:
            rec.rejected_roots += 1
            continue
        out.append(FixedPoint(v=v, delta=half, multipliers=mult,
                              stable=all(abs(z) < 1 for z in mult), residual=residual,
                              refined=refined.get(i, True)))
    return out


def _hop_multipliers(fine: ReturnMap, v: float, h: float, conservative: bool
                     ) -> tuple[complex, ...] | None:
    half = 0.5 * math.pi
    okm, _, dm = _eval(fine, v, half - h)
    if not okm:
        return None
    lam_d = complex((half - dm) / h)
    if conservative:
        return (lam_d,)
    okp, vp, _ = _eval(fine, v * (1 + h), half)
    okq, vq, _ = _eval(fine, v * (1 - h), half)
    if not (okp and okq):
        return None
    lam_v = complex((vp - vq) / (2 * h * v))
    return tuple(sorted((lam_v, lam_d), key=lambda z: -abs(z)))


def _dedupe(points: list[FixedPoint]) -> list[FixedPoint]:
    out: list[FixedPoint] = []
    for fp in sorted(points, key=lambda f: f.delta):
        if out and abs(fp.delta - out[-1].delta) < 1e-7 and abs(fp.v - out[-1].v) < 1e-6 * fp.v:
            continue
        out.append(fp)
    return out
