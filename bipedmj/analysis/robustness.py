"""Robustness to a single perturbation (the paper's future work): a step or an obstacle.

Starting on the stable period-1 orbit at (v0, phi0), the ground changes by ``h`` (m; h < 0 a
step down) before the next touchdown: for good (``step``) or for that one touchdown only
(``obstacle``: the ground is back at its old level from the touchdown after). The gait
survives if it keeps running (no STUMBLED, BACKDROPPED or NUMERICAL) for the time span.

* In the reference the touchdown height of the perturbed stride changes (``ground`` of
  :meth:`ReferenceMap.step`).
* In the MuJoCo engine the terrain really has the step: the perturbed stride runs in a model
  whose ground beyond the foot's highest point in flight is a box at height h (or whose floor
  lies at h beyond a platform, for a step down), and touchdown is the foot meeting it.

The largest step survived is found the same way for both: 1 cm increments from 0 to the
first failure, then bisection between the last success and the first failure to 1 mm.

With a stride-to-stride ``controller`` (:class:`.control.StrideController`, the reference
engine) every stride, the perturbed one included, runs under it.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

from ..errors import InputError
from ..params import TIME_SPAN, ModelParams, check_gait
from ..section import Outcome, Reason
from .fixed_points import FixedPoint, fixed_points
from .iterate import simulate, simulate_map

KINDS = ("step", "obstacle")
#: the scan's increment and the bisection's resolution (m)
SCAN_STEP, RESOLUTION = 0.01, 0.001
#: the scan gives up at this height (m): a leg of ~1 m can't meet more
MAX_HEIGHT = 0.5


@dataclass(frozen=True)
class Robustness:
    """The largest step down and up a gait survives, and every probe on the way."""

    model: str
    engine: str
    kind: str
    v0: float
    phi0: float
    orbit: FixedPoint
    max_step_down: float          #: m (>= 0): the deepest step down survived
    max_step_up: float            #: m (>= 0): the highest step up survived
    probes: tuple[tuple[float, str], ...] = field(default=())  #: (h, outcome name)

    @property
    def down_at_limit(self) -> bool:
        """The step down survived the scan's last height: a lower bound, not a measurement."""
        return at_limit(self.max_step_down)

    @property
    def up_at_limit(self) -> bool:
        return at_limit(self.max_step_up)


def at_limit(h: float) -> bool:
    """Is a largest |h| survived (m) the scan's limit MAX_HEIGHT (so only a bound)?"""
    return bool(abs(h) >= MAX_HEIGHT - 1e-9)


def height_text(h: float, unit: str = "cm") -> str:
    """A largest |h| survived for print: "33.1 cm", or "≥ 50.0 cm (the scan's limit)"."""
    x = abs(h) * (100.0 if unit == "cm" else 1000.0)
    return f"≥ {x:.1f} {unit} (the scan's limit)" if at_limit(h) else f"{x:.1f} {unit}"


def stable_orbit(params: ModelParams, v0: float, phi0: float, engine: str = "reference"
                 ) -> FixedPoint:
    """The stable period-1 orbit at (v0, phi0) (the most stable of several); InputError if
    there is none."""
    stable = [f for f in fixed_points(params, v0, phi0, engine=engine) if f.stable]
    if not stable:
        raise InputError(f"no stable period-1 orbit of the {params.model} model at v0 = "
                         f"{v0:g} m/s, phi0 = {math.degrees(phi0):g} deg ({engine})")
    return min(stable, key=lambda f: max(abs(z) for z in f.multipliers))


def _foot_apex_x(params: ModelParams, phi0: float, lo, vs: float) -> float:
    """x (m, from the stride's start) of the flight foot's highest point, from a lift-off
    state: the body at the foot pin (r0 sin phi0 ahead of the start) plus the leg vector."""
    r0 = params.touchdown_length
    r, phi = lo.rho * r0, lo.phi
    vx = (lo.drho * math.sin(phi) + lo.rho * lo.dphi * math.cos(phi)) * vs
    vz = (lo.drho * math.cos(phi) - lo.rho * lo.dphi * math.sin(phi)) * vs
    t_apex = max(vz, 0.0) / params.gravity
    return r0 * math.sin(phi0) + r * math.sin(phi) + vx * t_apex + r0 * math.sin(phi0)


