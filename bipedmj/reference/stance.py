"""One stance of the reference engine: DOP853 from touchdown to lift-off, events located exactly.

Lift-off is located to integration accuracy as the root of the lift-off event function
(:func:`bipedmj.laws.packed.liftoff_event`) on the accepted step's 7th-order dense output
(Illinois iteration), so the event is exact to the local truncation error, not to a step
boundary. The muscle's delayed force is read from the accepted steps' dense output
(:mod:`bipedmj.reference.history`); the step is bounded by the delay, so every stage's
delayed argument lies at or before the last accepted step; steps end on the breakpoints
where a derivative jumps and at the CE's mode switches, located like events.

Everything here is state in -> state out; the kernels allocate only their work arrays.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ..laws.packed import MUSCLE, P_DELAY, P_MAXSTEP, P_R0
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
from .dop853 import DENSE_ROWS, NS, ORDER_EXP, dense, interp, step
from .history import (
    LIFTOFF,
    N_BREAKS,
    append,
    clip_echo,
    dense_root,
    mode_switch,
    new_history,
    next_break,
    pop_break,
    push_break,
    window,
)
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
    Y_ACT,
    Y_DPHI,
    Y_DRHO,
    Y_PHI,
    Y_RHO,
    Y_SIG,
)
from .rhs import ce_length, liftoff_g, muscle_force_rate, natural_mode, rhs


@nb.njit(cache=True)
def _record(model, p, traj, itraj, t, y):
    """Row (t, y[0:6]) of the optional stance trajectory, the muscle's CE length l_ce/l_opt
    in place of its state's SE elongation; returns the next free row."""
    if itraj < traj.shape[0]:
        traj[itraj, 0] = t
        for i in range(6):
            traj[itraj, 1 + i] = y[i]
        if model == MUSCLE:
            traj[itraj, 1 + Y_SIG] = ce_length(p, y[Y_RHO], y[Y_SIG])
        return itraj + 1
    return itraj


@nb.njit(cache=True)
def _finish(out, steps, code, reason):
    out[O_STEPS] = steps
    out[O_REASON] = reason
    return code


@nb.njit(cache=True, error_model="numpy")
def _turns(model, p, y, ynew, dfm0, dfm1):
    """Can the lift-off event function have a minimum inside the step? The leg's length
    reaching a maximum (rho' from + to -: the passive legs' compression, the knee lock), or
    the muscle's force a minimum (its rate from - to +: the SE strain)."""
    if y[Y_DRHO] > 0.0 and ynew[Y_DRHO] < 0.0:
        return True
    return model == MUSCLE and dfm0 < 0.0 and dfm1 > 0.0


@nb.njit(cache=True, error_model="numpy")
def _grazing(model, p, y, F7, n, tmp):
    """A grazing lift-off inside an accepted step whose ends are loaded: the fraction x in
    (0, 1) where the dense output's event function is <= 0 near its minimum, or -1.

    The minimum is bracketed by a scan of 16 points and refined by golden section."""
    best_x, best_g = -1.0, 1e300
    for k in range(1, 16):
        x = k / 16.0
        interp(y, F7, x, n, tmp)
        gx = liftoff_g(model, p, tmp)
        if gx < best_g:
            best_x, best_g = x, gx
    a, b = max(best_x - 1.0 / 16.0, 0.0), min(best_x + 1.0 / 16.0, 1.0)
    r = 0.5 * (math.sqrt(5.0) - 1.0)
    for _ in range(40):
        if best_g <= 0.0:
            return best_x
        c, d = b - r * (b - a), a + r * (b - a)
        interp(y, F7, c, n, tmp)
        gc = liftoff_g(model, p, tmp)
        interp(y, F7, d, n, tmp)
        gd = liftoff_g(model, p, tmp)
        if gc < gd:
            b = d
            if gc < best_g:
                best_x, best_g = c, gc
        else:
            a = c
            if gd < best_g:
                best_x, best_g = d, gd
    return best_x if best_g <= 0.0 else -1.0


