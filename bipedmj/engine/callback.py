"""The engine's control callback: a numba ``cfunc`` installed with ``mujoco.set_mjcb_control``.

The Python bindings accept a ctypes function pointer for ``mjcb_control`` and call it directly
from C, without taking the GIL (a ctypes ``CFuncPtr`` is recognised; a plain int is not). The
compiled callback ignores its (mjModel*, mjData*) arguments and reads the addresses of the
arrays it needs from a process-wide context block (:data:`CONTEXT`), which the engine points
at its own ``MjData.qpos``/``ctrl`` views and packed parameters before stepping. It allocates
nothing: every array is a ``numba.carray`` view of memory owned elsewhere.

Because ``mjcb_control`` is process-global, it is installed only through
:func:`control_callback`, a context manager that always restores the previous callback.
"""

from __future__ import annotations

import contextlib
import ctypes
import math
from collections.abc import Iterator

import mujoco
import numba as nb
import numpy as np
from numba import types
from numba.extending import intrinsic

from ..laws import packed as _ref
from ..laws.legs import knee_lever, segmented_force, spring_force
from ..laws.muscle import mtc_length, se_force

# Engine state vector layout (float64 array shared by the callback and the stepping loop)
(S_MODEL, S_PHASE, S_QADR, S_LCE, S_ACT, S_T_TD, S_NHIST, S_FORCE, S_PIN_X, S_PIN_Z,
 S_SLIP, S_PEN) = range(12)
N_STATE = 12
FLIGHT, STANCE = 0.0, 1.0

#: context block read by the compiled callback: addresses of qpos, ctrl, packed params, state
CONTEXT = (ctypes.c_int64 * 4)()
_CONTEXT_ADDR = ctypes.addressof(CONTEXT)


@intrinsic
def _f64_ptr(typingctx, addr):
    sig = types.CPointer(types.float64)(addr)

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], context.get_value_type(types.CPointer(types.float64)))
    return sig, codegen


@intrinsic
def _i64_ptr(typingctx, addr):
    sig = types.CPointer(types.int64)(addr)

    def codegen(context, builder, signature, args):
        return builder.inttoptr(args[0], context.get_value_type(types.CPointer(types.int64)))
    return sig, codegen


@nb.njit(cache=True)
def generalized_force(p, st, qpos):
    """Generalized force (N on the leg slider, N m on the knee) of the force law in stance.

    SLIP: the spring force on the leg-length slider. Two-segment legs: the knee torque
    F(r) * dr/dpsi of the same force law the reference uses (legs.segmented_force; for the
    muscle d F_max f_se, the reference's F times the lever), with r = 2 s sin(psi/2) from the
    knee joint angle psi. Zero in flight.
    """
    if st[S_PHASE] != STANCE:
        return 0.0
    model = int(st[S_MODEL])
    q = qpos[int(st[S_QADR])]
    if model == _ref.SLIP:
        return spring_force(q, p[_ref.P_R0], p[_ref.P_K], p[_ref.P_NU])
    s = p[_ref.P_S]
    r = 2.0 * s * math.sin(0.5 * q)
    if model == _ref.SEGMENTED:
        return segmented_force(r, s, p[_ref.P_C], p[_ref.P_PSI0]) * knee_lever(r, s)
    l_mtc = mtc_length(q, p[_ref.P_LREF], p[_ref.P_D], p[_ref.P_PSIREF])
    f_se = se_force(l_mtc - st[S_LCE], p[_ref.P_LSLACK], p[_ref.P_EPSREF])
    return p[_ref.P_D] * p[_ref.P_FMAX] * f_se


def _make_cfunc():
    addr = _CONTEXT_ADDR
    nq = 4
    npar = _ref.N_PARAMS

    @nb.cfunc(types.void(types.voidptr, types.voidptr), nopython=True)
    def control(m, d):  # noqa: ARG001 - the arrays come from the context block
        ctx = nb.carray(_i64_ptr(addr), 4)
        qpos = nb.carray(_f64_ptr(ctx[0]), nq)
        ctrl = nb.carray(_f64_ptr(ctx[1]), 1)
        p = nb.carray(_f64_ptr(ctx[2]), npar)
        st = nb.carray(_f64_ptr(ctx[3]), N_STATE)
        ctrl[0] = generalized_force(p, st, qpos)

    return control


_CFUNC = None


def compiled_callback():
    """The ctypes function pointer of the compiled callback (compiled once per process)."""
    global _CFUNC
    if _CFUNC is None:
        _CFUNC = _make_cfunc()
    return _CFUNC.ctypes


def point_context(qpos: np.ndarray, ctrl: np.ndarray, p: np.ndarray, st: np.ndarray) -> None:
    """Point the callback at these arrays (they must stay alive while it is installed)."""
    for i, a in enumerate((qpos, ctrl, p, st)):
        if a.dtype != np.float64 or not a.flags.c_contiguous:
            raise ValueError("callback arrays must be contiguous float64")
        CONTEXT[i] = a.ctypes.data


def python_callback(p: np.ndarray, st: np.ndarray, qpos: np.ndarray, ctrl: np.ndarray):
    """The same callback as a plain Python callable (the benchmark's comparison)."""
    def control(m, d):
        ctrl[0] = generalized_force(p, st, qpos)
    return control


@contextlib.contextmanager
def control_callback(callback) -> Iterator[None]:
    """Install ``callback`` as mjcb_control for the block; always restore the previous one."""
    previous = mujoco.get_mjcb_control()
    mujoco.set_mjcb_control(callback)
    try:
        yield
    finally:
        mujoco.set_mjcb_control(previous)
