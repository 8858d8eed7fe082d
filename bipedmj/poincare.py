"""The touchdown Poincare section, its return map, forward simulation and fixed points.

Section: the instant the foot touches the ground (mass at height r0 cos(phi0), descending).
The state there is the touchdown velocity: speed ``v`` (m/s) and direction ``delta`` (rad,
below the horizontal). The return map P takes it to the next touchdown. Every engine
provides P through the :class:`ReturnMap` protocol; forward iteration, fixed points and
Floquet multipliers below are ordinary numerics on top of it and identical for all engines.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np
from scipy.optimize import brentq

from . import reference as _ref
from .params import ModelParams, MuscleParams, check_gait


class Outcome(enum.IntEnum):
    """Classified result of a stride or a simulation (never an exception)."""

    OK = _ref.OK                    #: a regular stride (single-stride results only)
    PERIODIC = _ref.PERIODIC        #: converged to a period-1 orbit within the tolerance
    RUNNING = _ref.RUNNING          #: survived the time span without converging (or period-k)
    STUMBLED = _ref.STUMBLED        #: the mass reached the ground or the leg can't be placed
    BACKDROPPED = _ref.BACKDROPPED  #: the mass stopped or moved backwards
    NUMERICAL = _ref.NUMERICAL      #: the integrator failed (step-size underflow, step limit)


@dataclass(frozen=True)
class LiftoffState:
    """Dimensionless polar state at lift-off (units r0, r0/v_s)."""

    rho: float
    phi: float
    drho: float
    dphi: float


@dataclass(frozen=True)
class Stride:
    """One touchdown-to-touchdown stride."""

    outcome: Outcome
    v: float                 #: next touchdown speed (m/s), nan on failure
    delta: float             #: next touchdown direction below horizontal (rad), nan on failure
    t_stance: float          #: stance duration (s)
    t_flight: float          #: flight duration (s)
    liftoff: LiftoffState | None
    touchdown_drho: float    #: rho' at the touchdown this stride started from
    touchdown_dphi: float    #: phi' at that touchdown
    peak_force: float        #: largest leg force in stance (N)
    min_leg_length: float    #: shortest leg in stance (m)
    apex_height: float       #: flight apex height of the mass above the ground (m)


class ReturnMap(Protocol):
    """What an engine provides: P(v, delta) at a fixed leg angle."""

    params: ModelParams
    phi0: float
    engine: str

    def step(self, v: float, delta: float) -> Stride: ...


class ReferenceMap:
    """The reference engine's return map (compiled stance, analytic flight)."""

    engine = "reference"

    def __init__(self, params: ModelParams, phi0: float, *, v_scale: float = 5.0,
                 rtol: float = 1e-10, atol: float | None = None) -> None:
        check_gait(v_scale, phi0)
        if not 0.0 < rtol < 1e-2:
            raise ValueError(f"rtol must lie in (0, 1e-2), got {rtol!r}")
        self.params = params
        self.phi0 = float(phi0)
        self.v_scale = float(v_scale)
        self.rtol = float(rtol)
        self.atol = float(rtol if atol is None else atol)
        self.code, self.p = _ref.pack_params(params)
        self._stride = _ref.STRIDE[self.code]
        self._out = np.zeros(_ref.N_OUT)
        self._traj = np.zeros((0, 7))
        self._work = _ref.new_work()

    def _run(self, v: float, delta: float, traj: np.ndarray) -> int:
        u = v / self.v_scale
        return self._stride(self.p, self.v_scale, u * math.cos(delta),
                           -u * math.sin(delta), self.phi0, self.rtol, self.atol, self._out, traj,
                           self._work)

    def __call__(self, v: float, delta: float) -> tuple[int, float, float]:
        """Fast path: (outcome code, v', delta')."""
        code = self._run(v, delta, self._traj)
        o = self._out
        if code != _ref.OK:
            return code, math.nan, math.nan
        return code, math.hypot(o[_ref.O_VX], o[_ref.O_VY]) * self.v_scale, \
            math.atan2(-o[_ref.O_VY], o[_ref.O_VX])

    def step(self, v: float, delta: float) -> Stride:
        code = self._run(v, delta, self._traj)
        return self._stride_from_out(code)

    def stance_trajectory(self, v: float, delta: float, n_max: int = 20000
                          ) -> tuple[Stride, np.ndarray]:
        """The stride and its accepted stance steps: rows (t [s], rho, phi, rho', phi', act, l_ce/l_opt)."""
        traj = np.zeros((n_max, 7))
        code = self._run(v, delta, traj)
        stride = self._stride_from_out(code)
        rows = traj[:, 0]
        n = 1 + int(np.argmax(~(rows[1:] > 0))) if n_max > 1 else 1
        out = traj[:n].copy()
        out[:, 0] *= self.p[_ref.P_R0] / self.v_scale
        return stride, out

    def _stride_from_out(self, code: int) -> Stride:
        o = self._out
        tscale = self.p[_ref.P_R0] / self.v_scale
        r0 = self.p[_ref.P_R0]
        ok = code == _ref.OK
        lo = None
        if o[_ref.O_T_STANCE] > 0 and (ok or o[_ref.O_RHO_LO] > 0):
            lo = LiftoffState(o[_ref.O_RHO_LO], o[_ref.O_PHI_LO], o[_ref.O_DRHO_LO],
                              o[_ref.O_DPHI_LO])
        return Stride(
            outcome=Outcome(code),
            v=math.hypot(o[_ref.O_VX], o[_ref.O_VY]) * self.v_scale if ok else math.nan,
            delta=math.atan2(-o[_ref.O_VY], o[_ref.O_VX]) if ok else math.nan,
            t_stance=o[_ref.O_T_STANCE] * tscale,
            t_flight=o[_ref.O_T_FLIGHT] * tscale,
            liftoff=lo,
            touchdown_drho=o[_ref.O_DRHO_TD],
            touchdown_dphi=o[_ref.O_DPHI_TD],
            peak_force=o[_ref.O_F_PEAK],
            min_leg_length=o[_ref.O_RHO_MIN] * r0,
            apex_height=o[_ref.O_APEX] * r0,
        )


