"""The zero curves of delta' - delta, traced across a 2-D map's search window.

The fixed points of the touchdown map P(v, delta) lie where both residuals vanish,
r1 = ln(v'/v) and r2 = delta' - delta. Each curve r2 = 0 is followed from a point on it in
both directions by pseudo-arclength steps (a secant predictor along the last chord, a
secant corrector along the normal) until it leaves the window, ends where strides fail,
stalls, or closes on itself. Its nodes carry r1, whose sign changes bracket the fixed
points on it; a local minimum of |r1| between nodes is traced again at an eighth of the
step (twice), so two fixed points closer than a step (next to a fold) are still
separated; where |r1| stays at most FAMILY_TOL over three nodes or more, the fixed points
form a family (a multiplier 1), reported as one.

Coordinates are scaled: X = ln v / ln(ratio) (a unit is one row of the search's scan),
Y = delta / DELTA_UNIT.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..section import OK, ReturnMap

#: the scaled unit of direction (rad): 5 deg, about three directions of the default scan
DELTA_UNIT = math.radians(5.0)
H_START, H_MAX, H_MIN = 0.25, 1.0, 1e-3   #: arclength steps (scaled units)
MAX_TURN = math.cos(math.radians(30.0))   #: largest turn of the chord per step
#: the corrector's tolerance on r2 (rad): the nodes only bracket the fixed points, which a
#: Newton iteration then solves for to 1e-12
CORRECTOR_TOL = 1e-8
CORRECTOR_ITER = 8
#: |ln(v'/v)| at or below which a node of a curve is a fixed point (the residual a fixed
#: point is accepted with): three such nodes in a row are a family
FAMILY_TOL = 1e-8
MAX_NODES = 2000      #: nodes per direction of a curve (a safeguard, never reached)
FD = 1e-3             #: the start's finite-difference step (scaled units)
REFINE_DEPTH = 2      #: levels of re-tracing at an eighth of the step around a minimum


@dataclass
class Node:
    z: np.ndarray     #: (X, Y), scaled
    r1: float         #: ln(v'/v)
    r2: float         #: delta' - delta (rad)


@dataclass
class Plane:
    """The map in scaled coordinates over a box (X_lo, X_hi, Y_lo, Y_hi), with the strides
    it took and how many failed."""

    rmap: ReturnMap
    sx: float                     #: ln(ratio): the scaled unit of ln v
    box: tuple[float, float, float, float]
    strides: int = 0
    failed: int = 0

    def v_delta(self, z) -> tuple[float, float]:
        return math.exp(z[0] * self.sx), z[1] * DELTA_UNIT

    def at(self, z) -> Node | None:
        v, d = self.v_delta(z)
        if not (0.0 < v < math.inf and -0.5 * math.pi < d < 0.5 * math.pi):
            return None
        code, v1, d1 = self.rmap(v, d)
        self.strides += 1
        if code != OK:
            self.failed += 1
            return None
        return Node(np.array(z, dtype=float), math.log(v1 / v), d1 - d)

    def inside(self, z) -> bool:
        x0, x1, y0, y1 = self.box
        return x0 <= z[0] <= x1 and y0 <= z[1] <= y1


@dataclass
class Curve:
    """A traced zero curve of r2: its nodes in order and how each of its ends ended
    ("window", "failure", "stalled", "closed")."""

    nodes: list[Node] = field(default_factory=list)
    ends: tuple[str, str] = ("", "")


def _normal(t: np.ndarray) -> np.ndarray:
    return np.array([-t[1], t[0]])


def _correct(plane: Plane, zp: np.ndarray, n: np.ndarray, slope: float, limit: float
             ) -> tuple[Node | None, float, int]:
    """The curve's point on the normal through the predictor zp: secant iteration in the
    offset s along n (``slope``: dr2/ds estimated), |s| at most ``limit``. Returns (node or
    None, the slope estimate, iterations)."""
    a = plane.at(zp)
    if a is None:
        return None, slope, 0
    if abs(a.r2) <= CORRECTOR_TOL:
        return a, slope, 0
    s0, f0, s1 = 0.0, a.r2, -a.r2 / slope
    for it in range(1, CORRECTOR_ITER + 1):
        if not abs(s1) <= limit:
            return None, slope, it
        b = plane.at(zp + s1 * n)
        if b is None:
            return None, slope, it
        if abs(b.r2) <= CORRECTOR_TOL:
            return b, slope, it
        if b.r2 != f0:
            slope = (b.r2 - f0) / (s1 - s0)
        s0, f0, s1 = s1, b.r2, s1 - b.r2 / slope
    return None, slope, CORRECTOR_ITER


def start_tangent(plane: Plane, node: Node) -> tuple[np.ndarray, float] | None:
    """The unit tangent of r2 = 0 at a node on it and dr2/ds along its normal, from forward
    differences (None where a stride fails)."""
    ax = plane.at(node.z + np.array([FD, 0.0]))
    ay = plane.at(node.z + np.array([0.0, FD]))
    if ax is None or ay is None:
        return None
    g = np.array([(ax.r2 - node.r2) / FD, (ay.r2 - node.r2) / FD])
    norm = float(np.hypot(*g))
    if not norm > 0.0:
        return None
    t = np.array([-g[1], g[0]]) / norm
    return t, float(g @ _normal(t))


def follow(plane: Plane, start: Node, t: np.ndarray, slope: float, *, h: float = H_START,
           h_max: float = H_MAX, until: float = math.inf) -> tuple[list[Node], str]:
    """Nodes of the curve from ``start`` along ``t`` (start excluded) and how it ended;
    ``until``: stop once this far (scaled) from the start along the chord."""
    nodes: list[Node] = []
    last = start
    while len(nodes) < MAX_NODES:
        zp = last.z + h * t
        n = _normal(t)
        node, s_new, it = _correct(plane, zp, n, slope, 0.5 * h)
        if node is not None:
            chord = node.z - last.z
            length = float(np.hypot(*chord))
            t_new = chord / length if length > 0.0 else t
            if float(t_new @ t) < MAX_TURN and h > H_MIN:
                node = None  # too sharp a turn for this step
        if node is None:
            h *= 0.5
            if h < H_MIN:
                return nodes, "stalled" if plane.failed == 0 else "failure"
            continue
        slope = s_new * float(_normal(t_new) @ n) if it else slope
        t, last = t_new, node
        nodes.append(node)
        if not plane.inside(node.z):
            return nodes, "window"
        if len(nodes) > 4 and float(np.hypot(*(node.z - start.z))) < h:
            return nodes, "closed"
        if float((node.z - start.z) @ t) >= until:
            return nodes, "until"
        h = min(h * 1.5, h_max) if it <= 1 else h
    return nodes, "stalled"


def trace(plane: Plane, start: Node) -> Curve | None:
    """The whole curve through ``start``, both ways (None: no tangent there)."""
    tg = start_tangent(plane, start)
    if tg is None:
        return None
    t, slope = tg
    fwd, end_f = follow(plane, start, t, slope)
    if end_f == "closed":
        return Curve([start] + fwd, ("closed", "closed"))
    back, end_b = follow(plane, start, -t, -slope)
    return Curve(back[::-1] + [start] + fwd, (end_b, end_f))


def crossings(curve: Curve, x: float) -> list[float]:
    """The Y at which the curve's chords cross the row X = x."""
    out = []
    for a, b in zip(curve.nodes[:-1], curve.nodes[1:]):
        if (a.z[0] - x) * (b.z[0] - x) <= 0.0 and a.z[0] != b.z[0]:
            w = (x - a.z[0]) / (b.z[0] - a.z[0])
            out.append(a.z[1] + w * (b.z[1] - a.z[1]))
    return out


