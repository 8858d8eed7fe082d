"""Leg force laws of the passive models, as pure compiled functions of SI leg length.

The same functions are called by the reference stance ODE and by the MuJoCo control
callback, so comparing the two engines tests contacts, phases and integration, not two
copies of the physics. All return the *compressive* leg force (N, pushing the mass away
from the foot); the contact is unilateral, so a leg longer than its rest length pulls
with zero force.
"""

from __future__ import annotations

import math

import numba as nb


@nb.njit(cache=True, fastmath=False)
def spring_force(r: float, r0: float, k: float, nu: float) -> float:
    """SLIP leg force F = k r0 (1 - r/r0)^nu (eqs. 3-4); zero in extension."""
    c = 1.0 - r / r0
    if c <= 0.0:
        return 0.0
    if nu == 1.0:
        return k * r0 * c
    return k * r0 * c**nu


@nb.njit(cache=True)
def spring_energy(r: float, r0: float, k: float, nu: float) -> float:
    """Elastic energy stored in the SLIP leg (J): integral of spring_force over compression."""
    c = 1.0 - r / r0
    if c <= 0.0:
        return 0.0
    return k * r0 * r0 * c ** (nu + 1.0) / (nu + 1.0)


@nb.njit(cache=True)
def knee_angle(r: float, s: float) -> float:
    """Knee angle psi (rad) of two segments of length s spanning r: cos psi = 1 - r^2/(2 s^2)."""
    c = 1.0 - r * r / (2.0 * s * s)
    if c < -1.0:
        c = -1.0
    elif c > 1.0:
        c = 1.0
    return math.acos(c)


@nb.njit(cache=True)
def knee_lever(r: float, s: float) -> float:
    """dr/dpsi = s cos(psi/2) (m/rad): converts a knee torque into an axial leg force."""
    half = r / (2.0 * s)
    if half >= 1.0:
        return 0.0
    return s * math.sqrt(1.0 - half * half)


@nb.njit(cache=True)
def segmented_force(r: float, s: float, c: float, psi0: float) -> float:
    """Passive two-segment leg, eq. (6): F = c (psi0 - psi) / (s cos(psi/2)); zero in extension."""
    psi = knee_angle(r, s)
    torque = c * (psi0 - psi)
    if torque <= 0.0:
        return 0.0
    return torque / knee_lever(r, s)


@nb.njit(cache=True)
def segmented_energy(r: float, s: float, c: float, psi0: float) -> float:
    """Energy in the knee spring (J): c (psi0 - psi)^2 / 2 for a flexed knee."""
    psi = knee_angle(r, s)
    if psi >= psi0:
        return 0.0
    return 0.5 * c * (psi0 - psi) ** 2
