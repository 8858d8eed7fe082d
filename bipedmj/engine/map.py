"""MuJoCo engine: the three running models as MuJoCo models, with the same return map.

Model (``models/scene_slip.xml``, ``models/scene_segmented.xml``): the body mass is a point
mass on two slide joints (x, z); the leg hangs on a hip hinge, as a slider (SLIP) or as a
thigh and a shank on a knee hinge (two-segment leg), with the foot sphere at its end. The
geometry and masses come from the parameter dataclasses (:func:`build_model`).

Forces. The leg force comes from the pure force laws of :mod:`bipedmj.legs` /
:mod:`bipedmj.muscle` evaluated by a compiled control callback (:mod:`._engine_callback`)
and applied as the generalized force of the leg joint (slider force, or knee torque
F * dr/dpsi). Nothing else acts on the leg joints.

Why the leg cannot disturb the body. The leg bodies between hip and foot are (nearly)
massless, and the leg joints give the foot two free planar degrees of freedom relative to
the body. So any force on the foot -- contact, pin, the foot's gravity and inertia -- reaches
the body only through the leg joints, whose only load is the force law. The body therefore
moves exactly as the paper's point mass on a massless leg whatever the foot mass is; the
foot mass (1e-3 of the body) only sets how hard the stance pin must work.

Phases.
* Flight: after every step the leg joints are placed kinematically at the touchdown pose
  (leg angle phi0, leg length r0 / knee at its touchdown angle) with zero joint velocity, so
  the foot moves with the body. Positions are written, no force is applied: the leg
  exchanges no momentum with the body (no PD controller kicking a tiny inertia).
* Touchdown: the foot's contact with the ground in MuJoCo's contact list (``d.ncon``; the
  foot is the only colliding geom). The detector is re-armed only after the foot has been
  out of contact once: right after lift-off the foot, placed at phi0, still touches or is
  under the ground. The instant is located inside the step by the ballistic flight of the
  body back to the touchdown height r0 cos phi0 (state, time and contact point).
* Stance: the foot is pinned at the touchdown point by a ``connect`` equality constraint
  (the paper's fixed pivot; no slip, no sinking: a soft contact alone would let a light
  foot sink and slide since its impedance scales with the effective mass). The leg joint
  velocities are set at touchdown so the foot is at rest (no impact).
* Lift-off: the leg force vanishes -- the same event function as the reference
  (``reference._liftoff_g``: compression for the passive legs; SE strain or full knee
  extension for the muscle). The pin is released; flight placement resumes.

Integration: MuJoCo's semi-implicit Euler (first order; symplectic for the conservative
legs, so no energy drift). The muscle states (activation, CE length) are advanced by the
engine after every MuJoCo step with the same timestep, explicitly, from the force-equilibrium
CE velocity and the delayed force; the delay line stores the MTC force at every step (a
uniform grid since touchdown) and is read by linear interpolation; the feedback counts only
for t - delay >= t_touchdown. At touchdown the muscle is in isometric equilibrium at
act = stim0 (``reference.pack_params``: P_LCE_TD), as in the reference.
"""

from __future__ import annotations

import contextlib
import importlib.resources
import math
from dataclasses import dataclass

import mujoco
import numba as nb
import numpy as np

from ..laws import packed as _ref
from ..laws.legs import knee_angle, knee_lever
from ..laws.muscle import ce_velocity_of_state, mtc_length, se_force, stimulation
from ..params import ModelParams, MuscleParams, SegmentedParams, SlipParams, check_gait
from ..section import MAX_STANCE_TIME, LiftoffState, Outcome, Reason, Stride
from .callback import (
    FLIGHT,
    N_STATE,
    S_ACT,
    S_FORCE,
    S_LCE,
    S_MODEL,
    S_NHIST,
    S_PEN,
    S_PHASE,
    S_PIN_X,
    S_PIN_Z,
    S_QADR,
    S_SLIP,
    S_T_TD,
    STANCE,
    compiled_callback,
    control_callback,
    generalized_force,
    point_context,
)

