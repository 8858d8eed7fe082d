"""The MuJoCo engine's return map: the compiled stride behind the ReturnMap protocol.

How the body moves exactly as the paper's point mass on a massless leg: the body is a point
mass on two slides whose only forces are gravity and the leg force F(r) of the force laws
(applied along the leg at every RK4 stage by the control callback); the leg is a separate
kinematic chain that the engine places after every step and that never acts on the body
(:mod:`.model`). Stance and flight are switched by events: touchdown when MuJoCo's collision
functions put the foot on the terrain, lift-off when the force law's event function vanishes
(:mod:`.kernel`).

Integration settings (:class:`Settings`) per leg were chosen by a convergence study against
the reference (tests/test_engine.py shows the fourth order): the stance step, with the
stiffness-scaled bound theta where the leg's stiffness varies, and long flight steps (RK4 is
exact for ballistic flight).
"""

from __future__ import annotations

import math
import threading
from collections.abc import Mapping
from dataclasses import dataclass, field

import mujoco
import numpy as np

from .. import legs
from ..errors import InputError
from ..params import ModelParams, check_gait, check_touchdown
from ..section import OK, LiftoffState, Outcome, Reason, Stride, touchdown_velocity
from ..slots import MAX_PARAMS, P_R0
from . import ffi
from .callback import installed
from .kernels import kernels
from .layout import (
    I_ACT,
    I_GFOOT,
    I_GROUND,
    I_NGROUND,
    I_NQ,
    I_NV,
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
    MAGIC,
    N_IA,
    N_OUT,
    N_SET,
    N_TRAJ,
    O_APEX,
    O_F_PEAK,
    O_LIFTED,
    O_LO_VX,
    O_LO_VZ,
    O_LO_X,
    O_LO_Z,
    O_NTRAJ,
    O_R_MIN,
    O_REASON,
    O_T_FLIGHT,
    O_T_STANCE,
    O_TD_Z,
    O_VX,
    O_VZ,
    S_DT_FLIGHT,
    S_DT_STANCE,
    S_PHI0,
    S_THETA,
    U_ACT,
    U_ACT_DYN,
    U_CONTROL,
    U_DX,
    U_DZ,
    U_MAGIC,
    U_NP,
    U_P,
    U_QX,
    U_QZ,
)
from .model import Box, build_model, ground_geoms


@dataclass(frozen=True)
class Settings:
    """Integration settings of the engine (s; theta dimensionless)."""

    stance_step: float   #: largest stance step
    flight_step: float   #: flight step (RK4 is exact for ballistic flight)
    theta: float = 0.0   #: > 0: stance steps at most theta / omega (omega: the leg's local
    #:                      stiffness over the mass; the muscle also: its CE relaxation rate)

    def __post_init__(self) -> None:
        for name in ("stance_step", "flight_step"):
            v = getattr(self, name)
            if not (math.isfinite(v) and 0.0 < v <= 0.1):
                raise InputError(f"{name} must lie in (0, 0.1] s, got {v!r}")
        if not (math.isfinite(self.theta) and self.theta >= 0.0):
            raise InputError(f"theta must be >= 0, got {self.theta!r}")


class _DefaultSettings(Mapping):
    """Each registered leg's settings (its Leg.engine_settings), by leg name. The paper's
    were chosen by a convergence study (tests/test_engine.py): the largest steps that keep
    the one-stride errors against the reference below 1e-6 deg in delta and the event times
    below 1e-9 s on the validation states. The SLIP's stiffness is constant (a fixed step);
    the segmented leg is ~80x stiffer near the straight knee than in mid-stance (theta)."""

    def __getitem__(self, name: str) -> Settings:
        found = legs.get(name).engine_settings
        if found is None:
            raise KeyError(f"leg {name!r} has no engine settings")
        return found if isinstance(found, Settings) else Settings(**found)

    def __iter__(self):
        return iter([leg.name for leg in legs.legs() if leg.engine_settings is not None])

    def __len__(self) -> int:
        return len(list(iter(self)))


DEFAULT_SETTINGS = _DefaultSettings()


@dataclass(frozen=True)
class EngineRecord:
    """Rows of (time from the stride's touchdown, body x, z, vx, vz, phase, leg force, pin x,
    pin z, activation, l_ce/l_opt) at every step of one or more strides (layout T_*)."""

    rows: np.ndarray = field(repr=False)
    strides: tuple[Stride, ...]


