"""The stance equations of the reference: the paper's eqs. (1)-(2) in dimensionless polar
coordinates about the foot, plus the muscle's two states.

    rho''       = rho phi'^2 + kappa f_leg - gamma cos(phi)
    rho phi''   = -2 rho' phi' + gamma sin(phi)

with length scale r0 (touchdown leg length), speed scale v_s and time scale r0/v_s; phi is
the leg angle from the vertical, positive forwards (touchdown at -phi0). The leg force is one
of the pure force laws of :mod:`bipedmj.laws` evaluated in SI, so
``kappa f_leg = F r0 / (m v_s^2)``. The muscle adds activation (eq. 10, with the delayed
feedback of eq. 11 read from the delay line) and the CE length (from force equilibrium,
eq. 12).
"""

from __future__ import annotations

import math

import numba as nb

from ..laws.legs import knee_angle, knee_lever, segmented_force_continued, spring_force_continued
from ..laws.muscle import ce_velocity_of_state, mtc_length, se_force, stimulation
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
from .layout import Y_ACT, Y_DPHI, Y_DRHO, Y_LAM, Y_PHI, Y_RHO


#: a delay-line row: the step's length, then for rho and for l_ce/l_opt the step's start value
#: and the 7 coefficients of its DOP853 dense output
HC_H, HC_RHO, HC_LAM = 0, 1, 9
N_HC = 17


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
    dense output (7th order) of leg length and CE length stored for every accepted step
    (times of the steps' starts ``ht``, rows ``hc``), so the delayed force is as accurate as
    the integration for any step up to the delay (read only in the past: tq <= t)."""
    lo, hi = 0, nh - 1
    if tq >= ht[hi]:
        lo = hi
    else:
        while hi - lo > 1:
            mid = (lo + hi) >> 1
            if ht[mid] <= tq:
                lo = mid
            else:
                hi = mid
    row = hc[lo]
    x = min(max((tq - ht[lo]) / row[HC_H], 0.0), 1.0)
    r = _dense_value(row, HC_RHO, x) * p[P_R0]
    l_mtc = mtc_length(knee_angle(r, p[P_S]), p[P_LREF], p[P_D], p[P_PSIREF])
    return se_force(l_mtc - _dense_value(row, HC_LAM, x) * p[P_LOPT], p[P_LSLACK], p[P_EPSREF])


@nb.njit(cache=True, error_model="numpy")
def rhs(model, p, vs, t, y, dy, ht, hc, nh):
    """Stance right-hand side in dimensionless time; returns the leg force in N.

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
        l_ce = y[Y_LAM] * l_opt
        psi = knee_angle(r, s)
        lever = knee_lever(r, s)
        l_mtc = mtc_length(psi, p[P_LREF], p[P_D], p[P_PSIREF])
        f_mtc = se_force(l_mtc - l_ce, p[P_LSLACK], p[P_EPSREF])
        F = p[P_D] * p[P_FMAX] * f_mtc / lever if lever > 0.0 else 0.0
        v_ce = ce_velocity_of_state(l_mtc, l_ce, act, p[P_LSLACK], p[P_EPSREF], l_opt,
                                    p[P_FLW], p[P_FLC], p[P_VMAX], p[P_FVK], p[P_FVN],
                                    p[P_REG], p[P_AFLOOR])
        tscale = r0 / vs  # seconds per unit of dimensionless time
        dy[Y_LAM] = v_ce / l_opt * tscale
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
    r0 = p[P_R0]
    s = p[P_S]
    r = y[Y_RHO] * r0
    psi = knee_angle(r, s)
    lever = knee_lever(r, s)
    l_mtc = mtc_length(psi, p[P_LREF], p[P_D], p[P_PSIREF])
    l_se = l_mtc - y[Y_LAM] * p[P_LOPT]
    eps = (l_se - p[P_LSLACK]) / p[P_LSLACK]
    if eps <= 0.0:
        return 0.0, 0.0
    er = p[P_EPSREF]
    dpsi = y[Y_DRHO] * r0 / lever if lever > 0.0 else 0.0
    dl_mtc = -p[P_D] * dpsi
    deps = (dl_mtc - dy[Y_LAM] * p[P_LOPT]) / p[P_LSLACK]
    return (eps / er) ** 2, 2.0 * eps / (er * er) * deps


@nb.njit(cache=True, error_model="numpy")
def liftoff_g(model, p, y):
    """The lift-off event function (laws.packed.liftoff_event) at a stance state."""
    if model != MUSCLE:
        return 1.0 - y[Y_RHO]  # = liftoff_event for the passive legs, without the rounding
    return liftoff_event(model, p, y[Y_RHO] * p[P_R0], y[Y_LAM] * p[P_LOPT])
