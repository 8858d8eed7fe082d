"""A gait sampled at fixed times: the engine-agnostic record that videos are made from.

:class:`GaitTrajectory` holds arrays on one time grid (SI units, angles in rad). Any engine
that can say where the body, the foot and the knee are at given times can fill it;
:func:`sample_reference` fills it from the reference engine by integrating strides with
:class:`~bipedmj.reference.map.ReferenceMap`:

* stance: the accepted integrator steps of each stance (polar state and its derivatives)
  are interpolated at the sample times by cubic Hermite polynomials (C1, exact at the
  steps), and the leg force is evaluated from the interpolated leg length with the same
  force law as the integrator (SLIP, segmented); the muscle force depends on the CE state,
  so it is evaluated at the steps and interpolated monotonically (PCHIP);
* flight: ballistic, in closed form, with the leg held at touchdown length and angle;
* the foot advances stride by stride: each touchdown puts it r0 sin(phi0) ahead of the body.

Geometry (the x-z plane, z up, motion towards +x): body = foot + r (sin phi, cos phi) with
``phi`` the leg angle from the vertical, positive when the body is ahead of the foot
(touchdown at ``phi = -phi0``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.interpolate import CubicHermiteSpline

from . import legs
from .analysis.stance import stance_samples
from .errors import InputError
from .params import ModelParams, check_gait
from .reference.map import ReferenceMap
from .section import Outcome

#: stance rows kept per stride at most; a muscle stance takes ~600 steps (1 ms max step)
_MAX_STANCE_ROWS = 20000


@dataclass(frozen=True)
class GaitTrajectory:
    """A gait sampled on a uniform time grid. Every array has one entry per sample."""

    model: str                     #: "slip", "segmented" or "muscle"
    engine: str                    #: who computed it ("reference", "mujoco", ...)
    t: np.ndarray = field(repr=False)           #: simulation time (s), uniform, from 0
    x: np.ndarray = field(repr=False)           #: body horizontal position (m)
    z: np.ndarray = field(repr=False)           #: body height above the ground (m)
    leg_angle: np.ndarray = field(repr=False)   #: leg angle from the vertical (rad), + forwards
    leg_length: np.ndarray = field(repr=False)  #: foot-to-body distance (m)
    knee_angle: np.ndarray = field(repr=False)  #: knee angle (rad); nan for a telescopic leg
    stance: np.ndarray = field(repr=False)      #: True while the foot is on the ground
    leg_force: np.ndarray = field(repr=False)   #: compressive leg force (N), 0 in flight
    outcome: str = "RUNNING"       #: how the simulated span ended (an Outcome name)

    def __post_init__(self) -> None:
        n = len(self.t)
        if n < 1:
            raise InputError("a trajectory needs at least one sample")
        for name in ("x", "z", "leg_angle", "leg_length", "knee_angle", "stance", "leg_force"):
            a = getattr(self, name)
            if np.shape(a) != (n,):
                raise InputError(f"{name} has shape {np.shape(a)}, expected ({n},)")
        if n > 1 and not np.all(np.diff(self.t) > 0):
            raise InputError("t must be strictly increasing")

    def __len__(self) -> int:
        return len(self.t)

    @property
    def foot_x(self) -> np.ndarray:
        """Foot position (m): on the ground in stance, the leg's free end in flight."""
        return self.x - self.leg_length * np.sin(self.leg_angle)

    @property
    def foot_z(self) -> np.ndarray:
        return self.z - self.leg_length * np.cos(self.leg_angle)

    @property
    def segment_length(self) -> np.ndarray:
        """Thigh = shank length (m) implied by leg length and knee angle (nan if telescopic)."""
        return self.leg_length / (2.0 * np.sin(0.5 * self.knee_angle))


def _segment(params: ModelParams) -> float | None:
    """The segment length (m) of a two-segment leg (drawn with a knee), else None."""
    return getattr(params, "segment_length", None)


def _check_span(dt, strides, time) -> None:
    if (strides is None) == (time is None):
        raise InputError("give exactly one of strides or time")
    if not (isinstance(dt, (int, float)) and math.isfinite(dt) and dt > 0):
        raise InputError(f"dt must be > 0 s, got {dt!r}")
    if strides is not None and strides < 1:
        raise InputError(f"strides must be >= 1, got {strides!r}")
    if time is not None and not (math.isfinite(time) and time > 0):
        raise InputError(f"time must be > 0 s, got {time!r}")


