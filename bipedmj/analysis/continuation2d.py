"""Pseudo-arclength continuation in phi0 of the fixed points of a 2-D touchdown map (the
muscle leg: speed and direction both change from stride to stride).

The fixed points z = (u, ln v, delta), u = phi0 (rad), solve F(z) = P_u(v, delta) -
(v, delta) = 0 in (ln v, delta): a curve in three dimensions. From a point on it, a step h
along the unit tangent (the null vector of the 2 x 3 derivative [F_u, J - I], J the map's
Jacobian in (ln v, delta)) predicts the next point, and Newton's method on F = 0 and
t . (z - z_pred) = 0 corrects it. The multipliers are the eigenvalues of J (the package's
central differences on the map at FD_RTOL). Stability changes are detected between
successive points by the test functions of a 2 x 2 map and located by bisection in the
arclength, each trial point corrected onto the curve:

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
LOCATE_TOL = 1e-10     #: arclength bracket of a located point (scaled units)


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

    def _map(self, u, v):
        if not 0.0 <= u < 0.5 * math.pi:
            raise _Failed("phi0 left [0, 90 deg)")
        return make_map(self.params, u, engine=self.engine, v_scale=v, **self.opts)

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


def _correct(curve: _Curve, z: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray,
                                                                   np.ndarray]:
    """Newton on F = 0, t.(z - z0) = 0 from the prediction z; (z, DF, J) at the result."""
    z0 = z.copy()
    for _ in range(8):
        f = curve.F(z)
        DF, J = curve.derivative(z)
        g = np.concatenate([f, [t @ (z - z0)]])
        if np.max(np.abs(f)) < CORRECTOR_TOL:
            return z, DF, J
        z = z - np.linalg.solve(np.vstack([DF, t]), g)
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


def _locate(curve, kind, za, zb) -> Bifurcation2D | None:
    """Bisection in the arclength between two points whose test function of ``kind``
    changed sign."""
    fa = _tests(curve.jac(za))[kind]
    lo, hi = 0.0, float(np.linalg.norm(zb - za))
    chord = (zb - za) / hi
    z, J = zb, curve.jac(zb)
    while hi - lo > LOCATE_TOL:
        mid = 0.5 * (lo + hi)
        z, _, J = _correct(curve, za + mid * chord, chord)
        fm = _tests(J)[kind]
        if not math.isfinite(fm):
            return None
        if (fm > 0) == (fa > 0):
            lo, fa = mid, fm
        else:
            hi = mid
    p = _point(z, J)
    return Bifurcation2D(kind, p.phi0, p.v, p.delta, p.multipliers, abs(_tests(J)[kind]))


def bounds_stable(points: list[Point2D], b: Bifurcation2D) -> bool:
    """Does the bifurcation b end a stable part of the branch? One of the two branch points
    next to it (in phi0 and ln v) is stable."""
    near = sorted(points, key=lambda p: math.hypot(p.phi0 - b.phi0, math.log(p.v / b.v)))
    return any(p.stable for p in near[:2])


def continue_2d(params: ModelParams, phi0: float, v: float, delta: float, *, lo: float,
                hi: float, step: float = 5e-3, max_step: float = 2e-2, max_points: int = 400,
                engine: str = "reference") -> tuple[list[Point2D], list[Bifurcation2D]]:
    """The branch of fixed points through the one next to (v, delta) at phi0 (rad),
    continued both ways within lo <= phi0 <= hi, and its folds, flips and Neimark-Sacker
    points located on it."""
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
    runs = []
    for sign in (-1.0, 1.0):
        pts, bifs = [(z0, _tangent(DF0, None, sign), J0)], []
        h = step
        while len(pts) < max_points:
            z, t, J = pts[-1]
            try:
                zn, DFn, Jn = _correct(curve, z + h * t, t)
            except _Failed:
                h *= 0.5
                if h < 1e-6:
                    break
                continue
            if not lo <= zn[0] <= hi:
                break
            tn = _tangent(DFn, t, sign)
            for kind, fa in _tests(J).items():
                fb = _tests(Jn)[kind]
                if math.isfinite(fa) and math.isfinite(fb) and (fa > 0) != (fb > 0):
                    b = _locate(curve, kind, z, zn)
                    if b is not None:
                        bifs.append(b)
            pts.append((zn, tn, Jn))
            h = min(1.5 * h, max_step)
        runs.append((pts, bifs))
    (down, bdown), (up, bup) = runs
    points = [_point(z, J) for z, _, J in down[::-1] + up[1:]]
    return points, bdown[::-1] + bup
