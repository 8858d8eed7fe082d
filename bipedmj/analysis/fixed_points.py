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


@dataclass(frozen=True)
class FixedPointFamily:
    """A curve of fixed points (a multiplier 1: every point of it is periodic), found where
    |ln(v'/v)| stays at most FAMILY_TOL along a zero curve of delta' - delta: a leg that
    conserves energy although its map is 2-D (the damped leg without damping or torque)."""

    v: tuple[float, float]        #: the speeds it spans (m/s), as traced within the window
    delta: tuple[float, float]    #: the directions it spans (rad)
    n_nodes: int                  #: its traced nodes
    multipliers: tuple[complex, ...]  #: at its middle node

    @property
    def delta_deg(self) -> tuple[float, float]:
        return math.degrees(self.delta[0]), math.degrees(self.delta[1])


@dataclass(frozen=True)
class Coverage:
    """What a search searched, at which resolution, and what it could not use."""

    v_range: tuple[float, float]      #: speeds (m/s); (v0, v0) on a conservative leg's level
    delta_range: tuple[float, float]  #: directions (rad)
    n_v: int                          #: rows of the scan (log-spaced speeds; 1: 1-D)
    v_ratio: float                    #: speed ratio of adjacent rows (1: 1-D)
    n_delta: int                      #: directions per row
    strides: int                      #: strides the search took (the polishing's aside)
    failed_strides: int               #: of them failed (a fall, a backward motion, ...)
    curves: int = 0                   #: zero curves of delta' - delta traced (2-D)
    curve_ends: tuple[tuple[str, int], ...] = ()  #: how their ends ended, counted
    refined: int = 0                  #: minima of |residual| searched again, finer

    @property
    def delta_step(self) -> float:
        return (self.delta_range[1] - self.delta_range[0]) / max(self.n_delta - 1, 1)

    @property
    def all_failed(self) -> bool:
        return self.strides > 0 and self.failed_strides == self.strides

    def as_dict(self) -> dict:
        """Plain numbers for JSON (directions in degrees), with the sentence."""
        return {"v_range": list(self.v_range), "n_v": self.n_v, "v_ratio": self.v_ratio,
                "delta_range_deg": [math.degrees(x) for x in self.delta_range],
                "n_delta": self.n_delta, "delta_step_deg": math.degrees(self.delta_step),
                "strides": self.strides, "failed_strides": self.failed_strides,
                "all_failed": self.all_failed, "curves": self.curves,
                "curve_ends": dict(self.curve_ends), "refined": self.refined,
                "text": self.describe()}

    def describe(self) -> str:
        d0, d1 = (math.degrees(x) for x in self.delta_range)
        step = math.degrees(self.delta_step)
        dirs = f"delta {d0:g}-{d1:g} deg ({self.n_delta} directions, {step:.3g} deg apart)"
        if self.n_v == 1:
            where = f"v = {self.v_range[0]:g} m/s (its energy level), {dirs}"
        else:
            where = (f"v {self.v_range[0]:.4g}-{self.v_range[1]:.4g} m/s ({self.n_v} rows, "
                     f"{self.v_ratio:.4g} apart), {dirs}")
        text = f"searched {where}; {self.strides} strides, {self.failed_strides} failed"
        if self.curves:
            ends = ", ".join(f"{n} {k}" for k, n in self.curve_ends)
            text += f"; {self.curves} zero curves of delta' - delta traced (ends: {ends})"
        if self.refined:
            text += f"; {self.refined} minima of the residual searched at a finer step"
        if self.all_failed:
            text += ": every stride failed, so nothing could be searched"
        return text


