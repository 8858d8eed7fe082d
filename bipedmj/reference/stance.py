"""One stance of the reference engine: DOP853 from touchdown to lift-off, events located exactly.

Lift-off is located to integration accuracy as the root of the leg's lift-off event function
(its ``ReferenceLeg.liftoff``) on the accepted step's 7th-order dense output (Illinois
iteration), so the event is exact to the local truncation error, not to a step boundary.
A leg with memory (the muscle's delayed force) reads it from the accepted steps' dense
output (:mod:`bipedmj.reference.history`); its step is bounded by the delay, so every
stage's delayed argument lies at or before the last accepted step; steps end on the
breakpoints where a derivative jumps and at the leg's mode switches, located like events.

Every function takes the leg's compiled functions (``leg``, or the system ``sy = (leg, p,
vs)`` of :mod:`.rhs`) and is specialised on them: a memoryless leg's stance holds none of
the muscle's bookkeeping.

Everything here is state in -> state out; the kernels allocate only their work arrays.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from .._inner import inner
from ..section import (
    BACKDROPPED,
    MAX_STANCE_TIME,
    NUMERICAL,
    OK,
    R_COLLAPSE,
    R_GROUND,
    R_MOVED_BACK,
    R_NONE,
    R_STEP_LIMIT,
    R_STEP_UNDERFLOW,
    STUMBLED,
)
from ..slots import P_R0
from .dop853 import DENSE_ROWS, NS, dense, interp, root8, step
from .history import dense_root, next_break, pop_break, push_break, window
from .layout import (
    MAX_STEPS,
    O_ACT_LO,
    O_DPHI_LO,
    O_DRHO_LO,
    O_F_PEAK,
    O_LAM_LO,
    O_LIFTED,
    O_PHI_LO,
    O_REASON,
    O_RHO_LO,
    O_RHO_MIN,
    O_STEPS,
    W_F0,
    W_F7,
    W_K,
    W_TMP,
    W_Y,
    W_YNEW,
    Y_DPHI,
    Y_DRHO,
    Y_PHI,
    Y_RHO,
)
from .rhs import rhs
from .trig import sincos


@nb.njit(inline="always")  # called with literal codes: no compiled copy per literal
def _finish(out, steps, code, reason):
    out[O_STEPS] = steps
    out[O_REASON] = reason
    return code


@inner
def _record(leg, p, traj, itraj, t, y):
    """Row (t, rho, phi, rho', phi', then the leg's report of its own states: the muscle's
    activation and CE length l_ce/l_opt) of the optional stance trajectory; returns the next
    free row."""
    if itraj < traj.shape[0]:
        traj[itraj, 0] = t
        for i in range(4):
            traj[itraj, 1 + i] = y[i]
        traj[itraj, 5], traj[itraj, 6] = leg.report(p, y)
        return itraj + 1
    return itraj


#: fractions of a step at which a recorded stance also samples the step's dense output: the
#: 4-point Gauss-Legendre nodes on [0, 1] (weights GAUSS_W), so that a quantity of the state
#: (the ground-reaction force) integrates over each step exactly to degree 7
GAUSS_X = np.array([0.5 - 0.4305681557970263, 0.5 - 0.1699905217924281,
                    0.5 + 0.1699905217924281, 0.5 + 0.4305681557970263])
GAUSS_W = np.array([0.1739274225687269, 0.3260725774312731,
                    0.3260725774312731, 0.1739274225687269])


@inner(error_model="numpy")
def _record_inside(sy, fz, dn, w, clk, traj, itraj):
    """Rows at the Gauss nodes of the accepted step's first fraction x_end (the part of the
    step the stance keeps; ``clk = (t, h, x_end)``, ``dn = (y, F7, n, tmp)`` its start state
    and dense output), before the step's end row; only when a trajectory is recorded. The
    dense output is recomputed from the step's stages (the same values), so nothing the
    stance computes next changes."""
    if traj.shape[0] == 0:
        return itraj
    leg, p, vs = sy
    y, F7, n, tmp = dn
    t, h, x_end = clk
    dense(sy, fz, t, y, h, w, F7)
    for k in range(4):
        x = GAUSS_X[k] * x_end
        interp(y, F7, x, n, tmp)
        itraj = _record(leg, p, traj, itraj, t + x * h, tmp)
    return itraj


@inner(cache=True, error_model="numpy")
def _turns(y, ynew, dfm0, dfm1):
    """Can the lift-off event function have a minimum inside the step? The leg's length
    reaching a maximum (rho' from + to -: the passive legs' compression, the knee lock), or
    the rate the leg's memory watches going from - to + (the muscle's force: the SE strain;
    always 0 for a memoryless leg)."""
    if y[Y_DRHO] > 0.0 and ynew[Y_DRHO] < 0.0:
        return True
    return dfm0 < 0.0 and dfm1 > 0.0


@inner(error_model="numpy")
def _grazing(leg, p, dn):
    """A grazing lift-off inside an accepted step whose ends are loaded: the fraction x in
    (0, 1) where the dense output's event function is <= 0 near its minimum, or -1.

    The minimum is bracketed by a scan of 16 points and refined by golden section."""
    y, F7, n, tmp = dn
    best_x, best_g = -1.0, 1e300
    for k in range(1, 16):
        x = k / 16.0
        interp(y, F7, x, n, tmp)
        gx = leg.liftoff(p, tmp)
        if gx < best_g:
            best_x, best_g = x, gx
    a, b = max(best_x - 1.0 / 16.0, 0.0), min(best_x + 1.0 / 16.0, 1.0)
    r = 0.5 * (math.sqrt(5.0) - 1.0)
    for _ in range(40):
        if best_g <= 0.0:
            return best_x
        c, d = b - r * (b - a), a + r * (b - a)
        interp(y, F7, c, n, tmp)
        gc = leg.liftoff(p, tmp)
        interp(y, F7, d, n, tmp)
        gd = leg.liftoff(p, tmp)
        if gc < gd:
            b = d
            if gc < best_g:
                best_x, best_g = c, gc
        else:
            a = c
            if gd < best_g:
                best_x, best_g = d, gd
    return best_x if best_g <= 0.0 else -1.0


@inner
def _liftoff(leg, p, out, y, traj, itraj, t, steps):
    """Record the lift-off state; a mass rotating backwards at lift-off has backdropped."""
    _record(leg, p, traj, itraj, t, y)
    if itraj + 1 < traj.shape[0]:
        traj[itraj + 1, 0] = np.nan
    out[O_RHO_LO] = y[Y_RHO]
    out[O_PHI_LO] = y[Y_PHI]
    out[O_DRHO_LO] = y[Y_DRHO]
    out[O_DPHI_LO] = y[Y_DPHI]
    out[O_ACT_LO], out[O_LAM_LO] = leg.report(p, y)
    out[O_LIFTED] = 1.0
    if y[Y_DPHI] < 0.0:
        return _finish(out, steps, BACKDROPPED, R_MOVED_BACK)
    return _finish(out, steps, OK, R_NONE)


@inner(cache=True)
def _after_step(out, y, F, nbp):
    """Stance statistics and the failures an accepted step can show: (code, reason);
    ``nbp`` < 0: the leg's memory is full."""
    if nbp < 0:
        return NUMERICAL, R_STEP_LIMIT
    if y[Y_RHO] < out[O_RHO_MIN]:
        out[O_RHO_MIN] = y[Y_RHO]
    if F > out[O_F_PEAK]:
        out[O_F_PEAK] = F
    if y[Y_RHO] * sincos(y[Y_PHI])[1] <= 0.0 or y[Y_RHO] <= 1e-6:
        return STUMBLED, R_GROUND
    if y[Y_DPHI] < 0.0:
        return BACKDROPPED, R_MOVED_BACK
    return OK, R_NONE


