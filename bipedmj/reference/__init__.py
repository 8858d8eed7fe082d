"""The reference engine: the paper's stance equations (1)-(2) in dimensionless polar
coordinates, integrated by a compiled DOP853 with exact events, and closed-form flight.

* :mod:`.layout` -- array layouts of the kernels;
* :mod:`.rhs` -- the stance right-hand side (mechanics and muscle states);
* :mod:`.dop853` -- the integrator step, dense output and interpolant;
* :mod:`.stance` -- one stance, lift-off located on the dense output;
* :mod:`.stride` -- stance + flight: one stride;
* :mod:`.iterate` -- compiled forward iteration, entry points per model;
* :mod:`.map` -- :class:`ReferenceMap`, the ReturnMap of this engine.
"""

from .map import ReferenceMap

__all__ = ["ReferenceMap"]
