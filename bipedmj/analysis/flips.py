"""Super- or subcritical: the period doubling at a flip of the touchdown map, classified
and checked.

At a flip the multiplier of the fixed point passes -1. In the coordinate x = delta - delta*
of a 1-D map (the conservative legs on an energy level) the map is, at the flip,

    P(delta* + x) - delta* = -x + a x^2 + b x^3 + O(x^4),

and its second iterate x - 2 c x^3 with the normal-form coefficient c = a^2 + b (Kuznetsov,
Elements of Applied Bifurcation Theory, Sect. 4.4). c > 0: **supercritical**, a stable
period-2 cycle is born on the side where the fixed point is unstable (|lambda| = 1 + eps),
its two touchdown directions delta* +- sqrt(eps / c); c < 0: **subcritical**, an unstable
cycle on the stable side, and past the flip the run leaves the orbit. a = P''/2 and
b = P'''/6 come from central differences of the map at the located flip (steps h and 2h,
h = CLASS_STEP).

The class is checked by forward iteration just past the flip (``check_flip``): from the
unstable fixed point there, a run that settles on a period-2 cycle (the package's CYCLE
detection) whose half-amplitude agrees with sqrt(eps / c), or a run that leaves and fails.
For a 2-D map (the muscle) only the forward check is made.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..maps import make_map
from ..params import ModelParams
from ..section import OK, Outcome
from .fixed_points import FD_RTOL, jacobian, nearest_fixed_point
from .iterate import simulate_map

#: step (rad in delta) of the normal form's differences: the map's noise (~1e-13 at
#: FD_RTOL) over h^3 stays ~1e-4 of c, the truncation error O(h^2) ~1e-6 of it (measured on
#: the SLIP's flip: c -44.05 at h = 1e-3 and 5e-4 alike to 1e-3)
CLASS_STEP = 1e-3
#: the checks run where the fixed point's |lambda| - 1 is this far from 0: the cycle's
#: amplitude sqrt(eps / |c|) (~5e-3 rad) far above the convergence tolerance, the normal
#: form still its leading order
EPS_TARGET = 1e-3
#: the forward run's span (s): a perturbation growing by 1 + EPS_TARGET a stride leaves a
#: 1e-4 rad start in ~6000 strides (~30 min of running)
CHECK_TIME = 1e4


@dataclass(frozen=True)
class FlipClass:
    """A flip's class and its checks."""

    kind: str                 #: "supercritical" or "subcritical"
    coefficient: float        #: c = a^2 + b (nan for a 2-D map: forward check only)
    param_past: float         #: where the forward run started, on the unstable side
    eps: float                #: |lambda| - 1 of the fixed point there
    outcome: str              #: the run's outcome (RUNNING on a stable period-2 cycle)
    period: int               #: its detected period (2: a period-2 cycle)
    #: half the spread of the period-2 cycle's directions (rad): the stable one the run
    #: settles on (supercritical) or the unstable one located on the stable side
    #: (subcritical, 1-D); nan: none
    amplitude: float
    predicted: float          #: sqrt(|eps| / |c|) there (rad; nan for a 2-D map)

    @property
    def confirmed(self) -> bool:
        """The checks show what the class says: a supercritical flip's run settles on a
        period-2 cycle, a subcritical one's leaves and fails; and for a 1-D map the cycle's
        amplitude is the normal form's to 25 %."""
        runs = self.outcome in ("PERIODIC", "RUNNING")
        if self.kind == "supercritical" and not (runs and self.period == 2):
            return False
        if self.kind == "subcritical" and runs:
            return False
        return not math.isfinite(self.predicted) or abs(self.amplitude / self.predicted - 1) < 0.25


def normal_form(rmap, v: float, delta: float, h: float = CLASS_STEP) -> tuple[float, float, float]:
    """(lambda, a, b) of the 1-D map delta -> P(delta) at its fixed point delta (speed v):
    the first, second / 2 and third / 6 derivatives by central differences."""
    P = {}
    for k in (-2, -1, 1, 2):
        code, _, d1 = rmap(v, delta + k * h)
        if code != OK:
            raise InputError(f"a stride {k * h:g} rad off the flip failed: no normal form")
        P[k] = d1 - delta
    lam = (P[1] - P[-1]) / (2 * h)
    a = (P[1] + P[-1]) / (2 * h * h)  # P(0) = 0 at the fixed point
    b = (P[2] - 2 * P[1] + 2 * P[-1] - P[-2]) / (12 * h ** 3)
    return lam, a, b


