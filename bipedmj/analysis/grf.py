"""Ground-reaction forces over a stance: what the ground pushes on the runner with, the
number a biomechanist compares with force-plate recordings.

The leg is massless, so the ground's force on the foot is the leg's force on the body: its
compressive axial force F along the leg (foot to body), plus a force across the leg where
the leg has one (a hip torque tau: tau / r, positive forwards). With the leg at angle phi
(the body ahead of the foot by r sin phi):

    GRF_x = F sin(phi) + T cos(phi),    GRF_z = F cos(phi) - T sin(phi)

sampled on the reference's stance solution (its accepted steps and the four Gauss-Legendre
nodes of each on the step's 7th-order dense output, interpolated by cubic Hermite
polynomials; a leg with states of its own by a monotone interpolation of the force at those
rows), in N and in body weights (BW = m g). Touchdown force (the jump from zero at the
instant of touchdown) and peak are the quantities a runner's leg must bear.

The MuJoCo engine's GRF (:func:`engine_stance_grf`) is sampled at its steps, from the
body's and the pinned foot's positions and the leg's force law at each step's state (the
recorded force at the touchdown row is the flight's zero; the law gives the jump), its
impulse by Simpson's rule on the steps: the balance holds to the engine's integration
accuracy (measured 5e-10 SLIP, 2e-8 segmented, 2e-10 damped, 2e-6 muscle, of m v).

The impulse is not integrated on the samples but by each step's Gauss-Legendre rule on its
nodes, where the state is the integrator's own (exact to degree 7 per step): so the balance
impulse = momentum change holds to the integration's tolerance (~1e-11), not to an
interpolation's (~1e-6).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import legs
from ..errors import InputError
from ..params import ModelParams, check_gait
from .stance import stance_samples

#: the stance solution's tolerance: tighter than the maps' so that the steps the samples are
#: interpolated between are short (the SLIP's stance: about 30 steps, not 9), which keeps
#: the interpolation's error (momentum balance, symmetry) near 1e-7
RTOL = 1e-13


@dataclass(frozen=True)
class StanceGRF:
    """The ground-reaction force over one stance (arrays sampled at ``t``)."""

    t: np.ndarray          #: time from touchdown (s), from 0 to the stance time
    fx: np.ndarray         #: horizontal GRF (N), positive forwards
    fz: np.ndarray         #: vertical GRF (N)
    weight: float          #: body weight m g (N)
    v_td: tuple[float, float]   #: the body's velocity at touchdown (m/s)
    v_lo: tuple[float, float]   #: the body's velocity at lift-off (m/s)
    #: the GRF (N; horizontal, vertical) at the Gauss nodes of the stance's steps, and the
    #: nodes' quadrature weights (s): the impulse's integration rule
    nodes: tuple[np.ndarray, np.ndarray, np.ndarray] | None = None

    @property
    def fx_bw(self) -> np.ndarray:
        return self.fx / self.weight

    @property
    def fz_bw(self) -> np.ndarray:
        return self.fz / self.weight

    @property
    def stance_time(self) -> float:
        return float(self.t[-1])

    @property
    def touchdown_bw(self) -> float:
        """The vertical GRF at the instant of touchdown (BW): the jump from zero."""
        return float(self.fz_bw[0])

    @property
    def peak_bw(self) -> float:
        """The largest vertical GRF (BW)."""
        return float(np.max(self.fz_bw))

    @property
    def t_peak(self) -> float:
        """When the vertical GRF peaks (s from touchdown)."""
        return float(self.t[int(np.argmax(self.fz))])

    def impulse(self) -> tuple[float, float]:
        """The GRF's impulse over the stance (N s), horizontal and vertical: the steps'
        Gauss-Legendre rules on their nodes (without nodes: Simpson's rule on the
        samples)."""
        if self.nodes is None:
            from scipy.integrate import simpson

            return float(simpson(self.fx, x=self.t)), float(simpson(self.fz, x=self.t))
        fx, fz, w = self.nodes
        return float(np.dot(w, fx)), float(np.dot(w, fz))


def stance_grf(params: ModelParams, v: float, delta: float, phi0: float, *,
               n: int = 401) -> StanceGRF:
    """The GRF over the stance that starts from the touchdown state (v m/s, delta rad below
    the horizontal) at leg angle phi0 (rad), at ``n`` evenly spaced instants from touchdown
    to lift-off, both included (the reference engine)."""
    from ..reference.map import ReferenceMap

    check_gait(v, phi0, delta)
    if not (isinstance(n, int) and n >= 3):
        raise InputError(f"n must be an integer >= 3, got {n!r}")
    leg = legs.of(params)
    rmap = ReferenceMap(params, phi0, v_scale=v, rtol=RTOL)
    stride, rows = rmap.stance_trajectory(v, delta)
    if stride.liftoff is None or stride.t_stance <= 0.0:
        raise InputError(f"the stance from v = {v:g} m/s, delta = {math.degrees(delta):g} deg "
                         f"does not lift off ({stride.outcome.name})")
    t = np.linspace(0.0, stride.t_stance, n)
    fx, fz = _grf(leg, params, *stance_samples(params, rows, np.minimum(t, rows[-1, 0]), v))
    lo = stride.liftoff
    v_lo = (v * (lo.drho * math.sin(lo.phi) + lo.rho * lo.dphi * math.cos(lo.phi)),
            v * (lo.drho * math.cos(lo.phi) - lo.rho * lo.dphi * math.sin(lo.phi)))
    return StanceGRF(t, fx, fz, params.mass * params.gravity,
                     (v * math.cos(delta), -v * math.sin(delta)), v_lo,
                     _gauss_nodes(leg, params, rows, v))


def engine_stance_grf(params: ModelParams, v: float, delta: float, phi0: float,
                      **engine_options) -> StanceGRF:
    """The GRF over the MuJoCo engine's stance from the touchdown state (v m/s, delta rad)
    at leg angle phi0, at the engine's steps (engine_options: MujocoMap's settings, terrain,
    floor)."""
    from ..engine.layout import STANCE, T_LAM, T_PHASE, T_PINX, T_PINZ, T_T, T_VX, T_VZ, T_X, T_Z
    from ..maps import make_map

    check_gait(v, phi0, delta)
    leg = legs.of(params)
    record = make_map(params, phi0, engine="mujoco", v_scale=v, **engine_options).record(v, delta)
    stride = record.strides[0]
    if stride.liftoff is None or stride.t_stance <= 0.0:
        raise InputError(f"the stance from v = {v:g} m/s, delta = {math.degrees(delta):g} deg "
                         f"does not lift off ({stride.outcome.name})")
    s = record.rows[record.rows[:, T_PHASE] == STANCE]
    s = s[s[:, T_T] <= stride.t_stance]  # the first stance
    dx, dz = s[:, T_X] - s[:, T_PINX], s[:, T_Z] - s[:, T_PINZ]
    r, phi = np.hypot(dx, dz), np.arctan2(dx, dz)
    rdot = (dx * s[:, T_VX] + dz * s[:, T_VZ]) / r
    force = np.array([leg.force(params, ri, li, rdot=di) for ri, li, di in zip(r, s[:, T_LAM], rdot)])
    if leg.has_states:
        force = np.maximum(force, 0.0)
    fx, fz = _grf(leg, params, r, phi, force)
    return StanceGRF(s[:, T_T] - s[0, T_T], fx, fz, params.mass * params.gravity,
                     (float(s[0, T_VX]), float(s[0, T_VZ])), (float(s[-1, T_VX]), float(s[-1, T_VZ])))


def _grf(leg, params, r, phi, force):
    """(GRF_x, GRF_z) in N from the leg's length, angle and axial force."""
    cross = np.zeros(len(r)) if leg.cross_force is None else np.array(
        [leg.cross_force(params, ri) for ri in r])
    return (force * np.sin(phi) + cross * np.cos(phi),
            force * np.cos(phi) - cross * np.sin(phi))


def _gauss_nodes(leg, params, rows, v):
    """The GRF at the Gauss nodes of each step of the stance rows (touchdown, then four
    nodes and the end of each step) and the nodes' weights (s)."""
    from ..reference.stance import GAUSS_W
    from .stance import leg_forces

    if (len(rows) - 1) % 5:
        raise RuntimeError(f"{len(rows)} stance rows: not touchdown + 5 per step")
    ends = rows[0::5, 0]
    inner = np.delete(rows, np.s_[0::5], axis=0)
    weights = (np.diff(ends)[:, None] * GAUSS_W[None, :]).ravel()
    r0 = params.touchdown_length
    r = inner[:, 1] * r0
    force = leg_forces(params, r, inner[:, 6], inner[:, 3] * v)
    if leg.has_states:  # as the samples: a muscle's force at its floor, not below
        force = np.maximum(force, 0.0)
    fx, fz = _grf(leg, params, r, inner[:, 2], force)
    return fx, fz, weights
