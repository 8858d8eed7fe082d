"""The engine's stride, compiled: RK4 steps of MuJoCo, events located by re-taking a step.

One call of :func:`stride` (specialised per leg by :mod:`.kernels` on the leg's engine
record, :func:`bipedmj.legs.base.engine_leg`) runs one touchdown-to-touchdown stride on a model built by
:mod:`.model`, without Python: it calls libmujoco (mj_step, mj_kinematics, mj_geomDistance,
mj_getState/mj_setState) through the function table of :mod:`.ffi` and reads and writes the
mjData's arrays in place. ``mjModel.opt.timestep`` is set for every step, so each engine
instance owns its model.

* Stance: MuJoCo's RK4 at ``dt_stance`` (with ``theta`` > 0 bounded by theta / omega, omega^2
  the leg's local stiffness over the body mass, and by the leg's own bounds: the muscle's
  CE relaxation rate, landing on its feedback switch-on t = delay, never exceeding the
  delay). The control callback applies the leg force.
* Lift-off: the leg's event function (its record's ``liftoff``).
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
from ..slots import P_G, P_MASS, P_R0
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
    T_PHASE,
    T_PINX,
    T_PINZ,
    T_T,
    T_VX,
    T_VZ,
    T_X,
    T_Z,
    U_MAGIC,
    U_NP,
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

# The stride's arrays travel as one tuple k = (ia, p, u, ext, qpos, qvel, s): the index
# table, the packed parameters, the userdata block, the leg's own userdata, the mjData's
# qpos and qvel, and the leg's own states in mjData.act (a placeholder if it has none);
# MuJoCo's as sim = (fn, m, d, save): the function table, mjModel*, mjData*, a state buffer.


@nb.njit(inline="always")
def _arrays(leg, d, ia):
    """The stride's arrays k (above), views of the mjData ``d``."""
    qpos = f64view(load_i64(d + D_QPOS), ia[I_NQ])
    qvel = f64view(load_i64(d + D_QVEL), ia[I_NV])
    full = f64view(load_i64(d + D_USERDATA), NUD_PASSIVE + leg.n_userdata)
    u = full[:NUD_PASSIVE]
    p = u[U_P:U_P + int(u[U_NP])]
    ext = full[NUD_PASSIVE:]
    if leg.n_act > 0:
        s = f64view(load_i64(d + D_ACT) + 8 * ia[I_ACT], leg.n_act)
    else:  # no states: a placeholder that is never read
        s = f64view(load_i64(d + D_QPOS), 1)
    return ia, p, u, ext, qpos, qvel, s


@nb.njit(cache=True, inline="always")
def _time(d):
    return f64view(d + D_TIME, 1)[0]


@nb.njit(inline="always")
def _steppable(leg, k):
    """Can MuJoCo step this state? Every qpos and qvel finite and within MAXVAL (the test
    of mj_step's mj_checkPos/mj_checkVel, which would warn into MUJOCO_LOG.TXT and reset
    the data), and the leg's own states finite."""
    ia, p, u, ext, qpos, qvel, s = k
    for i in range(ia[I_NQ]):
        if not abs(qpos[i]) <= MAXVAL:  # also NaN
            return False
    for i in range(ia[I_NV]):
        if not abs(qvel[i]) <= MAXVAL:
            return False
    return leg.finite(s)


@nb.njit(cache=True)
def _advance(sim, h):
    """Save the state, then take one RK4 step of length h."""
    fn, m, d, save = sim
    call_state(fn[F_GET_STATE], m, d, save.ctypes.data, STATE_FULLPHYSICS)
    f64view(m + M_TIMESTEP, 1)[0] = h
    call_md(fn[F_STEP], m, d)


@nb.njit(cache=True)
def _retake(sim, h):
    """Restore the saved state and take the step again with length h."""
    fn, m, d, save = sim
    call_state(fn[F_SET_STATE], m, d, save.ctypes.data, STATE_FULLPHYSICS)
    f64view(m + M_TIMESTEP, 1)[0] = h
    call_md(fn[F_STEP], m, d)


# ---------------------------------------------------------------------------------------
# leg placement and event functions

