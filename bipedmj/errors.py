"""The two kinds of error bipedmj raises on purpose.

* :class:`InputError` -- a value given by the user is unusable (a parameter out of range, an
  unparsable grid, a missing file). The command line prints its message in one line and exits
  with status 2. It subclasses ValueError, so library callers can catch either.
* :class:`GridPointError` -- an unexpected exception while a sweep evaluated one grid point: a
  bug, never a classified outcome. It names the grid point and chains the original error.

Numerical failures of a simulation (a fall, a backward motion, an integrator give-up) are
neither: they are classified outcomes (:class:`bipedmj.section.Outcome`) with a reason.
"""

from __future__ import annotations


class InputError(ValueError):
    """An unusable input value; the message names it as the user gave it."""


class ParameterError(InputError):
    """A model parameter out of its range. ``field`` is the dataclass field's name."""

    def __init__(self, field: str, message: str) -> None:
        super().__init__(message)
        self.field = field


class GridPointError(RuntimeError):
    """An unexpected exception at one grid point of a sweep (a bug, not an outcome)."""
