"""Forward simulation: iterate an engine's return map from a touchdown state.

The rules (when a run is periodic, a cycle, or a stride is no gait) are those of
:mod:`bipedmj.convergence`, shared with the reference's compiled loop; an engine that has a
compiled loop offers it as ``rmap.iterate(...)`` and is used through it.
"""

from __future__ import annotations

import math

import numpy as np

from ..convergence import CONVERGED, CONVERGENCE_TOL, CYCLE, MAX_PERIOD, is_zero_stride, verdict
from ..errors import InputError
from ..maps import make_map
from ..params import TIME_SPAN, ModelParams, check_gait, is_real, is_whole
from ..section import Outcome, Reason, ReturnMap, SimulationResult


def simulate(params: ModelParams, v0: float, phi0: float, *, delta0: float = 0.0,
             time: float = TIME_SPAN, strides: int | None = None, engine: str = "reference",
             tol: float = CONVERGENCE_TOL, max_period: int = MAX_PERIOD, rtol: float | None = None,
             stop_when_periodic: bool = True, **engine_options) -> SimulationResult:
    """Iterate the return map from the touchdown state (v0, delta0) for a time span or strides.

    The default delta0 = 0 (horizontal touchdown velocity: touchdown at the apex of a flight
    whose apex is the touchdown height) is the paper's "given initial speed v0" with no
    vertical component.
    """
    from .. import legs

    legs.of(params)  # TypeError for anything but a leg's parameters
    check_gait(v0, phi0, delta0)
    check_run(time=time, strides=strides, tol=tol, max_period=max_period)
    max_strides = strides if strides is not None else 1_000_000
    rmap = make_map(params, phi0, engine=engine, v_scale=v0, rtol=rtol, **engine_options)
    if stop_when_periodic and hasattr(rmap, "iterate"):
        return rmap.iterate(v0, delta0, time=time, strides=max_strides, tol=tol,
                            max_period=max_period)
    return simulate_map(rmap, v0, delta0, time=time, strides=max_strides, tol=tol,
                        max_period=max_period, stop_when_periodic=stop_when_periodic)


def check_run(*, time: float, strides: int | None, tol: float, max_period: int) -> None:
    """InputError naming the first unusable setting of a forward iteration: the time span a
    finite number of seconds > 0, ``strides`` (None: no limit) and ``max_period`` whole
    numbers >= 1, the convergence tolerance ``tol`` in (0, 1)."""
    if not (is_real(time) and math.isfinite(time) and time > 0):
        raise InputError(f"time must be a finite number of seconds > 0, got {time!r}")
    if strides is not None and not (is_whole(strides) and strides >= 1):
        raise InputError(f"strides must be a whole number >= 1, got {strides!r}")
    if not (is_real(tol) and 0.0 < tol < 1.0):
        raise InputError(f"tol must lie in (0, 1), got {tol!r}")
    if not (is_whole(max_period) and max_period >= 1):
        raise InputError(f"max_period must be a whole number >= 1, got {max_period!r}")


def simulate_map(rmap: ReturnMap, v0: float, delta0: float, *, time: float = TIME_SPAN,
                 strides: int = 1_000_000, tol: float = CONVERGENCE_TOL,
                 max_period: int = MAX_PERIOD, stop_when_periodic: bool = True
                 ) -> SimulationResult:
    """Forward iteration of any engine's map in Python (the rules of bipedmj.convergence)."""
    check_gait(v0, rmap.phi0, delta0)
    check_run(time=time, strides=strides, tol=tol, max_period=max_period)
    rows = np.zeros((64, 3))
    rows[0] = (0.0, v0, delta0)
    n, t, v, d = 0, 0.0, v0, delta0
    prev = -1.0
    time_unit = rmap.params.touchdown_length / v0
    outcome, reason, period = Outcome.RUNNING, Reason.STRIDE_COUNT, 0
    events = []
    for _ in range(strides):
        s = rmap.step(v, d)
        lifted = s.liftoff is not None
        events.append((t, t + s.t_stance if lifted else math.nan, s.t_stance,
                       s.t_flight if s.outcome is Outcome.OK else math.nan, int(s.outcome)))
        if s.outcome is not Outcome.OK:
            outcome, reason = s.outcome, s.reason
            break
        duration = s.t_stance + s.t_flight
        if not (math.isfinite(s.v) and math.isfinite(s.delta) and math.isfinite(duration)):
            # an engine's stride that returned a state beyond the floating-point range
            outcome, reason = Outcome.NUMERICAL, Reason.NONFINITE
            events[-1] = (*events[-1][:4], int(Outcome.NUMERICAL))
            break
        if is_zero_stride(duration, time_unit):
            outcome, reason = Outcome.STUMBLED, Reason.ZERO_STRIDE
            events[-1] = (*events[-1][:4], int(Outcome.STUMBLED))
            break
        t += duration
        v, d = s.v, s.delta
        n += 1
        if n == len(rows):
            rows = np.concatenate([rows, np.zeros_like(rows)])
        rows[n] = (t, v, d)
        judged, found, prev = verdict(rows, n, tol, max_period, prev)
        if stop_when_periodic and judged == CONVERGED:
            outcome, reason, period = Outcome.PERIODIC, Reason.CONVERGED, 1
            break
        if stop_when_periodic and judged == CYCLE:
            reason, period = Reason.CYCLE, found
            break
        if t >= time:
            reason = Reason.TIME_SPAN
            break
    rows = rows[:n + 1].copy()
    return SimulationResult(rmap.params.model, rmap.engine, outcome, n, float(rows[-1, 0]),
                            rows, period, reason, np.array(events, dtype=float).reshape(-1, 5))