@nb.njit(error_model="numpy")
def _place(leg, k, fx, fz, phi, r):
    """The kinematic leg: foot at (fx, fz), leg angle phi (foot ahead > 0), length r."""
    ia, p, u, ext, qpos, qvel, s = k
    qpos[ia[I_QFX]] = fx
    qpos[ia[I_QFZ]] = fz
    qpos[ia[I_QA]], qpos[ia[I_QL]] = leg.place(p, r, phi)
    qvel[ia[I_VFX]] = 0.0
    qvel[ia[I_VFZ]] = 0.0
    qvel[ia[I_VA]] = 0.0
    qvel[ia[I_VL]] = 0.0


@nb.njit(error_model="numpy")
def _place_touchdown_pose(leg, k, phi0):
    ia, p, u, ext, qpos, qvel, s = k
    r0 = p[P_R0]
    _place(leg, k, qpos[ia[I_QX]] + r0 * math.sin(phi0), qpos[ia[I_QZ]] - r0 * math.cos(phi0),
           phi0, r0)


@nb.njit(error_model="numpy")
def _place_stance(leg, k):
    ia, p, u, ext, qpos, qvel, s = k
    ex = qpos[ia[I_QX]] - u[U_PINX]
    ez = qpos[ia[I_QZ]] - u[U_PINZ]
    _place(leg, k, u[U_PINX], u[U_PINZ], math.atan2(-ex, ez), math.sqrt(ex * ex + ez * ez))


@nb.njit(cache=True, error_model="numpy")
def _length(k):
    """(leg length r, its rate rdot) at the current stance state."""
    ia, p, u, ext, qpos, qvel, s = k
    ex = qpos[ia[I_QX]] - u[U_PINX]
    ez = qpos[ia[I_QZ]] - u[U_PINZ]
    r = math.sqrt(ex * ex + ez * ez)
    return r, (ex * qvel[ia[I_VX]] + ez * qvel[ia[I_VZ]]) / r


@nb.njit(error_model="numpy")
def _g_stance(leg, k):
    """Lift-off event function and its time derivative at the current state."""
    r, rdot = _length(k)
    return leg.liftoff(k[1], r, rdot, k[6])


@nb.njit(error_model="numpy")
def _g_flight(leg, sim, k, phi0):
    """Touchdown event function: MuJoCo's foot-terrain distance in the touchdown pose."""
    fn, m, d, save = sim
    ia = k[0]
    _place_touchdown_pose(leg, k, phi0)
    call_md(fn[F_KINEMATICS], m, d)
    g = DISTMAX
    for j in range(ia[I_NGROUND]):
        gj = call_geom_distance(fn[F_GEOM_DISTANCE], m, d, ia[I_GFOOT], ia[I_GROUND + j],
                                DISTMAX)
        if gj < g:
            g = gj
    return g, k[5][ia[I_VZ]]


@nb.njit(error_model="numpy")
def _event(leg, sim, k, phi0, flight):
    if flight:
        return _g_flight(leg, sim, k, phi0)
    return _g_stance(leg, k)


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


@nb.njit(error_model="numpy")
def _illinois(leg, sim, k, bracket, phi0, flight, out, guess):
    """Root of g(h) for h in bracket = (a, ga, b, gb) (ga > 0 > gb): Illinois iteration on
    the step length, each evaluation restoring the saved state and re-taking the step;
    ``guess`` in (a, b) replaces the first secant point. Leaves the data at the root;
    returns (h, g)."""
    a, ga, b, gb = bracket
    side = 0
    c, gc = b, gb
    for it in range(80):
        c = (a * gb - b * ga) / (gb - ga)
        if it == 0 and a < guess < b:
            c = guess
        if not (a < c < b):
            c = 0.5 * (a + b)
        _retake(sim, c)
        gc = _event(leg, sim, k, phi0, flight)[0]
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