@nb.njit(cache=True)
def _liftoff(model, p, out, y, traj, itraj, t, steps):
    """Record the lift-off state; a mass rotating backwards at lift-off has backdropped."""
    _record(model, p, traj, itraj, t, y)
    if itraj + 1 < traj.shape[0]:
        traj[itraj + 1, 0] = np.nan
    out[O_RHO_LO] = y[Y_RHO]
    out[O_PHI_LO] = y[Y_PHI]
    out[O_DRHO_LO] = y[Y_DRHO]
    out[O_DPHI_LO] = y[Y_DPHI]
    out[O_ACT_LO] = y[Y_ACT]
    out[O_LAM_LO] = ce_length(p, y[Y_RHO], y[Y_SIG]) if model == MUSCLE else 0.0
    out[O_LIFTED] = 1.0
    if y[Y_DPHI] < 0.0:
        return _finish(out, steps, BACKDROPPED, R_MOVED_BACK)
    return _finish(out, steps, OK, R_NONE)


@nb.njit(cache=True)
def _after_step(out, y, F):
    """Stance statistics and the failures an accepted step can show: (code, reason)."""
    if y[Y_RHO] < out[O_RHO_MIN]:
        out[O_RHO_MIN] = y[Y_RHO]
    if F > out[O_F_PEAK]:
        out[O_F_PEAK] = F
    if y[Y_RHO] * math.cos(y[Y_PHI]) <= 0.0 or y[Y_RHO] <= 1e-6:
        return STUMBLED, R_GROUND
    if y[Y_DPHI] < 0.0:
        return BACKDROPPED, R_MOVED_BACK
    return OK, R_NONE


@nb.njit(cache=True, error_model="numpy")
def _liftoff_fraction(model, p, vs, md, t, y, h, n, K, ynew, F7, tmp, ht, hc, nv, g, gnew,
                      dfm0, dfm1, have_dense):
    """Fraction of an accepted step at which lift-off occurs (2: none), and whether the
    step's dense output has been computed."""
    xb, gb = 1.0, gnew
    if gnew > 0.0 and _turns(model, p, y, ynew, dfm0, dfm1):
        # both ends loaded, but the event function may dip below zero in between
        if not have_dense:
            dense(model, p, vs, md, t, y, h, n, K, ynew, F7, tmp, ht, hc, nv)
            have_dense = True
        xb = _grazing(model, p, y, F7, n, tmp)
        if xb > 0.0:
            interp(y, F7, xb, n, tmp)
            gb = liftoff_g(model, p, tmp)
    if gb > 0.0:
        return 2.0, have_dense
    # lift-off inside this accepted step: root of g on the step's dense output (3 extra
    # stages), so the event costs no re-stepping
    if not have_dense:
        dense(model, p, vs, md, t, y, h, n, K, ynew, F7, tmp, ht, hc, nv)
        have_dense = True
    return dense_root(model, p, y, F7, n, tmp, LIFTOFF, 0.0, g, xb, gb), have_dense


@nb.njit(cache=True, error_model="numpy")
def _refresh(model, p, vs, md, t, y, f0, ht, hc, nh, t_on):
    """Right-hand side after a jump of the frozen mode or of the delayed feedback (a cut
    step, a breakpoint), where the FSAL derivative is stale: (F, g, muscle force rate)."""
    wt, wc, nw = window(ht, hc, nh, t - t_on, t >= t_on)
    F = rhs(model, p, vs, md, t, y, f0, wt, wc, nw)
    dfm = muscle_force_rate(p, vs, y, f0)[1] if model == MUSCLE else 0.0
    return F, liftoff_g(model, p, y), dfm


@nb.njit(cache=True, error_model="numpy")
def _breaks_of_step(p, t, h, y, F7, n, tmp, bp, nbp, x_end, tau):
    """Push the breakpoints an accepted (part of a) step causes one delay later: the
    stimulation reaching its clip."""
    x = clip_echo(p, y, F7, n, tmp, x_end)
    if x <= 1.0:
        nbp = push_break(bp, nbp, t + x * h + tau)
    return nbp


@nb.njit(cache=True)
def _delay_clock(model, p, tscale, bp):
    """(h_max, t_on, tau, n_breaks): delayed arguments must lie in the past, so the step is
    bounded by the delay; the feedback switches on at tau, its jump of act' echoes at 2 tau."""
    if model != MUSCLE:
        return 1e300, 1e300, 1e300, 0
    tau = p[P_DELAY] / tscale
    return min(p[P_MAXSTEP] / tscale, tau), tau, tau, push_break(bp, push_break(bp, 0, tau),
                                                                 2.0 * tau)


