"""One touchdown-to-touchdown stride of the reference: the compiled stance, then closed-form
ballistic flight back to touchdown height."""

from __future__ import annotations

import math

import numba as nb

from .._inner import inner
from ..section import (
    BACKDROPPED,
    NUMERICAL,
    OK,
    R_BACKWARD_LIFTOFF,
    R_BACKWARD_TOUCHDOWN,
    R_NO_APEX,
    R_NONFINITE,
    STUMBLED,
)
from ..slots import P_G, P_GROUND, P_R0
from .layout import (
    N_OUT,
    O_APEX,
    O_DPHI_LO,
    O_DPHI_TD,
    O_DRHO_LO,
    O_DRHO_TD,
    O_PHI_LO,
    O_REASON,
    O_RHO_LO,
    O_T_FLIGHT,
    O_T_STANCE,
    O_VX,
    O_VY,
    W_Y0,
    Y_DPHI,
    Y_DRHO,
    Y_PHI,
    Y_RHO,
)
from .stance import stance


@inner(cache=True, error_model="numpy")
def touchdown_state(vx, vy, phi0, y):
    """Polar stance state at touchdown for a velocity (vx, vy) (units of v_s, vy < 0 down),
    the leg's own states zero (the leg's touchdown hook sets them)."""
    phi = -phi0
    y[Y_RHO] = 1.0
    y[Y_PHI] = phi
    # e_r = (sin phi, cos phi), e_phi = (cos phi, -sin phi)
    y[Y_DRHO] = vx * math.sin(phi) + vy * math.cos(phi)
    y[Y_DPHI] = vx * math.cos(phi) - vy * math.sin(phi)
    for i in range(4, y.shape[0]):
        y[i] = 0.0


#: the smallest normal float64: a dimensionless gravity below it has lost its precision
FLOAT_MIN_NORMAL = 2.2250738585072014e-308


@inner(cache=True, error_model="numpy")
def representable(p, vs, vx, vy):
    """Can the dimensionless stride hold this touchdown velocity (units of v_s)? Its square
    finite, and the dimensionless gravity g r0 / v_s^2 a normal float: at v_s > ~2e154 m/s
    it underflows to 0 and the flight never returns to touchdown height (inf, nan)."""
    gam = p[P_G] * p[P_R0] / (vs * vs)
    return math.isfinite(vx * vx + vy * vy) and FLOAT_MIN_NORMAL <= gam < math.inf


@nb.njit(inline="always")  # called with literal codes: no compiled copy per literal
def _fail(out, code, reason):
    out[O_REASON] = reason
    return code


@inner(cache=True, error_model="numpy")
def flight(p, vs, phi0, out):
    """Ballistic flight from the lift-off state in ``out`` to the next touchdown (closed form).

    Fills the next touchdown velocity out[O_VX], out[O_VY] (units of v_s), the flight time
    and the apex; returns OK, or a failure with its reason in out[O_REASON].
    """
    rho = out[O_RHO_LO]
    phi = out[O_PHI_LO]
    drho = out[O_DRHO_LO]
    dphi = out[O_DPHI_LO]
    ux = drho * math.sin(phi) + rho * dphi * math.cos(phi)
    uy = drho * math.cos(phi) - rho * dphi * math.sin(phi)
    if ux < 0.0:
        return _fail(out, BACKDROPPED, R_BACKWARD_LIFTOFF)
    gam = p[P_G] * p[P_R0] / (vs * vs)
    y_lo = rho * math.cos(phi)
    h_td = math.cos(phi0) + p[P_GROUND] / p[P_R0]  # touchdown height over the last ground
    disc = uy * uy + 2.0 * gam * (y_lo - h_td)
    if disc < 0.0 or (y_lo <= h_td and uy <= 0.0):
        # the apex stays at or below touchdown height (no flight phase): the leg can't be
        # placed ahead (a zero-length flight, touchdown at lift-off, is not running)
        return _fail(out, STUMBLED, R_NO_APEX)
    t_fl = (uy + math.sqrt(disc)) / gam
    out[O_T_FLIGHT] = t_fl
    out[O_APEX] = y_lo + (uy * uy / (2.0 * gam) if uy > 0.0 else 0.0)
    out[O_VX] = ux
    out[O_VY] = uy - gam * t_fl
    return OK


@inner(error_model="numpy")
def stride(leg, p, vs, gait, tol, out, traj, work):
    """One touchdown-to-touchdown stride of the leg ``leg`` (its compiled functions) from
    ``gait = (vx, vy, phi0)``: the touchdown velocity (units of v_s) and leg angle;
    ``tol = (rtol, atol)``.

    Returns an outcome code (OK or a failure, its reason in out[O_REASON]); the next
    touchdown velocity is in out[O_VX], out[O_VY] and the phase durations (dimensionless) in
    out[O_T_*].
    """
    vx, vy, phi0 = gait
    for i in range(N_OUT):
        out[i] = 0.0
    y0 = work[W_Y0]
    touchdown_state(vx, vy, phi0, y0)
    leg.touchdown(p, y0)
    out[O_DRHO_TD] = y0[Y_DRHO]
    out[O_DPHI_TD] = y0[Y_DPHI]
    if not representable(p, vs, vx, vy):
        return _fail(out, NUMERICAL, R_NONFINITE)
    if vx < 0.0:
        return _fail(out, BACKDROPPED, R_BACKWARD_TOUCHDOWN)
    code, t_st = stance(leg, p, vs, y0, tol, out, traj, work)
    out[O_T_STANCE] = t_st
    if code != OK:
        return code
    code = flight(p, vs, phi0, out)
    # a state beyond the floating-point range on the way (an overflow, a NaN)
    if code == OK and not (math.isfinite(out[O_VX]) and math.isfinite(out[O_VY])
                           and math.isfinite(out[O_T_FLIGHT]) and math.isfinite(t_st)):
        return _fail(out, NUMERICAL, R_NONFINITE)
    return code


@inner(error_model="numpy")
def return_map(leg, p, vs, state, tol, out, traj, work):
    """The return map of the leg ``leg`` at ``state = (v, delta, phi0)`` (m/s, rad below
    the horizontal, leg angle): (outcome code, v', delta'), NaN for a failed stride (its
    reason in out[O_REASON]); the stride's results in ``out`` as :func:`stride` leaves them.
    One compiled call, so a root search or a sweep pays the Python boundary once a stride."""
    v, delta, phi0 = state
    u = v / vs
    code = stride(leg, p, vs, (u * math.cos(delta), -u * math.sin(delta), phi0), tol, out,
                  traj, work)
    if code != OK:
        return code, math.nan, math.nan
    return code, math.hypot(out[O_VX], out[O_VY]) * vs, math.atan2(-out[O_VY], out[O_VX])
