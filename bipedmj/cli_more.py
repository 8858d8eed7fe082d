"""Registration of the commands that live in their own modules (sweep, figures, render)."""

from __future__ import annotations

import importlib

#: modules that provide ``register(subparsers)`` and a ``COMMANDS`` dict
_MODULES = ("bipedmj.cli_sweep", "bipedmj.cli_render")

COMMANDS: dict = {}


def add_commands(sub) -> None:
    for name in _MODULES:
        try:
            mod = importlib.import_module(name)
        except ModuleNotFoundError as e:
            if e.name == name:
                continue
            raise
        mod.register(sub)
        COMMANDS.update(mod.COMMANDS)
