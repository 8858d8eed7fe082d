"""The runner's hybrid logic inside MuJoCo's own loop (:mod:`bipedmj.runner`): a leg-generic
``mjcb_sensor`` that keeps the phase, the foot's pin and the leg's own states in the mjData
it is given.

MuJoCo calls the sensor callback once per ``mj_step``, at the state the step starts from
(its RK4 stages skip the sensors), after the position stage's collision functions. So the
phase changes here, at step boundaries, and the force callback (``mjcb_control``, every
RK4 stage) and the states' rates (``mjcb_act_dyn``) see one phase through the step:

* flight: the leg is held at phi0 below the body. Touchdown is the toe's signed distance to
  the world's geoms (a ``distance`` sensor: MuJoCo's narrow-phase collision between the toe
  sphere, fixed on the body at the touchdown pose, and the floor or terrain) reaching zero
  while approaching, once the toe has been above the ground since lift-off. The crossing
  lies inside the last step; it is dated back by tau = depth / approach speed: the foot is
  pinned where the toe crossed the surface and the stance clock starts then, which leaves
  the touchdown state second-order accurate in the step for a leg unloaded at touchdown.
* stance: the leg's lift-off event (its ``liftoff``) turning negative ends it at the step
  boundary; each step start feeds the leg's delay line (its ``after_step``) and switch-on
  flag (``feedback``).

The userdata block is armed from the model's ``bipedmj_runner`` numeric block (written by
:func:`bipedmj.runner.callbacks`) on the first call, after ``mj_resetData`` (which zeroes
userdata), whenever time runs backwards (a rollout's next initial state) and when the data
steps another model (a rollout's next model). Arming starts
in flight, armed for touchdown if the toe is not below the ground.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from .._inner import inner
from ..slots import P_G, P_MASS, P_R0
from .ffi import (
    D_ACT,
    D_QPOS,
    D_QVEL,
    D_SENSORDATA,
    D_TIME,
    D_USERDATA,
    M_NUMERIC_DATA,
    M_TIMESTEP,
    f64view,
    load_i64,
)
from .layout import (
    FLIGHT,
    MAGIC,
    N_ACT,
    N_ACT_DYN,
    N_CONTROL,
    N_DX,
    N_DZ,
    N_NP,
    N_P,
    N_PHI0,
    N_QA,
    N_QFX,
    N_QFZ,
    N_QL,
    N_QX,
    N_QZ,
    N_RUNNER,
    N_SDIST,
    N_SNORMAL,
    N_SUSER,
    N_VA,
    N_VFX,
    N_VFZ,
    N_VL,
    NUD_PASSIVE,
    STANCE,
    U_ACT,
    U_ACT_DYN,
    U_ARMED,
    U_CONTROL,
    U_DX,
    U_DZ,
    U_FALLEN,
    U_GPREV,
    U_LAST_T,
    U_MAGIC,
    U_MODEL,
    U_NLO,
    U_NP,
    U_NTD,
    U_P,
    U_PHASE,
    U_PHI0,
    U_PINX,
    U_PINZ,
    U_QA,
    U_QFX,
    U_QFZ,
    U_QL,
    U_QX,
    U_QZ,
    U_RUNNER,
    U_SDIST,
    U_SNORMAL,
    U_SUSER,
    U_TD_DELTA,
    U_TD_T,
    U_TD_V,
    U_TTD,
    U_VA,
    U_VFX,
    U_VFZ,
    U_VL,
)

#: block slots copied from the model's numeric block at arming (numeric -> userdata)
_COPY = ((N_CONTROL, U_CONTROL), (N_ACT_DYN, U_ACT_DYN), (N_PHI0, U_PHI0), (N_QX, U_QX),
         (N_QZ, U_QZ), (N_DX, U_DX), (N_DZ, U_DZ), (N_QFX, U_QFX), (N_QFZ, U_QFZ),
         (N_QA, U_QA), (N_QL, U_QL), (N_VFX, U_VFX), (N_VFZ, U_VFZ), (N_VA, U_VA),
         (N_VL, U_VL), (N_ACT, U_ACT), (N_SDIST, U_SDIST), (N_SNORMAL, U_SNORMAL),
         (N_SUSER, U_SUSER), (N_NP, U_NP))


@nb.njit(cache=True, inline="always")
def block(m):
    """The model's runner block (its first numeric field)."""
    return f64view(load_i64(m + M_NUMERIC_DATA), N_RUNNER)


