"""The engine's stride, compiled: RK4 steps of MuJoCo, events located by re-taking a step.

One call of :func:`stride` runs one touchdown-to-touchdown stride on a model built by
:mod:`.model`, without Python: it calls libmujoco (mj_step, mj_kinematics, mj_geomDistance,
mj_getState/mj_setState) through the function table of :mod:`.ffi` and reads and writes the
mjData's arrays in place. ``mjModel.opt.timestep`` is set for every step, so each engine
instance owns its model.

* Stance: MuJoCo's RK4 at ``dt_stance`` (with ``theta`` > 0 bounded by theta / omega, omega^2
  the leg's local stiffness over the body mass, and for the muscle by the CE's relaxation
  rate; the step also lands on the feedback switch-on t = delay and never exceeds the delay,
  so the delay line is read only in the past). The control callback applies the leg force.
* Lift-off: the force law's event function (:func:`bipedmj.laws.packed.liftoff_event`).
* Flight: long RK4 steps (exact for ballistic motion); the leg held at the touchdown pose.
* Touchdown: the foot's distance to the terrain from MuJoCo's collision functions
  (mj_geomDistance, the minimum over the terrain geoms) with the leg placed at the touchdown
  pose. The contact exerts no force: the engine's model has no contacts or constraints.
* Events: before each step the state is saved (mj_getState); after a step across an event
  the state is restored and the step re-taken with a root-found length (Illinois, seeded
  by the root of the cubic Hermite of the event function), to |g| <= 1e-15. A double
  crossing inside one step (a grazing lift-off, or a foot that rises above the ground only
  briefly) is caught at the Hermite's extremum.
"""

from __future__ import annotations

import math

import numba as nb

from ..laws.legs import knee_angle, knee_lever
from ..laws.muscle import ce_velocity_of_state, mtc_length, se_force
from ..laws.packed import (
    MUSCLE,
    N_PARAMS,
    P_AFLOOR,
    P_D,
    P_DELAY,
    P_EPSREF,
    P_FLC,
    P_FLW,
    P_FVK,
    P_FVN,
    P_G,
    P_LCE_TD,
    P_LOPT,
    P_LREF,
    P_LSLACK,
    P_MASS,
    P_NU,
    P_PSIREF,
    P_R0,
    P_REG,
    P_S,
    P_STIM0,
    P_VMAX,
    SLIP,
    liftoff_event,
    stance_force,
)
from ..section import (
    BACKDROPPED,
    MAX_STANCE_TIME,
    NUMERICAL,
    OK,
    R_BACKWARD_LIFTOFF,
    R_BACKWARD_TOUCHDOWN,
    R_COLLAPSE,
    R_GROUND,
    R_MOVED_BACK,
    R_NO_APEX,
    R_NONE,
    R_NONFINITE,
    R_STEP_LIMIT,
    STUMBLED,
)
from .ffi import (
    D_ACT,
    D_QPOS,
    D_QVEL,
    D_TIME,
    D_USERDATA,
    F_GEOM_DISTANCE,
    F_GET_STATE,
    F_KINEMATICS,
    F_SET_STATE,
    F_STEP,
    M_TIMESTEP,
    MAXVAL,
    STATE_FULLPHYSICS,
    call_geom_distance,
    call_md,
    call_state,
    f64view,
    load_i64,
)
from .layout import (
    FLIGHT,
    HISTORY,
    I_ACT,
    I_GFOOT,
    I_GROUND,
    I_NGROUND,
    I_NQ,
    I_NV,
    I_QA,
    I_QFX,
    I_QFZ,
    I_QL,
    I_QX,
    I_QZ,
    I_VA,
    I_VFX,
    I_VFZ,
    I_VL,
    I_VX,
    I_VZ,
    MAGIC,
    N_OUT,
    NUD_MUSCLE,
    NUD_PASSIVE,
    O_APEX,
    O_F_PEAK,
    O_GRAZE,
    O_LIFTED,
    O_LO_VX,
    O_LO_VZ,
    O_LO_X,
    O_LO_Z,
    O_NEVAL,
    O_NSTEP_FL,
    O_NSTEP_ST,
    O_NTRAJ,
    O_R_MIN,
    O_REASON,
    O_STRIDE_X,
    O_T_FLIGHT,
    O_T_STANCE,
    O_TD_Z,
    O_VX,
    O_VZ,
    S_DT_FLIGHT,
    S_DT_STANCE,
    S_PHI0,
    S_THETA,
    STANCE,
    T_ACT,
    T_F,
    T_LAM,
    T_PHASE,
    T_PINX,
    T_PINZ,
    T_T,
    T_VX,
    T_VZ,
    T_X,
    T_Z,
    U_FEEDBACK,
    U_H,
    U_MAGIC,
    U_MODEL,
    U_NH,
    U_P,
    U_PHASE,
    U_PINX,
    U_PINZ,
)

