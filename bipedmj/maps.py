"""The return map of an engine, by name: the one place that knows every engine.

``make_map(params, phi0, engine="reference" | "mujoco")``. The MuJoCo engine is imported
only when asked for (mujoco is heavy to import).
"""

from __future__ import annotations

from .engines import ENGINES  # noqa: F401  (re-exported: the names of the engines)
from .errors import InputError
from .params import ModelParams
from .section import ReturnMap

#: the options each engine's map takes (besides params, phi0, v_scale): the reference
#: integrator's tolerances; the MuJoCo engine's integration settings and terrain
ENGINE_OPTIONS = {"reference": ("rtol", "atol"), "mujoco": ("settings", "terrain", "floor")}


def check_engine_options(engine: str, options: dict) -> None:
    """InputError for an unknown engine; TypeError naming an option it does not take."""
    if engine not in ENGINES:
        raise InputError(f"unknown engine {engine!r}; choose one of {', '.join(ENGINES)}")
    bad = sorted(k for k in options if k not in ENGINE_OPTIONS[engine])
    if bad:
        raise TypeError(f"the {engine} engine takes no option {', '.join(map(repr, bad))} "
                        f"(its options: {', '.join(ENGINE_OPTIONS[engine])})")


def make_map(params: ModelParams, phi0: float, *, engine: str = "reference",
             v_scale: float = 5.0, rtol: float | None = None, **engine_options) -> ReturnMap:
    """The return map of the named engine at leg angle phi0 (rad).

    ``rtol`` (and the option ``atol``) are the reference integrator's tolerances (None: the
    leg's default, its Leg.reference_rtol); ``engine_options`` go to the MuJoCo
    engine (``settings``, ``terrain``, ``floor``: see engine.map.MujocoMap). An option the
    engine does not take is a TypeError, never ignored.
    """
    from . import legs

    legs.of(params)  # TypeError for anything but a leg's parameters
    if rtol is not None:
        engine_options = {"rtol": rtol, **engine_options}
    check_engine_options(engine, engine_options)
    if engine == "reference":
        from .reference.map import ReferenceMap

        return ReferenceMap(params, phi0, v_scale=v_scale, **engine_options)
    from .engine.map import MujocoMap

    return MujocoMap(params, phi0, v_scale=v_scale, **engine_options)
