"""The runner in MuJoCo's own loop: a leg's scene, and the callbacks that make any
``mujoco.mj_step`` loop (a user's, ``mujoco.rollout``, MuJoCo's viewer) run the paper's
runner stride after stride.

::

    import mujoco, bipedmj
    model, data = bipedmj.mujoco_runner("slip", v0=5.0, phi0_deg=22.0)
    with bipedmj.runner.callbacks(model):
        while data.time < 10.0:
            mujoco.mj_step(model, data)
    print(data.sensor("touchdown").data)     # count, time, speed, direction (rad)

The hybrid logic lives in three process-global C callbacks that read only the
``(mjModel, mjData)`` they are given, so any number of models and threads can run at once:

* ``mjcb_sensor`` (once per step, at the step's start: :mod:`bipedmj.engine.native`) keeps
  the phase, the foot's pin and the drawn leg; touchdown is the toe's distance sensor
  (MuJoCo's collision functions) crossing zero, dated back into the step; lift-off is the
  leg's own event function;
* ``mjcb_control`` (each RK4 stage) applies the leg force along the leg to the body's two
  slides (``qfrc_applied``) in stance;
* ``mjcb_act_dyn`` (each RK4 stage) gives the rates of a leg's own states (the muscle's
  activation and CE length, MuJoCo activations of the actuator ``mtc``), whose delayed
  force feedback reads a delay line in ``mjData.userdata``.

Their state is ``mjData.userdata``, armed from the model's numeric block ``bipedmj_runner``
(:func:`callbacks` writes it) at the first step, after ``mj_resetData`` and whenever time
runs backwards. Events happen at step boundaries, so the touchdown states agree with the
event-exact engines to the loop's event resolution: second order in the timestep for the
passive legs, first order for the muscle (its force jumps at touchdown and its feedback
switches on inside a step).
"""

from __future__ import annotations

import contextlib
import math
import os
from collections.abc import Iterator
from typing import NamedTuple

import mujoco
import numpy as np

from . import legs
from .engine.callback import compiling, installed
from .engine.kernels import kernels, runner_kernels
from .engine.layout import (
    MODEL_MAGIC,
    N_ACT,
    N_ACT_DYN,
    N_CONTROL,
    N_DX,
    N_DZ,
    N_MAGIC,
    N_NP,
    N_P,
    N_PHI0,
    N_PID,
    N_QA,
    N_QFX,
    N_QFZ,
    N_QL,
    N_QX,
    N_QZ,
    N_RUNNER,
    N_SDIST,
    N_SENSOR_USER,
    N_SNORMAL,
    N_SUPERVISOR,
    N_SUSER,
    N_VA,
    N_VFX,
    N_VFZ,
    N_VL,
    NUD_PASSIVE,
    RUNNER_NUMERIC,
    RUNNER_SENSORS,
)
from .engine.model import load_spec as _scene_spec
from .errors import InputError
from .params import ModelParams, check_gait
from .slots import P_R0

__all__ = ["Touchdown", "callbacks", "compile_spec", "load", "load_spec", "mujoco_runner",
           "last_touchdown", "rollout_row", "run", "set_touchdown", "touchdowns"]


def load_spec(model: str | ModelParams, *, phi0_deg: float | None = None,
              timestep: float | None = None) -> tuple[mujoco.MjSpec, ModelParams, float]:
    """The leg's scene as an MjSpec ready for a user's additions (terrain boxes, a trunk...):
    geometry from the parameters (``model``: a leg's name for its defaults, or a parameter
    set), the toe at ``phi0_deg`` (default: the file's), ``timestep`` (s) if given. Returns
    (spec, params, phi0 in rad); :func:`compile_spec` makes the runner's model of it."""
    params = legs.params_for(model) if isinstance(model, str) else model
    leg = legs.of(params)
    spec = _scene_spec(params)
    r0 = params.touchdown_length
    toe = spec.geom("toe")
    phi0 = _toe_angle(toe.pos) if phi0_deg is None else math.radians(phi0_deg)
    check_gait(1.0, phi0)
    toe.pos = [r0 * math.sin(phi0), 0.0, -r0 * math.cos(phi0)]
    if timestep is not None:
        if not (math.isfinite(timestep) and timestep > 0):
            raise InputError(f"the timestep must be > 0 s, got {timestep!r}")
        spec.option.timestep = timestep
    for j in spec.joints:  # the drawn leg is placed by the callbacks: no springs of its own
        if j.name not in ("body_x", "body_z"):
            j.stiffness, j.damping = [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]
    spec.nuserdata = max(spec.nuserdata, NUD_PASSIVE + leg.engine_userdata)
    _record(spec, params, phi0)
    return spec, params, phi0