#: a flight longer than this (s) never comes down to the terrain: the leg can't be placed
MAX_FLIGHT_TIME = 20.0
#: mj_geomDistance's cut-off (m): beyond it the distance reads as this value
DISTMAX = 100.0
#: most steps in one stance (accepted and re-taken)
MAX_STEPS = 200_000


@nb.njit(cache=True, inline="always")
def _views(d, ia):
    qpos = f64view(load_i64(d + D_QPOS), ia[I_NQ])
    qvel = f64view(load_i64(d + D_QVEL), ia[I_NV])
    model_code = int(f64view(load_i64(d + D_USERDATA), NUD_PASSIVE)[U_MODEL])
    full = f64view(load_i64(d + D_USERDATA), NUD_MUSCLE if model_code == MUSCLE else NUD_PASSIVE)
    if ia[I_ACT] >= 0:
        act = f64view(load_i64(d + D_ACT), ia[I_ACT] + 2)
    else:  # no muscle: a placeholder that is never read
        act = f64view(load_i64(d + D_QPOS), 1)
    return qpos, qvel, full, act


@nb.njit(cache=True, inline="always")
def _time(d):
    return f64view(d + D_TIME, 1)[0]


@nb.njit(cache=True, inline="always")
def _steppable(ia, model, qpos, qvel, act):
    """Can MuJoCo step this state? Every qpos and qvel finite and within MAXVAL (the test
    of mj_step's mj_checkPos/mj_checkVel, which would warn into MUJOCO_LOG.TXT and reset
    the data), and the muscle's activation states finite."""
    for i in range(ia[I_NQ]):
        if not abs(qpos[i]) <= MAXVAL:  # also NaN
            return False
    for i in range(ia[I_NV]):
        if not abs(qvel[i]) <= MAXVAL:
            return False
    if model == MUSCLE:
        a = ia[I_ACT]
        if not (math.isfinite(act[a]) and math.isfinite(act[a + 1])):
            return False
    return True


@nb.njit(cache=True)
def _advance(fn, m, d, save, h):
    """Save the state, then take one RK4 step of length h."""
    call_state(fn[F_GET_STATE], m, d, save.ctypes.data, STATE_FULLPHYSICS)
    f64view(m + M_TIMESTEP, 1)[0] = h
    call_md(fn[F_STEP], m, d)


@nb.njit(cache=True)
def _retake(fn, m, d, save, h):
    """Restore the saved state and take the step again with length h."""
    call_state(fn[F_SET_STATE], m, d, save.ctypes.data, STATE_FULLPHYSICS)
    f64view(m + M_TIMESTEP, 1)[0] = h
    call_md(fn[F_STEP], m, d)


# ---------------------------------------------------------------------------------------
# leg placement and event functions

@nb.njit(cache=True, error_model="numpy")
def _place(ia, model, p, qpos, qvel, fx, fz, phi, r):
    """The kinematic leg: foot at (fx, fz), leg angle phi (foot ahead > 0), length r."""
    qpos[ia[I_QFX]] = fx
    qpos[ia[I_QFZ]] = fz
    if model == SLIP:
        qpos[ia[I_QA]] = phi
        qpos[ia[I_QL]] = r
    else:
        psi = knee_angle(r, p[P_S])
        qpos[ia[I_QA]] = phi - 0.5 * (math.pi - psi)
        qpos[ia[I_QL]] = psi
    qvel[ia[I_VFX]] = 0.0
    qvel[ia[I_VFZ]] = 0.0
    qvel[ia[I_VA]] = 0.0
    qvel[ia[I_VL]] = 0.0


@nb.njit(cache=True, error_model="numpy")
def _place_touchdown_pose(ia, model, p, qpos, qvel, phi0):
    r0 = p[P_R0]
    _place(ia, model, p, qpos, qvel, qpos[ia[I_QX]] + r0 * math.sin(phi0),
           qpos[ia[I_QZ]] - r0 * math.cos(phi0), phi0, r0)


@nb.njit(cache=True, error_model="numpy")
def _place_stance(ia, model, p, u, qpos, qvel):
    ex = qpos[ia[I_QX]] - u[U_PINX]
    ez = qpos[ia[I_QZ]] - u[U_PINZ]
    _place(ia, model, p, qpos, qvel, u[U_PINX], u[U_PINZ], math.atan2(-ex, ez),
           math.sqrt(ex * ex + ez * ez))