@dataclass
class FixedPointSearch:
    """The fixed points found and what the search could not use, counted."""

    points: list[FixedPoint] = field(default_factory=list)
    #: curves of fixed points (a multiplier 1), reported as curves, not as members
    families: list[FixedPointFamily] = field(default_factory=list)
    #: what was searched at which resolution (None before the search ran)
    coverage: Coverage | None = None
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

    def describe(self) -> str:
        """One paragraph: what was found, and what was searched at which resolution."""
        n = len(self.points)
        k = len(self.families)
        fams = f"{k} famil{'ies' if k > 1 else 'y'} of fixed points (a multiplier 1)"
        if n:
            head = f"{n} fixed point{'s' if n != 1 else ''}" + (f" and {fams}" if k else "")
        elif k:
            head = fams + " and no isolated fixed point"
        else:
            head = "no fixed point found at this resolution on this window"
        return head + (f" ({self.coverage.describe()})" if self.coverage else "")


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


class _Counted:
    """A return map that counts its strides and failures (the search's coverage)."""

    __slots__ = ("_rmap", "params", "phi0", "engine", "strides", "failed")

    def __init__(self, rmap: ReturnMap) -> None:
        self._rmap = rmap
        self.params, self.phi0, self.engine = rmap.params, rmap.phi0, rmap.engine
        self.strides = self.failed = 0

    def delta_residual(self, v0: float):
        """delta' - delta on the energy level v0 (NaN where the stride fails), counted: the
        1-D search's inner loop, one Python call per stride above the compiled map's."""
        call = self._rmap.__call__

        def fun(d):
            code, _, d1 = call(v0, d)
            self.strides += 1
            if code != OK:
                self.failed += 1
                return math.nan
            return d1 - d
        return fun

    def step(self, v: float, delta: float):
        return self._rmap.step(v, delta)

    def __call__(self, v: float, delta: float):
        out = self._rmap(v, delta)
        self.strides += 1
        if out[0] != OK:
            self.failed += 1
        return out


class _Shown(_Counted):
    """... advancing a progress bar over the scan's strides (tracing and refining after the
    scan call the map too: the bar stops at its total)."""

    __slots__ = ("_bar",)

    def __init__(self, rmap: ReturnMap, bar) -> None:
        super().__init__(rmap)
        self._bar = bar

    def __call__(self, v: float, delta: float):
        if self._bar.n < self._bar.total:
            self._bar.update(1)
        return super().__call__(v, delta)

    def delta_residual(self, v0: float):
        fun = super().delta_residual(v0)

        def shown(d):
            if self._bar.n < self._bar.total:
                self._bar.update(1)
            return fun(d)
        return shown


#: default resolution (directions) of the 1-D search of the conservative legs
N_DELTA_1D = 181
#: default resolution of the 2-D search: (rows over the default window 0.3-2.5 v0, which
#: sets the speed ratio of adjacent rows everywhere, directions). The rows only seed the
#: zero curves of delta' - delta, which are then traced across the window (analysis.trace)
GRID_2D = (12, 61)


def v_ratio(n_v: int) -> float:
    """The speed ratio of adjacent rows of a 2-D scan of ``n_v`` rows per default window."""
    lo, hi = V_RANGE_FACTORS
    return (hi / lo) ** (1.0 / max(n_v - 1, 1))


def search(params: ModelParams, v0: float, phi0: float, *, engine: str = "reference",
           n_delta: int | None = None, v_range: tuple[float, float] | None = None,
           n_v: int | None = None, progress: bool = False, **engine_options
           ) -> FixedPointSearch:
    """Search the fixed points of P at leg angle phi0 (rad), saying what it searched.

    Conservative legs: ``n_delta`` directions in [0, 89.5 deg] (default N_DELTA_1D) bracket
    the roots of delta' - delta on the energy level v0, and every local minimum of its
    modulus between them is searched for a close pair of roots. 2-D maps (the muscle):
    rows of ``n_delta`` directions (default GRID_2D[1]) at speeds log-spaced over
    ``v_range`` (default 0.3-2.5 v0, m/s) at the ratio of ``n_v`` rows per default window
    (v_ratio; default GRID_2D[0]) seed the zero curves of delta' - delta, each traced
    across the window (:mod:`bipedmj.analysis.trace`); every sign change of ln(v'/v)
    along them is solved for. The result's ``coverage`` says what was searched at which
    resolution and how many strides failed; fixed points that form a curve are reported
    as one :class:`FixedPointFamily`. ``progress`` shows a bar (stderr) over the scan.
    """
    two_d = not is_conservative(params)
    n_delta = n_delta if n_delta is not None else GRID_2D[1] if two_d else N_DELTA_1D
    n_v = n_v if n_v is not None else GRID_2D[0]
    if not progress:
        return _search(params, v0, phi0, engine, (n_delta, v_range, n_v), None, engine_options)
    import sys

    from tqdm import tqdm

    window = _window(v0, v_range)
    total = n_delta * (_rows(window, n_v).size if two_d else 1)
    # one stride first: it loads (or compiles, once per install) the kernels, which would
    # otherwise count as the first stride's time and give the bar a nonsense ETA
    make_map(params, phi0, engine=engine, v_scale=v0, **engine_options)(v0, 0.0)
    with tqdm(total=total, unit="stride", desc=f"{params.model} fixed points ({engine})",
              file=sys.stderr, dynamic_ncols=True) as bar:
        return _search(params, v0, phi0, engine, (n_delta, v_range, n_v), bar, engine_options)