#: default timestep (s): the largest that meets the validation tolerances of
#: tests/test_engine.py for all three models (semi-implicit Euler is first order)
DEFAULT_TIMESTEP = 1e-5
#: foot sphere radius (m); the floor is lowered by it so the foot point touches at z = 0
FOOT_RADIUS = 0.02
#: mass (kg) MuJoCo needs on each leg body that the paper has massless (see the XML)
LEG_BODY_MASS = 1e-6

_SCENES = {"slip": "scene_slip.xml", "segmented": "scene_segmented.xml",
           "muscle": "scene_segmented.xml"}


@contextlib.contextmanager
def model_file(name: str):
    """Filesystem path of a packaged model file (found with importlib.resources)."""
    ref = importlib.resources.files("bipedmj") / "models" / name
    with importlib.resources.as_file(ref) as path:
        yield path


def touchdown_knee_angle(params: ModelParams) -> float:
    if isinstance(params, SegmentedParams):
        return params.knee_rest_angle
    if isinstance(params, MuscleParams):
        return params.touchdown_knee_angle
    return math.pi


def build_model(params: ModelParams, *, timestep: float = DEFAULT_TIMESTEP) -> mujoco.MjModel:
    """Compile the model of ``params`` with its geometry, masses and timestep set from them."""
    if not 0.0 < timestep <= 1e-3:
        raise ValueError(f"timestep must lie in (0, 1e-3] s, got {timestep!r}")
    with model_file(_SCENES[params.model]) as path:
        spec = mujoco.MjSpec.from_file(str(path))
    spec.option.timestep = timestep
    spec.option.gravity = [0.0, 0.0, -params.gravity]
    # the hip-axis leg body's mass moves with the body: count it in the body mass
    spec.body("body").mass = params.mass - LEG_BODY_MASS
    spec.geom("foot").size = [FOOT_RADIUS, 0.0, 0.0]
    spec.geom("floor").pos = [0.0, 0.0, -FOOT_RADIUS]
    # the pin's time constant: two timesteps, the stiffest MuJoCo integrates stably
    spec.equality("pin").solref = [2.0 * timestep, 1.0]
    if isinstance(params, SlipParams):
        r0 = params.leg_length
        spec.body("foot").pos = [0.0, 0.0, -r0]
        spec.joint("leg_length").ref = r0
        spec.geom("leg_geom").fromto = [0.0, 0.0, 0.0, 0.0, 0.0, -r0]
    else:
        s = params.segment_length
        spec.body("shank").pos = [0.0, 0.0, -s]
        spec.body("shank").ipos = [0.0, 0.0, -s]
        spec.body("foot").pos = [0.0, 0.0, -s]
        spec.geom("thigh_geom").fromto = [0.0, 0.0, 0.0, 0.0, 0.0, -s]
        spec.geom("shank_geom").fromto = [0.0, 0.0, 0.0, 0.0, 0.0, -s]
    return spec.compile()


# ---------------------------------------------------------------------------------------
# Per-step kernels (compiled; they read and write MjData arrays in place)

@nb.njit(cache=True)
def _leg_polar(p, st, qpos):
    """(r, leg angle theta) from the leg joints; theta > 0 puts the foot ahead of the body."""
    if int(st[S_MODEL]) == _ref.SLIP:
        return qpos[3], qpos[2]
    psi = qpos[3]
    return 2.0 * p[_ref.P_S] * math.sin(0.5 * psi), qpos[2] - 0.5 * (math.pi - psi)


@nb.njit(cache=True)
def _set_leg(p, st, qpos, r, theta):
    """Leg joints for leg length r and leg angle theta (inverse of _leg_polar)."""
    if int(st[S_MODEL]) == _ref.SLIP:
        qpos[2] = theta
        qpos[3] = r
    else:
        psi = knee_angle(r, p[_ref.P_S])
        qpos[3] = psi
        qpos[2] = theta + 0.5 * (math.pi - psi)


@nb.njit(cache=True)
def _liftoff_g(p, st, qpos):
    """The reference's lift-off event function at the current leg state."""
    r, _ = _leg_polar(p, st, qpos)
    return _ref.liftoff_event(int(st[S_MODEL]), p, r, st[S_LCE])


