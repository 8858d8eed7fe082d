"""Two-parameter continuation of the folds and flips of a conservative leg's touchdown map:
the boundary curves of its stable region in the plane of touchdown speed v0 (the energy
level) and leg angle phi0, the paper's Fig. 5 plane.

On an energy level the map is delta -> P(delta; v, phi0). A fold (lambda = +1) or a flip
(lambda = -1) is a solution z = (v / V_UNIT, phi0, delta) of the two equations

    G(z) = (P(delta) - delta, lambda(delta) - target) = 0,

a curve in three dimensions (AUTO's and MatCont's codimension-one curves in two
parameters). It is followed by pseudo-arclength continuation: the unit tangent is the null
vector of the 2 x 3 derivative DG, a step h along it predicts the next point and Newton's
method on G = 0, t . (z - z_pred) = 0 corrects it; the step grows after an easy correction
and halves after a failed one. lambda is the Richardson extrapolation of the package's
central difference of the map (continuation.py), DG central differences of G (step
DG_STEP). The map is the reference at FD_RTOL, or the MuJoCo engine's.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..maps import make_map
from ..params import ModelParams
from ..section import OK
from .fixed_points import FD_RTOL, FD_STEP, jacobian

#: the speed's unit in the arclength (m/s): a step of 1 in v/V_UNIT weighs as 1 rad
V_UNIT = 10.0
#: step of DG's central differences (in z's units)
DG_STEP = 1e-6
#: a corrected point is on the curve when |G| is at most this (rad; lambda: dimensionless)
CURVE_TOL = 1e-10
#: ... or, once Newton's iteration stalls, at most this: G's noise floor (its multiplier a
#: Richardson difference of strides at rtol 1e-12) was measured at up to 4.7e-10 on the
#: SLIP's and the segmented leg's curves at 4-10 m/s, so CURVE_TOL alone failed on luck
#: (a seed moved by 1e-11 stalled a landing at 1.1e-10); 4x the floor
NOISE_TOL = 2e-9
#: Newton iterations of a correction or a landing, and halvings of a step that fails or
#: grows the residual more than tenfold (a seed far from the curve)
NEWTON_ITER, BACKTRACK = 12, 4
TARGETS = {"fold": 1.0, "flip": -1.0}


@dataclass(frozen=True)
class CurvePoint:
    v: float          #: m/s
    phi0: float       #: rad
    delta: float      #: rad
    residual: float   #: max |G| at the point


@dataclass(frozen=True)
class BoundaryCurve:
    """One fold or flip curve, ordered along its arclength."""

    model: str
    type: str                         #: "fold" or "flip"
    points: tuple[CurvePoint, ...]
    ends: tuple[str, str]             #: why each end stopped
    strides: int

    def v(self) -> np.ndarray:
        return np.array([p.v for p in self.points])

    def phi0_deg(self) -> np.ndarray:
        return np.degrees([p.phi0 for p in self.points])


class _Failed(Exception):
    pass


class _G:
    def __init__(self, params: ModelParams, kind: str, engine: str) -> None:
        if kind not in TARGETS:
            raise InputError(f"a boundary curve is a fold or a flip, got {kind!r}")
        self.params, self.target, self.engine = params, TARGETS[kind], engine
        self.options = {"rtol": FD_RTOL} if engine == "reference" else {}
        self.strides = 0

    def __call__(self, z: np.ndarray) -> np.ndarray:
        v, phi0, d = float(z[0]) * V_UNIT, float(z[1]), float(z[2])
        if not (v > 0.0 and 0.0 <= phi0 < 0.5 * math.pi and 0.0 < d < 0.5 * math.pi):
            raise _Failed("left the map's domain")
        rmap = make_map(self.params, phi0, engine=self.engine, v_scale=v, **self.options)
        code, _, d1 = rmap(v, d)
        if code != OK:
            raise _Failed("a stride failed")
        lam = []
        for h in (FD_STEP, 2 * FD_STEP):
            J = jacobian(rmap, v, d, h)
            if J is None:
                raise _Failed("a stride of the multiplier's difference failed")
            lam.append(float(J[1, 1]))
        self.strides += 9
        return np.array([d1 - d, (4.0 * lam[0] - lam[1]) / 3.0 - self.target])

    def derivative(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        g = self(z)
        D = np.empty((2, 3))
        for k in range(3):
            e = np.zeros(3)
            e[k] = DG_STEP
            D[:, k] = (self(z + e) - self(z - e)) / (2 * DG_STEP)
        return g, D


def _tangent(D: np.ndarray, previous: np.ndarray | None, sign: float) -> np.ndarray:
    t = np.linalg.svd(D)[2][-1]
    if previous is not None:
        return t if float(t @ previous) >= 0.0 else -t
    return t if t[0] * sign > 0 else -t


def _correct(G: _G, z: np.ndarray, t: np.ndarray, max_iter: int = NEWTON_ITER
             ) -> tuple[np.ndarray, np.ndarray, float, int]:
    """Newton on G = 0 and t . (z - z_pred) = 0 from z_pred = z: (z, DG at z, max |G|,
    iterations)."""
    return _newton(G, z, t, float(t @ z), max_iter, least=1)


def _land(G: _G, z: np.ndarray, k: int, value: float, max_iter: int = NEWTON_ITER) -> np.ndarray:
    """The curve's point with z[k] = value (a window's edge), by Newton from z."""
    z = z.copy()
    z[k] = value
    row = np.zeros(3)
    row[k] = 1.0
    try:
        return _newton(G, z, row, value, max_iter, least=0)[0]
    except _Failed as e:
        raise _Failed(f"the landing on the window's edge did not converge: {e}") from None


def _newton(G: _G, z: np.ndarray, row: np.ndarray, value: float, max_iter: int, least: int
            ) -> tuple[np.ndarray, np.ndarray, float, int]:
    """Newton on (G(z), row . z - value) = 0 from z, at least ``least`` steps: done at
    |G| <= CURVE_TOL, else the best iterate once |G| is at its noise floor (<= NOISE_TOL);
    a step that fails or grows |G| tenfold is halved (BACKTRACK times)."""
    g, D = G.derivative(z)
    best = (math.inf, z, D, 0)
    for it in range(max_iter + 1):
        r = float(np.max(np.abs(g)))
        if r < best[0]:
            best = (r, z, D, it)
        if r <= CURVE_TOL and it >= least:
            return z, D, r, it
        if it == max_iter:
            break
        try:
            dz = np.linalg.solve(np.vstack([D, row]), -np.append(g, float(row @ z) - value))
        except np.linalg.LinAlgError:
            raise _Failed("singular extended Jacobian") from None
        z, g, D = _damped(G, z, dz, r)
    if best[0] <= NOISE_TOL and best[3] >= least:
        return best[1], best[2], best[0], best[3]
    raise _Failed(f"the corrector did not converge (max |G| {best[0]:.1e})")


def _damped(G: _G, z: np.ndarray, dz: np.ndarray, r: float):
    """z + s dz for the first s in 1, 1/2, ... whose G exists and is at most 10 r (or at
    the noise floor), with G and DG there."""
    why = "a step of the corrector failed"
    for _ in range(BACKTRACK + 1):
        try:
            g, D = G.derivative(z + dz)
        except _Failed as e:
            why = str(e)
        else:
            if float(np.max(np.abs(g))) <= max(10.0 * r, NOISE_TOL):
                return z + dz, g, D
            why = "the residual grew on every shortened step"
        dz = 0.5 * dz
    raise _Failed(why)


def curve_at_speed(params: ModelParams, kind: str, v: float, near: CurvePoint, *,
                   engine: str = "reference") -> CurvePoint:
    """The fold or flip curve's point at speed v (m/s), by Newton from the curve point
    ``near`` (damped; done at the map's noise floor). NumericalFailure if it does not
    converge (a start too far from the curve, or the curve not reaching v there)."""
    from ..errors import NumericalFailure

    G = _G(params, kind, engine)
    if not (math.isfinite(v) and v > 0):
        raise InputError(f"the speed must be a finite number > 0 m/s, got {v!r}")
    try:
        z = _land(G, np.array([near.v / V_UNIT, near.phi0, near.delta]), 0, v / V_UNIT)
    except (_Failed, np.linalg.LinAlgError) as e:
        raise NumericalFailure(f"no {kind} point at {v:g} m/s next to the given one ({e})"
                               ) from None
    return CurvePoint(float(z[0] * V_UNIT), float(z[1]), float(z[2]), float(np.max(np.abs(G(z)))))


def _exit(G, za, zb, box) -> np.ndarray | None:
    """Where the chord from za (inside the window) to zb (outside) leaves it, landed on the
    curve; None if that fails."""
    best = None
    for k, lo, hi in box:
        for edge in (lo, hi):
            if (zb[k] - edge) * (za[k] - edge) < 0:
                s = (edge - za[k]) / (zb[k] - za[k])
                if best is None or s < best[0]:
                    best = (s, k, edge)
    if best is None:
        return None
    s, k, edge = best
    try:
        return _land(G, za + s * (zb - za), k, edge)
    except (_Failed, np.linalg.LinAlgError):
        return None


def continue_curve(params: ModelParams, kind: str, v: float, phi0: float, delta: float, *,
                   v_range: tuple[float, float], phi_range: tuple[float, float],
                   step: float = 5e-3, max_step: float = 5e-3, max_points: int = 2000,
                   engine: str = "reference") -> BoundaryCurve:
    """The fold or flip curve through the point (v m/s, phi0 rad, delta rad) near it,
    continued both ways while v and phi0 stay in their ranges (m/s, rad)."""
    G = _G(params, kind, engine)
    box = ((0, v_range[0] / V_UNIT, v_range[1] / V_UNIT), (1, phi_range[0], phi_range[1]))
    z, D, res, _ = _correct(G, np.array([v / V_UNIT, phi0, delta]), np.array([0.0, 1.0, 0.0]))
    runs = []
    for sign in (-1.0, 1.0):
        pts, t, h, why = [(z, res)], _tangent(D, None, sign), step, "max_points"
        while len(pts) < max_points:
            za = pts[-1][0]
            try:
                zb, Db, rb, iters = _correct(G, za + h * t, t)
            except _Failed as e:
                h *= 0.5
                if h < 1e-7:
                    why = f"step underflow: {e}"
                    break
                continue
            vb, pb = zb[0] * V_UNIT, zb[1]
            if not (v_range[0] <= vb <= v_range[1] and phi_range[0] <= pb <= phi_range[1]):
                why = "window"
                edge = _exit(G, za, zb, box)
                if edge is not None:
                    pts.append((edge, float(np.max(np.abs(G(edge))))))
                break
            t = _tangent(Db, t, sign)
            pts.append((zb, rb))
            if iters <= 3:
                h = min(1.5 * h, max_step)
        runs.append((pts, why))
    (down, why_down), (up, why_up) = runs
    ordered = down[::-1] + up[1:]
    points = tuple(CurvePoint(float(q[0] * V_UNIT), float(q[1]), float(q[2]), r)
                   for q, r in ordered)
    return BoundaryCurve(params.model, kind, points, (why_down, why_up), G.strides)


def _perimeter(v: float, p: float, box) -> float:
    """Position of a point on the window's edge, counter-clockwise from its lower left
    corner: [0, 1) bottom, [1, 2) right, [2, 3) top, [3, 4) left."""
    (vlo, vhi), (plo, phi) = box
    tol = 1e-9
    if abs(p - plo) <= tol * max(1.0, abs(plo)) and v < vhi:
        return (v - vlo) / (vhi - vlo)
    if abs(v - vhi) <= tol * vhi and p < phi:
        return 1.0 + (p - plo) / (phi - plo)
    if abs(p - phi) <= tol * phi and v > vlo:
        return 2.0 + (vhi - v) / (vhi - vlo)
    if abs(v - vlo) <= tol * vlo:
        return 3.0 + (phi - p) / (phi - plo)
    raise InputError(f"({v:g} m/s, {p:g} deg) is not on the window's edge")


def stable_polygon(flip: BoundaryCurve, fold: BoundaryCurve, v_range: tuple[float, float],
                   phi_range_deg: tuple[float, float]) -> np.ndarray:
    """The stable region bounded by a flip curve below and a fold curve above, each running
    from the edge of the map's domain (the orbit's touchdown turning horizontal, delta -> 0)
    to the window's edge, as a polygon (rows v m/s, phi0 deg): the flip curve, the window's
    edge counter-clockwise to the fold curve's exit, the fold curve back; the short chord
    joining the two domain-edge ends closes it."""
    box = (tuple(v_range), tuple(phi_range_deg))
    curves = []
    for c in (flip, fold):
        pts = np.column_stack([c.v(), c.phi0_deg()])
        ends = c.ends
        if ends[0] == "window" and ends[1] != "window":
            pts, ends = pts[::-1], ends[::-1]
        if ends[1] != "window" or ends[0] == "window":
            raise InputError(f"the {c.type} curve does not run from the domain's edge to the "
                             f"window's (ends: {ends[0]}; {ends[1]})")
        curves.append(pts)
    a, b = curves
    sa, sb = _perimeter(*a[-1], box), _perimeter(*b[-1], box)
    corners = [(box[0][1], box[1][0]), (box[0][1], box[1][1]), (box[0][0], box[1][1]),
               (box[0][0], box[1][0])]
    walk, s = [], sa
    end = sb if sb >= sa else sb + 4.0
    for k in range(1, 9):
        if k > s and k < end:
            walk.append(corners[(k - 1) % 4])
    return np.vstack([a, np.array(walk).reshape(-1, 2), b[::-1]])


def polygon_area(poly: np.ndarray) -> float:
    """Signed area of a closed polygon (shoelace; counter-clockwise positive)."""
    x, y = poly[:, 0], poly[:, 1]
    return float(0.5 * (np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def band_curves(params: ModelParams, v: float, phi0: float, delta: float, *,
                v_range: tuple[float, float], phi_range: tuple[float, float],
                engine: str = "reference", max_step: float = 5e-3) -> dict[str, BoundaryCurve]:
    """The flip and fold curves of the stable band at speed v through the stable fixed point
    next to (phi0, delta) (rad): the band's edges located by continuation in phi0 at v, then
    each continued in (v, phi0) over the window (m/s, rad)."""
    from .continuation import continue_fixed_points

    br = continue_fixed_points(params, v, start=(phi0, delta), lo=max(phi_range[0], 1e-3),
                               hi=phi_range[1], engine=engine)
    stable = [p for p in br.points if p.stable]
    if not stable:
        raise InputError(f"no stable fixed point on the branch from phi0 = "
                         f"{math.degrees(phi0):g} deg at {v:g} m/s")
    mid = min(stable, key=lambda p: abs(p.param - phi0))
    out = {}
    for kind, below in (("flip", True), ("fold", False)):
        edges = [b for b in br.of_type(kind) if (b.param_value < mid.param) == below]
        if edges:
            b = min(edges, key=lambda b: abs(b.param_value - mid.param))
            out[kind] = continue_curve(params, kind, v, b.param_value, b.delta,
                                       v_range=v_range, phi_range=phi_range, engine=engine,
                                       max_step=max_step)
    return out


def curves_from_sweep(ds, params: ModelParams | None = None, max_step: float = 5e-3
                      ) -> dict[str, BoundaryCurve]:
    """The flip and fold curves of a conservative leg's Fig. 5 sweep: seeded at the middle
    stable cell of the speed row with the most stable cells, over the sweep's window."""
    from .. import legs
    from .metrics import periodic

    if params is None:
        params = legs.saved_params(ds.attrs)
    st = periodic(ds)
    if not st.any():
        raise InputError("the sweep has no stable cell to start the curves from")
    i = int(np.argmax(st.sum(axis=1)))
    j = int(np.nonzero(st[i])[0][len(np.nonzero(st[i])[0]) // 2])
    v0, phis = ds["v0"].values, ds["phi0_deg"].values
    return band_curves(params, float(v0[i]), math.radians(float(phis[j])),
                       math.radians(float(ds["delta_td_deg"].values[i, j])),
                       v_range=(float(v0.min()), float(v0.max())),
                       phi_range=(math.radians(float(phis.min())), math.radians(float(phis.max()))),
                       max_step=max_step)


def stable_area(curves: dict[str, BoundaryCurve], v_range, phi_range_deg) -> float:
    """The stable area (m/s x deg) between a band's flip and fold curves over the window."""
    return polygon_area(stable_polygon(curves["flip"], curves["fold"], v_range, phi_range_deg))


@dataclass(frozen=True)
class GridCheck:
    """A Fig. 5 grid against the stable region's polygon: which cells lie on the side their
    outcome says."""

    stable_inside: int               #: PERIODIC cells inside the region
    unstable_outside: int            #: other cells outside it
    #: (v0, phi0 deg, outcome name, distance from the boundary in grid steps) of the cells on
    #: the other side: a stable cell outside, or a cell inside whose run did not converge
    misplaced: tuple[tuple[float, float, str, float], ...]

    def beyond(self, steps: float = 1.0) -> list[tuple[float, float, str, float]]:
        """The misplaced cells farther than ``steps`` grid steps from the boundary."""
        return [m for m in self.misplaced if m[3] > steps]


def _distance(points: np.ndarray, poly: np.ndarray) -> np.ndarray:
    """Distance of each point from the polygon's edges (the same units as both)."""
    a, b = poly, np.roll(poly, -1, axis=0)
    ab = b - a
    L = np.maximum((ab ** 2).sum(axis=1), 1e-300)
    out = np.full(len(points), np.inf)
    for k, p in enumerate(points):
        t = np.clip(((p - a) * ab).sum(axis=1) / L, 0.0, 1.0)
        d = a + t[:, None] * ab - p
        out[k] = float(np.sqrt((d ** 2).sum(axis=1)).min())
    return out


def check_grid(ds, poly: np.ndarray) -> GridCheck:
    """Each cell of a Fig. 5 sweep inside or outside the polygon (v, phi0 deg), against its
    outcome (PERIODIC: inside), with the misplaced cells' distances in grid steps (the grid's
    spacing scales each axis)."""
    from matplotlib.path import Path

    from .metrics import outcome_names, periodic

    v0, phis = ds["v0"].values, ds["phi0_deg"].values
    dv, dp = float(np.diff(v0).min()), float(np.diff(phis).min())
    V, PH = np.meshgrid(v0, phis, indexing="ij")
    pts = np.column_stack([V.ravel(), PH.ravel()])
    inside = Path(poly).contains_points(pts).reshape(V.shape)
    st = periodic(ds)
    names = outcome_names(ds)
    wrong = np.argwhere(st != inside)
    scale = np.array([dv, dp])
    dist = _distance(pts.reshape(V.shape + (2,))[tuple(wrong.T)] / scale, poly / scale) if len(
        wrong) else np.array([])
    misplaced = tuple((float(v0[i]), float(phis[j]), names[int(ds["outcome"].values[i, j])],
                       float(d)) for (i, j), d in zip(wrong, dist))
    return GridCheck(int((st & inside).sum()), int((~st & ~inside).sum()), misplaced)