def make_map(params: ModelParams, phi0: float, *, engine: str = "reference",
             v_scale: float = 5.0, rtol: float = 1e-10, **engine_options) -> ReturnMap:
    """The return map of the named engine."""
    if engine == "reference":
        return ReferenceMap(params, phi0, v_scale=v_scale, rtol=rtol)
    if engine == "mujoco":
        from .engine import MujocoMap  # imported lazily: mujoco is heavy

        return MujocoMap(params, phi0, v_scale=v_scale, **engine_options)
    raise ValueError(f"unknown engine {engine!r}; choose reference or mujoco")


# ---------------------------------------------------------------------------------------
# Forward simulation

#: convergence tolerance of forward iteration: max(|dv|/v, |d delta| [rad]) between strides
CONVERGENCE_TOL = 1e-8
#: longest period-k cycle looked for
MAX_PERIOD = 8


@dataclass(frozen=True)
class SimulationResult:
    model: str
    engine: str
    outcome: Outcome
    strides: int
    time: float                           #: simulated time (s)
    touchdowns: np.ndarray = field(repr=False)  #: rows (t [s], v [m/s], delta [rad])
    period: int                           #: 1 for PERIODIC, k for a detected period-k cycle, else 0

    @property
    def steady(self) -> tuple[float, float] | None:
        """(v, delta) of the converged period-1 orbit, None otherwise."""
        if self.outcome is not Outcome.PERIODIC:
            return None
        return float(self.touchdowns[-1, 1]), float(self.touchdowns[-1, 2])