#: the custom text element that keeps a scene's parameters and touchdown angle through
#: MjSpec.to_xml (a text is written verbatim; numbers and positions only to 6 digits)
RUNNER_TEXT = "bipedmj_params"


def _record(spec: mujoco.MjSpec, params: ModelParams, phi0: float) -> None:
    """Write the parameters and phi0 into the spec's RUNNER_TEXT, exactly (repr: 17
    digits), replacing an older record."""
    import dataclasses
    import json

    for t in list(spec.texts):
        if t.name == RUNNER_TEXT:
            spec.delete(t)
    values = {f.name: float(getattr(params, f.name)) for f in dataclasses.fields(params)}
    spec.add_text(name=RUNNER_TEXT, data=json.dumps(
        {"model": params.model, "params": values, "phi0": float(phi0)}))


def _saved(m: mujoco.MjModel) -> tuple[ModelParams, float] | None:
    """(params, phi0) a saved scene's RUNNER_TEXT holds, or None without one."""
    import json

    i = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_TEXT, RUNNER_TEXT)
    if i < 0:
        return None
    adr, n = m.text_adr[i], m.text_size[i]
    try:
        rec = json.loads(bytes(m.text_data[adr:adr + n]).split(b"\0")[0].decode())
        cls = legs.get(rec["model"]).params
        return cls(**rec["params"]), float(rec["phi0"])
    except (ValueError, KeyError, TypeError) as e:
        raise InputError(f"the model's {RUNNER_TEXT!r} text is not a parameter record "
                         f"({e})") from None


def compile_spec(spec: mujoco.MjSpec, params: ModelParams, phi0: float) -> mujoco.MjModel:
    """The runner's model of a spec from :func:`load_spec` (its block filled)."""
    with compiling():
        m = spec.compile()
    write_block(m, params, phi0)
    return m


def load(model: str | ModelParams, *, phi0_deg: float | None = None,
         timestep: float | None = None) -> mujoco.MjModel:
    """The leg's scene compiled for the runner (:func:`load_spec` without additions)."""
    return compile_spec(*load_spec(model, phi0_deg=phi0_deg, timestep=timestep))


def _toe_angle(pos) -> float:
    return math.atan2(pos[0], -pos[2])


def write_block(m: mujoco.MjModel, params: ModelParams, phi0: float) -> None:
    """Fill the model's runner block: the joint, actuator and sensor addresses, phi0, the
    packed parameters and the leg's compiled callbacks."""
    leg = legs.of(params)
    b = _block(m)
    b[:] = 0.0
    for (q, v), name in zip(((N_QX, N_DX), (N_QZ, N_DZ), (N_QFX, N_VFX), (N_QFZ, N_VFZ),
                             (N_QA, N_VA), (N_QL, N_VL)),
                            ("body_x", "body_z", "foot_x", "foot_z", *leg.joints)):
        b[q], b[v] = m.joint(name).qposadr[0], m.joint(name).dofadr[0]
    b[N_ACT] = m.actuator(leg.actuator).actadr[0] if leg.actuator else 0
    b[N_SDIST], b[N_SNORMAL] = m.sensor("toe_ground").adr[0], m.sensor("toe_normal").adr[0]
    b[N_SUSER] = _user_sensors(m)
    b[N_PHI0] = phi0
    p = leg.pack(params)
    b[N_NP] = p.size
    b[N_P:N_P + p.size] = p
    _write_callbacks(m, leg)


def _write_callbacks(m: mujoco.MjModel, leg) -> None:
    """The addresses of the leg's compiled callbacks in this process, and the process's id:
    a model copied into another process gets its own before it runs."""
    b = _block(m)
    b[N_MAGIC] = 0.0
    bits = b.view(np.int64)
    bits[N_CONTROL] = kernels(leg.name, leg.engine).control.address
    bits[N_ACT_DYN] = kernels(leg.name, leg.engine).act_dyn.address if leg.engine.n_act else 0
    bits[N_SUPERVISOR] = runner_kernels(leg.name, leg.engine).supervisor.address
    b[N_PID] = os.getpid()
    b[N_MAGIC] = MODEL_MAGIC  # last: the callbacks act only on a complete block


