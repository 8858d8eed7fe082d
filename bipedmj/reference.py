"""Reference dynamics: the paper's stance equations (1)-(2), analytic flight, exact events.

Stance is integrated in the paper's dimensionless polar coordinates about the fixed foot,

    rho''       = rho phi'^2 + kappa f_leg - gamma cos(phi)
    rho phi''   = -2 rho' phi' + gamma sin(phi)

with length scale r0 (touchdown leg length), speed scale v_s and time scale r0/v_s; phi is
the leg angle from the vertical, positive forwards (touchdown at -phi0). The leg force is one
of the pure force laws of :mod:`bipedmj.legs` / :mod:`bipedmj.muscle` evaluated in SI, so
``kappa f_leg = F r0 / (m v_s^2)``. The muscle adds two states (activation, CE length) and a
delay line of its force.

The integrator is the explicit Dormand-Prince 8(5,3) pair (the tableau of
``scipy.integrate.DOP853``) with its error control, compiled with numba. Lift-off is located
to integration accuracy by re-stepping from the last accepted point with an Illinois
iteration on the step length, so an event costs a few extra steps and is exact to the
local truncation error, not to a step boundary. Flight is ballistic and solved in closed
form. The delayed muscle force is read from the accepted-step history by cubic Hermite
interpolation (force and its rate stored at every step); the step is limited so that the
interpolant's error stays below the integration tolerance and so that every delayed
argument lies in the past; the feedback switch-on at tau_delay is a step breakpoint.

Everything here is state in -> state out; the kernels allocate only their work arrays.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from scipy.integrate._ivp import dop853_coefficients as _dc

from .legs import (
    knee_angle,
    knee_lever,
    segmented_force_continued,
    spring_force_continued,
)
from .muscle import ce_velocity_of_state, mtc_length, se_force, stimulation
from .params import ModelParams, MuscleParams, SegmentedParams, SlipParams

# ---------------------------------------------------------------------------------------
# Model codes and packed-parameter layout (one place; see pack_params)
SLIP, SEGMENTED, MUSCLE = 0, 1, 2

P_R0, P_MASS, P_G = 0, 1, 2
# slip
P_K, P_NU = 3, 4
# segmented (and the geometry of the muscle leg)
P_S, P_C, P_PSI0 = 3, 4, 5
# muscle
(P_D, P_LREF, P_PSIREF, P_FMAX, P_LOPT, P_LSLACK, P_VMAX, P_FVK, P_FVN, P_EPSREF, P_FLW,
 P_FLC, P_TACT, P_STIM0, P_GAIN, P_DELAY, P_REG, P_AFLOOR, P_LCE_TD, P_MAXSTEP) = range(4, 24)
N_PARAMS = 24

# Stance state layout
Y_RHO, Y_PHI, Y_DRHO, Y_DPHI, Y_ACT, Y_LAM = range(6)

# Outcome codes (mirrored by bipedmj.poincare.Outcome)
OK, PERIODIC, RUNNING, STUMBLED, BACKDROPPED, NUMERICAL = 0, 1, 2, 3, 4, 5

# Stride output layout
(O_VX, O_VY, O_T_STANCE, O_T_FLIGHT, O_RHO_LO, O_PHI_LO, O_DRHO_LO, O_DPHI_LO, O_DRHO_TD,
 O_DPHI_TD, O_RHO_MIN, O_F_PEAK, O_STEPS, O_APEX, O_ACT_LO, O_LAM_LO) = range(16)
N_OUT = 16

# Scratch rows of the (W_ROWS x 6) work array: stages, dense output, states
W_K, W_F7, W_Y, W_YNEW, W_TMP, W_F0, W_Y0 = 0, 16, 23, 24, 25, 26, 27
W_ROWS = 28

#: a stride shorter than this (dimensionless time) is no gait: at phi0 = 0 a horizontal
#: touchdown velocity can touch down and lift off at once, over and over without time passing;
#: the leg is never loaded and the mass can't be carried, so forward iteration calls it STUMBLED
ZERO_STRIDE = 1e-12
#: knee angle (rad) at which the muscle leg is straight and locks: contact ends there, just
#: before the lever s cos(psi/2) of eq. (6) vanishes and the leg force diverges
KNEE_LOCK_ANGLE = math.radians(179.0)
#: a period-k cycle's points must lie this many convergence tolerances apart
CYCLE_MIN_SEPARATION = 1000.0
#: stance longer than this (s) is a collapse: the leg holds the mass and never lifts off
MAX_STANCE_TIME = 5.0
#: accepted + rejected steps allowed in one stance
MAX_STEPS = 200_000
#: default max step of the muscle stance (s): keeps the Hermite delay interpolant well below
#: the integration tolerance (its error ~ h^4/384 |F''''|); see tests/test_reference.py
MUSCLE_MAX_STEP = 1e-3

_A = np.ascontiguousarray(_dc.A[:_dc.N_STAGES, :_dc.N_STAGES])
_B = np.ascontiguousarray(_dc.B)
_C = np.ascontiguousarray(_dc.C[:_dc.N_STAGES])
_E3 = np.ascontiguousarray(_dc.E3)
_E5 = np.ascontiguousarray(_dc.E5)
_NS = _dc.N_STAGES  # 12
_AX = np.ascontiguousarray(_dc.A)  # with the 3 extra stages of the dense output
_CX = np.ascontiguousarray(_dc.C)
_D = np.ascontiguousarray(_dc.D)


def pack_params(params: ModelParams) -> tuple[int, np.ndarray]:
    """The model code and packed float64 parameter vector the kernels read."""
    p = np.zeros(N_PARAMS)
    p[P_R0] = params.touchdown_length
    p[P_MASS] = params.mass
    p[P_G] = params.gravity
    if isinstance(params, SlipParams):
        p[P_K] = params.stiffness
        p[P_NU] = params.exponent
        return SLIP, p
    if isinstance(params, SegmentedParams):
        p[P_S] = params.segment_length
        p[P_C] = params.knee_stiffness
        p[P_PSI0] = params.knee_rest_angle
        return SEGMENTED, p
    if isinstance(params, MuscleParams):
        from .muscle import isometric_ce_length

        p[P_S] = params.segment_length
        p[P_D] = params.lever_arm
        p[P_LREF] = params.mtc_ref_length
        p[P_PSIREF] = params.knee_ref_angle
        p[P_FMAX] = params.max_force
        p[P_LOPT] = params.ce_opt_length
        p[P_LSLACK] = params.se_slack_length
        p[P_VMAX] = params.ce_max_velocity
        p[P_FVK] = params.fv_curvature
        p[P_FVN] = params.fv_eccentric
        p[P_EPSREF] = params.se_ref_strain
        p[P_FLW] = params.fl_width
        p[P_FLC] = math.log(params.fl_residual)
        p[P_TACT] = params.activation_time
        p[P_STIM0] = params.stim0
        p[P_GAIN] = params.feedback_gain
        p[P_DELAY] = params.delay
        p[P_REG] = params.fv_regularization
        p[P_AFLOOR] = params.activation_floor
        p[P_LCE_TD] = isometric_ce_length(params) / params.ce_opt_length
        p[P_MAXSTEP] = MUSCLE_MAX_STEP
        return MUSCLE, p
    raise TypeError(f"unsupported parameter set {type(params).__name__}")


# ---------------------------------------------------------------------------------------
# Leg force (SI) at a stance state; the muscle also returns its state derivatives.

@nb.njit(cache=True, error_model="numpy")
def _history_value(ht, hf, hdf, n, tq):
    """Cubic Hermite interpolation of the stored force history at time tq (ht[0] <= tq)."""
    if tq >= ht[n - 1]:
        return hf[n - 1]
    lo, hi = 0, n - 1
    while hi - lo > 1:
        mid = (lo + hi) >> 1
        if ht[mid] <= tq:
            lo = mid
        else:
            hi = mid
    h = ht[hi] - ht[lo]
    s = (tq - ht[lo]) / h
    s2 = s * s
    s3 = s2 * s
    return ((2.0 * s3 - 3.0 * s2 + 1.0) * hf[lo] + (s3 - 2.0 * s2 + s) * h * hdf[lo]
            + (-2.0 * s3 + 3.0 * s2) * hf[hi] + (s3 - s2) * h * hdf[hi])


@nb.njit(cache=True)
def history_value(ht, hf, hdf, n, tq):
    """Public entry of the delay-line interpolant (used by the tests)."""
    return _history_value(ht, hf, hdf, n, tq)


@nb.njit(cache=True, error_model="numpy")
def _rhs(model, p, vs, t, y, dy, ht, hf, hdf, nh):
    """Stance right-hand side in dimensionless time; returns the leg force in N."""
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
    else:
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
        tq = t - p[P_DELAY] / tscale
        f_del = 0.0
        if tq >= 0.0 and nh > 0:
            f_del = _history_value(ht, hf, hdf, nh, tq)
        stim = stimulation(f_del, p[P_STIM0], p[P_GAIN])
        dy[Y_ACT] = (stim - act) / (p[P_TACT] / tscale)
    gam = p[P_G] * r0 / (vs * vs)
    dy[Y_RHO] = drho
    dy[Y_PHI] = dphi
    dy[Y_DRHO] = rho * dphi * dphi + F * r0 / (p[P_MASS] * vs * vs) - gam * math.cos(phi)
    dy[Y_DPHI] = (-2.0 * drho * dphi + gam * math.sin(phi)) / rho
    return F


@nb.njit(cache=True, error_model="numpy")
def muscle_leg_force(p, r, l_ce):
    """Axial force (N) of the muscle leg at leg length r and CE length l_ce (m): the SE force
    (eq. 8) through the lever arm d at the knee (eq. 7), as an axial force by eq. (6)."""
    s = p[P_S]
    lever = knee_lever(r, s)
    if lever <= 0.0:
        return 0.0
    l_mtc = mtc_length(knee_angle(r, s), p[P_LREF], p[P_D], p[P_PSIREF])
    return p[P_D] * p[P_FMAX] * se_force(l_mtc - l_ce, p[P_LSLACK], p[P_EPSREF]) / lever


@nb.njit(cache=True, error_model="numpy")
def _muscle_force_rate(p, vs, y, dy):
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
def liftoff_event(model, p, r, l_ce):
    """Lift-off event function of leg length r (m) [and CE length l_ce (m)], shared by both
    engines: positive while the leg is loaded, zero when its force vanishes.

    Passive legs: the compression 1 - r/r0 (unloaded at rest length). Muscle leg: the SE
    strain (the MTC force vanishes when it goes slack), or the knee reaching its locked,
    straight angle KNEE_LOCK_ANGLE, whichever comes first.
    """
    if model != MUSCLE:
        return 1.0 - r / p[P_R0]
    psi = knee_angle(r, p[P_S])
    l_mtc = mtc_length(psi, p[P_LREF], p[P_D], p[P_PSIREF])
    eps = (l_mtc - l_ce - p[P_LSLACK]) / p[P_LSLACK]
    lock = KNEE_LOCK_ANGLE - psi
    return eps if eps < lock else lock


@nb.njit(cache=True, error_model="numpy")
def _liftoff_g(model, p, y):
    if model != MUSCLE:
        return 1.0 - y[Y_RHO]  # = liftoff_event for the passive legs, without the rounding
    return liftoff_event(model, p, y[Y_RHO] * p[P_R0], y[Y_LAM] * p[P_LOPT])


@nb.njit(cache=True, error_model="numpy", fastmath={"reassoc", "contract"})
def _dense(model, p, vs, t, y, h, n, K, ynew, F7, tmp, ht, hf, hdf, nh):
    """Dense-output coefficients of the last step (scipy DOP853's interpolant, 7th order)."""
    for s in range(_NS + 1, 16):
        for i in range(n):
            acc = 0.0
            for j in range(s):
                acc += _AX[s, j] * K[j, i]
            tmp[i] = y[i] + h * acc
        _rhs(model, p, vs, t + _CX[s] * h, tmp, K[s], ht, hf, hdf, nh)
    for i in range(n):
        dy = ynew[i] - y[i]
        F7[0, i] = dy
        F7[1, i] = h * K[0, i] - dy
        F7[2, i] = 2.0 * dy - h * (K[_NS, i] + K[0, i])
        for r in range(4):
            acc = 0.0
            for j in range(16):
                acc += _D[r, j] * K[j, i]
            F7[3 + r, i] = h * acc


@nb.njit(cache=True, error_model="numpy")
def _interp(y, F7, x, n, out):
    """State at the fraction x of the last step from its dense output."""
    m = F7.shape[0]
    for i in range(n):
        acc = 0.0
        for k in range(m):
            acc += F7[m - 1 - k, i]
            acc *= x if k % 2 == 0 else 1.0 - x
        out[i] = acc + y[i]


@nb.njit(cache=True)
def new_work():
    """Scratch space of the stance integrator, reused across strides."""
    return np.zeros((W_ROWS, 6))


@nb.njit(cache=True)
def _grow(a):
    b = np.empty(2 * a.shape[0])
    b[:a.shape[0]] = a
    return b


# no nnan among the fastmath flags: a NaN error norm must stay detectable
@nb.njit(cache=True, error_model="numpy", fastmath={"reassoc", "contract"})
def _step(model, p, vs, t, y, f0, h, n, K, ynew, tmp, ht, hf, hdf, nh, rtol, atol):
    """One DOP853 step; fills ynew and K[12] = f(t+h, ynew).

    Returns (error norm, leg force [N] at ynew) -- the force of the FSAL evaluation, so the
    accepted step's force is not computed again.
    """
    for i in range(n):
        K[0, i] = f0[i]
    # (the same loop as in _dense over other stages; kept apart because constant bounds let
    # numba unroll it: a shared helper measured 6 % slower per stride)
    for s in range(1, _NS):
        for i in range(n):
            acc = 0.0
            for j in range(s):
                acc += _A[s, j] * K[j, i]
            tmp[i] = y[i] + h * acc
        _rhs(model, p, vs, t + _C[s] * h, tmp, K[s], ht, hf, hdf, nh)
    for i in range(n):
        acc = 0.0
        for j in range(_NS):
            acc += _B[j] * K[j, i]
        ynew[i] = y[i] + h * acc
    F_end = _rhs(model, p, vs, t + h, ynew, K[_NS], ht, hf, hdf, nh)
    e5 = 0.0
    e3 = 0.0
    for i in range(n):
        sc = atol + rtol * max(abs(y[i]), abs(ynew[i]))
        a5 = 0.0
        a3 = 0.0
        for j in range(_NS + 1):
            a5 += _E5[j] * K[j, i]
            a3 += _E3[j] * K[j, i]
        e5 += (a5 / sc) ** 2
        e3 += (a3 / sc) ** 2
    if e5 == 0.0 and e3 == 0.0:
        return 0.0, F_end
    return abs(h) * e5 / math.sqrt((e5 + 0.01 * e3) * n), F_end


@nb.njit(cache=True, error_model="numpy")
def stance(model, p, vs, y0, rtol, atol, out, traj, work):
    """Integrate one stance from touchdown state y0 to lift-off or failure.

    Returns (outcome, t_liftoff) with OK for a regular lift-off; the lift-off state is left in
    out[O_RHO_LO:...]. ``traj`` (k x 7: t, y[0:6]) receives the accepted steps if k > 0;
    ``work`` is a (W_ROWS x 6) scratch array (see new_work).
    """
    n = 6 if model == MUSCLE else 4
    K = work[W_K:W_K + 16]
    F7 = work[W_F7:W_F7 + _dc.INTERPOLATOR_POWER]
    y = work[W_Y]
    ynew = work[W_YNEW]
    tmp = work[W_TMP]
    f0 = work[W_F0]
    for i in range(n):
        y[i] = y0[i]
    tscale = p[P_R0] / vs
    if model == MUSCLE:
        ht = np.empty(1024)
        hf = np.empty(1024)
        hdf = np.empty(1024)
    else:  # no delay line: never read
        ht = work[W_Y0]
        hf = ht
        hdf = ht
    nh = 0
    t_max = MAX_STANCE_TIME / tscale
    h_max = 1e300
    t_break = 1e300
    F = _rhs(model, p, vs, 0.0, y, f0, ht, hf, hdf, nh)
    if model == MUSCLE:
        h_max = p[P_MAXSTEP] / tscale
        t_break = p[P_DELAY] / tscale
        fm, dfm = _muscle_force_rate(p, vs, y, f0)
        ht[0] = 0.0
        hf[0] = fm
        hdf[0] = dfm
        nh = 1
    out[O_F_PEAK] = F
    out[O_RHO_MIN] = y[Y_RHO]
    ntraj = traj.shape[0]
    itraj = 0
    if ntraj > 0:
        traj[0, 0] = 0.0
        for i in range(6):
            traj[0, 1 + i] = y[i]
        itraj = 1
    g = _liftoff_g(model, p, y)
    t = 0.0
    h = min(0.2 * rtol ** 0.125, h_max)  # ~0.011 at rtol 1e-10: a few % of a stance
    steps = 0
    rejected = False
    while True:
        if steps >= MAX_STEPS:
            out[O_STEPS] = steps
            return NUMERICAL, t
        if t >= t_max:
            out[O_STEPS] = steps
            return STUMBLED, t
        steps += 1
        if h > h_max:
            h = h_max
        land = False
        if t < t_break:
            if t_break - t <= 1e-12 * t_break:
                t = t_break  # rounding left the clock a hair short of the breakpoint
            elif t + h >= t_break:
                h = t_break - t
                land = True
        if h < 1e-14 * max(1.0, t):
            out[O_STEPS] = steps
            return NUMERICAL, t
        err, F_new = _step(model, p, vs, t, y, f0, h, n, K, ynew, tmp, ht, hf, hdf, nh, rtol,
                           atol)
        if not err <= 1.0:  # also catches NaN
            fac = 0.2 if not err == err else max(0.2, 0.9 * err ** -0.125)
            h *= fac
            rejected = True
            continue
        gnew = _liftoff_g(model, p, ynew)
        if gnew <= 0.0:
            # lift-off inside this accepted step: root of g on the step's 7th-order dense
            # output (3 extra stages), so the event costs no re-stepping
            _dense(model, p, vs, t, y, h, n, K, ynew, F7, tmp, ht, hf, hdf, nh)
            xa, ga = 0.0, g
            xb, gb = 1.0, gnew
            side = 0
            for _ in range(100):
                xc = xb - gb * (xb - xa) / (gb - ga) if gb != ga else 0.5 * (xa + xb)
                if not (xa < xc < xb):
                    xc = 0.5 * (xa + xb)
                _interp(y, F7, xc, n, tmp)
                gc = _liftoff_g(model, p, tmp)
                if gc > 0.0:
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
            _interp(y, F7, xb, n, tmp)  # end on the unloaded side of the event
            t += xb * h
            for i in range(n):
                y[i] = tmp[i]
            out[O_STEPS] = steps
            if ntraj > 0 and itraj < ntraj:
                traj[itraj, 0] = t
                for i in range(6):
                    traj[itraj, 1 + i] = y[i]
                itraj += 1
                if itraj < ntraj:
                    traj[itraj, 0] = np.nan
            out[O_RHO_LO] = y[Y_RHO]
            out[O_PHI_LO] = y[Y_PHI]
            out[O_DRHO_LO] = y[Y_DRHO]
            out[O_DPHI_LO] = y[Y_DPHI]
            out[O_ACT_LO] = y[Y_ACT]
            out[O_LAM_LO] = y[Y_LAM]
            if y[Y_DPHI] < 0.0:
                return BACKDROPPED, t
            return OK, t
        # accept
        t = t_break if land else t + h
        for i in range(n):
            y[i] = ynew[i]
            f0[i] = K[_NS, i]
        if model == MUSCLE:
            fm, dfm = _muscle_force_rate(p, vs, y, f0)
            if nh == ht.shape[0]:
                ht = _grow(ht)
                hf = _grow(hf)
                hdf = _grow(hdf)
            ht[nh] = t
            hf[nh] = fm
            hdf[nh] = dfm
            nh += 1
        F = F_new  # before lift-off the continued passive laws equal the unilateral ones
        g = gnew
        if ntraj > 0 and itraj < ntraj:
            traj[itraj, 0] = t
            for i in range(6):
                traj[itraj, 1 + i] = y[i]
            itraj += 1
        if y[Y_RHO] < out[O_RHO_MIN]:
            out[O_RHO_MIN] = y[Y_RHO]
        if F > out[O_F_PEAK]:
            out[O_F_PEAK] = F
        if y[Y_RHO] * math.cos(y[Y_PHI]) <= 0.0 or y[Y_RHO] <= 1e-6:
            out[O_STEPS] = steps
            return STUMBLED, t
        if y[Y_DPHI] < 0.0:
            out[O_STEPS] = steps
            return BACKDROPPED, t
        fac = 10.0 if err == 0.0 else min(10.0, 0.9 * err ** -0.125)
        if rejected:
            fac = min(1.0, fac)
        rejected = False
        h *= fac


@nb.njit(cache=True, error_model="numpy")
def touchdown_state(vx, vy, phi0, lam_td, y):
    """Polar stance state at touchdown for a velocity (vx, vy) (units of v_s, vy < 0 down)."""
    phi = -phi0
    y[Y_RHO] = 1.0
    y[Y_PHI] = phi
    # e_r = (sin phi, cos phi), e_phi = (cos phi, -sin phi)
    y[Y_DRHO] = vx * math.sin(phi) + vy * math.cos(phi)
    y[Y_DPHI] = vx * math.cos(phi) - vy * math.sin(phi)
    y[Y_ACT] = 0.0
    y[Y_LAM] = lam_td


@nb.njit(cache=True, error_model="numpy")
def stride(model, p, vs, vx, vy, phi0, rtol, atol, out, traj, work):
    """One touchdown-to-touchdown stride from touchdown velocity (vx, vy) (units of v_s).

    Returns an outcome code (OK or a failure); the next touchdown velocity is in
    out[O_VX], out[O_VY] and the phase durations (dimensionless) in out[O_T_*].
    """
    for i in range(N_OUT):
        out[i] = 0.0
    y0 = work[W_Y0]
    touchdown_state(vx, vy, phi0, p[P_LCE_TD], y0)
    if model == MUSCLE:
        y0[Y_ACT] = p[P_STIM0]
    out[O_DRHO_TD] = y0[Y_DRHO]
    out[O_DPHI_TD] = y0[Y_DPHI]
    if vx < 0.0:
        return BACKDROPPED
    code, t_st = stance(model, p, vs, y0, rtol, atol, out, traj, work)
    out[O_T_STANCE] = t_st
    if code != OK:
        return code
    rho = out[O_RHO_LO]
    phi = out[O_PHI_LO]
    drho = out[O_DRHO_LO]
    dphi = out[O_DPHI_LO]
    ux = drho * math.sin(phi) + rho * dphi * math.cos(phi)
    uy = drho * math.cos(phi) - rho * dphi * math.sin(phi)
    if ux < 0.0:
        return BACKDROPPED
    gam = p[P_G] * p[P_R0] / (vs * vs)
    y_lo = rho * math.cos(phi)
    h_td = math.cos(phi0)
    disc = uy * uy + 2.0 * gam * (y_lo - h_td)
    if disc < 0.0 or (y_lo < h_td and uy <= 0.0):
        return STUMBLED  # the apex stays below touchdown height: the leg can't be placed
    t_fl = (uy + math.sqrt(disc)) / gam
    out[O_T_FLIGHT] = t_fl
    out[O_APEX] = y_lo + (uy * uy / (2.0 * gam) if uy > 0.0 else 0.0)
    out[O_VX] = ux
    out[O_VY] = uy - gam * t_fl
    return OK


@nb.njit(cache=True)
def _dist(vx1, vy1, vx2, vy2):
    """Distance of two touchdown states in (relative speed, direction in rad)."""
    v1 = math.hypot(vx1, vy1)
    v2 = math.hypot(vx2, vy2)
    d1 = math.atan2(-vy1, vx1)
    d2 = math.atan2(-vy2, vx2)
    return max(abs(v1 - v2) / max(v1, 1e-300), abs(d1 - d2))


@nb.njit(cache=True)
def simulate(model, p, vs, vx0, vy0, phi0, t_max, max_strides, tol, max_period, rtol, atol,
             td):
    """Iterate the return map from (vx0, vy0) (units of v_s).

    Stops at a converged period-1 orbit (PERIODIC), a period-k cycle with 2 <= k <= max_period
    (RUNNING, period k), a failure, or when the dimensionless time t_max or max_strides is
    reached (RUNNING, period 0). ``td`` (max_strides+1 x 3) receives (t, vx, vy) of every
    touchdown. Returns (outcome, strides, period).
    """
    out = np.zeros(N_OUT)
    traj = np.zeros((0, 7))
    work = new_work()
    td[0, 0] = 0.0
    td[0, 1] = vx0
    td[0, 2] = vy0
    t = 0.0
    vx, vy = vx0, vy0
    prev_step = -1.0
    for k in range(max_strides):
        code = stride(model, p, vs, vx, vy, phi0, rtol, atol, out, traj, work)
        if code != OK:
            return code, k, 0
        if out[O_T_STANCE] + out[O_T_FLIGHT] <= ZERO_STRIDE:
            return STUMBLED, k, 0  # a contact that never loads the leg (see ZERO_STRIDE)
        t += out[O_T_STANCE] + out[O_T_FLIGHT]
        vx, vy = out[O_VX], out[O_VY]
        td[k + 1, 0] = t
        td[k + 1, 1] = vx
        td[k + 1, 2] = vy
        step = _dist(vx, vy, td[k, 1], td[k, 2])
        if step <= tol:
            # remaining distance to the fixed point ~ step / (1 - ratio) (geometric series)
            ratio = step / prev_step if prev_step > 0.0 else 0.0
            if step == 0.0 or (ratio < 1.0 and step / (1.0 - ratio) <= 10.0 * tol):
                return PERIODIC, k + 1, 1
        prev_step = step
        # a period-m cycle has distinct points; while the iterates still converge to a
        # period-1 orbit in an oscillation (multiplier in (-1, 0)), touchdowns m strides apart
        # agree before successive ones do, so that case is left to the period-1 test
        if step <= CYCLE_MIN_SEPARATION * tol:
            max_m = 1
        else:
            max_m = max_period
        for m in range(2, max_m + 1):
            if k + 1 >= 2 * m:
                if (_dist(vx, vy, td[k + 1 - m, 1], td[k + 1 - m, 2]) <= tol
                        and _dist(td[k, 1], td[k, 2], td[k - m, 1], td[k - m, 2]) <= tol):
                    return RUNNING, k + 1, m
        if t >= t_max:
            return RUNNING, k + 1, 0
    return RUNNING, max_strides, 0


# ---------------------------------------------------------------------------------------
# Entry points with the model code fixed at compile time. With ``model`` a constant, LLVM
# inlines the stance and removes the other legs' branches from the right-hand side; a
# SLIP stride costs half as much as through the generic kernel with a run-time model code.

@nb.njit(cache=True)
def _stride_slip(p, vs, vx, vy, phi0, rtol, atol, out, traj, work):
    return stride(SLIP, p, vs, vx, vy, phi0, rtol, atol, out, traj, work)


@nb.njit(cache=True)
def _stride_segmented(p, vs, vx, vy, phi0, rtol, atol, out, traj, work):
    return stride(SEGMENTED, p, vs, vx, vy, phi0, rtol, atol, out, traj, work)


@nb.njit(cache=True)
def _stride_muscle(p, vs, vx, vy, phi0, rtol, atol, out, traj, work):
    return stride(MUSCLE, p, vs, vx, vy, phi0, rtol, atol, out, traj, work)


@nb.njit(cache=True)
def _simulate_slip(p, vs, vx0, vy0, phi0, t_max, max_strides, tol, max_period, rtol, atol, td):
    return simulate(SLIP, p, vs, vx0, vy0, phi0, t_max, max_strides, tol, max_period, rtol,
                    atol, td)


@nb.njit(cache=True)
def _simulate_segmented(p, vs, vx0, vy0, phi0, t_max, max_strides, tol, max_period, rtol, atol,
                        td):
    return simulate(SEGMENTED, p, vs, vx0, vy0, phi0, t_max, max_strides, tol, max_period, rtol,
                    atol, td)


@nb.njit(cache=True)
def _simulate_muscle(p, vs, vx0, vy0, phi0, t_max, max_strides, tol, max_period, rtol, atol,
                     td):
    return simulate(MUSCLE, p, vs, vx0, vy0, phi0, t_max, max_strides, tol, max_period, rtol,
                    atol, td)


#: stride(p, vs, vx, vy, phi0, rtol, atol, out, traj, work) by model code
STRIDE = (_stride_slip, _stride_segmented, _stride_muscle)
#: simulate(p, vs, vx0, vy0, phi0, t_max, max_strides, tol, max_period, rtol, atol, td)
SIMULATE = (_simulate_slip, _simulate_segmented, _simulate_muscle)
