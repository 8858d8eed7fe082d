"""Pseudo-arclength continuation in phi0 of the fixed points of a 2-D touchdown map (the
muscle leg: speed and direction both change from stride to stride).

The fixed points z = (u, ln v, delta), u = phi0 (rad), solve F(z) = P_u(v, delta) -
(v, delta) = 0 in (ln v, delta): a curve in three dimensions. From a point on it, a step h
along the unit tangent (the null vector of the 2 x 3 derivative [F_u, J - I], J the map's
Jacobian in (ln v, delta)) predicts the next point, and Newton's method on F = 0 and
t . (z - z_pred) = 0 corrects it: the chord method, which keeps the derivative of the point
the step started from while the residual halves at each iteration (one stride an iteration
instead of seven; the derivative is taken afresh where it does not). The multipliers are
the eigenvalues of J (the package's central differences on the map at FD_RTOL). Stability
changes are detected between successive points by the test functions of a 2 x 2 map and
located by Brent's method in the arclength along the chord, each trial point corrected onto
the curve:

* fold: det(J - I) (a multiplier +1);
* flip: det(J + I) (a multiplier -1);
* Neimark-Sacker: det(J) - 1 while the multipliers are a complex pair (|lambda| = 1).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..maps import make_map
from ..params import ModelParams, check_gait
from .fixed_points import FD_RTOL, FD_STEP, jacobian, nearest_fixed_point

CORRECTOR_TOL = 1e-11
CORRECTOR_ITER = 12    #: corrector iterations before a step counts as failed
LOCATE_TOL = 1e-10     #: arclength bracket of a located point (scaled units)
MIN_STEP = 1e-6        #: the shortest step (scaled units): the branch ends there


@dataclass(frozen=True)
class Point2D:
    phi0: float            #: rad
    v: float               #: m/s
    delta: float           #: rad
    multipliers: tuple[complex, complex]

    @property
    def stable(self) -> bool:
        return max(abs(m) for m in self.multipliers) < 1.0


@dataclass(frozen=True)
class Bifurcation2D:
    type: str              #: "fold", "flip" or "neimark_sacker"
    phi0: float
    v: float
    delta: float
    multipliers: tuple[complex, complex]
    residual: float        #: |test function| at the located point


class _Failed(Exception):
    pass


class _Curve:
    def __init__(self, params: ModelParams, engine: str):
        self.params, self.engine = params, engine
        self.opts = {"rtol": FD_RTOL} if engine == "reference" else {}
        self.strides = 0
        self._aimed = None  # a map that moves to each (phi0, v) in place, where it can

    def _map(self, u, v):
        if not 0.0 <= u < 0.5 * math.pi:
            raise _Failed("phi0 left [0, 90 deg)")
        if self._aimed is not None:
            return self._aimed.aim(u, v)
        m = make_map(self.params, u, engine=self.engine, v_scale=v, **self.opts)
        if hasattr(m, "aim"):
            self._aimed = m
        return m

    def F(self, z: np.ndarray) -> np.ndarray:
        u, lv, d = z
        v = math.exp(lv)
        code, v1, d1 = self._map(u, v)(v, d)
        self.strides += 1
        if code != 0:
            raise _Failed("a stride failed")
        return np.array([math.log(v1) - lv, d1 - d])

    def jac(self, z: np.ndarray) -> np.ndarray:
        """J of the map in (ln v, delta) at z (central differences)."""
        u, lv, d = z
        v = math.exp(lv)
        J = jacobian(self._map(u, v), v, d, FD_STEP)
        self.strides += 4
        if J is None:
            raise _Failed("a stride of the multiplier's difference failed")
        return J

    def derivative(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(DF: 2 x 3, J)."""
        J = self.jac(z)
        h = FD_STEP
        fu = (self.F(z + [h, 0, 0]) - self.F(z - [h, 0, 0])) / (2 * h)
        return np.column_stack([fu, J - np.eye(2)]), J


def _tangent(DF: np.ndarray, previous: np.ndarray | None, sign: float) -> np.ndarray:
    t = np.linalg.svd(DF)[2][-1]
    if previous is not None:
        return t if float(t @ previous) >= 0 else -t
    return t if t[0] * sign > 0 else -t