@inner(error_model="numpy")
def _liftoff_fraction(sy, fz, t, y, h, w, F7, ev):
    """Fraction of an accepted step at which lift-off occurs (2: none), and whether the
    step's dense output has been computed. ``ev``: the event function at the step's start
    and end, the watched rate there, and whether the dense output is there already."""
    leg, p, vs = sy
    ynew, tmp = w[1], w[2]
    g, gnew, dfm0, dfm1, have_dense = ev
    dn = (y, F7, leg.n_states, tmp)
    xb, gb = 1.0, gnew
    if gnew > 0.0 and _turns(y, ynew, dfm0, dfm1):
        # both ends loaded, but the event function may dip below zero in between
        if not have_dense:
            dense(sy, fz, t, y, h, w, F7)
            have_dense = True
        xb = _grazing(leg, p, dn)
        if xb > 0.0:
            interp(y, F7, xb, leg.n_states, tmp)
            gb = leg.liftoff(p, tmp)
    if gb > 0.0:
        return 2.0, have_dense
    # lift-off inside this accepted step: root of g on the step's dense output (3 extra
    # stages), so the event costs no re-stepping
    if not have_dense:
        dense(sy, fz, t, y, h, w, F7)
        have_dense = True
    return dense_root(leg.lift, p, dn, 0.0, g, xb, gb), have_dense