def simulate(params: ModelParams, v0: float, phi0: float, *, delta0: float = 0.0,
             time: float = 100.0, strides: int | None = None, engine: str = "reference",
             tol: float = CONVERGENCE_TOL, max_period: int = MAX_PERIOD, rtol: float = 1e-10,
             stop_when_periodic: bool = True, **engine_options) -> SimulationResult:
    """Iterate the return map from the touchdown state (v0, delta0) for a time span or strides.

    The default delta0 = 0 (horizontal touchdown velocity: touchdown at the apex of a flight
    whose apex is the touchdown height) is the paper's "given initial speed v0" with no
    vertical component.
    """
    check_gait(v0, phi0, delta0)
    if not time > 0:
        raise ValueError(f"time must be > 0 s, got {time!r}")
    if strides is not None and strides < 1:
        raise ValueError(f"strides must be >= 1, got {strides!r}")
    max_strides = strides if strides is not None else 1_000_000
    if engine == "reference" and stop_when_periodic:
        rmap = ReferenceMap(params, phi0, v_scale=v0, rtol=rtol)
        t_max = time * v0 / rmap.p[_ref.P_R0]
        cap = min(max_strides, _stride_cap(params, v0, time))
        td = np.zeros((cap + 1, 3))
        code, k, period = _ref.SIMULATE[rmap.code](rmap.p, v0, math.cos(delta0),
                                        -math.sin(delta0), phi0, t_max, cap, tol, max_period,
                                        rmap.rtol, rmap.atol, td)
        td = td[:k + 1]
        rows = np.column_stack([td[:, 0] * rmap.p[_ref.P_R0] / v0,
                                np.hypot(td[:, 1], td[:, 2]) * v0,
                                np.arctan2(-td[:, 2], td[:, 1])])
        if code == _ref.RUNNING and period == 0 and k >= cap and cap < max_strides \
                and rows[-1, 0] < time:
            code = _ref.NUMERICAL  # pathological: strides shorter than the cap allows
        return SimulationResult(params.model, "reference", Outcome(code), k,
                                float(rows[-1, 0]), rows, period)
    rmap = make_map(params, phi0, engine=engine, v_scale=v0, rtol=rtol, **engine_options)
    return simulate_map(rmap, v0, delta0, time=time, strides=max_strides, tol=tol,
                        max_period=max_period, stop_when_periodic=stop_when_periodic)


def _stride_cap(params: ModelParams, v0: float, time: float) -> int:
    # a stride lasts at least the stance, which is longer than ~0.05 r0/v... keep generous
    return int(min(1_000_000, max(1000, 50 * time * max(v0, 1.0) / params.touchdown_length)))


def _distance(v1: float, d1: float, v2: float, d2: float) -> float:
    return max(abs(v1 - v2) / v1, abs(d1 - d2))


def simulate_map(rmap: ReturnMap, v0: float, delta0: float, *, time: float = 100.0,
                 strides: int = 1_000_000, tol: float = CONVERGENCE_TOL,
                 max_period: int = MAX_PERIOD, stop_when_periodic: bool = True
                 ) -> SimulationResult:
    """Forward iteration of any engine's map, in Python (the same rules as the compiled loop)."""
    rows = [(0.0, v0, delta0)]
    t, v, d = 0.0, v0, delta0
    prev = -1.0
    outcome, period = Outcome.RUNNING, 0
    for k in range(strides):
        s = rmap.step(v, d)
        if s.outcome is not Outcome.OK:
            outcome = s.outcome
            break
        if s.t_stance + s.t_flight <= _ref.ZERO_STRIDE * rmap.params.touchdown_length / v:
            outcome = Outcome.STUMBLED  # a contact that never loads the leg (ZERO_STRIDE)
            break
        t += s.t_stance + s.t_flight
        v, d = s.v, s.delta
        rows.append((t, v, d))
        step = _distance(v, d, rows[-2][1], rows[-2][2])
        if step <= tol and stop_when_periodic:
            ratio = step / prev if prev > 0 else 0.0
            if step == 0.0 or (ratio < 1.0 and step / (1.0 - ratio) <= 10 * tol):
                outcome, period = Outcome.PERIODIC, 1
                break
        prev = step
        found = 0
        cycles = step > _ref.CYCLE_MIN_SEPARATION * tol  # see reference.simulate
        for m in range(2, (max_period if cycles else 1) + 1):
            n = len(rows) - 1
            if n >= 2 * m and _distance(v, d, rows[n - m][1], rows[n - m][2]) <= tol and \
                    _distance(rows[n - 1][1], rows[n - 1][2], rows[n - 1 - m][1],
                              rows[n - 1 - m][2]) <= tol:
                found = m
                break
        if found and stop_when_periodic:
            period = found
            break
        if t >= time:
            break
    arr = np.array(rows, dtype=float)
    return SimulationResult(rmap.params.model, rmap.engine, outcome, len(rows) - 1,
                            float(arr[-1, 0]), arr, period)


