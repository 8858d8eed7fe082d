"""A plain ``scipy.integrate.solve_ivp`` return map of the passive legs, in Cartesian SI.

Independent of :mod:`bipedmj.reference` in everything but the force law: Cartesian
coordinates of the mass about the foot instead of dimensionless polar ones, scipy's
integrators and event location instead of the compiled kernel, flight integrated
numerically too. It is the slow, obviously-correct path the tests compare the reference
against, and the baseline of ``benchmarks/bench_reference.py``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from . import legs
from .params import ModelParams


@dataclass(frozen=True)
class BaselineStride:
    ok: bool
    v: float
    delta: float
    t_stance: float
    t_flight: float
    liftoff: np.ndarray  # (x, y, vx, vy) relative to the foot at lift-off (SI)


def _force(params: ModelParams):
    leg = legs.of(params)
    if not leg.conservative or leg.has_states:
        raise TypeError("the baseline covers legs whose force is a function of their length "
                        f"alone (conservative), not {leg.name}")
    return lambda r: leg.force(params, r)


def baseline_stance(params: ModelParams, phi0: float, v: float, delta: float, times, *,
                    rtol: float = 1e-12, atol: float = 1e-14) -> np.ndarray:
    """Body positions (x, z) relative to the foot (m) at the stance times ``times`` (s from
    touchdown), by the same Cartesian solve_ivp stance as baseline_stride."""
    force = _force(params)
    r0 = params.touchdown_length
    m, g = params.mass, params.gravity

    def stance(t, s):
        x, y, vx, vy = s
        r = math.hypot(x, y)
        a = force(r) / (m * r)
        return [vx, vy, a * x, a * y - g]

    s0 = [-r0 * math.sin(phi0), r0 * math.cos(phi0), v * math.cos(delta), -v * math.sin(delta)]
    times = np.asarray(times, dtype=float)
    sol = solve_ivp(stance, (0.0, float(times.max())), s0, method="DOP853", rtol=rtol, atol=atol,
                    t_eval=times)
    return sol.y[:2].T


def baseline_stride(params: ModelParams, phi0: float, v: float, delta: float, *,
                    rtol: float = 1e-10, atol: float = 1e-12, method: str = "DOP853",
                    max_step: float = math.inf) -> BaselineStride:
    """One touchdown-to-touchdown stride from speed v (m/s) and direction delta (rad).

    ``max_step`` (s) bounds the stance steps: solve_ivp checks events at step ends only, so a
    lift-off that grazes the rest length between two steps needs it."""
    force = _force(params)
    r0 = params.touchdown_length
    m, g = params.mass, params.gravity

    def stance(t, s):
        x, y, vx, vy = s
        r = math.hypot(x, y)
        a = force(r) / (m * r)
        return [vx, vy, a * x, a * y - g]

    def liftoff(t, s):  # leg back at rest length, lengthening
        return math.hypot(s[0], s[1]) - r0
    liftoff.terminal = True
    liftoff.direction = 1.0

    def ground(t, s):
        return s[1]
    ground.terminal = True

    s0 = [-r0 * math.sin(phi0), r0 * math.cos(phi0), v * math.cos(delta), -v * math.sin(delta)]
    # at t = 0 the event is 0 and then decreasing, so direction=+1 never fires at touchdown
    sol = solve_ivp(stance, (0.0, 10.0), s0, method=method, rtol=rtol, atol=atol,
                    events=(liftoff, ground), max_step=max_step)
    if sol.t_events[0].size == 0:
        return BaselineStride(False, math.nan, math.nan, math.nan, math.nan, np.full(4, np.nan))
    t_st = float(sol.t_events[0][0])
    lo = sol.y_events[0][0]
    if lo[2] < 0:
        return BaselineStride(False, math.nan, math.nan, t_st, math.nan, lo)

    def flight(t, s):
        return [s[2], s[3], 0.0, -g]

    h_td = r0 * math.cos(phi0)

    def touchdown(t, s):
        return s[1] - h_td
    touchdown.terminal = True
    touchdown.direction = -1.0
    sol2 = solve_ivp(flight, (0.0, 100.0), lo, method=method, rtol=rtol, atol=atol,
                     events=(touchdown,))
    if sol2.t_events[0].size == 0:
        return BaselineStride(False, math.nan, math.nan, t_st, math.nan, lo)
    td = sol2.y_events[0][0]
    return BaselineStride(True, math.hypot(td[2], td[3]), math.atan2(-td[3], td[2]), t_st,
                          float(sol2.t_events[0][0]), lo)
