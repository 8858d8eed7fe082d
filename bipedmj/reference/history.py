"""The muscle stance's memory and its discontinuities: the delay line, the breakpoints and
the CE mode switches of the reference integrator.

* **Delay line**: every accepted step's start time and the 7th-order DOP853 dense output
  of the SE elongation (:func:`bipedmj.reference.rhs.delayed_force` reads it), so the
  delayed force is as accurate as the integration for any step up to the delay.
* **Breakpoints**: instants where a derivative of the right-hand side jumps and a step must
  end: the feedback switch-on at t = delay and its echo at 2 delay, the instant the
  stimulation reaches its clip at 1 (one delay after the force crossed its threshold), and
  the echo, one delay later, of every CE mode switch.
* **Mode switches**: the CE velocity is piecewise (laws.muscle.ce_mode); the integrator
  freezes the mode over a step, so its right-hand side is smooth, and locates a switch on
  the step's dense output like an event (Illinois iteration), cutting the step there.
  Without this each kink cost a cluster of rejected steps (36 of 100 on a running stride).
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ..laws.delay import row_at
from ..laws.muscle import FLOORED
from ..laws.packed import MUSCLE, P_GAIN, P_STIM0
from .dop853 import interp
from .layout import W_Y0, Y_SIG
from .rhs import HC_H, HC_SIG, N_HC, branch_switch, liftoff_g, natural_mode, switch_value

#: initial delay-line capacity (steps); grown by doubling
_HISTORY = 256
#: pending breakpoints held at once (later ones are dropped: they only refine accuracy)
N_BREAKS = 32
#: no pending breakpoint
NO_BREAK = 1e300


@nb.njit(cache=True)
def new_history(model, work):
    """The delay line (step start times, dense-output rows); a scratch row for the passive
    legs (never read)."""
    if model != MUSCLE:
        return work[W_Y0], work[W_Y0:W_Y0 + 1], 0
    return np.empty(_HISTORY), np.empty((_HISTORY, N_HC)), 0


@nb.njit(cache=True)
def append(ht, hc, nh, t, h, y, F7):
    """Store an accepted step (start t, length h, start state y, dense output F7) in the
    delay line. A step cut at a mode switch keeps its full length h: its polynomial is
    read only up to the next step's start."""
    if nh == ht.shape[0]:
        ht2 = np.empty(2 * nh)
        hc2 = np.empty((2 * nh, N_HC))
        ht2[:nh] = ht
        hc2[:nh] = hc
        ht, hc = ht2, hc2
    ht[nh] = t
    hc[nh, HC_H] = h
    hc[nh, HC_SIG] = y[Y_SIG]
    for k in range(7):
        hc[nh, HC_SIG + 1 + k] = F7[k, Y_SIG]
    return ht, hc, nh + 1


@nb.njit(cache=True)
def window(ht, hc, nh, t_from, on):
    """The rows of the delay line a step starting at t can read (its delayed arguments lie
    at or after t_from = t - delay), as views, so each read searches a few rows, not all;
    none while the feedback is off."""
    if not on or nh == 0:
        return ht[:0], hc[:0], 0
    lo = row_at(ht, nh, t_from)
    return ht[lo:nh], hc[lo:nh], nh - lo


@nb.njit(cache=True)
def push_break(bp, nbp, tb):
    """Insert breakpoint tb into the ascending pending list bp[:nbp]; returns the count."""
    if nbp == bp.shape[0]:
        if tb >= bp[nbp - 1]:
            return nbp
        nbp -= 1  # drop the latest to make room
    i = nbp
    while i > 0 and bp[i - 1] > tb:
        bp[i] = bp[i - 1]
        i -= 1
    bp[i] = tb
    return nbp + 1


@nb.njit(cache=True)
def pop_break(bp, nbp):
    """Remove the earliest pending breakpoint; returns the count."""
    for i in range(nbp - 1):
        bp[i] = bp[i + 1]
    return nbp - 1