@nb.njit(error_model="numpy")
def _crossing(leg, sim, k, h, gs, phi0, flight, out):
    """After a step of length h from g0 > 0 (gs = (g0, gd0, g1, gd1)): locate a crossing
    g = 0 inside it, also one that dips below zero and back (found at the cubic Hermite's
    minimum). Returns True with the data at the event, or False with the data at the end
    of the step."""
    g0, gd0, g1, gd1 = gs
    if g1 < 0.0:
        _illinois(leg, sim, k, (0.0, g0, h, g1), phi0, flight, out,
                  _hermite_root(g0, gd0, g1, gd1, h))
        return True
    s, v = _hermite_extremum(g0, gd0, g1, gd1, h, True)
    if s > 0.0 and v < 0.0:
        hm = s * h
        _retake(sim, hm)
        gm = _event(leg, sim, k, phi0, flight)[0]
        out[O_NEVAL] += 1
        if gm < 0.0:
            out[O_GRAZE] += 1
            _illinois(leg, sim, k, (0.0, g0, hm, gm), phi0, flight, out, -1.0)
            return True
        _retake(sim, h)  # no crossing after all: back to the step's end
        _event(leg, sim, k, phi0, flight)
    return False


@nb.njit(error_model="numpy")
def _stance_step(leg, k, t, dt, theta):
    """Length of the next stance step: dt, with theta > 0 at most theta / omega (omega^2 the
    leg's local stiffness |dF/dr| over the body mass, a smooth function of the state, so the
    scheme stays 4th order in theta), and within the leg's own bounds (its ``step``), landed
    on its breakpoints (its ``land``)."""
    p, s = k[1], k[6]
    h = dt
    r, rdot = _length(k)
    b = leg.step(p, r, rdot, t, s, theta)
    if b < h:
        h = b
    if theta > 0.0:
        dr = 1e-6 * p[P_R0]
        stiff = abs(leg.force(p, r + dr, rdot, s) - leg.force(p, r - dr, rdot, s)) / (2.0 * dr)
        w = math.sqrt(stiff / p[P_MASS])
        if w > 0.0 and theta / w < h:
            h = theta / w
    return leg.land(p, t, h)


# ---------------------------------------------------------------------------------------
# the stride

@nb.njit
def _record(leg, traj, out, t, k, phase, F):
    ia, p, u, ext, qpos, qvel, s = k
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
        for i in range(min(leg.n_act, 2)):
            traj[n, T_ACT + i] = s[i]
        out[O_NTRAJ] = n + 1


@nb.njit(error_model="numpy")
def _leg(leg, k):
    """(leg length r, compressive leg force F) at the current stance state."""
    r, rdot = _length(k)
    return r, max(leg.force(k[1], r, rdot, k[6]), 0.0)


@nb.njit(error_model="numpy")
def _touchdown(leg, k, vx0, vz0, phi0):
    """The stride's initial state: body at (0, r0 cos phi0) with velocity (vx0, vz0), the
    foot pinned where the touchdown pose puts it, the leg's states at touchdown."""
    ia, p, u, ext, qpos, qvel, s = k
    for i in range(ia[I_NV]):
        qvel[i] = 0.0
    qpos[ia[I_QX]] = 0.0
    qpos[ia[I_QZ]] = p[P_R0] * math.cos(phi0)
    qvel[ia[I_VX]] = vx0
    qvel[ia[I_VZ]] = vz0
    _place_touchdown_pose(leg, k, phi0)
    u[U_PINX] = qpos[ia[I_QFX]]
    u[U_PINZ] = qpos[ia[I_QFZ]]
    u[U_PHASE] = STANCE
    r, rdot = _length(k)
    leg.touchdown(p, r, rdot, s, ext)


@nb.njit(cache=True, error_model="numpy")
def _stance_checks(k, t):
    """Failures an accepted stance step can show: (code, reason)."""
    ia, p, u, ext, qpos, qvel, s = k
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
def _stance_fail(d, out, nst, reason):
    out[O_NSTEP_ST] = nst
    out[O_T_STANCE] = _time(d)
    return NUMERICAL, reason


@nb.njit(error_model="numpy")
def _stance_accept(leg, sim, k, h, traj, out):
    """Bookkeeping of an accepted stance step that did not lift off: the leg's after-step
    hook, the leg placed, the row recorded; returns (code, reason, r, F)."""
    t = _time(sim[2])
    r, rdot = _length(k)
    if not leg.after_step(k[1], t, h, r, rdot, k[6], k[3]):
        return NUMERICAL, R_STEP_LIMIT, r, 0.0
    r, F = _leg(leg, k)
    _place_stance(leg, k)
    _record(leg, traj, out, t, k, STANCE, F)
    code, reason = _stance_checks(k, t)
    return code, reason, r, F


