"""The engine stride's arrays as views of an mjData, and MuJoCo's steps: save and step,
restore and re-take (the way every event is located).

The stride's arrays travel as one tuple k = (ia, p, u, ext, qpos, qvel, s): the index
table, the packed parameters, the userdata block, the leg's own userdata, the mjData's
qpos and qvel, and the leg's own states in mjData.act (a placeholder if it has none);
MuJoCo's as sim = (fn, m, d, save): the function table, mjModel*, mjData*, a state buffer.
"""

from __future__ import annotations

import numba as nb

from .._inner import inner
from .ffi import (
    D_ACT,
    D_QPOS,
    D_QVEL,
    D_TIME,
    D_USERDATA,
    F_GET_STATE,
    F_SET_STATE,
    F_STEP,
    M_TIMESTEP,
    MAXVAL,
    STATE_FULLPHYSICS,
    call_md,
    call_state,
    f64view,
    load_i64,
)
from .layout import (
    I_ACT,
    I_NQ,
    I_NV,
    NUD_PASSIVE,
    U_NP,
    U_P,
)


@nb.njit(inline="always")
def arrays(leg, d, ia):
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
def sim_time(d):
    return f64view(d + D_TIME, 1)[0]


@nb.njit(inline="always")
def steppable(leg, k):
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


@inner(cache=True)
def _state_and_step(sim, h, state_fn):
    """Save (mj_getState) or restore (mj_setState) the state, then one RK4 step of length
    h."""
    fn, m, d, save = sim
    call_state(fn[state_fn], m, d, save.ctypes.data, STATE_FULLPHYSICS)
    f64view(m + M_TIMESTEP, 1)[0] = h
    call_md(fn[F_STEP], m, d)


@inner(cache=True)
def advance(sim, h):
    """Save the state, then take one RK4 step of length h."""
    _state_and_step(sim, h, F_GET_STATE)


@inner(cache=True)
def retake(sim, h):
    """Restore the saved state and take the step again with length h."""
    _state_and_step(sim, h, F_SET_STATE)