def _grid(t0: float, duration: float, dt: float) -> np.ndarray:
    """Sample times of the global grid k dt in [t0, t0 + duration), relative to t0."""
    j0 = math.ceil(t0 / dt - 1e-9)
    j1 = math.ceil((t0 + duration) / dt - 1e-9)
    return np.clip(np.arange(j0, j1) * dt - t0, 0.0, duration)


def _stance_chunk(params, rows, t_td, t_st, dt, foot, v):
    """Columns (t, x, z, phi, r, stance, F) of one stance's samples."""
    tau = np.clip(_grid(t_td, t_st, dt), 0.0, rows[-1, 0])
    r, phi, force = stance_samples(params, rows, tau, v)
    return (tau + t_td, foot + r * np.sin(phi), r * np.cos(phi), phi, r,
            np.ones(len(tau), bool), force)


def _flight_chunk(params, stride, v, t_lo, foot, phi0, dt):
    """Columns of one flight's samples (ballistic, leg at the touchdown pose) and the next
    foot position (the foot lands r0 sin(phi0) ahead of the body)."""
    r0, g = params.touchdown_length, params.gravity
    lo = stride.liftoff
    xl = foot + lo.rho * r0 * math.sin(lo.phi)
    zl = lo.rho * r0 * math.cos(lo.phi)
    vx = v * (lo.drho * math.sin(lo.phi) + lo.rho * lo.dphi * math.cos(lo.phi))
    vz = v * (lo.drho * math.cos(lo.phi) - lo.rho * lo.dphi * math.sin(lo.phi))
    tau = _grid(t_lo, stride.t_flight, dt)
    n = len(tau)
    chunk = (tau + t_lo, xl + vx * tau, zl + vz * tau - 0.5 * g * tau * tau,
             np.full(n, -phi0), np.full(n, r0), np.zeros(n, bool), np.zeros(n))
    return chunk, xl + vx * stride.t_flight + r0 * math.sin(phi0)


def _record(params, chunks, t_end, time, outcome) -> GaitTrajectory:
    cols = [np.concatenate([c[i] for c in chunks]) for i in range(7)] if chunks else \
        [np.zeros(0)] * 7
    t = cols[0]
    keep = t <= t_end + 1e-12
    if time is not None:
        keep &= t <= time + 1e-12
    t, x, z, phi, r, stance, force = (c[keep] for c in cols)
    if len(t) == 0:
        raise InputError(f"the gait ended at once ({outcome.name}); nothing to sample")
    s_len = _segment(params)
    if s_len is None:
        knee = np.full(len(t), np.nan)
    else:
        knee = np.arccos(np.clip(1.0 - r * r / (2.0 * s_len * s_len), -1.0, 1.0))
    return GaitTrajectory(model=params.model, engine="reference", t=t, x=x, z=z, leg_angle=phi,
                          leg_length=r, knee_angle=knee, stance=stance.astype(bool),
                          leg_force=force, outcome=outcome.name)


def sample_reference(params: ModelParams, v0: float, phi0: float, *, delta0: float = 0.0,
                     dt: float, strides: int | None = None, time: float | None = None,
                     rtol: float | None = None) -> GaitTrajectory:
    """Sample the reference gait every ``dt`` seconds from a touchdown at (v0, delta0).

    The span is ``strides`` whole strides or ``time`` seconds (exactly one of them). At
    t = 0 the foot touches the ground at x = 0. If a stride fails (stumbling, moving
    backwards) the trajectory ends where the reference engine stopped and ``outcome``
    names the failure.
    """
    check_gait(v0, phi0, delta0)
    _check_span(dt, strides, time)
    rmap = ReferenceMap(params, phi0, v_scale=v0, rtol=rtol)
    chunks: list[tuple[np.ndarray, ...]] = []  # (t, x, z, phi, r, stance, F)
    t_td, foot = 0.0, 0.0
    v, delta = v0, delta0
    outcome = Outcome.RUNNING
    k = 0
    t_end = time
    while True:
        if strides is not None and k >= strides:
            t_end = t_td
            break
        if time is not None and t_td >= time:
            break
        stride, rows = rmap.stance_trajectory(v, delta, n_max=_MAX_STANCE_ROWS)
        if stride.t_stance > 0 and len(rows) > 0:
            chunks.append(_stance_chunk(params, rows, t_td, stride.t_stance, dt, foot, v))
        if stride.outcome is not Outcome.OK:
            outcome = stride.outcome
            t_end = t_td + max(stride.t_stance, 0.0)
            break
        t_lo = t_td + stride.t_stance
        chunk, foot = _flight_chunk(params, stride, v, t_lo, foot, phi0, dt)
        chunks.append(chunk)
        t_td = t_lo + stride.t_flight
        v, delta = stride.v, stride.delta
        k += 1
    return _record(params, chunks, t_end, time, outcome)


