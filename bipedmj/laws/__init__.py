"""Compiled force laws of the three legs (pure functions, SI units), shared by both engines.

* :mod:`.legs` -- the spring-mass leg (eqs. 3-4) and the passive two-segment leg (eqs. 5-6);
* :mod:`.muscle` -- the muscle-tendon complex (eqs. 7-12);
* :mod:`.delay` -- the delay line of the muscle's feedback (eq. 11);
* :mod:`.packed` -- the packed parameter vector, the axial leg force and the lift-off event.
"""

from .. import _numba_cache  # noqa: F401  (before any kernel is decorated)
