"""The stance equations of the reference: the paper's eqs. (1)-(2) in dimensionless polar
coordinates about the foot, with the leg's own states.

    rho''       = rho phi'^2 + kappa f_leg - gamma cos(phi)
    rho phi''   = -2 rho' phi' + gamma sin(phi)

with length scale r0 (touchdown leg length), speed scale v_s and time scale r0/v_s; phi is
the leg angle from the vertical, positive forwards (touchdown at -phi0). The leg force is
the leg's own compiled law (:class:`bipedmj.legs.base.ReferenceLeg`'s ``rhs``) evaluated in
SI, so ``kappa f_leg = F r0 / (m v_s^2)``; the same call writes the rates of the leg's own
states (the muscle's activation and SE elongation) into ``dy[4:]``.

A right-hand side is addressed by a *system* ``sy = (leg, p, vs)`` (the leg's functions,
its packed parameters, the speed scale) and a *frozen part* ``fz = (md, line)``: the mode
frozen over a step (the muscle's CE branch) and the delay line the step may read.

Functions that take a system are not cached on disk themselves (their signature holds the
leg's functions): they are compiled into, and cached with, the per-leg entry points of
:mod:`.kernels`.
"""

from __future__ import annotations

from .._inner import inner
from ..slots import P_G, P_MASS, P_R0
from .layout import Y_DPHI, Y_DRHO, Y_PHI, Y_RHO
from .trig import sincos


@inner(error_model="numpy")
def rhs(sy, fz, t, y, dy):
    """Stance right-hand side in dimensionless time into dy; returns the leg force in N."""
    leg, p, vs = sy
    md, line = fz
    r0 = p[P_R0]
    rho = y[Y_RHO]
    phi = y[Y_PHI]
    drho = y[Y_DRHO]
    dphi = y[Y_DPHI]
    F = leg.rhs(p, vs, md, t, y, dy, line)
    gam = p[P_G] * r0 / (vs * vs)
    sin_phi, cos_phi = sincos(phi)
    dy[Y_RHO] = drho
    dy[Y_PHI] = dphi
    dy[Y_DRHO] = rho * dphi * dphi + F * r0 / (p[P_MASS] * vs * vs) - gam * cos_phi
    if leg.torque:  # a force across the leg (a hip torque), positive forwards
        T = leg.tangential(p, vs, y) * r0 / (p[P_MASS] * vs * vs)
        dy[Y_DPHI] = (-2.0 * drho * dphi + gam * sin_phi + T) / rho
    else:
        dy[Y_DPHI] = (-2.0 * drho * dphi + gam * sin_phi) / rho
    return F