def check_grid(n_v: int, n_delta: int) -> None:
    """InputError unless the search grid is usable: ``n_v`` >= 2 rows per default window
    (the muscle's 2-D search) and ``n_delta`` >= 3 directions, whole numbers."""
    for name, n, least in (("n_v", n_v, 2), ("n_delta", n_delta, 3)):
        if not (is_whole(n) and n >= least):
            raise InputError(f"{name} must be a whole number >= {least}, got {n!r}")


def _window(v0: float, v_range) -> tuple[float, float]:
    if v_range is None:
        return default_v_range(v0)
    ok = (isinstance(v_range, (tuple, list)) and len(v_range) == 2
          and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v_range))
    if not ok or not 0 < v_range[0] < v_range[1] < math.inf:
        raise InputError(f"v_range must be a pair of speeds (lo, hi) in m/s with "
                         f"0 < lo < hi, got {v_range!r}")
    return float(v_range[0]), float(v_range[1])


def _rows(window: tuple[float, float], n_v: int) -> np.ndarray:
    """The scan's speeds: log-spaced over the window, no further apart than v_ratio(n_v)."""
    lo, hi = window
    n = max(2, math.ceil(math.log(hi / lo) / math.log(v_ratio(n_v)) - 1e-9) + 1)
    return np.exp(np.linspace(math.log(lo), math.log(hi), n))


def _search(params, v0, phi0, engine, grid, bar, engine_options) -> FixedPointSearch:
    n_delta, v_range, n_v = grid
    check_gait(v0, phi0)
    check_grid(n_v, n_delta)
    window = _window(v0, v_range)
    if engine == "reference":  # the options (rtol, atol) tune the coarse map
        coarse = make_map(params, phi0, v_scale=v0, **engine_options)
        fine = make_map(params, phi0, v_scale=v0, rtol=FD_RTOL)
    else:
        coarse = fine = make_map(params, phi0, engine=engine, v_scale=v0, **engine_options)
    coarse = _Counted(coarse) if bar is None else _Shown(coarse, bar)
    rec = FixedPointSearch()
    hops: list[FixedPoint] = []
    conservative = is_conservative(params)
    rows = np.array([v0]) if conservative else _rows(window, n_v)
    if phi0 == 0.0:  # vertical hopping: delta = 90 deg is invariant
        hops = _hop_fixed_points(coarse, fine, list(rows), rec)
    if conservative:
        found, extra = _fixed_points_1d(coarse, fine, v0, n_delta, rec)
    else:
        found, extra = _fixed_points_2d(coarse, fine, rows, n_delta, rec)
    rec.points = _dedupe(found + hops)
    rec.coverage = Coverage(
        v_range=(v0, v0) if conservative else window, delta_range=(0.0, float(_delta_grid(2)[1])),
        n_v=rows.size, v_ratio=1.0 if conservative else float(rows[1] / rows[0]),
        n_delta=n_delta, strides=coarse.strides, failed_strides=coarse.failed, **extra)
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