def sample_mujoco(params: ModelParams, v0: float, phi0: float, *, delta0: float = 0.0,
                  dt: float, strides: int | None = None, time: float | None = None,
                  **engine_options) -> GaitTrajectory:
    """The MuJoCo engine's gait (``bipedmj.engine``) on the same record and time grid.

    The engine records the body's state at every step (and at every event); the body's
    position is interpolated by cubic Hermite polynomials of position and velocity (exact for
    the ballistic flight), the leg follows from the body and the foot's pin.
    """
    from .engine.map import MujocoMap  # mujoco is heavy: imported on use

    check_gait(v0, phi0, delta0)
    _check_span(dt, strides, time)
    rmap = MujocoMap(params, phi0, v_scale=v0, **engine_options)
    if time is not None:  # enough strides for the span, from the first one's duration
        first = rmap.step(v0, delta0)
        period = first.t_stance + first.t_flight
        strides = int(math.ceil(time / period)) + 1 if period > 0 else 1
    rec = rmap.record(v0, delta0, strides=strides)
    rows = rec.rows
    keep = np.r_[np.diff(rows[:, 0]) > 0, True]  # an event row and the next stride's first
    rows = rows[keep]
    failed = [s.outcome for s in rec.strides if s.outcome is not Outcome.OK]
    t_end = float(rows[-1, 0]) if time is None else min(time, float(rows[-1, 0]))
    t = np.arange(int(math.floor(t_end / dt + 1e-9)) + 1) * dt
    x = CubicHermiteSpline(rows[:, 0], rows[:, 1], rows[:, 3])(t)
    z = CubicHermiteSpline(rows[:, 0], rows[:, 2], rows[:, 4])(t)
    j = np.clip(np.searchsorted(rows[:, 0], t, side="right") - 1, 0, len(rows) - 1)
    stance = rows[j, 5] > 0.5
    r0 = params.touchdown_length
    ex, ez = x - rows[j, 7], z - rows[j, 8]
    leg_length = np.where(stance, np.hypot(ex, ez), r0)
    leg_angle = np.where(stance, np.arctan2(ex, ez), -phi0)
    force = np.where(stance, np.maximum(np.interp(t, rows[:, 0], rows[:, 6]), 0.0), 0.0)
    s_len = _segment(params)
    knee = (np.full(len(t), np.nan) if s_len is None else
            np.arccos(np.clip(1.0 - leg_length ** 2 / (2.0 * s_len * s_len), -1.0, 1.0)))
    return GaitTrajectory(model=params.model, engine="mujoco", t=t, x=x, z=z,
                          leg_angle=leg_angle, leg_length=leg_length, knee_angle=knee,
                          stance=stance, leg_force=force,
                          outcome=failed[0].name if failed else "RUNNING")


#: trajectory samplers by engine, all with the signature of :func:`sample_reference`; an
#: engine that can produce a GaitTrajectory is rendered by adding its entry here
SAMPLERS = {"reference": sample_reference, "mujoco": sample_mujoco}


def sample_gait(params: ModelParams, v0: float, phi0: float, *, engine: str = "reference",
                **options) -> GaitTrajectory:
    """Sample a gait with the named engine's sampler (see :data:`SAMPLERS`)."""
    try:
        sampler = SAMPLERS[engine]
    except KeyError:
        raise InputError(f"no trajectory sampler for engine {engine!r}; "
                         f"available: {', '.join(SAMPLERS)}") from None
    return sampler(params, v0, phi0, **options)


# ---------------------------------------------------------------------------------------
# starting a video from a grid point of a saved sweep


@dataclass(frozen=True)
class GridGait:
    """The touchdown state to start a video from, picked from a saved sweep."""

    params: ModelParams
    v0: float          #: grid speed (m/s)
    phi0: float        #: grid leg angle (rad)
    v_td: float        #: touchdown speed to start from (m/s)
    delta_td: float    #: touchdown direction to start from (rad)
    periodic: bool     #: True if (v_td, delta_td) is the sweep's steady state
    note: str          #: one line saying which grid point and which start was taken