@inner(error_model="numpy")
def _refresh(sy, md, line, t, y, f0, t_on):
    """Right-hand side after a jump of the frozen mode or of the delayed feedback (a cut
    step, a breakpoint), where the FSAL derivative is stale: (F, g, watched rate)."""
    leg, p, vs = sy
    ht, hc, nh = line
    F = rhs(sy, (md, window(ht, hc, nh, t - t_on, t >= t_on)), t, y, f0)
    return F, leg.liftoff(p, y), leg.memory.rate(p, vs, y, f0)


@inner(cache=True)
def _move_to(y, F7, x, n, tmp):
    """Set y to the dense output at fraction x of the step (an event inside it)."""
    interp(y, F7, x, n, tmp)
    for i in range(n):
        y[i] = tmp[i]


@inner(cache=True)
def _take(y, ynew, f0, K, n):
    """Accept the whole step: its end state and (FSAL) derivative."""
    for i in range(n):
        y[i] = ynew[i]
        f0[i] = K[NS, i]


@nb.njit(inline="always")
def _growth(err, rejected, free, free_prev, h, h_prev, err_prev):
    """Factor for the next step after an accepted one (err: its error norm)."""
    fac = 10.0 if err == 0.0 else min(10.0, 0.9 / root8(err))
    if rejected:
        fac = min(1.0, fac)
    if free and free_prev and err > 0.0 and err_prev > 0.0:
        # Gustafsson's predictive control: follow the trend of the last two errors, so a
        # solution growing steadily harder (the knee locking) costs no rejections
        fac = min(fac, fac * (h / h_prev) * root8(err_prev / err))
    return fac


@inner(error_model="numpy")
def _events(sy, fz, t, y, h, w, F7, prev):
    """Events inside an accepted step: (g at its end, watched rate there, lift-off
    fraction (2: none), mode-switch fraction (> 1: none), the mode switched into).
    ``prev``: g and the watched rate at the step's start."""
    leg, p, vs = sy
    K, ynew, tmp = w[0], w[1], w[2]
    gnew = leg.liftoff(p, ynew)
    dfm = leg.memory.rate(p, vs, ynew, K[NS])
    have_dense = leg.memory.dense  # the delay line stores every step's dense output
    if have_dense:
        dense(sy, fz, t, y, h, w, F7)
    x_lo, have_dense = _liftoff_fraction(sy, fz, t, y, h, w, F7,
                                         (prev[0], gnew, prev[1], dfm, have_dense))
    x_sw, md_new = leg.memory.switch(p, fz[0], (y, F7, leg.n_states, tmp), ynew)
    return gnew, dfm, x_lo, x_sw, md_new