def families(nodes: list[Node]) -> list[tuple[int, int]]:
    """Runs (first, last index) of three or more nodes with |r1| <= FAMILY_TOL."""
    runs, i = [], 0
    while i < len(nodes):
        j = i
        while j < len(nodes) and abs(nodes[j].r1) <= FAMILY_TOL:
            j += 1
        if j - i >= 3:
            runs.append((i, j - 1))
        i = max(j, i + 1)
    return runs


def brackets(plane: Plane, nodes: list[Node], skip: set[int]) -> tuple[list[tuple[Node, Node]], int]:
    """Pairs of successive nodes between which r1 changes sign, with those found by
    re-tracing around each local minimum of |r1| (nodes in ``skip``, a family's, aside);
    and how many minima were re-traced."""
    pairs = [(a, b) for i, (a, b) in enumerate(zip(nodes[:-1], nodes[1:]))
             if i not in skip and i + 1 not in skip and a.r1 * b.r1 < 0.0]
    refined = 0
    for i in range(1, len(nodes) - 1):
        a, m, b = nodes[i - 1], nodes[i], nodes[i + 1]
        if {i - 1, i, i + 1} & skip or not (a.r1 * m.r1 > 0.0 and m.r1 * b.r1 > 0.0):
            continue
        if abs(m.r1) < abs(a.r1) and abs(m.r1) < abs(b.r1):
            refined += 1
            pairs += _retrace(plane, a, b, REFINE_DEPTH)
    return pairs, refined