class _At:
    """The map and its fixed point at one value of the parameter."""

    def __init__(self, params, phi0, param, value, v, delta, two_d):
        p = params if param == "phi0" else params.with_values(**{param: value})
        at = value if param == "phi0" else phi0
        self.rmap = make_map(p, at, v_scale=v, rtol=FD_RTOL)
        fp = nearest_fixed_point(p, at, v, delta)
        if fp is None:
            raise InputError(f"the fixed point is lost next to the flip ({param} = {value:g})")
        self.v, self.delta = fp.v, fp.delta
        J = jacobian(self.rmap, fp.v, fp.delta)
        if J is None:
            raise InputError(f"the map fails next to the flip's fixed point ({param} = {value:g})")
        lams = np.linalg.eigvals(J) if two_d else np.array([J[1, 1]])
        self.eps = float(np.max(np.abs(lams))) - 1.0


def _cycle(at: _At, guess: float) -> float:
    """Half-amplitude (rad) of the 1-D map's period-2 cycle through delta* + x, x near
    ``guess``: the root of P(P(delta)) - delta in [0.5, 1.5] guess (nan: none there)."""
    from scipy.optimize import brentq

    def g(x):
        code, _, d1 = at.rmap(at.v, at.delta + x)
        if code != OK:
            return math.nan
        code, _, d2 = at.rmap(at.v, d1)
        return d2 - at.delta - x if code == OK else math.nan

    lo, hi = 0.5 * guess, 1.5 * guess
    glo, ghi = g(lo), g(hi)
    if not (math.isfinite(glo) and math.isfinite(ghi)) or glo * ghi > 0:
        return math.nan
    x = brentq(g, lo, hi, xtol=1e-12)
    _, _, d1 = at.rmap(at.v, at.delta + x)
    return 0.5 * abs(at.delta + x - d1)


def classify_flip(params: ModelParams, v: float, delta: float, value: float, *,
                  param: str = "phi0", phi0: float | None = None, unstable_side: int,
                  two_d: bool = False) -> FlipClass:
    """Classify the flip at ``param`` = value (rad for phi0; ``phi0`` the fixed leg angle
    otherwise), fixed point (v, delta) there, and check it on both sides (``unstable_side``
    +1 or -1: where |lambda| > 1), where |lambda| is EPS_TARGET away from 1."""
    if unstable_side not in (1, -1):
        raise InputError(f"unstable_side must be +1 or -1, got {unstable_side!r}")
    c = math.nan
    if not two_d:
        flip = _At(params, phi0, param, value, v, delta, False)
        _, a, b = normal_form(flip.rmap, flip.v, flip.delta)
        c = a * a + b
    probe = 1e-5 * max(1.0, abs(value))
    slope = abs(_At(params, phi0, param, value + unstable_side * probe, v, delta, two_d).eps) / probe
    step = EPS_TARGET / slope
    past = _At(params, phi0, param, value + unstable_side * step, v, delta, two_d)
    res = simulate_map(past.rmap, past.v, past.delta + 1e-4, max_period=2, time=CHECK_TIME)
    amp = predicted = math.nan
    if res.period == 2:
        d = res.touchdowns[-2:, 2]
        amp = 0.5 * abs(float(d[0] - d[1]))
    if two_d:
        kind = "supercritical" if res.period == 2 else "subcritical"
    else:
        kind = "supercritical" if c > 0 else "subcritical"
        side = past if c > 0 else _At(params, phi0, param, value - unstable_side * step, v,
                                      delta, False)
        predicted = math.sqrt(abs(side.eps / c))
        if c < 0:  # the unstable cycle on the stable side
            amp = _cycle(side, predicted)
    return FlipClass(kind, c, value + unstable_side * step, past.eps,
                     Outcome(res.outcome).name, int(res.period), amp, predicted)


def unstable_side(values, stable, at: float) -> int:
    """The side (+1 above, -1 below) of the parameter value ``at`` where the branch points
    next to it (``values`` and their ``stable`` flags) are unstable."""
    below = [(at - x, s) for x, s in zip(values, stable) if x < at]
    if below and min(below)[1]:
        return 1
    return -1


def flip_record(fc: FlipClass) -> dict:
    """A flip's class as the ``continue --json`` bifurcation's ``class`` entry."""
    return {"kind": fc.kind, "normal_form_c": fc.coefficient, "checked_at": fc.param_past,
            "eps": fc.eps, "outcome": fc.outcome, "period": fc.period,
            "cycle_half_amplitude_rad": fc.amplitude, "predicted_rad": fc.predicted,
            "confirmed": fc.confirmed}