@nb.njit(cache=True, error_model="numpy")
def _ce_velocity(p, r, lam, a):
    l_mtc = mtc_length(knee_angle(r, p[P_S]), p[P_LREF], p[P_D], p[P_PSIREF])
    return ce_velocity_of_state(l_mtc, lam * p[P_LOPT], a, p[P_LSLACK], p[P_EPSREF],
                                p[P_LOPT], p[P_FLW], p[P_FLC], p[P_VMAX], p[P_FVK], p[P_FVN],
                                p[P_REG], p[P_AFLOOR])


@nb.njit(cache=True, error_model="numpy")
def _g_stance(ia, model, p, u, qpos, qvel, act):
    """Lift-off event function and its time derivative at the current state."""
    ex = qpos[ia[I_QX]] - u[U_PINX]
    ez = qpos[ia[I_QZ]] - u[U_PINZ]
    r = math.sqrt(ex * ex + ez * ez)
    rdot = (ex * qvel[ia[I_VX]] + ez * qvel[ia[I_VZ]]) / r
    if model != MUSCLE:
        return 1.0 - r / p[P_R0], -rdot / p[P_R0]
    a = ia[I_ACT]
    g = liftoff_event(model, p, r, act[a + 1] * p[P_LOPT])
    lever = knee_lever(r, p[P_S])  # 0 past the straight knee (a step across the lock)
    psidot = rdot / lever if lever > 1e-12 else math.copysign(1e12, rdot)
    psi = knee_angle(r, p[P_S])
    l_mtc = mtc_length(psi, p[P_LREF], p[P_D], p[P_PSIREF])
    eps = (l_mtc - act[a + 1] * p[P_LOPT] - p[P_LSLACK]) / p[P_LSLACK]
    if g == eps:
        return g, (-p[P_D] * psidot - _ce_velocity(p, r, act[a + 1], act[a])) / p[P_LSLACK]
    return g, -psidot


@nb.njit(cache=True, error_model="numpy")
def _g_flight(fn, m, d, ia, model, p, qpos, qvel, phi0):
    """Touchdown event function: MuJoCo's foot-terrain distance in the touchdown pose."""
    _place_touchdown_pose(ia, model, p, qpos, qvel, phi0)
    call_md(fn[F_KINEMATICS], m, d)
    g = DISTMAX
    for k in range(ia[I_NGROUND]):
        gk = call_geom_distance(fn[F_GEOM_DISTANCE], m, d, ia[I_GFOOT], ia[I_GROUND + k],
                                DISTMAX)
        if gk < g:
            g = gk
    return g, qvel[ia[I_VZ]]


@nb.njit(cache=True, error_model="numpy")
def _event(fn, m, d, ia, model, p, u, qpos, qvel, act, phi0, flight):
    if flight:
        return _g_flight(fn, m, d, ia, model, p, qpos, qvel, phi0)
    return _g_stance(ia, model, p, u, qpos, qvel, act)


@nb.njit(cache=True, error_model="numpy")
def _hermite(g0, gd0, g1, gd1, h):
    """Coefficients (a, b, c, e) of the cubic Hermite p(s) of g on a step, s in [0, 1]."""
    c = h * gd0
    a = 2.0 * g0 + h * gd0 - 2.0 * g1 + h * gd1
    b = -3.0 * g0 - 2.0 * h * gd0 + 3.0 * g1 - h * gd1
    return a, b, c, g0


@nb.njit(cache=True, error_model="numpy")
def _hermite_extremum(g0, gd0, g1, gd1, h, want_min):
    """Interior extremum (s in (0, 1), value) of the cubic Hermite of g; s = -1 if none."""
    a, b, c, e = _hermite(g0, gd0, g1, gd1, h)
    A, B, C = 3.0 * a, 2.0 * b, c  # p'(s) = A s^2 + B s + C
    r1, r2 = -1.0, -1.0
    if abs(A) < 1e-300:
        if B != 0.0:
            r1 = -C / B
    else:
        disc = B * B - 4.0 * A * C
        if disc >= 0.0:
            q = -0.5 * (B + math.copysign(math.sqrt(disc), B))
            if q != 0.0:
                r1, r2 = q / A, C / q
            else:
                r1 = 0.0
    best_s, best_v = -1.0, 0.0
    for s in (r1, r2):
        if 0.0 < s < 1.0:
            v = ((a * s + b) * s + c) * s + e
            if best_s < 0.0 or (want_min and v < best_v) or (not want_min and v > best_v):
                best_s, best_v = s, v
    return best_s, best_v


@nb.njit(cache=True, error_model="numpy")
def _hermite_root(g0, gd0, g1, gd1, h):
    """The root of the cubic Hermite of g in a step with g0 > 0 > g1 (bisection); the first
    guess of the event (exact for the ballistic flight's quadratic)."""
    a, b, c, e = _hermite(g0, gd0, g1, gd1, h)
    lo, hi = 0.0, 1.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        if ((a * mid + b) * mid + c) * mid + e > 0.0:
            lo = mid
        else:
            hi = mid
    return 0.5 * (lo + hi) * h