def _retrace(plane: Plane, a: Node, b: Node, depth: int) -> list[tuple[Node, Node]]:
    """Sign changes of r1 on the curve from a to b traced at an eighth of their distance,
    and again around a minimum it shows (``depth`` levels)."""
    chord = b.z - a.z
    span = float(np.hypot(*chord))
    tg = start_tangent(plane, a)
    if tg is None or span == 0.0:
        return []
    t, slope = tg
    if float(t @ chord) < 0.0:
        t, slope = -t, -slope
    sub, _ = follow(plane, a, t, slope, h=span / 8, h_max=span / 8, until=span)
    nodes = [a] + sub
    pairs = [(p, q) for p, q in zip(nodes[:-1], nodes[1:]) if p.r1 * q.r1 < 0.0]
    if pairs or depth <= 1:
        return pairs
    k = int(np.argmin([abs(n.r1) for n in nodes]))
    if 0 < k < len(nodes) - 1:
        return _retrace(plane, nodes[k - 1], nodes[k + 1], depth - 1)
    return []


#: Illinois iterations locating a sign change of r1 between two nodes, on the curve
SOLVE_ITER = 40


def solve(plane: Plane, a: Node, b: Node) -> tuple[float, float] | None:
    """(v, delta) where r1 vanishes on the curve between nodes a and b (r1 of opposite
    signs): Illinois iteration in the fraction w of the chord, each point corrected onto
    the curve along the chord's normal. On the curve the two fixed points next to a fold
    stay apart, where a 2-D Newton step from between them can jump to either. None if a
    stride fails on the way."""
    chord = b.z - a.z
    span = float(np.hypot(*chord))
    tg = start_tangent(plane, a)
    if tg is None or span == 0.0:
        return None
    n = _normal(chord / span)
    slope = float(np.array([-tg[0][1], tg[0][0]]) @ n) * tg[1]  # dr2/ds along n

    def r1(w):
        node, _, _ = _correct(plane, a.z + w * chord, n, slope, 0.5 * span)
        return None if node is None else node

    wa, fa, wb, fb, side, node = 0.0, a.r1, 1.0, b.r1, 0, a
    for _ in range(SOLVE_ITER):
        w = wb - fb * (wb - wa) / (fb - fa) if fb != fa else 0.5 * (wa + wb)
        if not wa < w < wb:
            w = 0.5 * (wa + wb)
        node = r1(w)
        if node is None:
            return None
        if node.r1 == 0.0 or wb - wa < 1e-12:
            break
        if (node.r1 > 0.0) == (fa > 0.0):
            wa, fa = w, node.r1
            if side == 1:
                fb *= 0.5
            side = 1
        else:
            wb, fb = w, node.r1
            if side == -1:
                fa *= 0.5
            side = -1
    return plane.v_delta(node.z)
