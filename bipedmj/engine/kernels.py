"""The engine's compiled entry points for one leg, made on first use and cached on disk.

:func:`kernels` closes the leg-generic :func:`~.kernel.stride` and the leg's MuJoCo
callbacks over one leg's engine record (:func:`bipedmj.legs.base.engine_leg`), so numba
specialises them on its functions and compiles only the legs a run uses. The callbacks are
C functions (numba ``cfunc``s) whose addresses go into each mjData's userdata block: the
process-global ``mjcb_control`` and ``mjcb_act_dyn`` of :mod:`.callback` call the one of the
data they are given, so legs stepping in several threads at once never share a slot. All
are cached on disk under a stamp of the leg's sources (:func:`bipedmj._numba_cache.leg_stamp`).
"""

from __future__ import annotations

import functools
import math
from typing import NamedTuple

from numba import types

from .._numba_cache import cached, compile_notice, leg_stamp, specialised, specialised_cfunc
from .ffi import (
    D_ACT,
    D_ACT_DOT,
    D_QFRC_APPLIED,
    D_QPOS,
    D_QVEL,
    D_TIME,
    D_USERDATA,
    M_NUSERDATA,
    f64view,
    load_i64,
)
from .kernel import stride
from .layout import (
    MAGIC,
    NUD_PASSIVE,
    STANCE,
    U_ACT,
    U_DX,
    U_DZ,
    U_FORCE,
    U_MAGIC,
    U_NP,
    U_P,
    U_PHASE,
    U_PINX,
    U_PINZ,
    U_QX,
    U_QZ,
    U_RUNNER,
    U_TTD,
)
from .native import supervise

CONTROL_SIG = types.void(types.int64, types.int64)
SENSOR_SIG = types.void(types.int64, types.int64, types.int32)
ACT_DYN_SIG = types.float64(types.int64, types.int64, types.int32)


#: seconds to compile a leg's engine kernels on 2 cores, measured from an empty cache in a
#: process of its own (load 0.8-0.9): a leg without activation states (the SLIP's and the
#: segmented leg's strides and callbacks: 10.7-11.0 s), one with (the muscle's: 13.5-14.6 s)
COMPILE_SECONDS = {False: 11.0, True: 15.0}


class Kernels(NamedTuple):
    #: stride((fn, m, d), ia, st, save, (vx0, vz0), out, traj) -> outcome code
    stride: object
    #: the leg's mjcb_control (a numba cfunc; its address at .address)
    control: object
    #: the leg's mjcb_act_dyn
    act_dyn: object


class RunnerKernels(NamedTuple):
    #: the runner's hybrid logic for the leg, an mjcb_sensor (:mod:`.native`)
    supervisor: object


def _entries(name: str, record):
    """The leg's entry points as Python functions (not compiled yet), their names, and
    their cache key."""
    leg = record

    def stride_entry(mj, ia, st, save, v0, out, traj):
        return stride(leg, mj, ia, st, save, v0, out, traj)

    names = (f"engine_stride_{name}", f"engine_control_{name}", f"engine_act_dyn_{name}")
    return (stride_entry, _control(leg), _act_dyn(leg)), names, leg_stamp(name, record)


def is_cached(name: str, record) -> bool:
    """Are the leg's entry points on disk already (made without compiling)?"""
    return _all_cached(*_entries(name, record))


def _all_cached(fns, names, key) -> bool:
    return all(cached(f, q, key) for f, q in zip(fns, names))


@functools.cache
def kernels(name: str, record) -> Kernels:
    """The entry points of the leg ``name`` whose engine record is ``record``."""
    fns, names, key = _entries(name, record)
    stride_entry, control, act_dyn = fns
    opts = dict(error_model="numpy")
    if not _all_cached(fns, names, key):
        compile_notice(f"{name} MuJoCo", COMPILE_SECONDS[record.n_act > 0])
    return Kernels(
        specialised(stride_entry, names[0], key, nogil=True, **opts),
        specialised_cfunc(control, names[1], key, CONTROL_SIG, **opts),
        specialised_cfunc(act_dyn, names[2], key, ACT_DYN_SIG, **opts))


