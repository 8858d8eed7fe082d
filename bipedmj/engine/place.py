"""The engine's kinematic leg: placing it from the foot and the body (touchdown pose,
stance), and its length, rate and force at the current state, from the leg's record."""

from __future__ import annotations

import math

from .._inner import inner
from ..slots import P_R0
from .layout import (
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
    U_PINX,
    U_PINZ,
)


@inner(error_model="numpy")
def place(leg, k, fx, fz, phi, r):
    """The kinematic leg: foot at (fx, fz), leg angle phi (foot ahead > 0), length r."""
    ia, p, u, ext, qpos, qvel, s = k
    qpos[ia[I_QFX]] = fx
    qpos[ia[I_QFZ]] = fz
    qpos[ia[I_QA]], qpos[ia[I_QL]] = leg.place(p, r, phi)
    qvel[ia[I_VFX]] = 0.0
    qvel[ia[I_VFZ]] = 0.0
    qvel[ia[I_VA]] = 0.0
    qvel[ia[I_VL]] = 0.0


@inner(error_model="numpy")
def touchdown_pose(leg, k, phi0):
    ia, p, u, ext, qpos, qvel, s = k
    r0 = p[P_R0]
    place(leg, k, qpos[ia[I_QX]] + r0 * math.sin(phi0), qpos[ia[I_QZ]] - r0 * math.cos(phi0),
           phi0, r0)


@inner(error_model="numpy")
def stance_pose(leg, k):
    ia, p, u, ext, qpos, qvel, s = k
    ex = qpos[ia[I_QX]] - u[U_PINX]
    ez = qpos[ia[I_QZ]] - u[U_PINZ]
    place(leg, k, u[U_PINX], u[U_PINZ], math.atan2(-ex, ez), math.sqrt(ex * ex + ez * ez))


@inner(cache=True, error_model="numpy")
def leg_length(k):
    """(leg length r, its rate rdot) at the current stance state."""
    ia, p, u, ext, qpos, qvel, s = k
    ex = qpos[ia[I_QX]] - u[U_PINX]
    ez = qpos[ia[I_QZ]] - u[U_PINZ]
    r = math.sqrt(ex * ex + ez * ez)
    return r, (ex * qvel[ia[I_VX]] + ez * qvel[ia[I_VZ]]) / r


@inner(error_model="numpy")
def leg_state(leg, k):
    """(leg length r, compressive leg force F) at the current stance state."""
    r, rdot = leg_length(k)
    return r, max(leg.force(k[1], r, rdot, k[6]), 0.0)

