"""The engine's stride, compiled: RK4 steps of MuJoCo, events located by re-taking a step.

One call of :func:`stride` (specialised per leg by :mod:`.kernels` on the leg's engine
record, :func:`bipedmj.legs.base.engine_leg`) runs one touchdown-to-touchdown stride on a
model built by :mod:`.model`, without Python: it calls libmujoco (mj_step, mj_kinematics,
mj_geomDistance, mj_getState/mj_setState) through the function table of :mod:`.ffi` and
reads and writes the mjData's arrays in place. ``mjModel.opt.timestep`` is set for every
step, so each engine instance owns its model. This module holds the loops; the pieces
they use are :mod:`.state` (the arrays as views of the mjData, stepping and re-taking),
:mod:`.place` (the kinematic leg) and :mod:`.events` (event functions and their roots).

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
  the state is restored and the step re-taken with a root-found length (the Illinois
  iteration the reference shares, :mod:`bipedmj.roots`, seeded by the root of the cubic
  Hermite of the event function), to |g| <= 1e-15. A double crossing inside one step (a
  grazing lift-off, or a foot that rises above the ground only briefly) is caught at the
  Hermite's extremum.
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
from .events import crossing, g_flight, g_stance, rise
from .ffi import (
    D_TIME,
    D_USERDATA,
    f64view,
    load_i64,
)
from .layout import (
    FLIGHT,
    I_NV,
    I_QFX,
    I_QFZ,
    I_QX,
    I_QZ,
    I_VX,
    I_VZ,
    MAGIC,
    N_OUT,
    NUD_PASSIVE,
    O_APEX,
    O_F_PEAK,
    O_LIFTED,
    O_LO_VX,
    O_LO_VZ,
    O_LO_X,
    O_LO_Z,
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
    U_PHASE,
    U_PINX,
    U_PINZ,
)
from .place import leg_length, leg_state, stance_pose, touchdown_pose
from .state import advance, arrays, sim_time, steppable

#: a flight longer than this (s) never comes down to the terrain: the leg can't be placed
MAX_FLIGHT_TIME = 20.0
#: most steps in one stance (accepted and re-taken)
MAX_STEPS = 200_000



# ---------------------------------------------------------------------------------------
# leg placement and event functions

@inner(error_model="numpy")
def _stance_step(leg, k, t, dt, theta):
    """Length of the next stance step: dt, with theta > 0 at most theta / omega (omega^2 the
    leg's local stiffness |dF/dr| over the body mass, a smooth function of the state, so the
    scheme stays 4th order in theta), and within the leg's own bounds (its ``step``), landed
    on its breakpoints (its ``land``)."""
    p, s = k[1], k[6]
    h = dt
    r, rdot = leg_length(k)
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

@inner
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


@inner(error_model="numpy")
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
    touchdown_pose(leg, k, phi0)
    u[U_PINX] = qpos[ia[I_QFX]]
    u[U_PINZ] = qpos[ia[I_QFZ]]
    u[U_PHASE] = STANCE
    r, rdot = leg_length(k)
    leg.touchdown(p, r, rdot, s, ext)


@inner(cache=True, error_model="numpy")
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


@nb.njit(inline="always", error_model="numpy")  # literal reasons: no copy per literal
def _stance_fail(d, out, nst, reason):
    out[O_NSTEP_ST] = nst
    out[O_T_STANCE] = sim_time(d)
    return NUMERICAL, reason


@inner(error_model="numpy")
def _stance_accept(leg, sim, k, h, traj, out):
    """Bookkeeping of an accepted stance step that did not lift off: the leg's after-step
    hook, the leg placed, the row recorded; returns (code, reason, r, F)."""
    t = sim_time(sim[2])
    r, rdot = leg_length(k)
    if not leg.after_step(k[1], t, h, r, rdot, k[6], k[3]):
        return NUMERICAL, R_STEP_LIMIT, r, 0.0
    r, F = leg_state(leg, k)
    stance_pose(leg, k)
    _record(leg, traj, out, t, k, STANCE, F)
    code, reason = _stance_checks(k, t)
    return code, reason, r, F


@inner(error_model="numpy")
def _stance(leg, sim, k, st, out, traj):
    """Integrate the stance to lift-off; returns (code, reason)."""
    d = sim[2]
    g0, gd0 = g_stance(leg, k)
    r_min, f_peak = leg_state(leg, k)
    nst = 0
    while gd0 >= 0.0 or nst > 0:  # a touchdown with the leg lengthening lifts off at once
        if nst >= MAX_STEPS:
            return _stance_fail(d, out, nst, R_STEP_LIMIT)
        if not steppable(leg, k):
            return _stance_fail(d, out, nst, R_NONFINITE)
        t = sim_time(d)
        h = _stance_step(leg, k, t, st[S_DT_STANCE], st[S_THETA])
        leg.feedback(k[1], t, k[3])
        advance(sim, h)
        nst += 1
        g1, gd1 = g_stance(leg, k)
        if not (math.isfinite(g1) and math.isfinite(gd1)):
            return _stance_fail(d, out, nst, R_NONFINITE)
        # a bool, not a literal: stance and flight share one compiled crossing and root
        if crossing(leg, sim, k, h, (g0, gd0, g1, gd1), st[S_PHI0], np.bool_(False), out):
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
    r, F = leg_state(leg, k)
    out[O_R_MIN], out[O_F_PEAK] = min(r_min, r), max(f_peak, F)
    return _liftoff(leg, sim, k, out, traj, F)


@inner(error_model="numpy")
def _liftoff(leg, sim, k, out, traj, F):
    """The lift-off state placed, recorded and checked; returns (code, reason)."""
    ia, p, u, ext, qpos, qvel, s = k
    d = sim[2]
    stance_pose(leg, k)
    _record(leg, traj, out, sim_time(d), k, STANCE, F)
    ex = qpos[ia[I_QX]] - u[U_PINX]
    ez = qpos[ia[I_QZ]] - u[U_PINZ]
    out[O_T_STANCE] = sim_time(d)
    out[O_LIFTED] = 1.0
    out[O_LO_X], out[O_LO_Z] = ex, ez
    out[O_LO_VX], out[O_LO_VZ] = qvel[ia[I_VX]], qvel[ia[I_VZ]]
    if qvel[ia[I_VX]] * ez - qvel[ia[I_VZ]] * ex < 0.0:
        return BACKDROPPED, R_MOVED_BACK
    if qvel[ia[I_VX]] < 0.0:
        return BACKDROPPED, R_BACKWARD_LIFTOFF
    return OK, R_NONE


@inner(error_model="numpy")
def _flight(leg, sim, k, st, out, traj):
    """Ballistic flight to the next touchdown; returns (code, reason)."""
    ia, p, u, ext, qpos, qvel, s = k
    d = sim[2]
    phi0, h = st[S_PHI0], st[S_DT_FLIGHT]
    u[U_PHASE] = FLIGHT
    t_lo = sim_time(d)
    z_lo, vz_lo = qpos[ia[I_QZ]], qvel[ia[I_VZ]]
    out[O_APEX] = z_lo + (vz_lo * vz_lo / (2.0 * p[P_G]) if vz_lo > 0.0 else 0.0)
    g0, gd0 = g_flight(leg, sim, k, phi0)
    _record(leg, traj, out, t_lo, k, FLIGHT, 0.0)  # the flight's first row
    if g0 <= 0.0 and gd0 <= 0.0:
        # the body leaves the stance at or below touchdown height and descending: no flight
        # phase (the same rule as the reference's, reference.stride)
        return STUMBLED, R_NO_APEX
    armed = g0 > 0.0
    nfl = 0
    while True:
        if not steppable(leg, k):
            out[O_NSTEP_FL] = nfl
            return NUMERICAL, R_NONFINITE
        advance(sim, h)
        nfl += 1
        g1, gd1 = g_flight(leg, sim, k, phi0)
        if armed:
            if crossing(leg, sim, k, h, (g0, gd0, g1, gd1), phi0, np.bool_(True), out):
                break
        elif g1 > 0.0:
            armed = True
        else:
            down, g1, gd1 = rise(leg, sim, k, h, (g0, gd0, g1, gd1), phi0, out)
            if down:
                break
            if gd1 < 0.0:
                out[O_NSTEP_FL] = nfl
                return STUMBLED, R_NO_APEX  # descending, and the leg was never clear
        if sim_time(d) - t_lo > MAX_FLIGHT_TIME:
            out[O_NSTEP_FL] = nfl
            return STUMBLED, R_NO_APEX
        _record(leg, traj, out, sim_time(d), k, FLIGHT, 0.0)
        g0, gd0 = g1, gd1
    out[O_NSTEP_FL] = nfl
    return _touchdown_end(leg, sim, k, phi0, t_lo, out, traj)


@inner(error_model="numpy")
def _touchdown_end(leg, sim, k, phi0, t_lo, out, traj):
    """The next touchdown's state placed, recorded and reported."""
    ia, p, u, ext, qpos, qvel, s = k
    d = sim[2]
    touchdown_pose(leg, k, phi0)
    _record(leg, traj, out, sim_time(d), k, FLIGHT, 0.0)
    out[O_T_FLIGHT] = sim_time(d) - t_lo
    out[O_VX], out[O_VZ] = qvel[ia[I_VX]], qvel[ia[I_VZ]]
    out[O_STRIDE_X] = qpos[ia[I_QX]]
    out[O_TD_Z] = qpos[ia[I_QZ]]
    return OK, R_NONE


@inner(error_model="numpy")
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
    k = arrays(leg, d, ia)
    sim = (fn, m, d, save)
    f64view(d + D_TIME, 1)[0] = 0.0
    _touchdown(leg, k, vx0, vz0, st[S_PHI0])
    out[O_R_MIN] = k[1][P_R0]
    if not steppable(leg, k):  # NaN, or a speed beyond MuJoCo's range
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
