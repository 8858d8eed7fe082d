"""Leg force laws of the passive models, as pure compiled functions of SI leg length.

The same functions are called by the reference stance ODE and by the MuJoCo control
callback, so comparing the two engines tests contacts, phases and integration, not two
copies of the physics. All return the *compressive* leg force (N, pushing the mass away
from the foot); the contact is unilateral, so a leg longer than its rest length pulls
with zero force.
"""

from __future__ import annotations

import math

from .._inner import shared


@shared(cache=True, error_model="numpy")
def spring_force_continued(r: float, r0: float, k: float, nu: float) -> float:
    """k r0 sign(c) |c|^nu with c = 1 - r/r0: the spring law continued smoothly into tension.

    Used inside the stance integrator only, so that trial steps across lift-off see a smooth
    right-hand side (the event is located exactly and no state beyond it is accepted).
    """
    c = 1.0 - r / r0
    if nu == 1.0:
        return k * r0 * c
    return k * r0 * math.copysign(abs(c) ** nu, c)


@shared(cache=True, error_model="numpy")
def spring_force(r: float, r0: float, k: float, nu: float) -> float:
    """SLIP leg force F = k r0 (1 - r/r0)^nu (eqs. 3-4); zero in extension (unilateral)."""
    f = spring_force_continued(r, r0, k, nu)
    return f if f > 0.0 else 0.0


@shared(cache=True, error_model="numpy")
def spring_energy(r: float, r0: float, k: float, nu: float) -> float:
    """Elastic energy stored in the SLIP leg (J): integral of spring_force over compression."""
    c = 1.0 - r / r0
    if c <= 0.0:
        return 0.0
    return k * r0 * r0 * c ** (nu + 1.0) / (nu + 1.0)


@shared(cache=True, error_model="numpy")
def knee_angle(r: float, s: float) -> float:
    """Knee angle psi (rad) of two segments of length s spanning r: cos psi = 1 - r^2/(2 s^2)."""
    c = 1.0 - r * r / (2.0 * s * s)
    if c < -1.0:
        c = -1.0
    elif c > 1.0:
        c = 1.0
    return math.acos(c)


@shared(cache=True, error_model="numpy")
def knee_lever(r: float, s: float) -> float:
    """dr/dpsi = s cos(psi/2) (m/rad): converts a knee torque into an axial leg force."""
    half = r / (2.0 * s)
    if half >= 1.0:
        return 0.0
    return s * math.sqrt(1.0 - half * half)


@shared(cache=True, error_model="numpy")
def segmented_force_continued(r: float, s: float, c: float, psi0: float) -> float:
    """Eq. (6) continued smoothly past the rest angle (see spring_force_continued)."""
    return c * (psi0 - knee_angle(r, s)) / knee_lever(r, s)


@shared(cache=True, error_model="numpy")
def segmented_force(r: float, s: float, c: float, psi0: float) -> float:
    """Passive two-segment leg, eq. (6): F = c (psi0 - psi) / (s cos(psi/2)); zero in extension."""
    if r >= 2.0 * s:
        return 0.0
    f = segmented_force_continued(r, s, c, psi0)
    return f if f > 0.0 else 0.0


@shared(cache=True, error_model="numpy")
def segmented_energy(r: float, s: float, c: float, psi0: float) -> float:
    """Energy in the knee spring (J): c (psi0 - psi)^2 / 2 for a flexed knee."""
    psi = knee_angle(r, s)
    if psi >= psi0:
        return 0.0
    return 0.5 * c * (psi0 - psi) ** 2
