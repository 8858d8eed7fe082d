"""The engine's MuJoCo models: the packaged MJCF files, compiled as the paper's model.

The files in ``models/<leg>/`` (the package ``bipedmj.models``) are the runner a MuJoCo
user opens and steps with the runner's callbacks (bipedmj.runner; read
``models/slip/slip.xml``). :func:`build_model` compiles a leg's scene for the event-exact
engine: geometry, masses and gravity from a parameter set, and the paper's massless leg, by
switching off what the leg's own dynamics would add:

* the runner's sensors and numeric block are deleted, and contacts, constraints, joint
  springs and dampers are disabled: the leg chain and the body share no joint, constraint
  or contact, so the body's only forces are gravity and the leg force the control callback
  applies;
* the leg is placed kinematically by the stride kernel after every step; its small masses
  never act on the body (the mass matrix is block diagonal);
* MuJoCo's automatic reset on a bad acceleration is disabled: it would wipe the parameter
  block in ``userdata``;
* the userdata block gets the leg's own room (the muscle's delay line).

Terrain for touchdown is a list of geoms (the floor plane, and e.g. boxes for a step); the
foot's distance to the nearest one is the touchdown event function.
"""

from __future__ import annotations

import contextlib
import importlib.resources
import math
import os
from collections.abc import Sequence
from dataclasses import dataclass

import mujoco

from .. import legs
from ..errors import InputError
from ..params import ModelParams
from .layout import MAX_GROUND, NUD_PASSIVE

#: radius of the foot sphere (m); the floor plane lies this much below z = 0 so the foot
#: point touches down at z = 0, the reference's ground
FOOT_RADIUS = 0.02


@contextlib.contextmanager
def model_file(name: str):
    """Filesystem path of a packaged model file (found with importlib.resources; a path
    relative to the package's models, e.g. "slip/scene.xml"), or of a leg's own file given
    by its absolute path."""
    if os.path.isabs(name):
        yield name
        return
    ref = importlib.resources.files("bipedmj.models").joinpath(*name.replace(os.sep, "/").split("/"))
    with importlib.resources.as_file(ref) as path:
        yield path


@dataclass(frozen=True)
class Box:
    """A terrain box: its top face from x0 to x1 (m) at height ``top`` (m), 1 m deep."""

    x0: float
    x1: float
    top: float

    def __post_init__(self) -> None:
        if not (math.isfinite(self.x0) and math.isfinite(self.x1) and self.x1 > self.x0
                and math.isfinite(self.top)):
            raise InputError(f"a terrain box needs x0 < x1 and a finite top, got {self}")


def mjcf_files() -> dict[str, str]:
    """Each registered leg's MJCF file (its Leg.mjcf)."""
    return {leg.name: leg.mjcf for leg in legs.legs()}


def load_spec(params: ModelParams) -> mujoco.MjSpec:
    """The leg's scene (its Leg.scene: the model file on a floor) with its geometry set from
    ``params`` by the leg's setup_spec."""
    leg = legs.of(params)
    with model_file(leg.scene) as path:
        spec = mujoco.MjSpec.from_file(str(path))
    spec.option.gravity = [0.0, 0.0, -params.gravity]
    spec.body("body").mass = params.mass
    leg.setup_spec(spec, params)
    return spec


#: compiled models kept per process (parameter set, terrain, floor): a sweep builds a map
#: per grid point, and compiling the scene (7.7 ms) cost as much as the point's strides
MODEL_CACHE = 64


def build_model(params: ModelParams, *, terrain: Sequence[Box] = (), floor: float = 0.0
                ) -> mujoco.MjModel:
    """The engine's model of ``params``: the paper's point mass on a massless leg (module
    doc), touching down on the floor (its surface at height ``floor``, m, where the foot
    stands) and on the ``terrain`` boxes. A model of its own (a copy, mj_copyModel: 0.4 ms)
    of one compiled once per process for these arguments."""
    import copy

    key = (type(params), tuple(float(x).hex() for x in params.as_dict().values()),
           tuple((b.x0, b.x1, b.top) for b in terrain), float(floor))
    return copy.copy(_compiled(key, params, tuple(terrain), float(floor)))


def _compiled(key, params, terrain, floor) -> mujoco.MjModel:
    # NaN fields (derived parameters) would defeat a cache keyed on the dataclass itself:
    # the key holds their bit patterns
    hit = _CACHE.get(key)
    if hit is None:
        hit = _CACHE[key] = _compile(params, terrain=terrain, floor=floor)
        while len(_CACHE) > MODEL_CACHE:
            _CACHE.pop(next(iter(_CACHE)))
    return hit


_CACHE: dict = {}


def _compile(params: ModelParams, *, terrain: Sequence[Box], floor: float) -> mujoco.MjModel:
    if not math.isfinite(floor):
        raise InputError(f"the floor height must be finite, got {floor!r}")
    if len(terrain) + 1 > MAX_GROUND:
        raise InputError(f"at most {MAX_GROUND - 1} terrain boxes, got {len(terrain)}")
    spec = load_spec(params)
    off = mujoco.mjtDisableBit
    spec.option.disableflags |= (off.mjDSBL_CONSTRAINT | off.mjDSBL_CONTACT | off.mjDSBL_SPRING
                                 | off.mjDSBL_DAMPER | off.mjDSBL_AUTORESET)
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_RK4
    for sensor in list(spec.sensors):  # the MuJoCo runner's (bipedmj.runner), not the engine's
        spec.delete(sensor)
    for numeric in list(spec.numerics):
        spec.delete(numeric)
    for j in spec.joints:
        j.stiffness = [0.0, 0.0, 0.0]
    for g in spec.geoms:  # nothing collides: touchdown is mj_geomDistance, no contact force
        g.contype = 0
        g.conaffinity = 0
    spec.nuserdata = NUD_PASSIVE + legs.of(params).engine_userdata
    spec.geom("floor").pos = [0.0, 0.0, floor - FOOT_RADIUS]
    for k, box in enumerate(terrain):
        half = 0.5 * (box.x1 - box.x0)
        spec.worldbody.add_geom(name=f"terrain{k}", type=mujoco.mjtGeom.mjGEOM_BOX,
                                size=[half, 0.5, 0.5], rgba=[0.6, 0.6, 0.55, 1.0],
                                pos=[box.x0 + half, 0.0, box.top - FOOT_RADIUS - 0.5],
                                contype=0, conaffinity=0)
    from .callback import compiling  # (the callbacks module imports this one's layout)

    with compiling():
        return spec.compile()


def ground_geoms(m: mujoco.MjModel) -> list[int]:
    """Geom ids the foot can touch down on: the floor and every terrain box."""
    ids = [m.geom("floor").id]
    for i in range(m.ngeom):
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, i) or ""
        if name.startswith("terrain"):
            ids.append(i)
    return ids
