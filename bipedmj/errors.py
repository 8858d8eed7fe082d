"""The two kinds of error bipedmj raises on purpose.

* :class:`InputError` -- a value given by the user is unusable (a parameter out of range, an
  unparsable grid, a missing file). The command line prints its message in one line and exits
  with status 2. It subclasses ValueError, so library callers can catch either.
* :class:`RunError` -- a run could not finish for a cause outside its input and outside
  bipedmj's code: a worker process died (the OOM killer, a crash in a native library) more
  often than it is retried, the disk filled up, the Dask scheduler went away. The command
  line prints its message in one line and exits with status 1; a sweep's checkpoints are
  kept, so the same command resumes once the cause is gone.
* :class:`GridPointError` -- an unexpected exception while a sweep evaluated one grid point: a
  bug, never a classified outcome. It names the grid point and chains the original error.

Numerical failures of a simulation (a fall, a backward motion, an integrator give-up) are
neither: they are classified outcomes (:class:`bipedmj.section.Outcome`) with a reason.
A numerical method of an analysis that does not converge from a valid start (a Newton
landing on a boundary curve) raises :class:`NumericalFailure`: a study records it as a
failed item of its report and carries on.
"""

from __future__ import annotations


class InputError(ValueError):
    """An unusable input value; the message names it as the user gave it."""


class ParameterError(InputError):
    """A model parameter out of its range. ``field`` is the dataclass field's name."""

    def __init__(self, field: str, message: str) -> None:
        super().__init__(message)
        self.field = field


class RunError(RuntimeError):
    """A run stopped by its environment (a dead worker, a full disk); resumable."""


class GridPointError(RuntimeError):
    """An unexpected exception at one grid point of a sweep (a bug, not an outcome)."""


class NumericalFailure(RuntimeError):
    """A numerical method that did not converge from a valid start: recorded, not bad input."""