@nb.njit(cache=True, error_model="numpy")
def _illinois(fn, m, d, ia, model, p, u, qpos, qvel, act, save, a, ga, b, gb, phi0, flight,
              out, guess):
    """Root of g(h) for h in [a, b] (ga > 0 > gb): Illinois iteration on the step length,
    each evaluation restoring the saved state and re-taking the step; ``guess`` in (a, b)
    replaces the first secant point. Leaves the data at the root; returns (h, g)."""
    side = 0
    c, gc = b, gb
    for it in range(80):
        c = (a * gb - b * ga) / (gb - ga)
        if it == 0 and a < guess < b:
            c = guess
        if not (a < c < b):
            c = 0.5 * (a + b)
        _retake(fn, m, d, save, c)
        gc = _event(fn, m, d, ia, model, p, u, qpos, qvel, act, phi0, flight)[0]
        out[O_NEVAL] += 1
        if abs(gc) <= 1e-15 or (b - a) <= 4e-16 * (1.0 + b):
            break
        if gc > 0.0:
            a, ga = c, gc
            if side == 1:
                gb *= 0.5
            side = 1
        else:
            b, gb = c, gc
            if side == -1:
                ga *= 0.5
            side = -1
    return c, gc


@nb.njit(cache=True, error_model="numpy")
def _crossing(fn, m, d, ia, model, p, u, qpos, qvel, act, save, h, g0, gd0, g1, gd1, phi0,
              flight, out):
    """After a step of length h from g0 > 0: locate a crossing g = 0 inside it, also one
    that dips below zero and back (found at the cubic Hermite's minimum). Returns True with
    the data at the event, or False with the data at the end of the step."""
    if g1 < 0.0:
        _illinois(fn, m, d, ia, model, p, u, qpos, qvel, act, save, 0.0, g0, h, g1, phi0,
                  flight, out, _hermite_root(g0, gd0, g1, gd1, h))
        return True
    s, v = _hermite_extremum(g0, gd0, g1, gd1, h, True)
    if s > 0.0 and v < 0.0:
        hm = s * h
        _retake(fn, m, d, save, hm)
        gm = _event(fn, m, d, ia, model, p, u, qpos, qvel, act, phi0, flight)[0]
        out[O_NEVAL] += 1
        if gm < 0.0:
            out[O_GRAZE] += 1
            _illinois(fn, m, d, ia, model, p, u, qpos, qvel, act, save, 0.0, g0, hm, gm, phi0,
                      flight, out, -1.0)
            return True
        _retake(fn, m, d, save, h)  # no crossing after all: back to the step's end
        _event(fn, m, d, ia, model, p, u, qpos, qvel, act, phi0, flight)
    return False


# ---------------------------------------------------------------------------------------
# the muscle's delay line (in userdata) and step bounds

@nb.njit(cache=True, error_model="numpy")
def _muscle_force_rate(ia, p, u, qpos, qvel, act):
    """Normalised MTC force f_se and its time derivative (1/s) at the current state."""
    a = ia[I_ACT]
    ex = qpos[ia[I_QX]] - u[U_PINX]
    ez = qpos[ia[I_QZ]] - u[U_PINZ]
    r = math.sqrt(ex * ex + ez * ez)
    rdot = (ex * qvel[ia[I_VX]] + ez * qvel[ia[I_VZ]]) / r
    l_mtc = mtc_length(knee_angle(r, p[P_S]), p[P_LREF], p[P_D], p[P_PSIREF])
    l_se = l_mtc - act[a + 1] * p[P_LOPT]
    eps = (l_se - p[P_LSLACK]) / p[P_LSLACK]
    if eps <= 0.0:
        return 0.0, 0.0
    er = p[P_EPSREF]
    lever = knee_lever(r, p[P_S])
    psidot = rdot / lever if lever > 1e-12 else math.copysign(1e12, rdot)
    deps = (-p[P_D] * psidot - _ce_velocity(p, r, act[a + 1], act[a])) / p[P_LSLACK]
    return se_force(l_se, p[P_LSLACK], er), 2.0 * eps / (er * er) * deps