@nb.njit(error_model="numpy")
def _stance(leg, sim, k, st, out, traj):
    """Integrate the stance to lift-off; returns (code, reason)."""
    d = sim[2]
    g0, gd0 = _g_stance(leg, k)
    r_min, f_peak = _leg(leg, k)
    nst = 0
    while gd0 >= 0.0 or nst > 0:  # a touchdown with the leg lengthening lifts off at once
        if nst >= MAX_STEPS:
            return _stance_fail(d, out, nst, R_STEP_LIMIT)
        if not _steppable(leg, k):
            return _stance_fail(d, out, nst, R_NONFINITE)
        t = _time(d)
        h = _stance_step(leg, k, t, st[S_DT_STANCE], st[S_THETA])
        leg.feedback(k[1], t, k[3])
        _advance(sim, h)
        nst += 1
        g1, gd1 = _g_stance(leg, k)
        if not (math.isfinite(g1) and math.isfinite(gd1)):
            return _stance_fail(d, out, nst, R_NONFINITE)
        if _crossing(leg, sim, k, h, (g0, gd0, g1, gd1), st[S_PHI0], False, out):
            break
        code, reason, r, F = _stance_accept(leg, sim, k, h, traj, out)
        if reason == R_STEP_LIMIT:
            return _stance_fail(d, out, nst, R_STEP_LIMIT)
        r_min, f_peak = min(r_min, r), max(f_peak, F)
        if code != OK:
            out[O_R_MIN], out[O_F_PEAK] = r_min, f_peak
            _stance_fail(d, out, nst, reason)
            return code, reason
        g0, gd0 = g1, gd1
    out[O_NSTEP_ST] = nst
    r, F = _leg(leg, k)
    out[O_R_MIN], out[O_F_PEAK] = min(r_min, r), max(f_peak, F)
    return _liftoff(leg, sim, k, out, traj, F)


@nb.njit(error_model="numpy")
def _liftoff(leg, sim, k, out, traj, F):
    """The lift-off state placed, recorded and checked; returns (code, reason)."""
    ia, p, u, ext, qpos, qvel, s = k
    d = sim[2]
    _place_stance(leg, k)
    _record(leg, traj, out, _time(d), k, STANCE, F)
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


@nb.njit(error_model="numpy")
def _rise(leg, sim, k, h, gs, phi0, out):
    """The foot (held at the touchdown pose) under the terrain at both ends of a flight step:
    did it rise above it inside the step and come down again? Returns (touched down, g1,
    gd1), the data at the touchdown or at the step's end."""
    g0, gd0, g1, gd1 = gs
    s, v = _hermite_extremum(g0, gd0, g1, gd1, h, False)
    if s > 0.0 and v > 0.0:
        _retake(sim, s * h)
        gm = _g_flight(leg, sim, k, phi0)[0]
        out[O_NEVAL] += 1
        if gm > 0.0:
            out[O_GRAZE] += 1
            _illinois(leg, sim, k, (s * h, gm, h, g1), phi0, True, out, -1.0)
            return True, g1, gd1
        _retake(sim, h)
        g1, gd1 = _g_flight(leg, sim, k, phi0)
    return False, g1, gd1