@nb.njit(cache=True)
def next_break(bp, nbp):
    return bp[0] if nbp > 0 else NO_BREAK


#: the event of :func:`dense_root` that is the lift-off event function, not a CE switch
LIFTOFF = -1


@nb.njit(cache=True, error_model="numpy")
def _event_value(model, p, y, kind):
    return liftoff_g(model, p, y) if kind == LIFTOFF else switch_value(p, y, kind)


@nb.njit(cache=True, error_model="numpy")
def dense_root(model, p, y, F7, n, tmp, kind, xa, ga, xb, gb):
    """Fraction in (xa, xb] of the step where the event ``kind`` (LIFTOFF, or a CE switch
    of switch_value) changes sign on the step's dense output, given its values ga, gb at the
    ends: Illinois iteration, the bracket shrinking from both ends; the result lies on the
    far side of the sign change (for lift-off: unloaded)."""
    side = 0
    for _ in range(100):
        xc = xb - gb * (xb - xa) / (gb - ga) if gb != ga else 0.5 * (xa + xb)
        if not (xa < xc < xb):
            xc = 0.5 * (xa + xb)
        interp(y, F7, xc, n, tmp)
        gc = _event_value(model, p, tmp, kind)
        if (gc > 0.0) == (ga > 0.0):
            xa, ga = xc, gc
            if side == 1:
                gb *= 0.5  # Illinois: keep the bracket shrinking from both ends
            side = 1
        else:
            xb, gb = xc, gc
            if side == -1:
                ga *= 0.5
            side = -1
        if gc == 0.0 or xb - xa <= 1e-15:
            break
    return xb


@nb.njit(cache=True, error_model="numpy")
def _crossing(p, y, F7, n, tmp, kind, xa, xb):
    """Fraction of the first sign change of switch_value(kind) in (xa, xb], or 2."""
    interp(y, F7, xa, n, tmp)
    ga = switch_value(p, tmp, kind)
    interp(y, F7, xb, n, tmp)
    gb = switch_value(p, tmp, kind)
    if (ga > 0.0) == (gb > 0.0):
        return 2.0
    return dense_root(MUSCLE, p, y, F7, n, tmp, kind, xa, ga, xb, gb)


@nb.njit(cache=True, error_model="numpy")
def mode_switch(model, p, md, y, ynew, F7, n, tmp):
    """The first CE mode switch inside an accepted step frozen in mode md: (fraction, mode
    beyond it), or (2, md). The mode is probed at the step's middle and end, so a boundary
    crossed and re-crossed within a half step is not seen (its effect is below the local
    error: the frozen formula is the analytic continuation of the true one)."""
    if model != MUSCLE:
        return 2.0, md
    interp(y, F7, 0.5, n, tmp)
    mid = natural_mode(model, p, tmp)
    xa, xb, target = 0.0, 0.5, mid
    if mid == md:
        target = natural_mode(model, p, ynew)
        if target == md:
            return 2.0, md
        xa, xb = 0.5, 1.0
    best, new = 2.0, md
    if (md >= FLOORED) != (target >= FLOORED):
        x = _crossing(p, y, F7, n, tmp, 2, xa, xb)
        if x < best:
            best, new = x, md - FLOORED if md >= FLOORED else md + FLOORED
    kind, branch = branch_switch(md, target)
    if kind >= 0:
        x = _crossing(p, y, F7, n, tmp, kind, xa, xb)
        if x < best:
            best, new = x, branch + (FLOORED if md >= FLOORED else 0)
    return best, new


@nb.njit(cache=True, error_model="numpy")
def clip_echo(p, y, F7, n, tmp, x_end):
    """Fraction in (0, x_end] where the MTC force crosses the level at which the fed-back
    stimulation reaches its clip at 1 (stim0 + a f = 1), or 2. The stimulation's kink
    follows one delay later: a breakpoint."""
    if p[P_GAIN] <= 0.0 or p[P_STIM0] >= 1.0:
        return 2.0
    return _crossing(p, y, F7, n, tmp, 3, 0.0, x_end)