def _block(m: mujoco.MjModel) -> np.ndarray:
    if m.nnumeric == 0 or m.numeric(0).name != RUNNER_NUMERIC:
        raise InputError(f"this model has no runner block: its first custom numeric must be "
                         f"{RUNNER_NUMERIC!r} of size {N_RUNNER} (read models/slip/slip.xml)")
    if m.numeric_size[0] != N_RUNNER:
        raise InputError(f"the numeric {RUNNER_NUMERIC!r} must have size {N_RUNNER}, got "
                         f"{m.numeric_size[0]}")
    if m.nuserdata < NUD_PASSIVE:
        raise InputError(f"the runner needs nuserdata >= {NUD_PASSIVE}, got {m.nuserdata}")
    return m.numeric_data[m.numeric_adr[0]:m.numeric_adr[0] + N_RUNNER]


def _user_sensors(m: mujoco.MjModel) -> int:
    """The address of the runner's user sensors, which must follow each other in the order
    of RUNNER_SENSORS."""
    first = m.sensor(RUNNER_SENSORS[0][0]).adr[0]
    adr = first
    for name, dim in RUNNER_SENSORS:
        s = m.sensor(name)
        if s.type[0] != mujoco.mjtSensor.mjSENS_USER or s.adr[0] != adr or s.dim[0] != dim:
            raise InputError(f"the runner's user sensors must be {RUNNER_SENSORS} in this "
                             f"order; {name!r} is not")
        adr += dim
    assert adr - first == N_SENSOR_USER
    return first


def _leg_of(m: mujoco.MjModel):
    """A model file's leg, from the model's name ``bipedmj_<leg>``."""
    name = bytes(m.names).split(b"\0", 1)[0].decode().split(" ")[0]  # the model's name
    if not name.startswith("bipedmj_"):
        raise InputError(f"cannot tell the leg of model {name!r}: pass params=")
    return legs.get(name[len("bipedmj_"):])


@contextlib.contextmanager
def callbacks(m: mujoco.MjModel, params: ModelParams | None = None) -> Iterator[mujoco.MjModel]:
    """Install the runner's callbacks (process-global, reference-counted) for the model
    ``m``: any mj_step of it inside the block runs the runner. A model from :func:`load`
    keeps its parameters; one loaded from its file gets ``params`` (default: its leg's
    defaults) with the toe's angle as phi0."""
    b = _block(m)
    _check_stepping(m)
    if params is not None or b[N_MAGIC] != MODEL_MAGIC:
        params, phi0 = _params_of(m, params)
        write_block(m, params, phi0)
    elif b[N_PID] != os.getpid():
        _write_callbacks(m, _leg_of(m))
    with installed():
        yield m


#: the model files' stepping, at which the runner's accuracy is documented and tested
FILE_TIMESTEP = 1e-4
#: models already warned about (one warning per model and setting, not per install)
_WARNED: set = set()


def _check_stepping(m: mujoco.MjModel) -> None:
    """Warn once when the model steps otherwise than the files (RK4 at 1e-4 s), at which
    the runner's accuracy holds: measured elsewhere, the SLIP lost 0.041 m/s in 60 s and the
    muscle fell from 6.045 to 5.263 m/s at MuJoCo's defaults (Euler, 2 ms), and with RK4
    at 5 ms the muscle fell after one stride."""
    import logging

    rk4 = m.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    dt = float(m.opt.timestep)
    key = (m._address, int(m.opt.integrator), dt)
    if (rk4 and dt <= FILE_TIMESTEP * (1 + 1e-9)) or key in _WARNED:
        return
    _WARNED.add(key)
    what = [] if rk4 else [f"the {mujoco.mjtIntegrator(m.opt.integrator).name[6:]} "
                           f"integrator (the files': RK4)"]
    if dt > FILE_TIMESTEP * (1 + 1e-9):
        what.append(f"a timestep of {dt:g} s (the files': {FILE_TIMESTEP:g} s)")
    logging.getLogger(__name__).warning(
        "this model steps with %s: the runner's tested accuracy holds for RK4 at <= %g s; "
        "expect the gait to drift or fall "
        "(at MuJoCo's defaults, Euler at 2 ms, the SLIP loses 0.041 m/s in 60 s)",
        " and ".join(what), FILE_TIMESTEP)