@functools.cache
def runner_kernels(name: str, record) -> RunnerKernels:
    """The MuJoCo runner's compiled callback of the leg ``name`` (:mod:`.native`)."""
    leg = record
    key = leg_stamp(name, record)

    def supervisor(m, d, stage):
        supervise(leg, m, d)

    qual = f"runner_supervisor_{name}"
    if not cached(supervisor, qual, key):
        compile_notice(f"{name} MuJoCo runner", COMPILE_SECONDS[record.n_act > 0] / 2)
    return RunnerKernels(specialised_cfunc(supervisor, qual, key, SENSOR_SIG,
                                           error_model="numpy"))


def _control(leg):
    """The leg's mjcb_control: in stance its force along (body - pin) (and its force across
    the leg, if it has one) into qfrc_applied of the body's slide dofs, zero in flight (the
    global callback checked the block)."""

    def control_entry(m, d):
        u = f64view(load_i64(d + D_USERDATA), NUD_PASSIVE)
        qx, qz, dx, dz = int(u[U_QX]), int(u[U_QZ]), int(u[U_DX]), int(u[U_DZ])
        qpos = f64view(load_i64(d + D_QPOS), max(qx, qz) + 1)
        qfrc = f64view(load_i64(d + D_QFRC_APPLIED), max(dx, dz) + 1)
        fx = 0.0
        fz = 0.0
        F = 0.0
        if u[U_PHASE] == STANCE:
            p = u[U_P:U_P + int(u[U_NP])]
            ex = qpos[qx] - u[U_PINX]
            ez = qpos[qz] - u[U_PINZ]
            r = math.sqrt(ex * ex + ez * ez)
            a = int(u[U_ACT])
            if leg.n_act > 0:
                s = f64view(load_i64(d + D_ACT) + 8 * a, leg.n_act)
            else:
                s = qpos[:1]
            qvel = f64view(load_i64(d + D_QVEL), max(dx, dz) + 1)
            rdot = (ex * qvel[dx] + ez * qvel[dz]) / r
            F = leg.force(p, r, rdot, s)
            if F < 0.0 and u[U_RUNNER] != 0.0:  # MuJoCo's loop: past lift-off, inside a step
                F = 0.0
            fx = F * ex / r
            fz = F * ez / r
            if leg.torque:  # a force across the leg, positive forwards: along (ez, -ex) / r
                T = leg.tangential(p, r, rdot, s)
                fx += T * ez / r
                fz -= T * ex / r
        qfrc[dx] = fx
        qfrc[dz] = fz
        u[U_FORCE] = F

    return control_entry


def _act_dyn(leg):
    """The leg's mjcb_act_dyn: its states' rates in stance (its ``act_dyn``), zero in
    flight; nothing on a model without the leg's userdata room."""
    need = NUD_PASSIVE + leg.n_userdata

    def act_dyn_entry(m, d, i):
        if leg.n_act == 0 or load_i64(m + M_NUSERDATA) < need:
            return 0.0
        full = f64view(load_i64(d + D_USERDATA), need)
        u = full[:NUD_PASSIVE]
        if u[U_MAGIC] != MAGIC:
            return 0.0
        a = int(u[U_ACT])
        s = f64view(load_i64(d + D_ACT) + 8 * a, max(leg.n_act, 1))
        sdot = f64view(load_i64(d + D_ACT_DOT) + 8 * a, max(leg.n_act, 1))
        if u[U_PHASE] != STANCE:
            for j in range(leg.n_act):
                sdot[j] = 0.0
            return 0.0
        p = u[U_P:U_P + int(u[U_NP])]
        qx, qz = int(u[U_QX]), int(u[U_QZ])
        qpos = f64view(load_i64(d + D_QPOS), max(qx, qz) + 1)
        ex = qpos[qx] - u[U_PINX]
        ez = qpos[qz] - u[U_PINZ]
        r = math.sqrt(ex * ex + ez * ez)
        t = f64view(d + D_TIME, 1)[0] - u[U_TTD]  # from touchdown (the stride kernel: t)
        leg.act_dyn(p, r, t, s, sdot, full[NUD_PASSIVE:])
        return 0.0

    return act_dyn_entry