@nb.njit(cache=True, error_model="numpy")
def _history_append(full, t, f, df, keep_from):
    """Store an accepted step in the delay line; when full, drop the entries before
    ``keep_from`` (older than the delay needs). False if nothing can be dropped."""
    H = HISTORY
    n = int(full[U_NH])
    if n == H:
        k = 0
        while k < n - 1 and full[U_H + k + 1] <= keep_from:
            k += 1
        if k == 0:
            return False
        for j in range(n - k):
            full[U_H + j] = full[U_H + k + j]
            full[U_H + H + j] = full[U_H + H + k + j]
            full[U_H + 2 * H + j] = full[U_H + 2 * H + k + j]
        n -= k
    full[U_H + n] = t
    full[U_H + H + n] = f
    full[U_H + 2 * H + n] = df
    full[U_NH] = n + 1
    return True


#: the CE's stiffness bound: h <= CE_RATE theta / |dv_ce/dl_ce| (RK4 is stable to
#: |h lambda| = 2.8; CE_RATE theta = 0.4 at the default theta)
CE_RATE = 50.0
#: the SE's bound: a stretching elastic element's elongation may grow by at most SE_STEP
#: theta of itself in a step (a nearly slack tendon's force changes fastest relative to
#: itself: right after touchdown, with the CE near the activation floor)
SE_STEP = 2.5
#: a SLIP leg with a non-integer exponent nu (eq. 4): f = (1 - rho)^nu is not smooth where
#: the leg reaches its rest length (a derivative of order ceil(nu) is infinite at touchdown
#: and at lift-off), and fixed RK4 steps lose their order there (one stride at nu = 0.5
#: gained 2.6e-5 in v). Steps are graded towards both ends: at most GRADE x the time to the
#: nearer one (since touchdown; to the lift-off predicted from the leg's lengthening rate),
#: at least GRADE_MIN s (which lets the last step cross lift-off, re-taken at its root)
GRADE = 0.05
GRADE_MIN = 1e-9


@nb.njit(cache=True, error_model="numpy")
def _se_step(ia, p, u, qpos, qvel, act, r, theta):
    """Step bound from the SE's relative elongation rate: h <= SE_STEP theta / (d ln x/dt) with
    x = l_se - l_slack while x grows (a smooth function of the state there)."""
    a = ia[I_ACT]
    ex = qpos[ia[I_QX]] - u[U_PINX]
    ez = qpos[ia[I_QZ]] - u[U_PINZ]
    rdot = (ex * qvel[ia[I_VX]] + ez * qvel[ia[I_VZ]]) / r
    lever = knee_lever(r, p[P_S])
    psidot = rdot / lever if lever > 1e-12 else 0.0
    l_mtc = mtc_length(knee_angle(r, p[P_S]), p[P_LREF], p[P_D], p[P_PSIREF])
    x = l_mtc - act[a + 1] * p[P_LOPT] - p[P_LSLACK]
    rate = -p[P_D] * psidot - _ce_velocity(p, r, act[a + 1], act[a])  # dx/dt
    if x <= 0.0 or rate <= 0.0:  # a slackening tendon is the lift-off event's business
        return 1e300
    return SE_STEP * theta * x / rate


@nb.njit(cache=True, error_model="numpy")
def _graded_step(ia, p, u, qpos, qvel, r, t):
    """Step bound of a SLIP leg whose force law is not smooth at rest length (GRADE)."""
    nu = p[P_NU]
    if nu == math.floor(nu):
        return 1e300
    ex = qpos[ia[I_QX]] - u[U_PINX]
    ez = qpos[ia[I_QZ]] - u[U_PINZ]
    rdot = (ex * qvel[ia[I_VX]] + ez * qvel[ia[I_VZ]]) / r
    tau = t  # time since touchdown (the stride's clock starts there)
    if rdot > 0.0:
        tau = min(tau, (p[P_R0] - r) / rdot)
    return max(GRADE * tau, GRADE_MIN)


@nb.njit(cache=True, error_model="numpy")
def _stance_step(ia, model, p, u, qpos, qvel, act, t, dt, theta):
    """Length of the next stance step: dt, with theta > 0 at most theta / omega (omega^2 the
    leg's local stiffness |dF/dr| over the body mass, a smooth function of the state, so the
    scheme stays 4th order in theta); for the muscle also at most theta / |dv_ce/dl_ce| and
    the delay, landing on the feedback's switch-on t = delay."""
    h = dt
    ex = qpos[ia[I_QX]] - u[U_PINX]
    ez = qpos[ia[I_QZ]] - u[U_PINZ]
    r = math.sqrt(ex * ex + ez * ez)
    lam, a = 0.0, 0.0
    if model == MUSCLE:
        lam, a = act[ia[I_ACT] + 1], act[ia[I_ACT]]
    if model == SLIP:
        h = min(h, _graded_step(ia, p, u, qpos, qvel, r, t))
    if theta > 0.0:
        dr = 1e-6 * p[P_R0]
        k = abs(stance_force(model, p, r + dr, lam * p[P_LOPT])
                - stance_force(model, p, r - dr, lam * p[P_LOPT])) / (2.0 * dr)
        w = math.sqrt(k / p[P_MASS])
        if w > 0.0 and theta / w < h:
            h = theta / w
        if model == MUSCLE:
            dl = 1e-6
            rate = abs(_ce_velocity(p, r, lam + dl, a) - _ce_velocity(p, r, lam - dl, a)) / (
                2.0 * dl * p[P_LOPT])
            if rate > 0.0 and CE_RATE * theta / rate < h:
                h = CE_RATE * theta / rate
            h = min(h, _se_step(ia, p, u, qpos, qvel, act, r, theta))
    if model == MUSCLE:
        delay = p[P_DELAY]
        if h > delay:
            h = delay
        if t < delay * (1.0 - 1e-12) and t + h > delay:
            h = delay - t
    return h


