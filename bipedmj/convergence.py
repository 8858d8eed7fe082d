"""The rules of forward iteration, written once: when a run has converged, found a cycle, or
taken a stride that is no gait.

Compiled with numba so that the reference engine's compiled loop
(:func:`bipedmj.reference.iterate.simulate`) and the Python loop over any engine's return map
(:func:`bipedmj.analysis.iterate.simulate_map`) call the same functions on the same numbers.
Touchdowns are rows ``(t, v, delta)`` of a float array in any consistent units: the distance
of two touchdown states is relative in the speed and absolute in the direction (rad).
"""

from __future__ import annotations

import math

from . import _numba_cache  # noqa: F401  (before any kernel is decorated)
from ._inner import shared

#: convergence tolerance of forward iteration: max(|dv|/v, |d delta| [rad]) between strides
CONVERGENCE_TOL = 1e-8
#: a run that survives its time span without converging is "next to a periodic orbit" (paper,
#: Fig. 5(f): "solutions next to periodic orbits after simulation of 100 s") if its last
#: touchdown state lies this close to a fixed point of the map found from it: 1 % in speed,
#: 10 mrad (0.57 deg) in direction
NEAR_ORBIT = 1e-2
#: longest period-k cycle looked for
MAX_PERIOD = 8
#: a period-k cycle's points must lie this many convergence tolerances apart
CYCLE_MIN_SEPARATION = 1000.0
#: a stride shorter than this (in units of r0/v0) is no gait: at phi0 = 0 a horizontal
#: touchdown velocity can touch down and lift off at once, over and over without time passing;
#: the leg is never loaded and the mass can't be carried, so forward iteration calls it STUMBLED
ZERO_STRIDE = 1e-12

# verdicts of :func:`verdict`
CONTINUE, CONVERGED, CYCLE = 0, 1, 2


@shared(cache=True)
def distance(v1: float, d1: float, v2: float, d2: float) -> float:
    """Distance of two touchdown states: max(|v1 - v2| / v1, |d1 - d2|)."""
    return max(abs(v1 - v2) / max(v1, 1e-300), abs(d1 - d2))


@shared(cache=True)
def is_zero_stride(duration: float, time_unit: float) -> bool:
    """True for a stride of no duration (``duration`` and ``time_unit`` = r0/v0 in one unit)."""
    return duration <= ZERO_STRIDE * time_unit


@shared(cache=True)
def verdict(td, n: int, tol: float, max_period: int, prev_step: float):
    """Judge the run after touchdown ``n`` (rows td[0..n] = (t, v, delta)).

    Returns ``(verdict, period, step)`` with ``step`` the distance of the last two touchdowns:

    * CONVERGED (period 1): the step is below ``tol`` and the geometric-series estimate of the
      remaining distance to the fixed point, step / (1 - step/prev_step), below 10 tol;
    * CYCLE (period m, 2 <= m <= max_period): touchdowns m strides apart agree to ``tol``, twice
      in a row, and the points of the cycle are distinct (successive touchdowns more than
      CYCLE_MIN_SEPARATION tol apart). While iterates still converge to a period-1 orbit in an
      oscillation (multiplier in (-1, 0)), touchdowns m apart agree before successive ones do;
      that case is left to the period-1 test;
    * CONTINUE otherwise.
    """
    step = distance(td[n, 1], td[n, 2], td[n - 1, 1], td[n - 1, 2])
    if step <= tol:
        ratio = step / prev_step if prev_step > 0.0 else 0.0
        if step == 0.0 or (ratio < 1.0 and step / (1.0 - ratio) <= 10.0 * tol):
            return CONVERGED, 1, step
    max_m = 1 if step <= CYCLE_MIN_SEPARATION * tol else max_period
    for m in range(2, max_m + 1):
        if n >= 2 * m:
            if (distance(td[n, 1], td[n, 2], td[n - m, 1], td[n - m, 2]) <= tol
                    and distance(td[n - 1, 1], td[n - 1, 2], td[n - 1 - m, 1],
                                 td[n - 1 - m, 2]) <= tol):
                return CYCLE, m, step
    return CONTINUE, 0, step


@shared(cache=True)
def speed_direction(vx: float, vy: float):
    """(speed, direction below the horizontal) of a velocity with vy < 0 pointing down."""
    return math.hypot(vx, vy), math.atan2(-vy, vx)
