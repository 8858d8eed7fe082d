"""The reference's compiled entry points for one leg, made on first use and cached on disk.

:func:`kernels` closes the leg-generic :func:`~.stride.stride` and :func:`~.iterate.simulate`
over one leg's compiled functions, so numba specialises the whole stance on them (a
memoryless leg's kernel holds none of the muscle's bookkeeping) and compiles only the legs
a run uses. The entries are cached on disk under a stamp of the leg's sources
(:func:`bipedmj._numba_cache.leg_stamp`).
"""

from __future__ import annotations

import functools
from typing import NamedTuple

from .._numba_cache import leg_stamp, specialised
from .iterate import simulate
from .stride import stride


class Kernels(NamedTuple):
    #: stride(p, vs, (vx, vy, phi0), (rtol, atol), out, traj, work) -> outcome code
    stride: object
    #: simulate(p, vs, (vx0, vy0, phi0), (t_max, max_strides, tol, max_period),
    #: (rtol, atol), td) -> (outcome, reason, strides, period, t_fail, lifted)
    simulate: object


@functools.cache
def kernels(name: str, functions: tuple) -> Kernels:
    """The entry points of the leg ``name`` whose compiled reference functions are
    ``functions`` (its :class:`bipedmj.legs.base.ReferenceLeg`)."""
    leg = functions
    key = leg_stamp(name, functions)

    def stride_entry(p, vs, gait, tol, out, traj, work):
        return stride(leg, p, vs, gait, tol, out, traj, work)

    def simulate_entry(p, vs, gait, stop, tol, td):
        return simulate(leg, p, vs, gait, stop, tol, td)

    return Kernels(specialised(stride_entry, f"stride_{name}", key),
                   specialised(simulate_entry, f"simulate_{name}", key))