def _params_of(m: mujoco.MjModel, params: ModelParams | None) -> tuple[ModelParams, float]:
    """The parameters and phi0 a model's block is written from: ``params`` with the toe's
    angle; else a saved scene's record (MjSpec.to_xml kept it verbatim, the toe only to 6
    digits: the toe is put back exactly where the record's parameters and phi0 place it);
    else the leg's defaults with the toe's angle."""
    saved = _saved(m) if params is None else None
    if saved is not None:
        params, phi0 = saved
        r0 = params.touchdown_length
        if abs(math.hypot(m.geom("toe").pos[0], m.geom("toe").pos[2]) - r0) > 1e-5 * r0:
            raise InputError(f"the toe was moved from where the model's saved parameters put "
                             f"it (r0 = {r0!r} m at phi0 = {math.degrees(phi0)!r} deg)")
        m.geom("toe").pos[:] = [r0 * math.sin(phi0), 0.0, -r0 * math.cos(phi0)]
        return params, phi0
    params = params if params is not None else _leg_of(m).params()
    r0 = params.touchdown_length
    pos = m.geom("toe").pos
    lies = math.hypot(pos[0], pos[2])
    if abs(lies - r0) > 1e-9 * r0:
        raise InputError(f"the toe lies {lies!r} m from the body; these parameters touch down "
                         f"at r0 = {r0!r} m ({abs(lies - r0):.2g} m apart)")
    return params, _toe_angle(pos)


class Touchdown(NamedTuple):
    t: float        #: time (s)
    v: float        #: speed (m/s)
    delta: float    #: velocity direction below the horizontal (rad)


def set_touchdown(m: mujoco.MjModel, d: mujoco.MjData, v0: float,
                  delta0_deg: float = 0.0) -> None:
    """Reset ``d`` to the touchdown state: the body at the touchdown height r0 cos phi0 with
    speed v0 (m/s) at ``delta0_deg`` below the horizontal; the toe on the ground, so the
    first step touches down."""
    b = _block(m)
    delta0 = math.radians(delta0_deg)
    check_gait(v0, float(b[N_PHI0]), delta0)
    mujoco.mj_resetData(m, d)
    r0, phi0 = b[N_P + P_R0], b[N_PHI0]
    d.qpos[int(b[N_QX])], d.qpos[int(b[N_QZ])] = 0.0, r0 * math.cos(phi0)
    d.qvel[int(b[N_DX])], d.qvel[int(b[N_DZ])] = v0 * math.cos(delta0), -v0 * math.sin(delta0)
    mujoco.mj_forward(m, d)


def mujoco_runner(model: str | ModelParams, *, v0: float, phi0_deg: float,
                  delta0_deg: float = 0.0, timestep: float | None = None
                  ) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """The leg's model (``model``: its name, or a parameter set) with the toe at
    ``phi0_deg`` and a data at touchdown with speed ``v0`` (m/s), ``delta0_deg`` below the
    horizontal. Step it inside :func:`callbacks`."""
    m = load(model, phi0_deg=phi0_deg, timestep=timestep)
    d = mujoco.MjData(m)
    with callbacks(m):
        set_touchdown(m, d, v0, delta0_deg)
    return m, d


def touchdowns(sensordata: np.ndarray, m: mujoco.MjModel, count: float = 0.0
               ) -> list[Touchdown]:
    """The touchdowns in a run's sensor rows (steps x nsensordata, e.g. from
    ``mujoco.rollout``): one per change of the touchdown count, which was ``count`` before
    the first row."""
    a = m.sensor("touchdown").adr[0]
    rows = np.atleast_2d(sensordata)
    new = np.flatnonzero(np.diff(np.concatenate(([count], rows[:, a]))) > 0)
    return [Touchdown(float(rows[i, a + 1]), float(rows[i, a + 2]), float(rows[i, a + 3]))
            for i in new]


def last_touchdown(m: mujoco.MjModel, d: mujoco.MjData) -> Touchdown:
    """The last touchdown the `touchdown` sensor reports."""
    a = m.sensor("touchdown").adr[0]
    return Touchdown(*(float(x) for x in d.sensordata[a + 1:a + 4]))


def run(m: mujoco.MjModel, d: mujoco.MjData, *, time: float | None = None,
        strides: int | None = None, steps: int | None = None, on_touchdown=None,
        until_fall: bool = True) -> list[Touchdown]:
    """Step ``d`` with mj_step (callbacks installed) for ``time`` seconds, ``strides``
    touchdowns or ``steps`` steps (exactly one), and with ``until_fall`` no longer than the
    body runs; returns the touchdowns, each passed to ``on_touchdown`` as it happens."""
    if sum(x is not None for x in (time, strides, steps)) != 1:
        raise InputError("give the run's time, its strides or its steps")
    a = m.sensor("touchdown").adr[0]
    fallen = m.sensor("fallen").adr[0]
    out: list[Touchdown] = []
    end = d.time + time if time is not None else math.inf
    n = 0
    with callbacks(m):
        mujoco.mj_forward(m, d)  # the sensors of this state (a state just set has stale ones)
        seen = d.sensordata[a]
        while (d.time < end - 0.5 * m.opt.timestep and (strides is None or len(out) < strides)
               and (steps is None or n < steps)):
            mujoco.mj_step(m, d)
            n += 1
            if d.sensordata[a] != seen:
                seen = d.sensordata[a]
                out.append(last_touchdown(m, d))
                if on_touchdown is not None:
                    on_touchdown(out[-1])
            if until_fall and d.sensordata[fallen]:
                break
    return out



