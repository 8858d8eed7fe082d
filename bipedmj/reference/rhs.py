"""The stance equations of the reference: the paper's eqs. (1)-(2) in dimensionless polar
coordinates about the foot, plus the muscle's two states.

    rho''       = rho phi'^2 + kappa f_leg - gamma cos(phi)
    rho phi''   = -2 rho' phi' + gamma sin(phi)

with length scale r0 (touchdown leg length), speed scale v_s and time scale r0/v_s; phi is
the leg angle from the vertical, positive forwards (touchdown at -phi0). The leg force is one
of the pure force laws of :mod:`bipedmj.laws` evaluated in SI, so
``kappa f_leg = F r0 / (m v_s^2)``. The muscle adds activation (eq. 10, with the delayed
feedback of eq. 11 read from the delay line) and the SE elongation sigma = (l_se -
l_slack)/l_opt; the CE length l_ce = l_mtc - l_se follows from it exactly, and its rate from
force equilibrium (eq. 12): sigma' = (l_mtc' - v_ce)/l_opt. The elongation is the state
because the MTC force is a function of it alone: in it the stiff CE relaxation is a single
slow-moving coordinate, and the DOP853 takes about half the steps it needs in l_ce (measured
on a running stride).
"""

from __future__ import annotations

import math

import numba as nb

from ..laws.delay import row_at
from ..laws.legs import knee_angle, knee_lever, segmented_force_continued, spring_force_continued
from ..laws.muscle import (
    FLOORED,
    FV_CONCENTRIC,
    FV_ECCENTRIC,
    FV_LINEAR,
    ce_mode,
    ce_velocity_frozen,
    force_length,
    fv_asymptote,
    mtc_length,
    stimulation,
)
from ..laws.packed import (
    MUSCLE,
    P_AFLOOR,
    P_C,
    P_D,
    P_DELAY,
    P_EPSREF,
    P_FLC,
    P_FLW,
    P_FMAX,
    P_FVK,
    P_FVN,
    P_G,
    P_GAIN,
    P_K,
    P_LOPT,
    P_LREF,
    P_LSLACK,
    P_MASS,
    P_NU,
    P_PSI0,
    P_PSIREF,
    P_R0,
    P_REG,
    P_S,
    P_STIM0,
    P_TACT,
    P_VMAX,
    SEGMENTED,
    SLIP,
    liftoff_event,
)
from .layout import Y_ACT, Y_DPHI, Y_DRHO, Y_PHI, Y_RHO, Y_SIG

#: a delay-line row: the step's length, then the SE elongation's start value and the 7
#: coefficients of its DOP853 dense output
HC_H, HC_SIG = 0, 1
N_HC = 9


@nb.njit(cache=True, error_model="numpy")
def ce_length(p, rho, sig):
    """CE length / l_opt at leg length rho (units of r0) and SE elongation sig."""
    l_mtc = mtc_length(knee_angle(rho * p[P_R0], p[P_S]), p[P_LREF], p[P_D], p[P_PSIREF])
    return (l_mtc - p[P_LSLACK]) / p[P_LOPT] - sig


@nb.njit(cache=True, error_model="numpy")
def se_elongation(p, rho, lam):
    """SE elongation (l_se - l_slack)/l_opt at leg length rho and CE length lam * l_opt."""
    return ce_length(p, rho, lam)  # the map is its own inverse: sig + lam = const(rho)


@nb.njit(cache=True, error_model="numpy")
def _se_force_of(p, sig):
    """Normalised MTC force at SE elongation sig (eq. 8): zero when slack."""
    if sig <= 0.0:
        return 0.0
    x = sig * p[P_LOPT] / (p[P_LSLACK] * p[P_EPSREF])
    return x * x


@nb.njit(cache=True, error_model="numpy")
def _dense_value(row, off, x):
    """Value at the fraction x of a step from its stored dense output (dop853.interp)."""
    acc = 0.0
    for k in range(7):
        acc += row[off + 7 - k]
        acc *= x if k % 2 == 0 else 1.0 - x
    return acc + row[off]


@nb.njit(cache=True, error_model="numpy")
def delayed_force(p, ht, hc, nh, tq):
    """The normalised MTC force at dimensionless time tq from the delay line: the DOP853
    dense output (7th order) of the SE elongation stored for every accepted step (times of
    the steps' starts ``ht``, rows ``hc``), so the delayed force is as accurate as the
    integration for any step up to the delay (read only in the past: tq <= t)."""
    lo = row_at(ht, nh, tq)
    row = hc[lo]
    x = min(max((tq - ht[lo]) / row[HC_H], 0.0), 1.0)
    return _se_force_of(p, _dense_value(row, HC_SIG, x))