@inner(error_model="numpy")
def _start(sy, y0, out, traj, work):
    """The stance's initial state in work[W_Y], its line, clock and mode, and the first
    right-hand side: (line, clock, md, (F, g, rate), itraj)."""
    leg, p, vs = sy
    y, f0 = work[W_Y], work[W_F0]
    for i in range(leg.n_states):
        y[i] = y0[i]
    line = leg.memory.line(work)
    clock = leg.memory.clock(p, p[P_R0] / vs, work)  # (bp, h_max, t_on, tau, nbp)
    md = leg.memory.mode(p, y)
    ev = _refresh(sy, md, line, 0.0, y, f0, clock[2])
    out[O_F_PEAK], out[O_RHO_MIN] = ev[0], y[Y_RHO]
    return line, clock, md, ev, _record(leg, p, traj, np.int64(0), 0.0, y)


@inner(error_model="numpy")
def _cut(sy, md, line, dn, brk, clk, f0):
    """A mode switch at the fraction x of an accepted step: the step ends there, the next
    starts in the new mode md. Keep the step, push the
    switch's echo one delay later, move there. ``brk = (bp, nbp)``, ``clk = (t, h, x, tau,
    t_on)``. Returns (line, nbp, t, (F, g, rate)) in the new mode md."""
    leg, p, vs = sy
    bp, nbp = brk
    t, h, x, tau, t_on = clk
    line, nbp = leg.memory.store(p, t, h, dn, brk, x, tau, line)
    if nbp < 0:  # the memory is full
        return line, nbp, t, (0.0, 0.0, 0.0)
    nbp = push_break(bp, nbp, t + x * h + tau)
    _move_to(dn[0], dn[1], x, dn[2], dn[3])
    t = t + x * h
    return line, nbp, t, _refresh(sy, md, line, t, dn[0], f0, t_on)


@inner(error_model="numpy")
def _accept(sy, md, line, dn, brk, clk, w, ev):
    """Accept the whole step: keep it, take its end state and (FSAL) derivative; at a
    breakpoint (a derivative jumps there) f from the right. ``clk = (t, h, land, tau,
    t_on)``, ``ev``: the step's end (F, g, rate). Returns (line, nbp, t, (F, g, rate))."""
    leg, p, vs = sy
    bp, nbp = brk
    t, h, land, tau, t_on = clk
    y, f0 = dn[0], w[3]
    line, nbp = leg.memory.store(p, t, h, dn, brk, 1.0, tau, line)
    if nbp < 0:  # the memory is full
        return line, nbp, t, ev
    t = next_break(bp, nbp) if land else t + h
    _take(y, w[1], f0, w[0], dn[2])
    if land:
        nbp = pop_break(bp, nbp)
        ev = _refresh(sy, md, line, t, y, f0, t_on)
    return line, nbp, t, ev


#: a leg whose force is not smooth at lift-off (ReferenceLeg.rough) re-takes a step that
#: crosses lift-off before this fraction of it, to end 1e-7 of its length past the root
RETAKE_AT = 1.0 - 1e-6


@nb.njit(inline="always")
def _limit(out, steps, t, t_max):
    """A stance that took too many steps or too long: its outcome code, or -1."""
    if steps >= MAX_STEPS:
        return _finish(out, steps, NUMERICAL, R_STEP_LIMIT)
    if t >= t_max:
        return _finish(out, steps, STUMBLED, R_COLLAPSE)
    return -1