def _roots_1d(fun, grid: np.ndarray, xtol: float, rec: FixedPointSearch,
              minima: list | None = None) -> list[float]:
    """The roots of ``fun`` bracketed by sign changes on the grid; with ``minima`` (a list
    the number of searched minima is appended to), also the close pairs of roots that a
    local minimum of |fun| between same-signed samples hides (:func:`_pair_at_minimum`)."""
    vals = [fun(x) for x in grid]
    f = np.array(vals)
    roots = []
    with np.errstate(invalid="ignore"):  # NaN (a failed stride) compares False
        cells = np.flatnonzero(np.isfinite(f[1:]) & ((f[:-1] == 0.0) | (f[:-1] * f[1:] < 0.0)))
    for i in cells:
        if vals[i] == 0.0:
            roots.append(grid[i])
            continue
        r = _brent(fun, grid[i], grid[i + 1], xtol)
        if r is None:
            rec.failed_brackets += 1
        else:
            roots.append(r)
    if minima is None:
        return roots
    fa, fm, fb = f[:-2], f[1:-1], f[2:]
    with np.errstate(invalid="ignore"):  # NaN (a failed stride) compares False
        at = np.flatnonzero((fa * fm > 0.0) & (fm * fb > 0.0) & (abs(fm) < abs(fa))
                            & (abs(fm) < abs(fb))) + 1
    for i in at:
        roots += _pair_at_minimum(fun, (grid[i - 1], grid[i + 1]), vals[i], xtol, rec)
    minima.append(at.size)
    return sorted(roots)


#: a minimum's search ends when its bracket is 1e-4 of the two grid cells it spans, far
#: below the spacing at which two roots still differ
MINIMUM_XTOL = 1e-4


class _Crossed(Exception):
    """The minimum's search met a value of the other sign: a pair of roots, found."""

    def __init__(self, x: float) -> None:
        self.x = x


def _pair_at_minimum(fun, bracket: tuple[float, float], f_mid: float, xtol: float,
                     rec: FixedPointSearch) -> list[float]:
    """Two roots of ``fun`` inside ``bracket`` where |fun| has a minimum between samples
    of one sign, if the minimum crosses zero: Brent's bounded minimisation of sign * fun
    (parabolic steps; about 8 strides where golden section takes 20), stopped at the
    first value of the other sign, then Brent's root search on either side of it."""
    from scipy.optimize import minimize_scalar

    sign = 1.0 if f_mid > 0.0 else -1.0
    a, b = bracket

    def objective(x):
        f = sign * fun(x)
        if f < 0.0:
            raise _Crossed(x)
        if not math.isfinite(f):
            raise _MapFailed
        return f

    try:
        minimize_scalar(objective, bounds=bracket, method="bounded",
                        options={"xatol": MINIMUM_XTOL * (b - a)})
    except _Crossed as hit:
        pair = [_brent(fun, a, hit.x, xtol), _brent(fun, hit.x, b, xtol)]
        rec.failed_brackets += sum(p is None for p in pair)
        return [p for p in pair if p is not None]
    except _MapFailed:
        return []
    return []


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
                     rec: FixedPointSearch) -> tuple[list[FixedPoint], dict]:
    if isinstance(coarse, _Counted):
        fun = coarse.delta_residual(v0)
    else:
        def fun(d):
            ok, _, d1 = _eval(coarse, v0, d)
            return d1 - d if ok else math.nan

    result, minima = [], []
    for root in _roots_1d(fun, _delta_grid(n), 1e-10, rec, minima):
        result += _fixed_points_1d_at(fine, v0, root, rec)
    return _dedupe(result), {"refined": minima[0]}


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


def _row_roots(plane, rows: np.ndarray, n_delta: int, rec: FixedPointSearch
               ) -> tuple[list[tuple[float, float]], int]:
    """(X, Y) of the roots of delta' - delta in delta on each row of the scan, close pairs
    hidden between samples included, and how many minima were searched for them."""
    from .trace import DELTA_UNIT

    grid = _delta_grid(n_delta)
    out = []
    minima: list[int] = []
    for v in rows:
        x = math.log(v) / plane.sx

        def fun(d, x=x):
            node = plane.at((x, d / DELTA_UNIT))
            return node.r2 if node is not None else math.nan
        out += [(x, r / DELTA_UNIT) for r in _roots_1d(fun, grid, 1e-9, rec, minima)]
    return out, sum(minima)