def _sweep_params(attrs: dict, model: str, sets: dict[str, str]) -> ModelParams:
    import json


    values: dict[str, str] = {}
    if "params_json" in attrs:
        values = {k: str(v) for k, v in json.loads(attrs["params_json"]).items()}
    else:
        known = {r["name"] for r in legs.get(model).params.describe()}
        for key, val in attrs.items():
            name = key[6:] if key.startswith("param_") else key
            if name in known:
                values[name] = str(val)
    values.update(sets)
    return legs.get(model).params.from_cli(values)


def gait_from_results(path: str, model: str, at: tuple[float, float], *,
                      delta0_deg: float | None = None, sets: dict[str, str] | None = None
                      ) -> GridGait:
    """The grid point of a sweep nearest to ``at`` = (v0 [m/s], phi0 [deg]).

    Starts from the steady touchdown state (``v_td``, ``delta_td_deg``) where the sweep found a
    periodic gait (``outcome`` PERIODIC), else from the grid speed with ``delta0_deg`` (default:
    the sweep's own initial direction, attribute ``delta0_deg``, else 0). A point outside the
    grid by more than one grid step is an error.
    """
    import os

    from .sweep.dataset import load

    ds = load(path)  # the one validator every reader of a sweep uses
    file_model = str(ds.attrs.get("model", model))
    if file_model != model:
        raise InputError(f"results {path!r} are for model {file_model!r}, not {model!r}")
    params = _sweep_params(dict(ds.attrs), model, dict(sets or {}))
    sel = {}
    for name, want in (("v0", at[0]), ("phi0_deg", at[1])):
        grid = np.asarray(ds[name].values, dtype=float)
        step = float(np.min(np.diff(np.sort(grid)))) if len(grid) > 1 else 0.0
        if not grid.min() - step - 1e-9 <= want <= grid.max() + step + 1e-9:
            raise InputError(f"--at {name} = {want:g} lies outside the grid "
                             f"[{grid.min():g}, {grid.max():g}] of {path!r}")
        sel[name] = int(np.argmin(np.abs(grid - want)))
    if "mass" in ds.dims:  # a mass sweep: the grid mass nearest to the parameters' mass
        masses = np.asarray(ds["mass"].values, dtype=float)
        sel["mass"] = int(np.argmin(np.abs(masses - params.mass)))
        params = params.with_values(mass=float(masses[sel["mass"]]))
    point = ds.isel(sel)
    v0 = float(point["v0"])
    phi0_deg = float(point["phi0_deg"])
    code = point["outcome"].values.item()
    periodic = (code == "PERIODIC") if isinstance(code, str) else int(code) == int(Outcome.PERIODIC)
    v_td, d_td = float(point["v_td"]), float(point["delta_td_deg"])
    where = f"grid point v0 = {v0:g} m/s, phi0 = {phi0_deg:g} deg of {os.path.basename(path)}"
    if periodic and math.isfinite(v_td) and v_td > 0 and math.isfinite(d_td):
        note = (f"{where}: starting from its steady touchdown state v = {v_td:.6g} m/s, "
                f"delta = {d_td:.6g} deg")
        return GridGait(params, v0, math.radians(phi0_deg), v_td, math.radians(d_td), True, note)
    if delta0_deg is None:
        delta0_deg = float(ds.attrs.get("delta0_deg", 0.0))
    name = _outcome_name(code, ds.attrs)
    note = (f"{where}: not periodic ({name}); starting from v0 = {v0:g} m/s, "
            f"delta0 = {delta0_deg:g} deg")
    check_gait(v0, math.radians(phi0_deg), math.radians(delta0_deg))
    return GridGait(params, v0, math.radians(phi0_deg), v0, math.radians(delta0_deg), False, note)


def _outcome_name(code, attrs: dict) -> str:
    import json

    if isinstance(code, str):
        return code
    names = {}
    if "outcome_names" in attrs:
        try:
            names = {int(k): v for k, v in json.loads(attrs["outcome_names"]).items()}
        except (ValueError, TypeError):
            names = {}
    try:
        return names.get(int(code)) or Outcome(int(code)).name
    except ValueError:
        return f"outcome {code}"