@inner(cache=True, error_model="numpy")
def _arm(m, u, sens):
    """Fill the userdata block from the model's: flight, armed unless the toe is below the
    ground, no touchdowns yet."""
    nb_ = block(m)
    u[U_MAGIC] = 0.0
    for i in range(NUD_PASSIVE):
        u[i] = 0.0
    for src, dst in _COPY:
        u[dst] = nb_[src]
    n = int(nb_[N_NP])
    for i in range(n):
        u[U_P + i] = nb_[N_P + i]
    u[U_PHASE] = FLIGHT
    u[U_ARMED] = 1.0 if sens[int(u[U_SDIST])] >= -1e-9 * u[U_P + P_R0] else 0.0
    u[U_LAST_T] = -1e300
    u[U_RUNNER] = 1.0
    u[U_MODEL] = m
    u[U_MAGIC] = MAGIC  # last: the other callbacks act only on a complete block


@inner(cache=True, error_model="numpy")
def _views(m, d, leg_ud):
    u = f64view(load_i64(d + D_USERDATA), NUD_PASSIVE + leg_ud)
    sens = f64view(load_i64(d + D_SENSORDATA), int(block(m)[N_SUSER]) + 8)
    return u, sens


@inner(cache=True, error_model="numpy")
def _qpos(d, u):
    n = int(max(u[U_QX], u[U_QZ], u[U_QFX], u[U_QFZ], u[U_QA], u[U_QL])) + 1
    return f64view(load_i64(d + D_QPOS), n)


@inner(cache=True, error_model="numpy")
def _qvel(d, u):
    n = int(max(u[U_DX], u[U_DZ], u[U_VFX], u[U_VFZ], u[U_VA], u[U_VL])) + 1
    return f64view(load_i64(d + D_QVEL), n)


@inner(cache=True, error_model="numpy")
def _leg_state(u, qpos, qvel):
    """(ex, ez, r, rdot): the leg from the pin to the body, its length and rate."""
    ex = qpos[int(u[U_QX])] - u[U_PINX]
    ez = qpos[int(u[U_QZ])] - u[U_PINZ]
    r = math.sqrt(ex * ex + ez * ez)
    rdot = (ex * qvel[int(u[U_DX])] + ez * qvel[int(u[U_DZ])]) / r if r > 0.0 else 0.0
    return ex, ez, r, rdot


@inner(cache=True, error_model="numpy")
def _normal(u, sens, depth):
    """The ground's outward normal (x, z) at the toe: the distance sensor's normal (from the
    toe's surface point to the ground's) inside the ground, reversed outside; straight up
    on the surface or where the sensor gives none."""
    ni = int(u[U_SNORMAL])
    nx, nz = sens[ni], sens[ni + 2]
    if depth > 0.0:
        return -nx, -nz
    if depth == 0.0 or nx * nx + nz * nz == 0.0:
        return 0.0, 1.0
    return nx, nz


@inner(cache=True, error_model="numpy")
def _approach(u, sens, vx, vz, depth):
    """The toe's speed towards the ground (along its normal)."""
    nx, nz = _normal(u, sens, depth)
    return -(vx * nx + vz * nz)


@inner(cache=True, error_model="numpy")
def _since_crossing(u, sens, vx, vz, depth, g):
    """How long ago the toe crossed the ground, from its depth (< 0), its approach speed a
    and gravity's part along the normal: the flight is ballistic, so the crossing solves
    depth + a tau - g_n tau^2 / 2 = 0 (its small root)."""
    nx, nz = _normal(u, sens, depth)
    a = -(vx * nx + vz * nz)
    disc = a * a + 2.0 * g * nz * depth
    root = math.sqrt(disc) if disc > 0.0 else 0.0
    return -2.0 * depth / (a + root) if a + root > 0.0 else 0.0


