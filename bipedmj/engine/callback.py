"""The engine's callbacks: the leg force (``mjcb_control``) and the muscle's states
(``mjcb_act_dyn``), compiled numba ``cfunc``s called from C without the GIL.

Both read everything from the ``(mjModel*, mjData*)`` they are given: the parameter block in
``mjData.userdata`` (layout :mod:`.layout`), the body's position, the muscle's activation
states. So one process-global pair of callbacks serves any number of models stepped in any
number of threads. A model or data without this engine's marked userdata block (another
model of the process, a blank mjData while MuJoCo compiles) is left untouched.

* control: in stance, the leg force F(r) of :func:`bipedmj.laws.packed.stance_force` along
  (body - pin), written to ``qfrc_applied`` of the body's two slide dofs; zero in flight.
  MuJoCo's RK4 calls it at each of its four stages, so the force is 4th-order accurate.
* act_dyn: the muscle actuator (dyntype user, actdim 2) carries activation and l_ce/l_opt
  as MuJoCo activations integrated by the same RK4; their rates are eq. (10) with the
  delayed feedback of eq. (11) read from the delay line in userdata, and the CE velocity
  of force equilibrium (eq. 12). Held constant in flight.

Because the slots are process-global, they are installed only inside :func:`installed`, a
reference-counted context manager that restores the previous callbacks when the last user
leaves (safe with several threads stepping at once).
"""

from __future__ import annotations

import contextlib
import math
import threading
from collections.abc import Iterator

import mujoco
import numba as nb
from numba import types

from ..laws.delay import history_value
from ..laws.legs import knee_angle
from ..laws.muscle import ce_velocity_of_state, mtc_length, stimulation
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
    P_GAIN,
    P_LOPT,
    P_LREF,
    P_LSLACK,
    P_PSIREF,
    P_REG,
    P_S,
    P_STIM0,
    P_TACT,
    P_VMAX,
    stance_force,
)
from .ffi import D_ACT, D_ACT_DOT, D_QFRC_APPLIED, D_QPOS, D_TIME, D_USERDATA, M_NUSERDATA, f64view, load_i64
from .layout import (
    HISTORY,
    MAGIC,
    NUD_MUSCLE,
    NUD_PASSIVE,
    STANCE,
    U_ACT,
    U_DX,
    U_DZ,
    U_FEEDBACK,
    U_FORCE,
    U_H,
    U_MAGIC,
    U_MODEL,
    U_NH,
    U_P,
    U_PHASE,
    U_PINX,
    U_PINZ,
    U_QX,
    U_QZ,
)


@nb.njit(cache=True, inline="always")
def _block(m, d):
    """The engine's userdata block of this data (length NUD_PASSIVE), or None."""
    if m == 0 or d == 0 or load_i64(m + M_NUSERDATA) < NUD_PASSIVE:
        return None
    ud = load_i64(d + D_USERDATA)
    if ud == 0:
        return None
    u = f64view(ud, NUD_PASSIVE)
    if u[U_MAGIC] != MAGIC:
        return None
    return u


@nb.cfunc(types.void(types.int64, types.int64), nopython=True, error_model="numpy", cache=True)
def control(m, d):
    u = _block(m, d)
    if u is None:
        return
    qx, qz, dx, dz = int(u[U_QX]), int(u[U_QZ]), int(u[U_DX]), int(u[U_DZ])
    qpos = f64view(load_i64(d + D_QPOS), max(qx, qz) + 1)
    qfrc = f64view(load_i64(d + D_QFRC_APPLIED), max(dx, dz) + 1)
    fx = 0.0
    fz = 0.0
    F = 0.0
    if u[U_PHASE] == STANCE:
        model = int(u[U_MODEL])
        p = u[U_P:U_P + N_PARAMS]
        ex = qpos[qx] - u[U_PINX]
        ez = qpos[qz] - u[U_PINZ]
        r = math.sqrt(ex * ex + ez * ez)
        l_ce = 0.0
        if model == MUSCLE:
            a = int(u[U_ACT])
            l_ce = f64view(load_i64(d + D_ACT), a + 2)[a + 1] * p[P_LOPT]
        F = stance_force(model, p, r, l_ce)
        fx = F * ex / r
        fz = F * ez / r
    qfrc[dx] = fx
    qfrc[dz] = fz
    u[U_FORCE] = F