@nb.njit(cache=True)
def _move_to(y, F7, x, n, tmp):
    """Set y to the dense output at fraction x of the step (an event inside it)."""
    interp(y, F7, x, n, tmp)
    for i in range(n):
        y[i] = tmp[i]


@nb.njit(cache=True)
def _switch_at(y, F7, x, n, tmp, t, h, tau, bp, nbp):
    """Move to a CE mode switch at fraction x of the step and push its echo one delay later:
    (new time, breakpoint count)."""
    nbp = push_break(bp, nbp, t + x * h + tau)
    _move_to(y, F7, x, n, tmp)
    return t + x * h, nbp


@nb.njit(cache=True)
def _take(y, ynew, f0, K, n):
    """Accept the whole step: its end state and (FSAL) derivative."""
    for i in range(n):
        y[i] = ynew[i]
        f0[i] = K[NS, i]


@nb.njit(cache=True, error_model="numpy")
def _store(model, p, t, h, y, F7, n, tmp, bp, nbp, x_end, tau, ht, hc, nh):
    """Keep the accepted part [0, x_end] of a muscle step in the delay line, with the
    breakpoints it causes one delay later."""
    if model == MUSCLE:
        ht, hc, nh = append(ht, hc, nh, t, h, y, F7)
        nbp = _breaks_of_step(p, t, h, y, F7, n, tmp, bp, nbp, x_end, tau)
    return ht, hc, nh, nbp


@nb.njit(cache=True)
def _growth(err, rejected, free, free_prev, h, h_prev, err_prev):
    """Factor for the next step after an accepted one (err: its error norm)."""
    fac = 10.0 if err == 0.0 else min(10.0, 0.9 * err ** (-1.0 / ORDER_EXP))
    if rejected:
        fac = min(1.0, fac)
    if free and free_prev and err > 0.0 and err_prev > 0.0:
        # Gustafsson's predictive control: follow the trend of the last two errors, so a
        # solution growing steadily harder (the knee locking) costs no rejections
        fac = min(fac, fac * (h / h_prev) * (err_prev / err) ** (1.0 / ORDER_EXP))
    return fac


@nb.njit(cache=True, error_model="numpy")
def _events(model, p, vs, md, t, y, h, n, K, ynew, F7, tmp, wt, wc, nv, g, dfm_prev):
    """Events inside an accepted step: (g at its end, muscle force rate there, lift-off
    fraction (2: none), mode-switch fraction (> 1: none), the mode switched into)."""
    gnew = liftoff_g(model, p, ynew)
    dfm = muscle_force_rate(p, vs, ynew, K[NS])[1] if model == MUSCLE else 0.0
    have_dense = model == MUSCLE  # the delay line stores every step's dense output
    if have_dense:
        dense(model, p, vs, md, t, y, h, n, K, ynew, F7, tmp, wt, wc, nv)
    x_lo, have_dense = _liftoff_fraction(model, p, vs, md, t, y, h, n, K, ynew, F7, tmp,
                                         wt, wc, nv, g, gnew, dfm_prev, dfm, have_dense)
    x_sw, md_new = mode_switch(model, p, md, y, ynew, F7, n, tmp)
    return gnew, dfm, x_lo, x_sw, md_new