@inner(error_model="numpy")
def _touchdown(leg, u, sens, q, s, ext, t, depth):
    """Touchdown dated back into the last step (module doc): the pin, the stance clock, the
    touchdown record and the leg's states at touchdown; q = (qpos, qvel)."""
    qpos, qvel = q
    p = u[U_P:U_P + int(u[U_NP])]
    g = p[P_G]
    vx, vz = qvel[int(u[U_DX])], qvel[int(u[U_DZ])]
    tau = _since_crossing(u, sens, vx, vz, depth, g)
    r0, phi0 = p[P_R0], u[U_PHI0]
    u[U_PINX] = qpos[int(u[U_QX])] + r0 * math.sin(phi0) - vx * tau
    u[U_PINZ] = qpos[int(u[U_QZ])] - r0 * math.cos(phi0) - (vz + 0.5 * g * tau) * tau
    u[U_TTD] = t - tau
    u[U_PHASE] = STANCE
    u[U_NTD] += 1.0
    vzc = vz + g * tau  # the body's velocity at the crossing
    u[U_TD_T], u[U_TD_V] = t - tau, math.sqrt(vx * vx + vzc * vzc)
    u[U_TD_DELTA] = math.atan2(-vzc, vx)
    ex, ez, r, rdot = _leg_state(u, qpos, qvel)
    leg.touchdown(p, r, rdot, s, ext)
    leg.feedback(p, t - u[U_TTD], ext)
    if leg.n_act:  # the leg's states, too, advance over the tau already in stance
        sdot = np.zeros(leg.n_act)
        leg.act_dyn(p, r, 0.0, s, sdot, ext)
        for i in range(leg.n_act):
            s[i] += tau * sdot[i]
    _impulse(leg, u, qvel, p, (ex, ez, r, rdot), s, tau)


@inner(error_model="numpy")
def _impulse(leg, u, qvel, p, e, s, tau):
    """The leg's impulse over the tau the body already spent in stance (trapezoidal, from
    the leg at its touchdown length to now) added to the body's velocity: the touchdown
    state stays second order also for a leg loaded at touchdown."""
    ex, ez, r, rdot = e
    f0 = max(leg.force(p, p[P_R0], rdot, s), 0.0)
    f1 = max(leg.force(p, r, rdot, s), 0.0)
    J = 0.5 * (f0 + f1) * tau / p[P_MASS]
    jx, jz = J * ex / r, J * ez / r
    if leg.torque:  # a force across the leg, positive forwards: along (ez, -ex) / r
        T = 0.5 * (leg.tangential(p, p[P_R0], rdot, s) + leg.tangential(p, r, rdot, s))
        jx += T * tau / p[P_MASS] * ez / r
        jz -= T * tau / p[P_MASS] * ex / r
    qvel[int(u[U_DX])] += jx
    qvel[int(u[U_DZ])] += jz


#: the runner's failures (its `fallen` sensor; 0 while it runs): the body reached the
#: foot's height in stance (the reference's STUMBLED, GROUND), the leg rotated backwards in
#: stance or touched down moving backwards (BACKDROPPED), a flight that fell before the toe
#: rose above the ground (STUMBLED, NO_APEX)
FELL, MOVED_BACK, NO_APEX = 1.0, 2.0, 3.0


@inner(cache=True)
def _fail(u, code):
    """The runner stops: flight from here, never armed again (the body falls)."""
    u[U_PHASE] = FLIGHT
    u[U_FALLEN] = code
    u[U_ARMED] = 0.0


@inner(cache=True, error_model="numpy")
def _flight(u, sens, vx, vz, depth):
    """A flight step start: armed once the toe is above the ground; a touchdown due (True)
    when it has reached the ground again, approaching; a fall when the body descends before
    the toe ever rose above the ground, or a touchdown moving backwards."""
    if depth > 0.0:
        u[U_ARMED] = 1.0
        return False
    if u[U_ARMED] != 1.0:
        if vz < 0.0:
            _fail(u, NO_APEX)
        return False
    if _approach(u, sens, vx, vz, depth) <= 0.0:
        return False
    if vx < 0.0:
        _fail(u, MOVED_BACK)
        return False
    return True


@inner(error_model="numpy")
def _stance(leg, u, q, s, ext, t, h):
    """A stance step start: lift-off at the event's sign change, a fall when the body is at
    or below the pin, else the leg's delay line and feedback flag for the coming step;
    q = (qpos, qvel)."""
    qpos, qvel = q
    p = u[U_P:U_P + int(u[U_NP])]
    ex, ez, r, rdot = _leg_state(u, qpos, qvel)
    if ez <= 0.0 or r <= 1e-6 * p[P_R0] or not leg.finite(s):
        _fail(u, FELL)
        return
    if qvel[int(u[U_DX])] * ez - qvel[int(u[U_DZ])] * ex < 0.0:  # the leg rotates backwards
        _fail(u, MOVED_BACK)
        return
    g, gd = leg.liftoff(p, r, rdot, s)
    if g < 0.0 or (g == 0.0 and gd < 0.0):
        _liftoff(leg, u, qvel, p, (ex, ez, r, rdot), s, g, h)
        return
    u[U_GPREV] = g
    ts = t - u[U_TTD]
    leg.after_step(p, ts, h, r, rdot, s, ext)
    leg.feedback(p, ts, ext)


