"""Touchdown/lift-off symmetry of a stance phase: the paper's "sufficient condition".

Sect. 3 of the paper states that "the sufficient condition for stable period-1 orbits is
symmetry between touch down and lift off concerning the leg angle phi": phi_TD = -phi0,
phi_LO = phi0, rho(phi0) = rho(-phi0), rho'(phi0) = -rho'(-phi0), phi'(phi0) = phi'(-phi0).
This module measures each condition's residual on one stride, in the dimensionless polar
coordinates of the stance equations (lengths in r0, the touchdown leg length; speeds in the
map's speed scale v_s; time in r0 / v_s). The leg angle phi is measured from the vertical,
positive forwards; touchdown is at phi = -phi0 and rho = 1 by construction of the section
(:mod:`bipedmj.reference.stride`), so the first condition holds identically and the residuals
are

* ``phi``:  phi_LO - phi0 (rad),
* ``rho``:  rho_LO - rho_TD = rho_LO - 1,
* ``drho``: rho'_LO + rho'_TD,
* ``dphi``: phi'_LO - phi'_TD.

A stance mirror-symmetric about mid-stance has all four zero. For a conservative,
time-reversible stance (the SLIP, the passive segmented leg) every period-1 orbit lifts off
at rest length, so the conditions are what periodicity itself imposes; they say nothing of
stability. The verdict ``symmetric`` compares the largest residual with a tolerance that the
caller gives or that follows from the integration tolerance (:data:`TOL_PER_RTOL`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ..errors import InputError
from ..maps import make_map
from ..params import ModelParams, check_gait
from ..section import Stride

#: default tolerance of the verdict per unit of the integrator's relative tolerance. Measured:
#: the residuals of every fixed point of the passive legs at 5 m/s (phi0 18-34 deg, stable and
#: unstable) are <= 2e-12 at rtol = 1e-12, i.e. a few rtol; 1e3 rtol leaves room for the
#: fixed point's own error (its delta is known to ~rtol / |1 - lambda|)
TOL_PER_RTOL = 1e3
#: the integrator tolerance :func:`orbit_symmetry` uses by default (that of the fixed-point
#: refinement, bipedmj.analysis.fixed_points.FD_RTOL)
ORBIT_RTOL = 1e-12

#: the residuals' names, in the order of :attr:`StanceSymmetry.residuals`
CONDITIONS = ("phi", "rho", "drho", "dphi")


@dataclass(frozen=True)
class StanceSymmetry:
    """Residuals of the touchdown/lift-off symmetry conditions of one stance (dimensionless)."""

    phi: float        #: phi_LO - phi0 (rad; touchdown is at -phi0)
    rho: float        #: rho_LO - rho_TD (units of r0; rho_TD = 1)
    drho: float       #: rho'_LO + rho'_TD (units of v_s)
    dphi: float       #: phi'_LO - phi'_TD (units of v_s / r0)
    tol: float        #: the verdict's tolerance on the largest |residual|
    symmetric: bool   #: every |residual| <= tol

    @property
    def residuals(self) -> tuple[float, float, float, float]:
        """(phi, rho, drho, dphi), the order of :data:`CONDITIONS`."""
        return (self.phi, self.rho, self.drho, self.dphi)

    @property
    def max_residual(self) -> float:
        return max(abs(r) for r in self.residuals)


def default_tol(rtol: float) -> float:
    """The verdict's tolerance for a stride integrated at relative tolerance ``rtol``."""
    return TOL_PER_RTOL * rtol


def stride_symmetry(stride: Stride, phi0: float, *, tol: float) -> StanceSymmetry:
    """The symmetry residuals of ``stride``'s stance at leg angle ``phi0`` (rad).

    The stride must have lifted off (a stride that failed after lift-off, e.g. in flight, has
    a stance and is accepted). Its touchdown and lift-off rates are in the speed scale of the
    map that took it (``v_scale``), so residuals of two maps compare only at equal scales.
    """
    if stride.liftoff is None:
        raise InputError(f"the stride never lifted off ({stride.outcome.name}, "
                         f"{stride.reason.name}): its stance has no lift-off to compare")
    if not (isinstance(tol, (int, float)) and tol > 0 and math.isfinite(tol)):
        raise InputError(f"tol must be a positive finite number, got {tol!r}")
    lo = stride.liftoff
    res = (float(lo.phi) - phi0, float(lo.rho) - 1.0,
           float(lo.drho) + float(stride.touchdown_drho),
           float(lo.dphi) - float(stride.touchdown_dphi))
    # a non-finite residual is not symmetric (nan <= tol is False)
    return StanceSymmetry(*res, tol=float(tol), symmetric=all(abs(r) <= tol for r in res))


def orbit_symmetry(params: ModelParams, phi0: float, v: float, delta: float, *,
                   engine: str = "reference", rtol: float = ORBIT_RTOL,
                   tol: float | None = None, **engine_options) -> StanceSymmetry:
    """The symmetry residuals of the stride from the touchdown state (v [m/s], delta [rad])
    at leg angle phi0 (rad): for a fixed point, of its periodic orbit.

    The map's speed scale is ``v`` (the touchdown speed is 1 in the stance's units). The
    reference engine integrates at ``rtol`` and ``tol`` defaults to :func:`default_tol`; any
    other engine has no such tolerance, so ``tol`` must be given.
    """
    check_gait(v, phi0, delta)
    if engine == "reference":
        rmap = make_map(params, phi0, v_scale=v, rtol=rtol, **engine_options)
        tol = default_tol(rtol) if tol is None else tol
    else:
        if tol is None:
            raise InputError(f"the {engine} engine has no integration tolerance to derive the "
                             f"verdict's from: give tol")
        rmap = make_map(params, phi0, engine=engine, v_scale=v, **engine_options)
    return stride_symmetry(rmap.step(v, delta), phi0, tol=tol)