# ---------------------------------------------------------------------------------------
# the stride

@nb.njit(cache=True)
def _record(traj, out, t, qpos, qvel, ia, u, phase, F, act):
    n = int(out[O_NTRAJ])
    if n < traj.shape[0]:
        traj[n, T_T] = t
        traj[n, T_X] = qpos[ia[I_QX]]
        traj[n, T_Z] = qpos[ia[I_QZ]]
        traj[n, T_VX] = qvel[ia[I_VX]]
        traj[n, T_VZ] = qvel[ia[I_VZ]]
        traj[n, T_PHASE] = phase
        traj[n, T_F] = F
        traj[n, T_PINX] = u[U_PINX]
        traj[n, T_PINZ] = u[U_PINZ]
        if ia[I_ACT] >= 0:
            traj[n, T_ACT] = act[ia[I_ACT]]
            traj[n, T_LAM] = act[ia[I_ACT] + 1]
        out[O_NTRAJ] = n + 1


@nb.njit(cache=True, error_model="numpy")
def _leg(ia, p, u, qpos, act, model):
    """(leg length r, compressive leg force F) at the current stance state."""
    ex = qpos[ia[I_QX]] - u[U_PINX]
    ez = qpos[ia[I_QZ]] - u[U_PINZ]
    r = math.sqrt(ex * ex + ez * ez)
    l_ce = act[ia[I_ACT] + 1] * p[P_LOPT] if model == MUSCLE else 0.0
    return r, max(stance_force(model, p, r, l_ce), 0.0)


@nb.njit(cache=True, error_model="numpy")
def _touchdown(ia, model, p, u, full, qpos, qvel, act, vx0, vz0, phi0):
    """The stride's initial state: body at (0, r0 cos phi0) with velocity (vx0, vz0), the
    foot pinned where the touchdown pose puts it, the muscle at its touchdown state."""
    for i in range(ia[I_NV]):
        qvel[i] = 0.0
    qpos[ia[I_QX]] = 0.0
    qpos[ia[I_QZ]] = p[P_R0] * math.cos(phi0)
    qvel[ia[I_VX]] = vx0
    qvel[ia[I_VZ]] = vz0
    _place_touchdown_pose(ia, model, p, qpos, qvel, phi0)
    u[U_PINX] = qpos[ia[I_QFX]]
    u[U_PINZ] = qpos[ia[I_QFZ]]
    u[U_PHASE] = STANCE
    if model == MUSCLE:
        act[ia[I_ACT]] = p[P_STIM0]
        act[ia[I_ACT] + 1] = p[P_LCE_TD]
        f, df = _muscle_force_rate(ia, p, u, qpos, qvel, act)
        full[U_NH] = 0.0
        _history_append(full, 0.0, f, df, 0.0)


@nb.njit(cache=True, error_model="numpy")
def _stance_checks(ia, u, qpos, qvel, t):
    """Failures an accepted stance step can show: (code, reason)."""
    ex = qpos[ia[I_QX]] - u[U_PINX]
    ez = qpos[ia[I_QZ]] - u[U_PINZ]
    if ez <= 0.0 or ex * ex + ez * ez <= 1e-12:
        return STUMBLED, R_GROUND
    if t > MAX_STANCE_TIME:
        return STUMBLED, R_COLLAPSE
    # the leg angle's rate (from the vertical, positive forwards) turned negative
    if qvel[ia[I_VX]] * ez - qvel[ia[I_VZ]] * ex < 0.0:
        return BACKDROPPED, R_MOVED_BACK
    return OK, R_NONE