@inner(error_model="numpy")
def stance(leg, p, vs, y0, tol, out, traj, work):
    """One stance from touchdown y0 to lift-off or failure: (outcome, t_liftoff); the lift-off
    state in out[O_RHO_LO:...], a failure's reason in out[O_REASON]; ``tol = (rtol, atol)``;
    ``traj`` (k x 7) the accepted steps and their Gauss nodes (empty: none)."""
    sy, n = (leg, p, vs), leg.n_states
    w = (work[W_K:W_K + 16], work[W_YNEW], work[W_TMP], work[W_F0])
    F7, y, f0 = work[W_F7:W_F7 + DENSE_ROWS], work[W_Y], work[W_F0]
    line, (bp, h_max, t_on, tau, nbp), md, (F, g, dfm_prev), itraj = _start(sy, y0, out, traj,
                                                                            work)
    t, h_prev, err_prev, h = 0.0, 0.0, 0.0, min(0.2 * root8(tol[0]), h_max)  # ~0.011 at 1e-10
    steps, flips, rejected, free_prev, retaken = 0, 0, False, False, False
    while True:
        code = _limit(out, steps, t, MAX_STANCE_TIME / (p[P_R0] / vs))
        if code >= 0:
            return code, t
        steps += 1
        if next_break(bp, nbp) - t <= 1e-12 * max(1.0, t):  # at a breakpoint (a cut step
            t, nbp = max(t, next_break(bp, nbp)), pop_break(bp, nbp)  # ended a rounding short)
            F, g, dfm_prev = _refresh(sy, md, line, t, y, f0, t_on)
        land = t + min(h, h_max) >= next_break(bp, nbp)  # the step reaches a breakpoint
        h = next_break(bp, nbp) - t if land else min(h, h_max)
        if h < 1e-14 * max(1.0, t):
            return _finish(out, steps, NUMERICAL, R_STEP_UNDERFLOW), t
        fz = (md, window(line[0], line[1], line[2], t - t_on, t >= t_on))  # t_on: the delay
        err, F_new = step(sy, fz, t, y, f0, h, w, tol)
        if not err <= 1.0:  # also catches NaN
            h, rejected = h * (0.2 if not err == err else max(0.2, 0.9 / root8(err))), True
            continue
        gnew, dfm, x_lo, x_sw, md_new = _events(sy, fz, t, y, h, w, F7, (g, dfm_prev))
        dn = (y, F7, n, w[2])
        if x_lo < RETAKE_AT and x_lo < x_sw and not retaken and leg.rough(p):
            h, retaken = h * x_lo * (1.0 + 1e-7), True  # once: to end just past lift-off
            continue
        if x_sw <= x_lo and x_sw <= 1.0:
            md = md_new
            if x_sw * h <= 1e-12 * max(1.0, t) and flips < 4:  # started on the boundary:
                flips += 1  # retake the step in the mode it moves into
                F, g, dfm_prev = _refresh(sy, md, line, t, y, f0, t_on)
                continue
        itraj = _record_inside(sy, fz, dn, w, (t, h, min(x_sw, x_lo, 1.0)), traj, itraj)
        if x_sw <= x_lo and x_sw <= 1.0:
            line, nbp, t, (F, g, dfm_prev) = _cut(sy, md, line, dn, (bp, nbp),
                                                  (t, h, x_sw, tau, t_on), f0)
        elif x_lo <= 1.0:
            _move_to(y, F7, x_lo, n, w[2])
            return _liftoff(leg, p, out, y, traj, itraj, t + x_lo * h, steps), t + x_lo * h
        else:
            line, nbp, t, (F, g, dfm_prev) = _accept(sy, md, line, dn, (bp, nbp),
                                                     (t, h, land, tau, t_on), w,
                                                     (F_new, gnew, dfm))
        flips, retaken = 0, False
        itraj = _record(leg, p, traj, itraj, t, y)
        code, reason = _after_step(out, y, F, nbp)
        if code != OK:
            return _finish(out, steps, code, reason), t
        free = x_sw > 1.0 and not land  # a step not truncated by an event or breakpoint
        fac = _growth(err, rejected, free, free_prev, h, h_prev, err_prev)
        free_prev, h_prev, err_prev, rejected = free, h, err, False
        if x_sw > 1.0:
            h *= fac