def keyframes(name: str) -> dict[str, dict[str, np.ndarray]]:
    """The keyframes the leg's model file holds at its defaults: ``home``, standing on the
    unbent leg at rest (the model's default state), and ``touchdown``, the touchdown state
    of its default gait (Leg.gait) with the drawn leg placed and the leg's states at
    touchdown. Each a dict of qpos, qvel and act."""
    leg = legs.get(name)
    v0, phi0_deg, delta0_deg = leg.gait
    m = load(leg.params(), phi0_deg=phi0_deg)
    d = mujoco.MjData(m)
    home = {"qpos": m.qpos0.copy(), "qvel": np.zeros(m.nv), "act": np.zeros(m.na)}
    with callbacks(m):
        set_touchdown(m, d, v0, delta0_deg)
    b = _block(m)
    p = b[N_P:N_P + int(b[N_NP])]
    s = np.zeros(max(m.na, 1))
    if leg.engine.n_act:
        leg.engine.touchdown(p, p[P_R0], 0.0, s, np.zeros(leg.engine.n_userdata))
        home["act"] = s[:m.na].copy()
    qvel = np.zeros(m.nv)
    qvel[int(b[N_DX])], qvel[int(b[N_DZ])] = d.qvel[int(b[N_DX])], d.qvel[int(b[N_DZ])]
    return {"home": home, "touchdown": {"qpos": d.qpos.copy(), "qvel": qvel,
                                        "act": s[:m.na].copy()}}


#: the runner's `fallen` sensor codes (bipedmj.engine.native): what the reference calls them
FAILURES = {1.0: ("STUMBLED", "GROUND"), 2.0: ("BACKDROPPED", "MOVED_BACK"),
            3.0: ("STUMBLED", "NO_APEX")}


class RolloutResult(NamedTuple):
    phi0_deg: np.ndarray          #: the row's leg angles (deg)
    fallen: np.ndarray            #: each run's `fallen` code at the end (0: still running)
    touchdowns: list              #: each run's touchdowns (Touchdown)
    seconds: float                #: wall time of the rollouts (s)
    warnings: int                 #: MuJoCo warnings raised in the threads' data


def rollout_row(model: str | ModelParams, v0: float, phi0_deg, *, delta0_deg: float = 0.0,
                time: float = 5.0, timestep: float | None = None, nthread: int = 2,
                group: int = 8) -> RolloutResult:
    """Runs from the touchdown state (v0, delta0) at each leg angle of ``phi0_deg``, all
    with ``mujoco.rollout`` on ``nthread`` threads (one model per angle: the toe's place and
    phi0 are the model's), ``group`` runs per call to bound the memory of the recorded
    sensors; the first MuJoCo-native batch path (benchmarks/bench_rollout.py)."""
    import time as _time

    from mujoco import rollout

    phis = np.asarray(phi0_deg, dtype=float)
    models = [load(model, phi0_deg=float(p), timestep=timestep) for p in phis]
    datas = [mujoco.MjData(models[0]) for _ in range(max(1, nthread))]
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    states = np.empty((len(models), mujoco.mj_stateSize(models[0], spec)))
    nstep = int(round(time / models[0].opt.timestep))
    fallen = models[0].sensor("fallen").adr[0]
    out_fallen, out_tds, seconds = np.zeros(len(models)), [], 0.0
    with callbacks(models[0]):
        for i, m in enumerate(models):
            d = datas[0]
            set_touchdown(m, d, v0, delta0_deg)
            mujoco.mj_getState(m, d, states[i], spec)
        for k in range(0, len(models), group):
            ms = models[k:k + group]
            t0 = _time.perf_counter()
            _, sens = rollout.rollout(ms, datas, states[k:k + group], nstep=nstep)
            seconds += _time.perf_counter() - t0
            for j in range(len(ms)):
                out_fallen[k + j] = sens[j, -1, fallen]
                out_tds.append(touchdowns(sens[j], ms[j], count=1.0))
    warned = sum(w.number for d in datas for w in d.warning)
    return RolloutResult(phis, out_fallen, out_tds, seconds, int(warned))