@nb.njit(cache=True, error_model="numpy")
def _stance(fn, m, d, ia, st, model, p, u, full, qpos, qvel, act, save, out, traj):
    """Integrate the stance to lift-off; returns (code, reason)."""
    g0, gd0 = _g_stance(ia, model, p, u, qpos, qvel, act)
    r_min, f_peak = _leg(ia, p, u, qpos, act, model)
    nst = 0
    while gd0 >= 0.0 or nst > 0:  # a touchdown with the leg lengthening lifts off at once
        if nst >= MAX_STEPS:
            out[O_NSTEP_ST] = nst
            out[O_T_STANCE] = _time(d)
            return NUMERICAL, R_STEP_LIMIT
        if not _steppable(ia, model, qpos, qvel, act):
            out[O_NSTEP_ST] = nst
            out[O_T_STANCE] = _time(d)
            return NUMERICAL, R_NONFINITE
        t = _time(d)
        h = _stance_step(ia, model, p, u, qpos, qvel, act, t, st[S_DT_STANCE], st[S_THETA])
        if model == MUSCLE:
            u[U_FEEDBACK] = 1.0 if t >= p[P_DELAY] * (1.0 - 1e-12) else 0.0
        _advance(fn, m, d, save, h)
        nst += 1
        g1, gd1 = _g_stance(ia, model, p, u, qpos, qvel, act)
        if not (math.isfinite(g1) and math.isfinite(gd1)):
            out[O_NSTEP_ST] = nst
            out[O_T_STANCE] = _time(d)
            return NUMERICAL, R_NONFINITE
        if _crossing(fn, m, d, ia, model, p, u, qpos, qvel, act, save, h, g0, gd0, g1, gd1,
                     st[S_PHI0], False, out):
            break
        if model == MUSCLE:
            f, df = _muscle_force_rate(ia, p, u, qpos, qvel, act)
            if not _history_append(full, _time(d), f, df, _time(d) - p[P_DELAY] - 2.0 * h):
                out[O_NSTEP_ST] = nst
                out[O_T_STANCE] = _time(d)
                return NUMERICAL, R_STEP_LIMIT
        r, F = _leg(ia, p, u, qpos, act, model)
        r_min, f_peak = min(r_min, r), max(f_peak, F)
        _place_stance(ia, model, p, u, qpos, qvel)
        _record(traj, out, _time(d), qpos, qvel, ia, u, STANCE, F, act)
        code, reason = _stance_checks(ia, u, qpos, qvel, _time(d))
        if code != OK:
            out[O_NSTEP_ST] = nst
            out[O_T_STANCE] = _time(d)
            out[O_R_MIN], out[O_F_PEAK] = r_min, f_peak
            return code, reason
        g0, gd0 = g1, gd1
    out[O_NSTEP_ST] = nst
    r, F = _leg(ia, p, u, qpos, act, model)
    out[O_R_MIN], out[O_F_PEAK] = min(r_min, r), max(f_peak, F)
    _place_stance(ia, model, p, u, qpos, qvel)
    _record(traj, out, _time(d), qpos, qvel, ia, u, STANCE, F, act)
    ex = qpos[ia[I_QX]] - u[U_PINX]
    ez = qpos[ia[I_QZ]] - u[U_PINZ]
    out[O_T_STANCE] = _time(d)
    out[O_LIFTED] = 1.0
    out[O_LO_X], out[O_LO_Z] = ex, ez
    out[O_LO_VX], out[O_LO_VZ] = qvel[ia[I_VX]], qvel[ia[I_VZ]]
    if qvel[ia[I_VX]] * ez - qvel[ia[I_VZ]] * ex < 0.0:
        return BACKDROPPED, R_MOVED_BACK
    if qvel[ia[I_VX]] < 0.0:
        return BACKDROPPED, R_BACKWARD_LIFTOFF
    return OK, R_NONE