@nb.cfunc(types.float64(types.int64, types.int64, types.int32), nopython=True,
          error_model="numpy", cache=True)
def act_dyn(m, d, i):
    u = _block(m, d)
    if u is None or int(u[U_MODEL]) != MUSCLE or load_i64(m + M_NUSERDATA) < NUD_MUSCLE:
        return 0.0
    a = int(u[U_ACT])
    act = f64view(load_i64(d + D_ACT), a + 2)
    act_dot = f64view(load_i64(d + D_ACT_DOT), a + 2)
    if u[U_PHASE] != STANCE:
        act_dot[a] = 0.0
        act_dot[a + 1] = 0.0
        return 0.0
    full = f64view(load_i64(d + D_USERDATA), NUD_MUSCLE)
    p = full[U_P:U_P + N_PARAMS]
    qx, qz = int(u[U_QX]), int(u[U_QZ])
    qpos = f64view(load_i64(d + D_QPOS), max(qx, qz) + 1)
    ex = qpos[qx] - u[U_PINX]
    ez = qpos[qz] - u[U_PINZ]
    r = math.sqrt(ex * ex + ez * ez)
    l_opt = p[P_LOPT]
    l_mtc = mtc_length(knee_angle(r, p[P_S]), p[P_LREF], p[P_D], p[P_PSIREF])
    v_ce = ce_velocity_of_state(l_mtc, act[a + 1] * l_opt, act[a], p[P_LSLACK], p[P_EPSREF],
                                l_opt, p[P_FLW], p[P_FLC], p[P_VMAX], p[P_FVK], p[P_FVN],
                                p[P_REG], p[P_AFLOOR])
    # the delayed force, in steps that start at or after the switch-on t = delay (the
    # kernel's flag; a step ending at the switch-on integrates stim0 throughout)
    nh = int(u[U_NH])
    f_del = 0.0
    if u[U_FEEDBACK] != 0.0 and nh > 0:
        tq = max(f64view(d + D_TIME, 1)[0] - p[P_DELAY], 0.0)  # time since touchdown - delay
        f_del = history_value(full[U_H:U_H + HISTORY], full[U_H + HISTORY:U_H + 2 * HISTORY],
                              full[U_H + 2 * HISTORY:U_H + 3 * HISTORY], nh, tq)
    act_dot[a] = (stimulation(f_del, p[P_STIM0], p[P_GAIN]) - act[a]) / p[P_TACT]
    act_dot[a + 1] = v_ce / l_opt
    return 0.0


_LOCK = threading.Lock()
_USERS = 0
_PREVIOUS: tuple = (None, None)


@contextlib.contextmanager
def installed() -> Iterator[None]:
    """Install the engine's callbacks for the block; the previous ones come back when the
    last concurrent user leaves."""
    global _USERS, _PREVIOUS
    with _LOCK:
        if _USERS == 0:
            _PREVIOUS = (mujoco.get_mjcb_control(), mujoco.get_mjcb_act_dyn())
            mujoco.set_mjcb_control(control.ctypes)
            mujoco.set_mjcb_act_dyn(act_dyn.ctypes)
        _USERS += 1
    try:
        yield
    finally:
        with _LOCK:
            _USERS -= 1
            if _USERS == 0:
                mujoco.set_mjcb_control(_PREVIOUS[0])
                mujoco.set_mjcb_act_dyn(_PREVIOUS[1])
                _PREVIOUS = (None, None)


@contextlib.contextmanager
def compiling() -> Iterator[None]:
    """Compile a model without running somebody else's callbacks on it: MuJoCo calls the
    callbacks while it compiles, and a foreign callback may not expect a blank mjData. While
    the engine's own are installed they stay (they ignore blank data)."""
    with _LOCK:
        foreign = _USERS == 0
        saved = (mujoco.get_mjcb_control(), mujoco.get_mjcb_act_dyn())
        if foreign:
            mujoco.set_mjcb_control(None)
            mujoco.set_mjcb_act_dyn(None)
        try:
            yield
        finally:
            if foreign:
                mujoco.set_mjcb_control(saved[0])
                mujoco.set_mjcb_act_dyn(saved[1])
