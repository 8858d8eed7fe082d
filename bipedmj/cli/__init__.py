"""The ``bipedmj`` command: ``main`` parses and dispatches (see :mod:`.main`)."""

from .main import main

__all__ = ["main"]