@nb.njit(cache=True)
def _muscle_advance(p, st, qpos, hist, dt):
    """One explicit step of activation and CE length; appends the MTC force to the delay line."""
    l_opt = p[_ref.P_LOPT]
    l_ce = st[S_LCE]
    act = st[S_ACT]
    l_mtc = mtc_length(qpos[3], p[_ref.P_LREF], p[_ref.P_D], p[_ref.P_PSIREF])
    v_ce = ce_velocity_of_state(l_mtc, l_ce, act, p[_ref.P_LSLACK], p[_ref.P_EPSREF], l_opt,
                                p[_ref.P_FLW], p[_ref.P_FLC], p[_ref.P_VMAX], p[_ref.P_FVK],
                                p[_ref.P_FVN], p[_ref.P_REG], p[_ref.P_AFLOOR])
    # delayed force at the start of this step: samples k = 0..n-1 at t_td + k dt
    n = int(st[S_NHIST])
    x = (n - 1) - p[_ref.P_DELAY] / dt  # fractional sample index of t - delay
    f_del = 0.0
    if x >= -1e-9:
        if x < 0.0:
            x = 0.0
        cap = hist.shape[0]
        i = int(math.floor(x))
        w = x - i
        a = hist[i % cap]
        b = hist[(i + 1) % cap] if i + 1 < n else a
        f_del = (1.0 - w) * a + w * b
    stim = stimulation(f_del, p[_ref.P_STIM0], p[_ref.P_GAIN])
    st[S_LCE] = l_ce + dt * v_ce
    st[S_ACT] = act + dt * (stim - act) / p[_ref.P_TACT]
    # the MTC force after the step, the next delay-line sample
    hist[n % hist.shape[0]] = se_force(l_mtc - st[S_LCE], p[_ref.P_LSLACK], p[_ref.P_EPSREF])
    st[S_NHIST] = n + 1


#: post-step event codes
EV_NONE, EV_LIFTOFF, EV_STUMBLED, EV_BACKDROPPED, EV_COLLAPSE = 0, 1, 2, 3, 4


@nb.njit(cache=True)
def _post_step(p, st, qpos, qvel, foot_xpos, hist, dt, phi0, psi_td):
    """Bookkeeping after one MuJoCo step: flight placement, stance checks, muscle states."""
    if st[S_PHASE] == FLIGHT:
        _set_leg(p, st, qpos, p[_ref.P_R0], phi0)
        if int(st[S_MODEL]) != _ref.SLIP:
            qpos[3] = psi_td
            qpos[2] = phi0 + 0.5 * (math.pi - psi_td)
        qvel[2] = 0.0
        qvel[3] = 0.0
        return EV_NONE  # the flight loop itself checks for the ground and for touchdown
    # stance: foot_xpos is the foot position of the state the step started from
    slip = abs(foot_xpos[0] - st[S_PIN_X])
    pen = st[S_PIN_Z] - foot_xpos[2]
    if slip > st[S_SLIP]:
        st[S_SLIP] = slip
    if pen > st[S_PEN]:
        st[S_PEN] = pen
    st[S_FORCE] = generalized_force(p, st, qpos)
    if int(st[S_MODEL]) == _ref.MUSCLE:
        _muscle_advance(p, st, qpos, hist, dt)
    if _liftoff_g(p, st, qpos) <= 0.0:
        return EV_LIFTOFF
    dx = qpos[0] - st[S_PIN_X]
    dz = qpos[1] - st[S_PIN_Z]
    if dz <= 0.0 or dx * dx + dz * dz <= 1e-12:
        return EV_STUMBLED
    # phi' < 0 (polar angle from the vertical, positive forwards): the mass moves back
    # (a relative tolerance keeps vertical hopping, phi' = 0 up to rounding, classified OK)
    if qvel[0] * dz - qvel[1] * dx < -1e-12 * (abs(qvel[0]) + abs(qvel[1])):
        return EV_BACKDROPPED
    return EV_NONE


# ---------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Trajectory:
    """Sampled trajectory of one or more strides (SI; angles in rad)."""

    time: np.ndarray        #: s
    x: np.ndarray           #: body x (m)
    z: np.ndarray           #: body height above the ground (m)
    leg_angle: np.ndarray   #: leg axis angle to the vertical, positive with the foot ahead
    leg_length: np.ndarray  #: hip-foot distance (m)
    knee_angle: np.ndarray  #: knee angle psi (rad); pi for the SLIP
    phase: np.ndarray       #: 1 in stance, 0 in flight
    leg_force: np.ndarray   #: axial leg force (N)
    foot_contact: np.ndarray  #: number of contacts in MuJoCo's list at the sample
    strides: tuple[Stride, ...]


