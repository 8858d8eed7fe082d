"""The return map of an engine, by name: the one place that knows every engine.

``make_map(params, phi0, engine="reference" | "mujoco")``. The MuJoCo engine is imported
only when asked for (mujoco is heavy to import).
"""

from __future__ import annotations

from .errors import InputError
from .params import ModelParams
from .section import ReturnMap

ENGINES = ("reference", "mujoco")


def make_map(params: ModelParams, phi0: float, *, engine: str = "reference",
             v_scale: float = 5.0, rtol: float | None = None, **engine_options) -> ReturnMap:
    """The return map of the named engine at leg angle phi0 (rad).

    ``rtol`` is the reference integrator's tolerance (None: the model's default,
    reference.map.DEFAULT_RTOL); ``engine_options`` go to the MuJoCo
    engine (e.g. ``timestep``).
    """
    if engine == "reference":
        from .reference.map import ReferenceMap

        return ReferenceMap(params, phi0, v_scale=v_scale, rtol=rtol)
    if engine == "mujoco":
        from .engine.map import MujocoMap

        return MujocoMap(params, phi0, v_scale=v_scale, **engine_options)
    raise InputError(f"unknown engine {engine!r}; choose one of {', '.join(ENGINES)}")