class MujocoMap:
    """The return map P(v, delta) simulated with MuJoCo (ReturnMap protocol).

    Thread-safe: threads sharing one map take its strides one at a time (a lock), each with
    the result it would have alone; for strides in parallel, give each thread its own map
    (the kernel releases the GIL, and maps do not share state).
    """

    engine = "mujoco"

    def __init__(self, params: ModelParams, phi0: float, *, v_scale: float = 5.0,
                 settings: Settings | None = None, terrain: tuple[Box, ...] = (),
                 floor: float = 0.0) -> None:
        check_gait(v_scale, phi0)
        self.params = params
        self.phi0 = float(phi0)
        self.v_scale = float(v_scale)
        self.settings = settings or DEFAULT_SETTINGS[params.model]
        self.leg = leg = legs.of(params)
        if leg.engine is None:
            raise InputError(f"leg {leg.name!r} has no MuJoCo engine functions")
        self.p = np.asarray(leg.pack(params), dtype=float)
        if self.p.size > MAX_PARAMS:
            raise InputError(f"leg {leg.name!r}: its packed vector is longer than {MAX_PARAMS}")
        self.kernels = kernels(leg.name, leg.engine)
        self.terrain, self.floor = tuple(terrain), float(floor)
        self.model = m = build_model(params, terrain=terrain, floor=floor)
        self.data = d = mujoco.MjData(m)
        ffi.check_data(d)
        self.ia = self._index_table(m)
        self._init_userdata()
        s = self.settings
        self.st = np.zeros(N_SET)
        self.st[S_PHI0], self.st[S_DT_STANCE] = self.phi0, s.stance_step
        self.st[S_DT_FLIGHT], self.st[S_THETA] = s.flight_step, s.theta
        self.save = np.zeros(ffi.state_size(m))
        self.out = np.zeros(N_OUT)
        self._no_traj = np.zeros((0, N_TRAJ))
        self._addr = (m._address, d._address)
        #: one stride at a time: it steps this engine's mjData, sets its mjModel's timestep
        #: before every step and leaves its results in self.out (see the class docstring)
        self._lock = threading.Lock()

    def __reduce__(self):
        # pickled or copied, a map is made anew (its mjModel, mjData and lock are its own)
        return _rebuilt, (self.params, self.phi0, self.v_scale, self.settings, self.terrain,
                          self.floor)

    def _index_table(self, m: mujoco.MjModel) -> np.ndarray:
        ia = np.full(N_IA, -1, dtype=np.int64)
        angle, length = self.leg.joints
        names = {I_QX: "body_x", I_QZ: "body_z", I_QFX: "foot_x", I_QFZ: "foot_z",
                 I_QA: angle, I_QL: length}
        dofs = {I_QX: I_VX, I_QZ: I_VZ, I_QFX: I_VFX, I_QFZ: I_VFZ, I_QA: I_VA, I_QL: I_VL}
        for slot, name in names.items():
            ia[slot] = m.joint(name).qposadr[0]
            ia[dofs[slot]] = m.joint(name).dofadr[0]
        ia[I_GFOOT] = m.geom("foot").id
        ground = ground_geoms(m)
        ia[I_NGROUND] = len(ground)
        ia[I_GROUND:I_GROUND + len(ground)] = ground
        ia[I_NQ], ia[I_NV] = m.nq, m.nv
        if self.leg.actuator is not None:
            ia[I_ACT] = int(m.actuator(self.leg.actuator).actadr[0])
        return ia

    def _init_userdata(self) -> None:
        u = self.data.userdata
        u[:] = 0.0
        bits = u.view(np.int64)  # the leg's callbacks, called by the global ones
        bits[U_CONTROL] = self.kernels.control.address
        bits[U_ACT_DYN] = self.kernels.act_dyn.address if self.leg.engine.n_act else 0
        u[U_QX], u[U_QZ] = self.ia[I_QX], self.ia[I_QZ]
        u[U_DX], u[U_DZ] = self.ia[I_VX], self.ia[I_VZ]
        u[U_ACT] = self.ia[I_ACT]
        u[U_NP] = self.p.size
        u[U_P:U_P + self.p.size] = self.p
        u[U_MAGIC] = MAGIC  # last: the callbacks act only on a complete block

    @property
    def warnings(self) -> int:
        """MuJoCo warnings raised on this engine's data so far."""
        return int(sum(w.number for w in self.data.warning))

    # -- one stride ---------------------------------------------------------------------
    def _run(self, v: float, delta: float, traj: np.ndarray) -> int:
        """One stride on this engine's model and data (the caller holds ``self._lock``)."""
        with installed():
            return self.kernels.stride((ffi.FN, *self._addr), self.ia, self.st, self.save,
                                       touchdown_velocity(v, delta), self.out, traj)

    def __call__(self, v: float, delta: float) -> tuple[int, float, float]:
        """Fast path: (outcome code, v', delta')."""
        with self._lock:
            code = self._run(v, delta, self._no_traj)
            o = self.out
            if code != OK:
                return code, math.nan, math.nan
            return code, math.hypot(o[O_VX], o[O_VZ]), math.atan2(-o[O_VZ], o[O_VX])

    def step(self, v: float, delta: float) -> Stride:
        """One stride (InputError for a start off the section)."""
        check_touchdown(v, delta)
        with self._lock:
            code = self._run(v, delta, self._no_traj)
            return self._stride_from_out(code, v, delta)

    def _stride_from_out(self, code: int, v: float, delta: float) -> Stride:
        o, r0, vs = self.out, self.p[P_R0], self.v_scale
        ok = code == OK
        lo = None
        ex, ez = o[O_LO_X], o[O_LO_Z]
        if o[O_LIFTED]:
            r = math.hypot(ex, ez)
            rdot = (ex * o[O_LO_VX] + ez * o[O_LO_VZ]) / r
            phidot = (o[O_LO_VX] * ez - o[O_LO_VZ] * ex) / (r * r)
            lo = LiftoffState(r / r0, math.atan2(ex, ez), rdot / vs, phidot * r0 / vs)
        (vx, vz), phi = touchdown_velocity(v, delta), -self.phi0
        return Stride(
            outcome=Outcome(code),
            v=math.hypot(o[O_VX], o[O_VZ]) if ok else math.nan,
            delta=math.atan2(-o[O_VZ], o[O_VX]) if ok else math.nan,
            t_stance=o[O_T_STANCE], t_flight=o[O_T_FLIGHT], liftoff=lo,
            touchdown_drho=(vx * math.sin(phi) + vz * math.cos(phi)) / vs,
            touchdown_dphi=(vx * math.cos(phi) - vz * math.sin(phi)) / vs,
            peak_force=o[O_F_PEAK], min_leg_length=o[O_R_MIN], apex_height=o[O_APEX],
            reason=Reason(int(o[O_REASON])),
            ground=o[O_TD_Z] - r0 * math.cos(self.phi0) if ok else math.nan)

    # -- recorded strides (videos) ------------------------------------------------------
    def record(self, v: float, delta: float, *, strides: int = 1,
               rows_per_stride: int = 20000) -> EngineRecord:
        """Run ``strides`` strides from (v, delta) recording every step; times are made
        continuous and x counts from the first touchdown."""
        if strides < 1:
            raise InputError(f"strides must be >= 1, got {strides!r}")
        with self._lock:
            return self._record(v, delta, strides, rows_per_stride)

    def _record(self, v: float, delta: float, strides: int, rows_per_stride: int
                ) -> EngineRecord:
        chunks, result = [], []
        t0 = x0 = 0.0
        for _ in range(strides):
            traj = np.zeros((rows_per_stride, N_TRAJ))
            code = self._run(v, delta, traj)
            rows = traj[:int(self.out[O_NTRAJ])].copy()
            rows[:, 0] += t0
            rows[:, 1] += x0
            rows[:, 7] += x0
            chunks.append(rows)
            s = self._stride_from_out(code, v, delta)
            result.append(s)
            if code != OK:
                break
            t0 += s.t_stance + s.t_flight
            x0 = rows[-1, 1]
            v, delta = s.v, s.delta
        return EngineRecord(np.concatenate(chunks), tuple(result))


def _rebuilt(params, phi0, v_scale, settings, terrain, floor) -> MujocoMap:
    """A map equal to a pickled or copied one (MujocoMap.__reduce__)."""
    return MujocoMap(params, phi0, v_scale=v_scale, settings=settings, terrain=terrain,
                     floor=floor)
