"""The registry of legs: those of this package (the paper's three first), those a user
registers, those other packages declare in the ``bipedmj.legs`` entry-point group.

A leg is one module that defines everything about it as one :class:`~.base.Leg`
(:mod:`.base`); :mod:`.slip`, :mod:`.segmented` and :mod:`.muscle` are the paper's. The
CLI's model choices, ``bipedmj params``, both engines, the analyses, figures, renders and
sweeps all read the registry, so a leg registered here works everywhere::

    # in a third party's pyproject.toml
    [project.entry-points."bipedmj.legs"]
    progressive = "mypackage.progressive:LEG"

or, in a script, ``bipedmj.register_leg(LEG)``.
"""

from __future__ import annotations

import importlib
import pkgutil
import threading
from importlib.metadata import entry_points

from .. import params as _params
from ..errors import InputError
from .base import Leg

#: the paper's legs, in the paper's order
PAPER = ("slip", "segmented", "muscle")
#: modules of this package that are not legs
_SUPPORT = {"base", "memoryless"}


def _builtin() -> tuple[str, ...]:
    """The legs shipped in this package: every module of it with a leg (its name the leg's),
    the paper's first. Found by listing the folder, so a new leg module needs no edit here,
    and nothing is imported to list them."""
    found = {m.name for m in pkgutil.iter_modules(__path__)
             if not m.name.startswith("_") and m.name not in _SUPPORT}
    return tuple(n for n in PAPER if n in found) + tuple(sorted(found - set(PAPER)))


#: the legs shipped in this package, by module name
BUILTIN = _builtin()
#: the entry-point group through which other packages declare legs
ENTRY_POINT_GROUP = "bipedmj.legs"

_LEGS: dict[str, Leg] = {}
_LOCK = threading.RLock()


def _entry_points() -> dict:
    """The legs other packages declare, by name, not loaded (their name must be the leg's)."""
    return {ep.name: ep for ep in entry_points(group=ENTRY_POINT_GROUP)}


def _load(name: str) -> Leg | None:
    """The leg ``name``, importing its module on first use (so the CLI's --help and model
    list import no compiled code)."""
    with _LOCK:
        if name in _LEGS:
            return _LEGS[name]
        if name in BUILTIN:
            _add(importlib.import_module(f"{__name__}.{name}").LEG)
            return _LEGS[name]
        ep = _entry_points().get(name)
    if ep is None:
        return None
    try:
        leg = ep.load()
    except Exception as e:  # a broken plug-in must not break the paper's legs
        raise InputError(f"leg {name!r}: its entry point {ep.value} failed to load: {e}") from e
    if not isinstance(leg, Leg) or leg.name != name:
        raise InputError(f"leg entry point {name!r} ({ep.value}) must name a bipedmj Leg "
                         f"called {name!r}, got {leg!r}")
    with _LOCK:
        if name not in _LEGS:
            _add(leg)
        return _LEGS[name]


def _add(leg: Leg) -> None:
    _LEGS[leg.name] = leg
    _params.MODELS[leg.name] = leg.params  # so params_for and the CLI's --set know it


def register_leg(leg: Leg, *, replace: bool = False) -> Leg:
    """Register ``leg`` under its name (ValueError if the name is taken, unless
    ``replace``); returns it."""
    if not isinstance(leg, Leg):
        raise TypeError(f"register_leg needs a bipedmj.legs.Leg, got {leg!r}")
    if leg.name in BUILTIN and not replace:
        raise ValueError(f"{leg.name!r} is one of the package's legs (replace=True to replace "
                         "it)")
    with _LOCK:
        if leg.name in _LEGS and _LEGS[leg.name] is not leg and not replace:
            raise ValueError(f"a leg named {leg.name!r} is registered already "
                             "(replace=True to replace it)")
        _add(leg)
    return leg


def unregister_leg(name: str) -> None:
    """Remove a leg registered by name (the paper's legs cannot be removed)."""
    if name in BUILTIN:
        raise ValueError(f"the package's leg {name!r} cannot be unregistered")
    with _LOCK:
        _LEGS.pop(name, None)
        _params.MODELS.pop(name, None)


def names() -> list[str]:
    """Every leg's name: the paper's first, then those registered, then those declared by
    entry points (none of them imported)."""
    with _LOCK:
        out = list(BUILTIN) + [n for n in _LEGS if n not in BUILTIN]
    return out + [n for n in _entry_points() if n not in out]


def legs() -> list[Leg]:
    """Every leg (importing them). A plug-in that fails to load is left out with a warning
    naming it: it breaks only the commands that ask for it (get), not a listing of the
    others (before, `fixed-points slip --v-range 1:2` named the broken plug-in instead of
    saying that --v-range is for the 2-D legs)."""
    import logging

    out = []
    for n in names():
        try:
            out.append(get(n))
        except InputError as e:
            if n in BUILTIN:
                raise
            logging.getLogger(__name__).warning("%s (left out)", e)
    return out


def get(name: str) -> Leg:
    """The leg called ``name`` (InputError naming the known ones)."""
    leg = _load(name) if isinstance(name, str) else None
    if leg is None:
        raise InputError(f"unknown model {name!r}; choose one of {', '.join(names())}")
    return leg


def saved_params(attrs):
    """The parameter set a saved dataset was made with: its attributes' ``model`` and
    ``params_json`` (command-line names and units), read back as the command line would."""
    import json

    values = json.loads(attrs["params_json"])
    return get(str(attrs["model"])).params.from_cli({k: str(x) for k, x in values.items()})


def of(params) -> Leg:
    """The leg whose parameter class ``params`` is an instance of (TypeError for anything
    but a leg's parameters)."""
    if not isinstance(params, _params.ModelParams):
        hint = f"; use params_for({params!r})" if isinstance(params, str) else ""
        raise TypeError(f"params must be a model's parameters (a ModelParams such as "
                        f"SlipParams() or params_for('slip')), got {params!r}{hint}")
    leg = get(type(params).model)
    if not isinstance(params, leg.params):
        raise TypeError(f"{type(params).__name__} says model {type(params).model!r}, whose "
                        f"parameters are {leg.params.__name__}")
    return leg


def preset_values(model: str, name: str) -> dict[str, float]:
    """The values of a named preset of ``model`` (InputError naming the known ones)."""
    known = get(model).presets
    if name not in known:
        names_ = ", ".join(known) or "none"
        raise InputError(f"unknown preset {name!r} for model {model}; known: {names_}")
    return dict(known[name][1])


def params_for(model: str, preset: str | None = None, **values: float):
    """The parameters of ``model``: defaults, then the named ``preset``, then ``values``."""
    leg = get(model)
    base = preset_values(model, preset) if preset is not None else {}
    return leg.params(**{**base, **values})


__all__ = ["BUILTIN", "ENTRY_POINT_GROUP", "Leg", "get", "legs", "names", "of", "params_for",
           "preset_values", "register_leg", "unregister_leg"]