def _fixed_points_2d(coarse: ReturnMap, fine: ReturnMap, rows: np.ndarray, n_delta: int,
                     rec: FixedPointSearch) -> tuple[list[FixedPoint], dict]:
    """The fixed points on the zero curves of delta' - delta through the scan's roots,
    each curve traced across the window; families aside (:mod:`bipedmj.analysis.trace`)."""
    from collections import Counter

    from . import trace as T

    sx = math.log(rows[1] / rows[0])
    box = (math.log(rows[0]) / sx, math.log(rows[-1]) / sx, 0.0,
           float(_delta_grid(2)[1]) / T.DELTA_UNIT)
    plane = T.Plane(coarse, sx, box)
    roots, refined = _row_roots(plane, rows, n_delta, rec)
    covered = [False] * len(roots)
    curves, found = [], []
    for k, (x, y) in enumerate(roots):
        if covered[k]:
            continue
        covered[k] = True
        start = plane.at((x, y))
        curve = T.trace(plane, start) if start is not None else None
        if curve is None:
            rec.abandoned_seeds += 1
            continue
        curves.append(curve)
        _cover(curve, roots, covered)
        pts, n = _on_curve(plane, coarse, fine, curve, rec)
        found += pts
        refined += n
    ends = Counter(e for c in curves for e in c.ends)
    return _dedupe(found), {"curves": len(curves), "curve_ends": tuple(sorted(ends.items())),
                            "refined": refined}


def _cover(curve, roots: list[tuple[float, float]], covered: list[bool]) -> None:
    """Mark the row roots the curve passes through: a crossing of their row closer to
    them than a quarter of the gap to the row's next root (and than half a unit), so that
    a curve next to another is not taken for it."""
    from . import trace as T

    for j, (xj, yj) in enumerate(roots):
        if covered[j]:
            continue
        gap = min((abs(y - yj) for k, (x, y) in enumerate(roots) if x == xj and k != j),
                  default=math.inf)
        tol = min(0.5, 0.25 * gap)
        if any(abs(c - yj) < tol for c in T.crossings(curve, xj)):
            covered[j] = True


def _on_curve(plane, coarse, fine, curve, rec) -> tuple[list[FixedPoint], int]:
    """The fixed points on one traced curve (its families into ``rec.families``) and the
    minima of |ln(v'/v)| re-traced."""
    from . import trace as T

    skip = set()
    for i, j in T.families(curve.nodes):
        skip |= set(range(i, j + 1))
        rec.families.append(_family(plane, fine, curve.nodes[i:j + 1]))
    pairs, refined = T.brackets(plane, curve.nodes, skip)
    found = []
    for a, b in pairs:
        at = T.solve(plane, a, b)
        fp = None if at is None else _root_2d(coarse, fine, *at)
        if fp is None:
            rec.abandoned_seeds += 1
        else:
            found.append(fp)
    return found, refined


def _family(plane, fine: ReturnMap, nodes) -> FixedPointFamily:
    # the span within the window (a curve's last node may lie a step beyond its edge)
    nodes = [n for n in nodes if plane.inside(n.z)] or nodes
    vd = np.array([plane.v_delta(n.z) for n in nodes])
    v, d = vd[len(vd) // 2]
    J = jacobian(fine, float(v), float(d))
    mult = () if J is None else tuple(sorted((complex(z) for z in np.linalg.eigvals(J)),
                                             key=lambda z: -abs(z)))
    return FixedPointFamily(v=(float(vd[:, 0].min()), float(vd[:, 0].max())),
                            delta=(float(vd[:, 1].min()), float(vd[:, 1].max())),
                            n_nodes=len(nodes), multipliers=mult)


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