@nb.njit(error_model="numpy")
def _flight(leg, sim, k, st, out, traj):
    """Ballistic flight to the next touchdown; returns (code, reason)."""
    ia, p, u, ext, qpos, qvel, s = k
    d = sim[2]
    phi0, h = st[S_PHI0], st[S_DT_FLIGHT]
    u[U_PHASE] = FLIGHT
    t_lo = _time(d)
    z_lo, vz_lo = qpos[ia[I_QZ]], qvel[ia[I_VZ]]
    out[O_APEX] = z_lo + (vz_lo * vz_lo / (2.0 * p[P_G]) if vz_lo > 0.0 else 0.0)
    g0, gd0 = _g_flight(leg, sim, k, phi0)
    _record(leg, traj, out, t_lo, k, FLIGHT, 0.0)  # the flight's first row
    if g0 <= 0.0 and gd0 <= 0.0:
        # the body leaves the stance at or below touchdown height and descending: no flight
        # phase (the same rule as the reference's, reference.stride)
        return STUMBLED, R_NO_APEX
    armed = g0 > 0.0
    nfl = 0
    while True:
        if not _steppable(leg, k):
            out[O_NSTEP_FL] = nfl
            return NUMERICAL, R_NONFINITE
        _advance(sim, h)
        nfl += 1
        g1, gd1 = _g_flight(leg, sim, k, phi0)
        if armed:
            if _crossing(leg, sim, k, h, (g0, gd0, g1, gd1), phi0, True, out):
                break
        elif g1 > 0.0:
            armed = True
        else:
            down, g1, gd1 = _rise(leg, sim, k, h, (g0, gd0, g1, gd1), phi0, out)
            if down:
                break
            if gd1 < 0.0:
                out[O_NSTEP_FL] = nfl
                return STUMBLED, R_NO_APEX  # descending, and the leg was never clear
        if _time(d) - t_lo > MAX_FLIGHT_TIME:
            out[O_NSTEP_FL] = nfl
            return STUMBLED, R_NO_APEX
        _record(leg, traj, out, _time(d), k, FLIGHT, 0.0)
        g0, gd0 = g1, gd1
    out[O_NSTEP_FL] = nfl
    return _touchdown_end(leg, sim, k, phi0, t_lo, out, traj)


@nb.njit(error_model="numpy")
def _touchdown_end(leg, sim, k, phi0, t_lo, out, traj):
    """The next touchdown's state placed, recorded and reported."""
    ia, p, u, ext, qpos, qvel, s = k
    d = sim[2]
    _place_touchdown_pose(leg, k, phi0)
    _record(leg, traj, out, _time(d), k, FLIGHT, 0.0)
    out[O_T_FLIGHT] = _time(d) - t_lo
    out[O_VX], out[O_VZ] = qvel[ia[I_VX]], qvel[ia[I_VZ]]
    out[O_STRIDE_X] = qpos[ia[I_QX]]
    out[O_TD_Z] = qpos[ia[I_QZ]]
    return OK, R_NONE


@nb.njit(error_model="numpy")
def stride(leg, mj, ia, st, save, v0, out, traj):
    """One touchdown-to-touchdown stride of the leg whose engine record is ``leg``
    (:func:`bipedmj.legs.base.engine_leg`) from touchdown velocity v0 = (vx0, vz0) (m/s).

    ``mj`` = (fn, m, d): ffi.FN and the engine's own mjModel*/mjData* (addresses); ``ia``:
    the index table; ``st``: the settings (phi0, steps, theta); ``save``: a state buffer;
    ``out``: outputs (layout O_*); ``traj``: rows recorded at every step (k x N_TRAJ, k may
    be 0). On return the data holds the state at the next touchdown (or the failure), with
    the time counted from this stride's touchdown. Returns an outcome code (OK or a
    failure), its reason in out[O_REASON].
    """
    fn, m, d = mj
    vx0, vz0 = v0
    for i in range(N_OUT):
        out[i] = 0.0
    if f64view(load_i64(d + D_USERDATA), NUD_PASSIVE)[U_MAGIC] != MAGIC:
        out[O_REASON] = R_NONFINITE
        return NUMERICAL  # the userdata block is gone (e.g. mj_resetData): nothing to run
    k = _arrays(leg, d, ia)
    sim = (fn, m, d, save)
    f64view(d + D_TIME, 1)[0] = 0.0
    _touchdown(leg, k, vx0, vz0, st[S_PHI0])
    out[O_R_MIN] = k[1][P_R0]
    if not _steppable(leg, k):  # NaN, or a speed beyond MuJoCo's range
        out[O_REASON] = R_NONFINITE
        return NUMERICAL
    if vx0 < 0.0:
        out[O_REASON] = R_BACKWARD_TOUCHDOWN
        return BACKDROPPED
    _record(leg, traj, out, 0.0, k, STANCE, 0.0)
    code, reason = _stance(leg, sim, k, st, out, traj)
    if code == OK:
        code, reason = _flight(leg, sim, k, st, out, traj)
    if code == OK and not (math.isfinite(out[O_VX]) and math.isfinite(out[O_VZ])
                           and math.isfinite(out[O_T_FLIGHT])):
        code, reason = NUMERICAL, R_NONFINITE
    out[O_REASON] = reason
    return code