# ---------------------------------------------------------------------------------------
# Fixed points and Floquet multipliers

@dataclass(frozen=True)
class FixedPoint:
    v: float                      #: touchdown speed (m/s)
    delta: float                  #: touchdown direction (rad)
    multipliers: tuple[complex, ...]  #: non-trivial Floquet multipliers (eigenvalues of DP)
    stable: bool                  #: all |lambda| < 1
    residual: float               #: |P(x) - x| at the reported point (m/s and rad)

    @property
    def delta_deg(self) -> float:
        return math.degrees(self.delta)


#: finite-difference step of the Jacobian (rad for delta; relative for v). With the map
#: evaluated at rtol = 1e-12 the rounding part of the error is ~1e-12/h = 1e-8 and the
#: truncation part h^2 |P'''|/6 ~ 1e-8 |P'''|; tests/test_poincare.py checks the result
#: against the contraction rate of forward iteration.
FD_STEP = 1e-4
FD_RTOL = 1e-12


def is_conservative(params: ModelParams) -> bool:
    return not isinstance(params, MuscleParams)


def fixed_points(params: ModelParams, v0: float, phi0: float, *, engine: str = "reference",
                 n_delta: int = 181, v_range: tuple[float, float] | None = None,
                 n_v: int = 40, **engine_options) -> list[FixedPoint]:
    """All fixed points of P at leg angle phi0, sorted by delta.

    Conservative models (slip, segmented): v_TD = v0 on the energy level, so P reduces to a
    1-D map delta -> delta'; all its roots on a grid of ``n_delta`` directions in [0, 90 deg)
    are bracketed and refined by Brent's method, then the multiplier dP/ddelta is taken by
    central differences at a tighter tolerance. Muscle model: 2-D map in (v, delta); the
    curves delta'(v, delta) = delta are traced over ``n_v`` speeds in ``v_range``
    (default [0.3 v0, 2.5 v0]) and sign changes of v' - v along them seed a 2-D Newton
    iteration with a finite-difference Jacobian, whose eigenvalues are the multipliers.
    """
    check_gait(v0, phi0)
    if n_delta < 3:
        raise ValueError(f"n_delta must be >= 3, got {n_delta!r}")
    if engine == "reference":
        coarse = ReferenceMap(params, phi0, v_scale=v0, rtol=1e-10)
        fine = ReferenceMap(params, phi0, v_scale=v0, rtol=FD_RTOL)
    else:
        coarse = fine = make_map(params, phi0, engine=engine, v_scale=v0, **engine_options)
    lo, hi = v_range if v_range is not None else (0.3 * v0, 2.5 * v0)
    if not 0 < lo < hi:
        raise ValueError(f"v_range must satisfy 0 < lo < hi, got {v_range!r}")
    hops: list[FixedPoint] = []
    if phi0 == 0.0:  # vertical hopping: delta = 90 deg is invariant
        hops = _hop_fixed_points(coarse, fine, [v0] if is_conservative(params)
                                 else list(np.linspace(lo, hi, n_v)))
    if is_conservative(params):
        return _dedupe(_fixed_points_1d(coarse, fine, v0, n_delta) + hops)
    return _dedupe(_fixed_points_2d(coarse, fine, np.linspace(lo, hi, n_v), n_delta) + hops)