@nb.njit(cache=True, error_model="numpy")
def _flight(fn, m, d, ia, st, model, p, u, qpos, qvel, act, save, out, traj):
    """Ballistic flight to the next touchdown; returns (code, reason)."""
    phi0, h = st[S_PHI0], st[S_DT_FLIGHT]
    u[U_PHASE] = FLIGHT
    t_lo = _time(d)
    z_lo, vz_lo = qpos[ia[I_QZ]], qvel[ia[I_VZ]]
    out[O_APEX] = z_lo + (vz_lo * vz_lo / (2.0 * p[P_G]) if vz_lo > 0.0 else 0.0)
    g0, gd0 = _g_flight(fn, m, d, ia, model, p, qpos, qvel, phi0)
    _record(traj, out, t_lo, qpos, qvel, ia, u, FLIGHT, 0.0, act)  # the flight's first row
    if g0 <= 0.0 and gd0 <= 0.0:
        # the body leaves the stance at or below touchdown height and descending: no flight
        # phase (the same rule as the reference's, reference.stride)
        return STUMBLED, R_NO_APEX
    armed = g0 > 0.0
    nfl = 0
    while True:
        if not _steppable(ia, model, qpos, qvel, act):
            out[O_NSTEP_FL] = nfl
            return NUMERICAL, R_NONFINITE
        _advance(fn, m, d, save, h)
        nfl += 1
        g1, gd1 = _g_flight(fn, m, d, ia, model, p, qpos, qvel, phi0)
        if armed:
            if _crossing(fn, m, d, ia, model, p, u, qpos, qvel, act, save, h, g0, gd0, g1, gd1,
                         phi0, True, out):
                break
        elif g1 > 0.0:
            armed = True
        else:
            # the foot (held at the touchdown pose) under the terrain at both ends of the
            # step: did it rise above it inside the step and come down again?
            s, v = _hermite_extremum(g0, gd0, g1, gd1, h, False)
            if s > 0.0 and v > 0.0:
                _retake(fn, m, d, save, s * h)
                gm = _g_flight(fn, m, d, ia, model, p, qpos, qvel, phi0)[0]
                out[O_NEVAL] += 1
                if gm > 0.0:
                    out[O_GRAZE] += 1
                    _illinois(fn, m, d, ia, model, p, u, qpos, qvel, act, save, s * h, gm, h, g1,
                              phi0, True, out, -1.0)
                    break
                _retake(fn, m, d, save, h)
                g1, gd1 = _g_flight(fn, m, d, ia, model, p, qpos, qvel, phi0)
            if gd1 < 0.0:
                out[O_NSTEP_FL] = nfl
                return STUMBLED, R_NO_APEX  # descending, and the leg was never clear
        if _time(d) - t_lo > MAX_FLIGHT_TIME:
            out[O_NSTEP_FL] = nfl
            return STUMBLED, R_NO_APEX
        _record(traj, out, _time(d), qpos, qvel, ia, u, FLIGHT, 0.0, act)
        g0, gd0 = g1, gd1
    out[O_NSTEP_FL] = nfl
    _place_touchdown_pose(ia, model, p, qpos, qvel, phi0)
    _record(traj, out, _time(d), qpos, qvel, ia, u, FLIGHT, 0.0, act)
    out[O_T_FLIGHT] = _time(d) - t_lo
    out[O_VX], out[O_VZ] = qvel[ia[I_VX]], qvel[ia[I_VZ]]
    out[O_STRIDE_X] = qpos[ia[I_QX]]
    out[O_TD_Z] = qpos[ia[I_QZ]]
    return OK, R_NONE


@nb.njit(cache=True, nogil=True, error_model="numpy")
def stride(fn, m, d, ia, st, save, vx0, vz0, out, traj):
    """One touchdown-to-touchdown stride from touchdown velocity (vx0, vz0) (m/s).

    ``fn``: ffi.FN; ``m``, ``d``: the engine's own mjModel*/mjData* (addresses); ``ia``: the
    index table; ``st``: the settings (phi0, steps, theta); ``save``: a state buffer;
    ``out``: outputs (layout O_*); ``traj``: rows recorded at every step (k x N_TRAJ, k may
    be 0). On return the data holds the state at the next touchdown (or the failure), with
    the time counted from this stride's touchdown. Returns an outcome code (OK or a
    failure), its reason in out[O_REASON].
    """
    for i in range(N_OUT):
        out[i] = 0.0
    qpos, qvel, full, act = _views(d, ia)
    u = full[:NUD_PASSIVE]
    if u[U_MAGIC] != MAGIC:
        out[O_REASON] = R_NONFINITE
        return NUMERICAL  # the userdata block is gone (e.g. mj_resetData): nothing to run
    model = int(u[U_MODEL])
    p = full[U_P:U_P + N_PARAMS]
    f64view(d + D_TIME, 1)[0] = 0.0
    _touchdown(ia, model, p, u, full, qpos, qvel, act, vx0, vz0, st[S_PHI0])
    out[O_R_MIN] = p[P_R0]
    if not _steppable(ia, model, qpos, qvel, act):  # NaN, or a speed beyond MuJoCo's range
        out[O_REASON] = R_NONFINITE
        return NUMERICAL
    if vx0 < 0.0:
        out[O_REASON] = R_BACKWARD_TOUCHDOWN
        return BACKDROPPED
    _record(traj, out, 0.0, qpos, qvel, ia, u, STANCE, 0.0, act)
    code, reason = _stance(fn, m, d, ia, st, model, p, u, full, qpos, qvel, act, save, out,
                           traj)
    if code == OK:
        code, reason = _flight(fn, m, d, ia, st, model, p, u, qpos, qvel, act, save, out, traj)
    if code == OK and not (math.isfinite(out[O_VX]) and math.isfinite(out[O_VZ])
                           and math.isfinite(out[O_T_FLIGHT])):
        code, reason = NUMERICAL, R_NONFINITE
    out[O_REASON] = reason
    return code