@nb.njit(cache=True, error_model="numpy")
def rhs(model, p, vs, md, t, y, dy, ht, hc, nh):
    """Stance right-hand side in dimensionless time; returns the leg force in N.

    ``md``: the muscle's frozen CE mode (laws.muscle.ce_mode), so the right-hand side is
    smooth over a step; the caller locates mode switches as events (:func:`switch_value`).
    ``ht``, ``hc``, ``nh``: the muscle's delay line (:func:`delayed_force`), of which the
    caller shows ``nh`` steps (none before the feedback's switch-on).
    """
    r0 = p[P_R0]
    rho = y[Y_RHO]
    phi = y[Y_PHI]
    drho = y[Y_DRHO]
    dphi = y[Y_DPHI]
    r = rho * r0
    # the passive laws continued past lift-off: a smooth RHS for the steps that straddle it
    if model == SLIP:
        F = spring_force_continued(r, r0, p[P_K], p[P_NU])
    elif model == SEGMENTED:
        F = segmented_force_continued(r, p[P_S], p[P_C], p[P_PSI0])
    else:  # the muscle: its states' derivatives into dy (kept inline: a call costs 1.6x)
        s = p[P_S]
        act = y[Y_ACT]
        l_opt = p[P_LOPT]
        psi = knee_angle(r, s)
        lever = knee_lever(r, s)
        l_mtc = mtc_length(psi, p[P_LREF], p[P_D], p[P_PSIREF])
        l_ce = l_mtc - p[P_LSLACK] - y[Y_SIG] * l_opt
        f_mtc = _se_force_of(p, y[Y_SIG])
        F = p[P_D] * p[P_FMAX] * f_mtc / lever if lever > 0.0 else 0.0
        act_fl = act * force_length(l_ce, l_opt, p[P_FLW], p[P_FLC])
        v_ce = ce_velocity_frozen(md, f_mtc, act_fl, p[P_VMAX], p[P_FVK], p[P_FVN], p[P_REG],
                                  p[P_AFLOOR])
        tscale = r0 / vs  # seconds per unit of dimensionless time
        # l_mtc' = -d psi' with psi' = r'/lever (eq. 6); per unit dimensionless time
        dl_mtc = -p[P_D] * drho * r0 / lever if lever > 0.0 else 0.0
        dy[Y_SIG] = (dl_mtc - v_ce * tscale) / l_opt
        # the caller shows the delay line (nh > 0) only in steps that start at or after the
        # feedback's switch-on t = delay, so a step ending there integrates stim0 throughout
        f_del = 0.0
        if nh > 0:
            f_del = delayed_force(p, ht, hc, nh, max(t - p[P_DELAY] / tscale, 0.0))
        stim = stimulation(f_del, p[P_STIM0], p[P_GAIN])
        dy[Y_ACT] = (stim - act) / (p[P_TACT] / tscale)
    gam = p[P_G] * r0 / (vs * vs)
    dy[Y_RHO] = drho
    dy[Y_PHI] = dphi
    dy[Y_DRHO] = rho * dphi * dphi + F * r0 / (p[P_MASS] * vs * vs) - gam * math.cos(phi)
    dy[Y_DPHI] = (-2.0 * drho * dphi + gam * math.sin(phi)) / rho
    return F


@nb.njit(cache=True, error_model="numpy")
def muscle_force_rate(p, vs, y, dy):
    """Normalised MTC force and its rate per unit dimensionless time at state y."""
    if y[Y_SIG] <= 0.0:
        return 0.0, 0.0
    c = p[P_LOPT] / (p[P_LSLACK] * p[P_EPSREF])
    x = y[Y_SIG] * c
    return x * x, 2.0 * x * c * dy[Y_SIG]


@nb.njit(cache=True, error_model="numpy")
def liftoff_g(model, p, y):
    """The lift-off event function (laws.packed.liftoff_event) at a stance state."""
    if model != MUSCLE:
        return 1.0 - y[Y_RHO]  # = liftoff_event for the passive legs, without the rounding
    return liftoff_event(model, p, y[Y_RHO] * p[P_R0], ce_length(p, y[Y_RHO], y[Y_SIG]) * p[P_LOPT])


@nb.njit(cache=True, error_model="numpy")
def _force_and_drive(p, y):
    """(f_se, act f_l) of the muscle at stance state y."""
    lam = ce_length(p, y[Y_RHO], y[Y_SIG])
    return _se_force_of(p, y[Y_SIG]), y[Y_ACT] * force_length(lam * p[P_LOPT], p[P_LOPT],
                                                               p[P_FLW], p[P_FLC])


@nb.njit(cache=True, error_model="numpy")
def natural_mode(model, p, y):
    """The CE mode the muscle is in at state y (0 for the passive legs)."""
    if model != MUSCLE:
        return 0
    f, af = _force_and_drive(p, y)
    return ce_mode(f, af, p[P_FVK], p[P_FVN], p[P_REG], p[P_AFLOOR])


@nb.njit(cache=True, error_model="numpy")
def branch_switch(md0, md1):
    """The f_v boundary a switch from mode md0 towards md1 crosses first (-1: none): 0 the
    kink at q = 1, 1 the start of the tangent continuation q = q_lin; and the branch beyond."""
    b0 = md0 - FLOORED if md0 >= FLOORED else md0
    b1 = md1 - FLOORED if md1 >= FLOORED else md1
    if b0 == b1:
        return -1, b0
    if b0 == FV_CONCENTRIC:
        return 0, FV_ECCENTRIC
    if b0 == FV_LINEAR:
        return 1, FV_ECCENTRIC
    return (0, FV_CONCENTRIC) if b1 == FV_CONCENTRIC else (1, FV_LINEAR)


@nb.njit(cache=True, error_model="numpy")
def switch_value(p, y, kind):
    """Switching function of a boundary at state y, zero on it: 0 and 1 the f_v boundaries
    (:func:`branch_switch`), 2 the activation floor, 3 the force at which the fed-back
    stimulation reaches its clip at 1."""
    if kind == 3:
        f_clip = (1.0 - p[P_STIM0]) / p[P_GAIN]
        return y[Y_SIG] - math.sqrt(f_clip) * p[P_LSLACK] * p[P_EPSREF] / p[P_LOPT]
    f, af = _force_and_drive(p, y)
    if kind == 2:
        return af - p[P_AFLOOR]
    q = f / max(af, p[P_AFLOOR])
    if kind == 0:
        return q - 1.0
    return q - p[P_REG] * fv_asymptote(p[P_FVK], p[P_FVN])