def _eval(rmap: ReturnMap, v: float, d: float) -> tuple[bool, float, float]:
    if isinstance(rmap, ReferenceMap):
        code, v1, d1 = rmap(v, d)
        return code == _ref.OK, v1, d1
    s = rmap.step(v, d)
    return s.outcome is Outcome.OK, s.v, s.delta


def _delta_grid(n: int) -> np.ndarray:
    return np.linspace(0.0, math.radians(89.5), n)


def _roots_1d(fun, grid: np.ndarray, xtol: float) -> list[float]:
    vals = [fun(x) for x in grid]
    roots = []
    for a, b, fa, fb in zip(grid[:-1], grid[1:], vals[:-1], vals[1:]):
        if not (math.isfinite(fa) and math.isfinite(fb)):
            continue
        if fa == 0.0:
            roots.append(a)
        elif fa * fb < 0.0:
            try:
                r = brentq(lambda x: _finite(fun(x)), a, b, xtol=xtol, rtol=1e-15, maxiter=200)
            except (ValueError, RuntimeError):
                continue
            roots.append(r)
    return roots


def _finite(x: float) -> float:
    if not math.isfinite(x):
        raise ValueError("left the domain of the map")
    return x


def _fixed_points_1d(coarse: ReturnMap, fine: ReturnMap, v0: float, n: int) -> list[FixedPoint]:
    def g(rmap):
        def fun(d):
            ok, _, d1 = _eval(rmap, v0, d)
            return d1 - d if ok else math.nan
        return fun

    result = []
    for root in _roots_1d(g(coarse), _delta_grid(n), xtol=1e-10):
        try:
            root = brentq(lambda x: _finite(g(fine)(x)), root - 1e-7, root + 1e-7,
                          xtol=1e-14, rtol=1e-15)
        except (ValueError, RuntimeError):
            pass
        ok, v1, d1 = _eval(fine, v0, root)
        if not ok:
            continue
        residual = abs(d1 - root)
        if residual > 1e-7:  # a jump of the map, not a root
            continue
        h = FD_STEP
        okp, _, dp = _eval(fine, v0, root + h)
        okm, _, dm = _eval(fine, v0, root - h)
        if not (okp and okm):
            continue
        lam = (dp - dm) / (2 * h)
        result.append(FixedPoint(v=v0, delta=root, multipliers=(complex(lam),),
                                 stable=abs(lam) < 1.0, residual=max(residual, abs(v1 - v0) / v0)))
    return _dedupe(result)


def jacobian(rmap: ReturnMap, v: float, d: float, h: float = FD_STEP) -> np.ndarray | None:
    """Central-difference Jacobian of P in (ln v, delta) coordinates (None off the domain)."""
    J = np.zeros((2, 2))
    for j, (dv, dd) in enumerate(((v * h, 0.0), (0.0, h))):
        okp, vp, dp = _eval(rmap, v + dv, d + dd)
        okm, vm, dm = _eval(rmap, v - dv, d - dd)
        if not (okp and okm):
            return None
        J[0, j] = (math.log(vp) - math.log(vm)) / (2 * h)
        J[1, j] = (dp - dm) / (2 * h)
    return J