def _correct(curve: _Curve, z: np.ndarray, t: np.ndarray, DF: np.ndarray | None = None
             ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Newton on F = 0, t.(z - z0) = 0 from the prediction z; (z, DF, J) at the result.

    With ``DF`` (the derivative at the point the step started from) the iteration keeps
    that matrix (the chord method: one stride per iteration instead of seven) for as long as
    it halves the residual each time, and takes the derivative afresh where it does not."""
    z0, A, best = z.copy(), None if DF is None else np.vstack([DF, t]), math.inf
    for _ in range(CORRECTOR_ITER):
        f = curve.F(z)
        r = float(np.max(np.abs(f)))
        if r < CORRECTOR_TOL:
            DF, J = curve.derivative(z)
            return z, DF, J
        if A is None or r > 0.5 * best:
            A = np.vstack([curve.derivative(z)[0], t])
        best = min(best, r)
        z = z - np.linalg.solve(A, np.concatenate([f, [t @ (z - z0)]]))
    raise _Failed("the corrector did not converge")


def _tests(J: np.ndarray) -> dict[str, float]:
    lam = np.linalg.eigvals(J)
    complex_pair = abs(lam[0].imag) > 1e-12
    return {"fold": float(np.linalg.det(J - np.eye(2))),
            "flip": float(np.linalg.det(J + np.eye(2))),
            "neimark_sacker": float(np.linalg.det(J) - 1.0) if complex_pair else math.nan}


def _point(z, J) -> Point2D:
    lam = np.linalg.eigvals(J)
    return Point2D(float(z[0]), math.exp(z[1]), float(z[2]), (complex(lam[0]), complex(lam[1])))


def _locate(curve, kind, a, b, DFa) -> Bifurcation2D | None:
    """The root in the arclength of the test function of ``kind``, which changed sign
    between two successive points a = (z, J) and b (Brent's method, each trial point
    corrected onto the curve across the chord; DFa: the derivative at a)."""
    from scipy.optimize import brentq

    (za, Ja), (zb, Jb) = a, b
    hi = float(np.linalg.norm(zb - za))
    chord = (zb - za) / hi
    at = {0.0: (za, Ja, _tests(Ja)[kind]), hi: (zb, Jb, _tests(Jb)[kind])}

    def test(s: float) -> float:
        if s not in at:
            z, _, J = _correct(curve, za + s * chord, chord, DFa)
            at[s] = (z, J, _tests(J)[kind])
        return at[s][2]

    s = brentq(test, 0.0, hi, xtol=LOCATE_TOL, rtol=4 * np.finfo(float).eps)
    test(s)
    z, J, fm = at[s]
    if not math.isfinite(fm):
        return None
    p = _point(z, J)
    return Bifurcation2D(kind, p.phi0, p.v, p.delta, p.multipliers, abs(fm))


def _changes(curve, z, J, DF, zn, Jn) -> list[Bifurcation2D]:
    """The bifurcations between two successive branch points, located (DF: the derivative
    at the first)."""
    found = []
    for kind, fa in _tests(J).items():
        fb = _tests(Jn)[kind]
        if math.isfinite(fa) and math.isfinite(fb) and (fa > 0) != (fb > 0):
            b = _locate(curve, kind, (z, J), (zn, Jn), DF)
            if b is not None:
                found.append(b)
    return found


def bounds_stable(points: list[Point2D], b: Bifurcation2D) -> bool:
    """Does the bifurcation b end a stable part of the branch? One of the two branch points
    next to it (in phi0 and ln v) is stable."""
    near = sorted(points, key=lambda p: math.hypot(p.phi0 - b.phi0, math.log(p.v / b.v)))
    return any(p.stable for p in near[:2])


def _follow(curve: _Curve, start, sign: float, window: tuple[float, float, float, float],
            step: float, max_step: float, max_points: int):
    """The branch from ``start`` = (z, t, J, DF) one way, within ``window`` = (phi0 lo, hi
    (rad), ln v lo, hi): its points and bifurcations."""
    pts, bifs, h = [start], [], step
    lo, hi, lv_lo, lv_hi = window
    while len(pts) < max_points:
        z, t, J, DF = pts[-1]
        try:
            zn, DFn, Jn = _correct(curve, z + h * t, t, DF)
            if not (lo <= zn[0] <= hi and lv_lo <= zn[1] <= lv_hi):
                break
            found = _changes(curve, z, J, DF, zn, Jn)
        except _Failed:  # the step (or locating a bifurcation on it) again, shorter
            h *= 0.5
            if h < MIN_STEP:
                break
            continue
        bifs.extend(found)
        pts.append((zn, _tangent(DFn, t, sign), Jn, DFn))
        h = min(1.5 * h, max_step)
    return pts, bifs


def continue_2d(params: ModelParams, phi0: float, v: float, delta: float, *, lo: float,
                hi: float, speeds: tuple[float, float] = (0.0, math.inf), step: float = 5e-3,
                max_step: float = 2e-2, max_points: int = 400, engine: str = "reference"
                ) -> tuple[list[Point2D], list[Bifurcation2D]]:
    """The branch of fixed points through the one next to (v, delta) at phi0 (rad),
    continued both ways within lo <= phi0 <= hi and ``speeds`` (m/s; the branch ends at the
    first step outside), and its folds, flips and Neimark-Sacker points located on it. A
    step whose corrector, or the location of a bifurcation on it, fails is taken again at
    half the length; the branch ends where the step is shorter than MIN_STEP."""
    check_gait(v, phi0, min(max(delta, 0.0), 0.5 * math.pi))
    fp = nearest_fixed_point(params, phi0, v, delta, engine=engine)
    if fp is None:
        raise InputError(f"no fixed point next to v = {v:g} m/s, delta = "
                         f"{math.degrees(delta):g} deg at phi0 = {math.degrees(phi0):g} deg")
    curve = _Curve(params, engine)
    z0 = np.array([phi0, math.log(fp.v), fp.delta])
    try:
        DF0, J0 = curve.derivative(z0)
    except _Failed as e:
        raise InputError(f"the map fails next to the fixed point at phi0 = "
                         f"{math.degrees(phi0):g} deg ({e}): no branch") from None
    window = (lo, hi, math.log(speeds[0]) if speeds[0] > 0 else -math.inf,
              math.log(speeds[1]))
    (down, bdown), (up, bup) = (
        _follow(curve, (z0, _tangent(DF0, None, sign), J0, DF0), sign, window, step,
                max_step, max_points) for sign in (-1.0, 1.0))
    points = [_point(z, J) for z, _, J, _ in down[::-1] + up[1:]]
    return points, bdown[::-1] + bup
