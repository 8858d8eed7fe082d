"""The registry of legs: the paper's three, those a user registers, those other packages
declare in the ``bipedmj.legs`` entry-point group.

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
import threading
import warnings
from importlib.metadata import entry_points

from ..errors import InputError
from .base import Leg

#: the paper's legs, in the paper's order (module, attribute)
BUILTIN = ("slip", "segmented", "muscle")
#: the entry-point group through which other packages declare legs
ENTRY_POINT_GROUP = "bipedmj.legs"

_LEGS: dict[str, Leg] = {}
_LOCK = threading.RLock()
_LOADED = False


def _load() -> None:
    global _LOADED
    with _LOCK:
        if _LOADED:
            return
        for name in BUILTIN:
            leg = importlib.import_module(f"{__name__}.{name}").LEG
            _LEGS.setdefault(leg.name, leg)
        _LOADED = True  # before the entry points: a plug-in may import bipedmj itself
        for ep in entry_points(group=ENTRY_POINT_GROUP):
            try:
                leg = ep.load()
            except Exception as e:  # a broken plug-in must not break the paper's legs
                warnings.warn(f"leg entry point {ep.name!r} ({ep.value}) failed to load: {e}",
                              stacklevel=2)
                continue
            if not isinstance(leg, Leg):
                warnings.warn(f"leg entry point {ep.name!r} ({ep.value}) is not a "
                              f"bipedmj Leg: {leg!r}", stacklevel=2)
                continue
            if leg.name in _LEGS and _LEGS[leg.name] is not leg:
                warnings.warn(f"leg entry point {ep.name!r}: a leg named {leg.name!r} is "
                              "registered already; ignored", stacklevel=2)
                continue
            _LEGS[leg.name] = leg


def register_leg(leg: Leg, *, replace: bool = False) -> Leg:
    """Register ``leg`` under its name (ValueError if the name is taken, unless
    ``replace``); returns it."""
    if not isinstance(leg, Leg):
        raise TypeError(f"register_leg needs a bipedmj.legs.Leg, got {leg!r}")
    _load()
    with _LOCK:
        if leg.name in _LEGS and _LEGS[leg.name] is not leg and not replace:
            raise ValueError(f"a leg named {leg.name!r} is registered already "
                             "(replace=True to replace it)")
        _LEGS[leg.name] = leg
    return leg


def unregister_leg(name: str) -> None:
    """Remove a leg registered by name (the paper's legs cannot be removed)."""
    _load()
    if name in BUILTIN:
        raise ValueError(f"the paper's leg {name!r} cannot be unregistered")
    with _LOCK:
        _LEGS.pop(name, None)


def names() -> list[str]:
    """The registered legs' names: the paper's first, then in order of registration."""
    _load()
    return list(_LEGS)


def legs() -> list[Leg]:
    _load()
    return list(_LEGS.values())


def get(name: str) -> Leg:
    """The leg registered as ``name`` (InputError naming the known ones)."""
    _load()
    try:
        return _LEGS[name]
    except (KeyError, TypeError):
        raise InputError(f"unknown model {name!r}; choose one of {', '.join(_LEGS)}") from None


def of(params) -> Leg:
    """The leg whose parameter class ``params`` is an instance of."""
    leg = get(type(params).model)
    if not isinstance(params, leg.params):
        raise TypeError(f"{type(params).__name__} says model {type(params).model!r}, whose "
                        f"parameters are {leg.params.__name__}")
    return leg


__all__ = ["BUILTIN", "ENTRY_POINT_GROUP", "Leg", "get", "legs", "names", "of",
           "register_leg", "unregister_leg"]