@inner(error_model="numpy")
def _liftoff(leg, u, qvel, p, e, s, g, h):
    """Flight from here; a force across the leg (a hip torque, which does not vanish at
    lift-off as the axial force does) acted past the event for the time since it, tau
    (the event's secant over the last step): its impulse is taken back."""
    u[U_PHASE] = FLIGHT
    u[U_ARMED] = 0.0
    u[U_NLO] += 1.0
    if qvel[int(u[U_DX])] < 0.0:  # lifting off backwards (the reference's BACKDROPPED)
        _fail(u, MOVED_BACK)
    if not leg.torque:
        return
    ex, ez, r, rdot = e
    g0 = u[U_GPREV]
    tau = h * (-g) / (g0 - g) if g0 > g else 0.0
    J = leg.tangential(p, r, rdot, s) * min(max(tau, 0.0), h) / p[P_MASS]
    qvel[int(u[U_DX])] -= J * ez / r
    qvel[int(u[U_DZ])] += J * ex / r


@inner(error_model="numpy")
def _place(leg, u, qpos, qvel):
    """The drawn leg chain: the foot at the pin (stance) or at the toe (flight), the leg's
    joints from its length and angle; the chain's dofs at rest."""
    p = u[U_P:U_P + int(u[U_NP])]
    if u[U_PHASE] == STANCE:
        ex, ez, r, rdot = _leg_state(u, qpos, qvel)
        phi = math.atan2(-ex, ez)  # positive with the foot ahead of the body
        fx, fz = u[U_PINX], u[U_PINZ]
    else:
        r, phi = p[P_R0], u[U_PHI0]
        fx = qpos[int(u[U_QX])] + r * math.sin(phi)
        fz = qpos[int(u[U_QZ])] - r * math.cos(phi)
    if u[U_QFX] < 0.0:  # a model without a drawn leg chain
        return
    qpos[int(u[U_QFX])], qpos[int(u[U_QFZ])] = fx, fz
    qpos[int(u[U_QA])], qpos[int(u[U_QL])] = leg.place(p, r, phi)
    for i in (U_VFX, U_VFZ, U_VA, U_VL):
        qvel[int(u[i])] = 0.0


@inner(error_model="numpy")
def _report(leg, u, sens, qpos, qvel, s):
    """The runner's user sensors (layout.RUNNER_SENSORS)."""
    p = u[U_P:U_P + int(u[U_NP])]
    a = int(u[U_SUSER])
    r, F = p[P_R0], 0.0
    if u[U_PHASE] == STANCE:
        ex, ez, r, rdot = _leg_state(u, qpos, qvel)
        F = max(leg.force(p, r, rdot, s), 0.0)
    sens[a], sens[a + 1], sens[a + 2] = u[U_PHASE], r, F
    sens[a + 3], sens[a + 4] = u[U_NTD], u[U_TD_T]
    sens[a + 5], sens[a + 6] = u[U_TD_V], u[U_TD_DELTA]
    sens[a + 7] = u[U_FALLEN]


@inner(error_model="numpy")
def supervise(leg, m, d):
    """One call of the runner's sensor callback (module doc)."""
    u, sens = _views(m, d, leg.n_userdata)
    t = f64view(d + D_TIME, 1)[0]
    if u[U_MAGIC] != MAGIC or t < u[U_LAST_T] or u[U_MODEL] != m:
        _arm(m, u, sens)
    qpos, qvel = _qpos(d, u), _qvel(d, u)
    na = max(leg.n_act, 1)
    s = f64view(load_i64(d + D_ACT) + 8 * int(u[U_ACT]), na) if leg.n_act else qpos[:1]
    ext = u[NUD_PASSIVE:]
    if t != u[U_LAST_T]:  # a repeated mj_forward at the same state changes nothing
        depth = sens[int(u[U_SDIST])]
        if u[U_PHASE] == STANCE:
            _stance(leg, u, (qpos, qvel), s, ext, t, f64view(m + M_TIMESTEP, 1)[0])
        elif u[U_FALLEN] == 0.0:
            if _flight(u, sens, qvel[int(u[U_DX])], qvel[int(u[U_DZ])], depth):
                _touchdown(leg, u, sens, (qpos, qvel), s, ext, t, depth)
        u[U_LAST_T] = t
    _place(leg, u, qpos, qvel)
    _report(leg, u, sens, qpos, qvel, s)