class MujocoMap:
    """The return map P(v, delta) simulated with MuJoCo (ReturnMap protocol)."""

    engine = "mujoco"

    def __init__(self, params: ModelParams, phi0: float, *, timestep: float = DEFAULT_TIMESTEP,
                 v_scale: float = 5.0) -> None:
        check_gait(v_scale, phi0)
        self.params = params
        self.phi0 = float(phi0)
        self.timestep = float(timestep)
        self.v_scale = float(v_scale)
        self.code, self.p = _ref.pack_params(params)
        self.model = build_model(params, timestep=timestep)
        self.data = mujoco.MjData(self.model)
        self.psi_td = touchdown_knee_angle(params)
        self.st = np.zeros(N_STATE)
        self.st[S_MODEL] = self.code
        self.st[S_QADR] = 3  # qpos address of the driven leg joint (slider or knee)
        m = self.model
        self._foot = m.body("foot").id
        self._pin = m.equality("pin").id
        self._floor = m.geom("floor").id
        self._foot_geom = m.geom("foot").id
        ndelay = int(math.ceil(params.delay / timestep)) + 4 if self.code == _ref.MUSCLE else 1
        self.hist = np.zeros(ndelay)
        self._callback = compiled_callback()
        self.warnings = 0

    def with_timestep(self, timestep: float) -> MujocoMap:
        return MujocoMap(self.params, self.phi0, timestep=timestep, v_scale=self.v_scale)

    # -- phases ---------------------------------------------------------------------------
    def _begin_stance(self, x: float, vx: float, vz: float, t: float) -> None:
        """Touchdown at body x (height r0 cos phi0) with velocity (vx, vz): pin the foot."""
        m, d, p, st = self.model, self.data, self.p, self.st
        r0 = p[_ref.P_R0]
        d.qpos[0] = x
        d.qpos[1] = r0 * math.cos(self.phi0)
        d.qvel[0] = vx
        d.qvel[1] = vz
        _set_leg(p, st, d.qpos, r0, self.phi0)
        if self.code != _ref.SLIP:
            d.qpos[3] = self.psi_td
            d.qpos[2] = self.phi0 + 0.5 * (math.pi - self.psi_td)
        d.time = t
        pin = (x + r0 * math.sin(self.phi0), 0.0)
        m.eq_data[self._pin, 3:6] = (pin[0], 0.0, pin[1])
        d.eq_active[self._pin] = 1
        st[S_PIN_X], st[S_PIN_Z] = pin
        # leg joint velocities that hold the foot at rest: J_leg qd_leg = -v_body
        d.qvel[2:4] = 0.0
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        jac = np.zeros((3, m.nv))
        mujoco.mj_jacBody(m, d, jac, None, self._foot)
        J = jac[[0, 2]]
        d.qvel[2:4] = np.linalg.solve(J[:, 2:4], -(J[:, 0:2] @ d.qvel[0:2]))
        st[S_PHASE] = STANCE
        st[S_SLIP] = 0.0
        st[S_PEN] = 0.0
        st[S_T_TD] = t
        if self.code == _ref.MUSCLE:
            st[S_LCE] = p[_ref.P_LCE_TD] * p[_ref.P_LOPT]
            st[S_ACT] = p[_ref.P_STIM0]
            l_mtc = mtc_length(self.psi_td, p[_ref.P_LREF], p[_ref.P_D], p[_ref.P_PSIREF])
            self.hist[0] = se_force(l_mtc - st[S_LCE], p[_ref.P_LSLACK], p[_ref.P_EPSREF])
            st[S_NHIST] = 1
        st[S_FORCE] = generalized_force(p, st, d.qpos)
        mujoco.mj_forward(m, d)

    def _end_stance(self) -> None:
        self.data.eq_active[self._pin] = 0
        self.st[S_PHASE] = FLIGHT

    def _axial_force(self) -> float:
        """Axial leg force (N) from the generalized force of the driven joint."""
        if self.st[S_PHASE] != STANCE:
            return 0.0
        if self.code == _ref.SLIP:
            return float(self.st[S_FORCE])
        r, _ = _leg_polar(self.p, self.st, self.data.qpos)
        lever = knee_lever(r, self.p[_ref.P_S])
        return float(self.st[S_FORCE] / lever) if lever > 0 else 0.0

    # -- one or more strides ----------------------------------------------------------------
    def _run(self, v: float, delta: float, strides: int, sample_every: int = 0):
        m, d, p, st = self.model, self.data, self.p, self.st
        mujoco.mj_resetData(m, d)
        d.eq_active[self._pin] = 0
        st[S_PHASE] = FLIGHT
        self.hist[:] = 0.0
        dt = self.timestep
        g = self.params.gravity
        r0 = p[_ref.P_R0]
        h_td = r0 * math.cos(self.phi0)
        vs = self.v_scale
        tscale = r0 / vs
        qpos, qvel = d.qpos, d.qvel
        xpos = d.xpos
        foot = self._foot
        hist = self.hist
        phi0, psi_td = self.phi0, self.psi_td
        samples: list[tuple] = []
        result: list[Stride] = []
        vx, vz = v * math.cos(delta), -v * math.sin(delta)
        t = 0.0
        point_context(qpos, d.ctrl, p, st)
        with control_callback(self._callback):
            for _ in range(strides):
                stride = self._one_stride(vx, vz, t, dt, g, h_td, vs, tscale, qpos, qvel,
                                          xpos, foot, hist, phi0, psi_td, sample_every, samples)
                result.append(stride[0])
                if stride[0].outcome is not Outcome.OK:
                    break
                vx, vz, t = stride[1], stride[2], stride[3]
        self.warnings = int(sum(w.number for w in d.warning))
        return result, samples

    def _one_stride(self, vx, vz, t, dt, g, h_td, vs, tscale, qpos, qvel, xpos, foot, hist,
                    phi0, psi_td, sample_every, samples):
        m, d, p, st = self.model, self.data, self.p, self.st
        r0 = p[_ref.P_R0]
        td_drho = (vx * math.sin(-phi0) + vz * math.cos(-phi0)) / vs
        td_dphi = (vx * math.cos(-phi0) - vz * math.sin(-phi0)) / vs / 1.0

        def fail(outcome, reason, t_stance=0.0, t_flight=0.0, lo=None, peak=0.0, rmin=r0,
                 apex=0.0):
            return (Stride(outcome, math.nan, math.nan, t_stance, t_flight, lo, td_drho, td_dphi,
                           peak, rmin, apex, reason), 0.0, 0.0, t)

        if vx < 0.0:
            return fail(Outcome.BACKDROPPED, Reason.BACKWARD_TOUCHDOWN)
        self._begin_stance(qpos[0], vx, vz, t)
        t_td = t
        peak, rmin = 0.0, r0
        n_max = int(MAX_STANCE_TIME / dt)
        mj_step = mujoco.mj_step
        k = 0
        ev = EV_NONE
        while True:
            mj_step(m, d)
            ev = _post_step(p, st, qpos, qvel, xpos[foot], hist, dt, phi0, psi_td)
            k += 1
            F = self._axial_force()
            if F > peak:
                peak = F
            r, _ = _leg_polar(p, st, qpos)
            if r < rmin:
                rmin = r
            if sample_every and k % sample_every == 0:
                samples.append(self._sample(F))
            if ev != EV_NONE:
                break
            if k >= n_max:
                ev = EV_COLLAPSE
                break
        t_lo = float(d.time)
        t_stance = t_lo - t_td
        self.last_slip = float(st[S_SLIP])
        self.last_penetration = float(st[S_PEN])
        dx, dz = qpos[0] - st[S_PIN_X], qpos[1] - st[S_PIN_Z]
        rho = math.hypot(dx, dz)
        phi = math.atan2(dx, dz)
        er = (dx / rho, dz / rho)
        ep = (dz / rho, -dx / rho)
        lo = LiftoffState(rho / r0, phi, (qvel[0] * er[0] + qvel[1] * er[1]) / vs,
                          (qvel[0] * ep[0] + qvel[1] * ep[1]) / rho * tscale)
        self._end_stance()
        if ev == EV_STUMBLED or ev == EV_COLLAPSE:
            return fail(Outcome.STUMBLED, Reason.GROUND if ev == EV_STUMBLED else Reason.COLLAPSE,
                        t_stance, lo=lo, peak=peak, rmin=rmin)
        if ev == EV_BACKDROPPED or qvel[0] < 0.0:
            return fail(Outcome.BACKDROPPED, Reason.MOVED_BACK if ev == EV_BACKDROPPED
                        else Reason.BACKWARD_LIFTOFF, t_stance, lo=lo, peak=peak, rmin=rmin)
        # flight: re-arm the touchdown detector only once the foot has left the ground
        armed = False
        apex = float(qpos[1])
        n_max = k + int(MAX_STANCE_TIME / dt)
        while True:
            # place the leg before the step so the contact list refers to the flight pose
            _post_step(p, st, qpos, qvel, xpos[foot], hist, dt, phi0, psi_td)
            mj_step(m, d)
            k += 1
            if qpos[1] > apex:
                apex = float(qpos[1])
            if sample_every and k % sample_every == 0:
                samples.append(self._sample(0.0))
            ncon = d.ncon
            if not armed:
                if ncon == 0:
                    armed = True
                elif qvel[1] < 0.0:
                    # descending with the foot still in the ground: it can't be placed
                    return fail(Outcome.STUMBLED, Reason.NO_APEX, t_stance, lo=lo, peak=peak,
                                rmin=rmin, apex=apex)
                continue
            if ncon > 0 and self._foot_touches():
                break
            if qpos[1] <= 0.0 or k >= n_max:
                return fail(Outcome.STUMBLED, Reason.NO_APEX, t_stance, lo=lo, peak=peak,
                            rmin=rmin, apex=apex)
        # locate the crossing of the touchdown height inside the step (ballistic backwards)
        z, w = float(qpos[1]), float(qvel[1])
        disc = w * w + 2.0 * g * (z - h_td)
        tau = (-w - math.sqrt(max(disc, 0.0))) / g if w < 0.0 else 0.0
        tau = min(max(tau, 0.0), 2.0 * dt)
        vx1, vz1 = float(qvel[0]), w + g * tau
        x1 = float(qpos[0]) - vx1 * tau
        t1 = float(d.time) - tau
        qpos[0] = x1
        stride = Stride(Outcome.OK, math.hypot(vx1, vz1), math.atan2(-vz1, vx1), t_stance,
                        t1 - t_lo, lo, td_drho, td_dphi, peak, rmin, apex)
        return stride, vx1, vz1, t1

    def _foot_touches(self) -> bool:
        d = self.data
        for i in range(d.ncon):
            c = d.contact[i]
            if {int(c.geom[0]), int(c.geom[1])} == {self._foot_geom, self._floor}:
                return True
        return False

    def _sample(self, F: float) -> tuple:
        d = self.data
        r, theta = _leg_polar(self.p, self.st, d.qpos)
        psi = float(d.qpos[3]) if self.code != _ref.SLIP else math.pi
        return (float(d.time), float(d.qpos[0]), float(d.qpos[1]), theta, r, psi,
                float(self.st[S_PHASE]), F, int(d.ncon))

    # -- ReturnMap protocol -----------------------------------------------------------------
    def step(self, v: float, delta: float) -> Stride:
        strides, _ = self._run(v, delta, 1)
        return strides[0]

    def __call__(self, v: float, delta: float) -> tuple[int, float, float]:
        s = self.step(v, delta)
        return int(s.outcome), s.v, s.delta

    def trajectory(self, v: float, delta: float, *, strides: int = 1,
                   sample_every: int = 10) -> Trajectory:
        """Simulate ``strides`` strides from touchdown (v, delta), sampling every k steps."""
        if sample_every < 1:
            raise ValueError(f"sample_every must be >= 1, got {sample_every!r}")
        result, samples = self._run(v, delta, strides, sample_every)
        a = np.array(samples, dtype=float).reshape(-1, 9)
        return Trajectory(a[:, 0], a[:, 1], a[:, 2], a[:, 3], a[:, 4], a[:, 5], a[:, 6],
                          a[:, 7], a[:, 8], tuple(result))