def _engine_stride(params, phi0, v, delta, h):
    """One MuJoCo stride onto terrain that changes by h beyond the foot's apex."""
    from ..engine.map import MujocoMap
    from ..engine.model import Box

    flat = MujocoMap(params, phi0, v_scale=v)
    s = flat.step(v, delta)
    if s.liftoff is None:
        return s
    x0 = _foot_apex_x(params, phi0, s.liftoff, v)
    if h > 0:
        rmap = MujocoMap(params, phi0, v_scale=v, terrain=(Box(x0, x0 + 1e3, h),))
    else:
        rmap = MujocoMap(params, phi0, v_scale=v, terrain=(Box(x0 - 1e3, x0, 0.0),), floor=h)
    s = rmap.step(v, delta)
    if s.outcome is Outcome.OK and not on_top(s, h):
        # the foot met the box's face, not its top: the leg could not be placed on the step
        return dataclasses.replace(s, outcome=Outcome.STUMBLED, reason=Reason.NO_APEX)
    return s


def on_top(stride, h: float) -> bool:
    """Did the stride touch down on the top of ground at height h? (Its ``ground``, the
    terrain as the engine met it, is exact to ~1e-12 m in MuJoCo; a foot that met a face or
    an edge stands lower.)"""
    return abs(stride.ground - h) <= 1e-9


def _perturbed_stride(params, phi0, v, delta, h, engine):
    if engine == "mujoco":
        return _engine_stride(params, phi0, v, delta, h)
    from ..reference.map import ReferenceMap

    return ReferenceMap(params, phi0, v_scale=v).step(v, delta, ground=h)


def survives(params: ModelParams, phi0: float, orbit: FixedPoint, h: float, *,
             kind: str = "step", engine: str = "reference", time: float = TIME_SPAN,
             controller=None) -> str:
    """The outcome name of the run that meets the perturbation h from the orbit:
    ``PERIODIC`` or ``RUNNING`` if it survives the time span."""
    v, delta, t = orbit.v, orbit.delta, 0.0
    cmap = None
    if controller is not None:
        from .control import ControlledMap

        cmap = ControlledMap(params, phi0, controller)
    for dh in ((h, -h) if kind == "obstacle" else (h,)):
        s = (_perturbed_stride(params, phi0, v, delta, dh, engine) if cmap is None
             else cmap.step(v, delta, ground=dh))
        if s.outcome is not Outcome.OK:
            return s.outcome.name
        v, delta, t = s.v, s.delta, t + s.t_stance + s.t_flight
    if not 0.0 <= delta <= 0.5 * math.pi:
        return Outcome.BACKDROPPED.name
    if cmap is not None:
        return simulate_map(cmap, v, delta, time=max(time - t, 1e-9)).outcome.name
    res = simulate(params, v, phi0, delta0=delta, time=max(time - t, 1e-9), engine=engine)
    return res.outcome.name


def _ok(name: str) -> bool:
    return name in ("PERIODIC", "RUNNING")


def largest_step(params, phi0, orbit, sign: int, *, kind: str, engine: str, time: float,
                 probes: list, controller=None) -> float:
    """The largest |h| (m) survived in direction ``sign`` (+1 up, -1 down)."""
    def probe(a: float) -> bool:
        name = survives(params, phi0, orbit, sign * a, kind=kind, engine=engine, time=time,
                        controller=controller)
        probes.append((sign * a, name))
        return _ok(name)

    good, bad = 0.0, None
    k = 1
    while k * SCAN_STEP <= MAX_HEIGHT + 1e-12:
        a = round(k * SCAN_STEP, 6)
        if not probe(a):
            bad = a
            break
        good, k = a, k + 1
    if bad is None:
        return good
    while bad - good > RESOLUTION + 1e-12:
        mid = round(0.5 * (good + bad), 6)
        if probe(mid):
            good = mid
        else:
            bad = mid
    return good


def robustness(params: ModelParams, v0: float, phi0: float, *, kind: str = "step",
               engine: str = "reference", time: float = TIME_SPAN, controller=None
               ) -> Robustness:
    """The largest step down and up survived from the stable orbit at (v0, phi0) (under a
    stride-to-stride ``controller`` if given: the reference engine only)."""
    if controller is not None and engine != "reference":
        raise InputError("a controlled gait's robustness is measured on the reference engine")
    check_gait(v0, phi0)
    if kind not in KINDS:
        raise InputError(f"kind must be one of {', '.join(KINDS)}, got {kind!r}")
    if not time > 0:
        raise InputError(f"time must be > 0 s, got {time!r}")
    orbit = stable_orbit(params, v0, phi0, engine)
    probes: list = []
    down = largest_step(params, phi0, orbit, -1, kind=kind, engine=engine, time=time,
                        probes=probes, controller=controller)
    up = largest_step(params, phi0, orbit, +1, kind=kind, engine=engine, time=time,
                      probes=probes, controller=controller)
    return Robustness(params.model, engine, kind, v0, phi0, orbit, down, up, tuple(probes))
