"""The engine's events: the lift-off and touchdown event functions, and their roots inside
a step, located by re-taking the step (:func:`bipedmj.roots.illinois`, seeded by the root
of the cubic Hermite of the event function); a double crossing inside one step (a grazing
lift-off, a foot that rises above the ground only briefly) is caught at the Hermite's
extremum.
"""

from __future__ import annotations

import math

import numpy as np

from .._inner import inner
from .._static import Static
from ..roots import illinois
from .ffi import (
    F_GEOM_DISTANCE,
    F_KINEMATICS,
    call_geom_distance,
    call_md,
)
from .layout import (
    I_GFOOT,
    I_GROUND,
    I_NGROUND,
    I_VZ,
    O_GRAZE,
    O_NEVAL,
)
from .place import leg_length, touchdown_pose
from .state import retake

#: mj_geomDistance's cut-off (m): beyond it the distance reads as this value
DISTMAX = 100.0


@inner(error_model="numpy")
def g_stance(leg, k):
    """Lift-off event function and its time derivative at the current state."""
    r, rdot = leg_length(k)
    return leg.liftoff(k[1], r, rdot, k[6])


@inner(error_model="numpy")
def g_flight(leg, sim, k, phi0):
    """Touchdown event function: MuJoCo's foot-terrain distance in the touchdown pose."""
    fn, m, d, save = sim
    ia = k[0]
    touchdown_pose(leg, k, phi0)
    call_md(fn[F_KINEMATICS], m, d)
    g = DISTMAX
    for j in range(ia[I_NGROUND]):
        gj = call_geom_distance(fn[F_GEOM_DISTANCE], m, d, ia[I_GFOOT], ia[I_GROUND + j],
                                DISTMAX)
        if gj < g:
            g = gj
    return g, k[5][ia[I_VZ]]


@inner(error_model="numpy")
def event(leg, sim, k, phi0, flight):
    if flight:
        return g_flight(leg, sim, k, phi0)
    return g_stance(leg, k)


@inner(cache=True, error_model="numpy")
def _hermite(g0, gd0, g1, gd1, h):
    """Coefficients (a, b, c, e) of the cubic Hermite p(s) of g on a step, s in [0, 1]."""
    c = h * gd0
    a = 2.0 * g0 + h * gd0 - 2.0 * g1 + h * gd1
    b = -3.0 * g0 - 2.0 * h * gd0 + 3.0 * g1 - h * gd1
    return a, b, c, g0


@inner(cache=True, error_model="numpy")
def _hermite_extremum(g0, gd0, g1, gd1, h, want_min):
    """Interior extremum (s in (0, 1), value) of the cubic Hermite of g; s = -1 if none."""
    a, b, c, e = _hermite(g0, gd0, g1, gd1, h)
    A, B, C = 3.0 * a, 2.0 * b, c  # p'(s) = A s^2 + B s + C
    r1, r2 = -1.0, -1.0
    if abs(A) < 1e-300:
        if B != 0.0:
            r1 = -C / B
    else:
        disc = B * B - 4.0 * A * C
        if disc >= 0.0:
            q = -0.5 * (B + math.copysign(math.sqrt(disc), B))
            if q != 0.0:
                r1, r2 = q / A, C / q
            else:
                r1 = 0.0
    best_s, best_v = -1.0, 0.0
    for s in (r1, r2):
        if 0.0 < s < 1.0:
            v = ((a * s + b) * s + c) * s + e
            if best_s < 0.0 or (want_min and v < best_v) or (not want_min and v > best_v):
                best_s, best_v = s, v
    return best_s, best_v


@inner(cache=True, error_model="numpy")
def _hermite_root(g0, gd0, g1, gd1, h):
    """The root of the cubic Hermite of g in a step with g0 > 0 > g1 (bisection); the first
    guess of the event (exact for the ballistic flight's quadratic)."""
    a, b, c, e = _hermite(g0, gd0, g1, gd1, h)
    lo, hi = 0.0, 1.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if ((a * mid + b) * mid + c) * mid + e > 0.0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi) * h


@inner(error_model="numpy")
def _on_retake(ctx, h):
    """The event function after re-taking the saved step with length h."""
    leg, sim, k, phi0, flight, out = ctx
    retake(sim, h)
    out[O_NEVAL] += 1
    return event(leg, sim, k, phi0, flight)[0]


#: an event's value at a step length, by re-taking the step (:func:`bipedmj.roots.illinois`)
_RETAKE = Static("re-taken step", value=_on_retake)
#: done at |g| <= 1e-15 or a bracket of 4e-16 (1 + h): the step length's resolution
_RETAKE_STOP = (1e-15, 4e-16, 4e-16, 80)


@inner(error_model="numpy")
def _illinois(leg, sim, k, bracket, phi0, flight, out, guess):
    """Root of g(h) for h in bracket = (a, ga, b, gb) (ga > 0 > gb), each evaluation
    restoring the saved state and re-taking the step; ``guess`` in (a, b) replaces the first
    secant point. Leaves the data at the root; returns (h, g)."""
    h, g, _ = illinois(_RETAKE, (leg, sim, k, phi0, flight, out), bracket, guess, _RETAKE_STOP)
    return h, g


@inner(error_model="numpy")
def crossing(leg, sim, k, h, gs, phi0, flight, out):
    """After a step of length h from g0 > 0 (gs = (g0, gd0, g1, gd1)): locate a crossing
    g = 0 inside it, also one that dips below zero and back (found at the cubic Hermite's
    minimum). Returns True with the data at the event, or False with the data at the end
    of the step."""
    g0, gd0, g1, gd1 = gs
    if g1 < 0.0:
        _illinois(leg, sim, k, (0.0, g0, h, g1), phi0, flight, out,
                  _hermite_root(g0, gd0, g1, gd1, h))
        return True
    s, v = _hermite_extremum(g0, gd0, g1, gd1, h, True)
    if s > 0.0 and v < 0.0:
        hm = s * h
        retake(sim, hm)
        gm = event(leg, sim, k, phi0, flight)[0]
        out[O_NEVAL] += 1
        if gm < 0.0:
            out[O_GRAZE] += 1
            _illinois(leg, sim, k, (0.0, g0, hm, gm), phi0, flight, out, -1.0)
            return True
        retake(sim, h)  # no crossing after all: back to the step's end
        event(leg, sim, k, phi0, flight)
    return False


@inner(error_model="numpy")
def rise(leg, sim, k, h, gs, phi0, out):
    """The foot (held at the touchdown pose) under the terrain at both ends of a flight step:
    did it rise above it inside the step and come down again? Returns (touched down, g1,
    gd1), the data at the touchdown or at the step's end."""
    g0, gd0, g1, gd1 = gs
    s, v = _hermite_extremum(g0, gd0, g1, gd1, h, False)
    if s > 0.0 and v > 0.0:
        retake(sim, s * h)
        gm = g_flight(leg, sim, k, phi0)[0]
        out[O_NEVAL] += 1
        if gm > 0.0:
            out[O_GRAZE] += 1
            _illinois(leg, sim, k, (s * h, gm, h, g1), phi0, np.bool_(True), out, -1.0)
            return True, g1, gd1
        retake(sim, h)
        g1, gd1 = g_flight(leg, sim, k, phi0)
    return False, g1, gd1