def _newton_2d(rmap: ReturnMap, v: float, d: float, iters: int = 30) -> FixedPoint | None:
    for _ in range(iters):
        ok, v1, d1 = _eval(rmap, v, d)
        if not ok:
            return None
        F = np.array([math.log(v1) - math.log(v), d1 - d])
        J = jacobian(rmap, v, d)
        if J is None:
            return None
        try:
            dx = np.linalg.solve(J - np.eye(2), -F)
        except np.linalg.LinAlgError:
            return None
        scale = min(1.0, 0.2 / max(abs(dx[0]), abs(dx[1]), 1e-300))  # damped
        v *= math.exp(scale * dx[0])
        d += scale * dx[1]
        if not (0 < v < 1e3 and -0.5 * math.pi < d < 0.5 * math.pi):
            return None
        if max(abs(dx[0]), abs(dx[1])) < 1e-11:
            break
    ok, v1, d1 = _eval(rmap, v, d)
    if not ok:
        return None
    residual = max(abs(v1 - v) / v, abs(d1 - d))
    if residual > 1e-8:
        return None
    J = jacobian(rmap, v, d)
    if J is None:
        return None
    lam = np.linalg.eigvals(J)
    lam = tuple(sorted((complex(x) for x in lam), key=lambda z: -abs(z)))
    return FixedPoint(v=v, delta=d, multipliers=lam, stable=all(abs(z) < 1 for z in lam),
                      residual=residual)


def _fixed_points_2d(coarse: ReturnMap, fine: ReturnMap, vgrid: np.ndarray, n_delta: int
                     ) -> list[FixedPoint]:
    grid = _delta_grid(n_delta)
    per_v = []  # per v: [(v, delta_root, v' - v)]
    for v in vgrid:
        def fun(d, v=v):
            ok, _, d1 = _eval(coarse, v, d)
            return d1 - d if ok else math.nan
        rows = []
        for r in _roots_1d(fun, grid, xtol=1e-9):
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
    found = [fp for fp in (_newton_2d(fine, v, d) for v, d in seeds) if fp is not None]
    return _dedupe(found)


def _hop_fixed_points(coarse: ReturnMap, fine: ReturnMap, vgrid: list[float]
                      ) -> list[FixedPoint]:
    """Fixed points on the invariant line delta = 90 deg of a vertical leg (phi0 = 0).

    The map is mirror-symmetric about delta = 90 deg (a backward hop is the mirror image of a
    forward one), so d delta'/d delta is the one-sided difference from below, and by the
    same symmetry the speed and direction perturbations decouple: the multipliers are
    dv'/dv and d delta'/d delta.
    """
    half = 0.5 * math.pi
    h = FD_STEP

    def g(rmap, v):
        ok, v1, _ = _eval(rmap, v, half)
        return v1 - v if ok else math.nan

    if len(vgrid) == 1:  # conservative: every hop is periodic (v' = v)
        roots = list(vgrid)
    else:
        roots = []
        for r in _roots_1d(lambda v: g(coarse, v), np.asarray(vgrid), xtol=1e-10):
            try:
                r = brentq(lambda v: _finite(g(fine, v)), r * (1 - 1e-6), r * (1 + 1e-6),
                           xtol=1e-13, rtol=1e-15)
            except (ValueError, RuntimeError):
                pass
            roots.append(r)
    out = []
    for v in roots:
        ok, v1, d1 = _eval(fine, v, half)
        okm, _, dm = _eval(fine, v, half - h)
        if not (ok and okm):
            continue
        lam_d = (half - dm) / h
        if len(vgrid) == 1:
            mult: tuple[complex, ...] = (complex(lam_d),)
        else:
            okp, vp, _ = _eval(fine, v * (1 + h), half)
            okq, vq, _ = _eval(fine, v * (1 - h), half)
            if not (okp and okq):
                continue
            lam_v = (vp - vq) / (2 * h * v)
            mult = tuple(sorted((complex(lam_v), complex(lam_d)), key=lambda z: -abs(z)))
        residual = max(abs(v1 - v) / v, abs(d1 - half))
        if residual > 1e-7:
            continue
        out.append(FixedPoint(v=v, delta=half, multipliers=mult,
                              stable=all(abs(z) < 1 for z in mult), residual=residual))
    return out


def _dedupe(points: list[FixedPoint]) -> list[FixedPoint]:
    out: list[FixedPoint] = []
    for fp in sorted(points, key=lambda f: f.delta):
        if out and abs(fp.delta - out[-1].delta) < 1e-7 and abs(fp.v - out[-1].v) < 1e-6 * fp.v:
            continue
        out.append(fp)
    return out