@nb.njit(cache=True, error_model="numpy")
def stance(model, p, vs, y0, rtol, atol, out, traj, work):
    """Integrate one stance from touchdown state y0 to lift-off or failure: (outcome,
    t_liftoff), OK for a regular lift-off, its state in out[O_RHO_LO:...], a failure's reason
    in out[O_REASON]. ``traj`` (k x 7: t, y[0:6]) receives the accepted steps if k > 0;
    ``work`` is a (W_ROWS x 6) scratch array (see dop853.new_work)."""
    n = 6 if model == MUSCLE else 4
    K, F7 = work[W_K:W_K + 16], work[W_F7:W_F7 + DENSE_ROWS]
    y, ynew, tmp, f0 = work[W_Y], work[W_YNEW], work[W_TMP], work[W_F0]
    y[:n] = y0[:n]
    tscale = p[P_R0] / vs
    ht, hc, nh = new_history(model, work)
    bp = np.empty(N_BREAKS)
    h_max, t_on, tau, nbp = _delay_clock(model, p, tscale, bp)
    md = natural_mode(model, p, y)
    F, g, dfm_prev = _refresh(model, p, vs, md, 0.0, y, f0, ht, hc, nh, t_on)
    out[O_F_PEAK], out[O_RHO_MIN] = F, y[Y_RHO]
    itraj = _record(model, p, traj, 0, 0.0, y)
    t = h_prev = err_prev = 0.0
    h = min(0.2 * rtol ** 0.125, h_max)  # ~0.011 at rtol 1e-10: a few % of a stance
    steps = flips = 0
    rejected = free_prev = False
    while True:
        if steps >= MAX_STEPS:
            return _finish(out, steps, NUMERICAL, R_STEP_LIMIT), t
        if t >= MAX_STANCE_TIME / tscale:
            return _finish(out, steps, STUMBLED, R_COLLAPSE), t
        steps += 1
        if next_break(bp, nbp) - t <= 1e-12 * max(1.0, t):
            # the clock is at a breakpoint (a cut step ended a rounding error short of it)
            t = max(t, next_break(bp, nbp))
            nbp = pop_break(bp, nbp)
            F, g, dfm_prev = _refresh(model, p, vs, md, t, y, f0, ht, hc, nh, t_on)
        land = t + min(h, h_max) >= next_break(bp, nbp)  # the step reaches a breakpoint
        h = next_break(bp, nbp) - t if land else min(h, h_max)
        if h < 1e-14 * max(1.0, t):
            return _finish(out, steps, NUMERICAL, R_STEP_UNDERFLOW), t
        wt, wc, nv = window(ht, hc, nh, t - t_on, t >= t_on)  # t_on is the delay
        err, F_new = step(model, p, vs, md, t, y, f0, h, n, K, ynew, tmp, wt, wc, nv, rtol, atol)
        if not err <= 1.0:  # also catches NaN
            h *= 0.2 if not err == err else max(0.2, 0.9 * err ** (-1.0 / ORDER_EXP))
            rejected = True
            continue
        gnew, dfm, x_lo, x_sw, md_new = _events(model, p, vs, md, t, y, h, n, K, ynew, F7,
                                                tmp, wt, wc, nv, g, dfm_prev)
        if x_sw <= x_lo and x_sw <= 1.0:
            md = md_new
            if x_sw * h <= 1e-12 * max(1.0, t) and flips < 4:
                # the step started on the boundary: retake it in the mode it moves into
                flips += 1
                F, g, dfm_prev = _refresh(model, p, vs, md, t, y, f0, ht, hc, nh, t_on)
                continue
            # a mode switch: the step ends there, the next one starts in the new mode
            ht, hc, nh, nbp = _store(model, p, t, h, y, F7, n, tmp, bp, nbp, x_sw, tau,
                                     ht, hc, nh)
            t, nbp = _switch_at(y, F7, x_sw, n, tmp, t, h, tau, bp, nbp)
            F, g, dfm_prev = _refresh(model, p, vs, md, t, y, f0, ht, hc, nh, t_on)
        elif x_lo <= 1.0:
            _move_to(y, F7, x_lo, n, tmp)
            return _liftoff(model, p, out, y, traj, itraj, t + x_lo * h, steps), t + x_lo * h
        else:  # accept the whole step
            ht, hc, nh, nbp = _store(model, p, t, h, y, F7, n, tmp, bp, nbp, 1.0, tau,
                                     ht, hc, nh)
            t = next_break(bp, nbp) if land else t + h
            _take(y, ynew, f0, K, n)
            F, g, dfm_prev = F_new, gnew, dfm
            if land:  # a derivative jumps here: f from the right, not FSAL
                nbp = pop_break(bp, nbp)
                F, g, dfm_prev = _refresh(model, p, vs, md, t, y, f0, ht, hc, nh, t_on)
        flips = 0
        itraj = _record(model, p, traj, itraj, t, y)
        code, reason = _after_step(out, y, F)
        if code != OK:
            return _finish(out, steps, code, reason), t
        free = x_sw > 1.0 and not land  # a step not truncated by an event or breakpoint
        fac = _growth(err, rejected, free, free_prev, h, h_prev, err_prev)
        free_prev, h_prev, err_prev = free, h, err
        rejected = False
        if x_sw > 1.0:
            h *= fac
