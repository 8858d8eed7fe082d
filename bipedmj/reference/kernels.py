"""The reference's compiled entry points for one leg, made on first use and cached on disk.

:func:`kernels` closes the leg-generic :func:`~.stride.return_map` and :func:`~.iterate.simulate`
over one leg's compiled functions, so numba specialises the whole stance on them (a
memoryless leg's kernel holds none of the muscle's bookkeeping) and compiles only the legs
a run uses. The entries are cached on disk under a stamp of the leg's sources
(:func:`bipedmj._numba_cache.leg_stamp`).
"""

from __future__ import annotations

import functools
import threading

from numba.core import types

from .._numba_cache import cached, compile_notice, leg_stamp, specialised
from .buffer import split
from .iterate import simulate
from .stride import return_map

#: seconds to compile a leg's reference kernels (both entries) on 2 cores, measured from an
#: empty cache in a process of its own (load 0.5-0.7), the shared force laws included: a
#: memoryless leg's (the SLIP's and the segmented leg's 12.3-13.4 s), one with a delay line
#: and modes (the muscle's 13.8-18.9 s, as the machine's speed varied)
COMPILE_SECONDS = {False: 13.0, True: 17.0}
#: the map entry's arguments (buffer, v, delta): compiled for these alone, so a call
#: converts an int or a numpy scalar instead of compiling the whole stance again for it,
#: and needs no float() of its own (Python's conversions were 4 % of a SLIP stride)
MAP_SIGNATURE = (types.float64[::1], types.float64, types.float64)


class Kernels:
    """The entry points of one leg, each made (loaded from disk, or compiled with a notice on
    stderr) when first used: a run of ``simulate`` never compiles the return map.

    * ``simulate(p, vs, (vx0, vy0, phi0), (t_max, max_strides, tol, max_period),
      (rtol, atol), td, (out, traj, work))`` -> (outcome, reason, strides, period, t_fail,
      lifted);
    * ``map(buf, v, delta)`` -> (outcome code, v', delta'), the return map in one call
      (:func:`~.stride.return_map`) on a :func:`~.buffer.new_buffer` (the work, output,
      the map's constants, a trajectory and the parameters in one array, which a call
      from Python unboxes fastest); it is also the single stride, whose results are in
      the buffer's ``out`` (a third entry for the stride alone would compile the whole
      stance into machine code once more).
    """

    def __init__(self, name: str, functions) -> None:
        leg = functions

        def map_entry(buf, v, delta):
            work, out, traj, p, (vs, phi0, rtol, atol) = split(leg.memory.work_rows, buf)
            return return_map(leg, p, vs, (v, delta, phi0), (rtol, atol), out, traj, work)

        def simulate_entry(p, vs, gait, stop, tol, td, scratch):
            return simulate(leg, p, vs, gait, stop, tol, td, scratch)

        self._name, self._functions = name, functions
        self._key = leg_stamp(name, functions)
        self._entries = {"map": map_entry, "simulate": simulate_entry}
        self._made: dict = {}
        self._noticed = False
        self._lock = threading.Lock()

    def is_cached(self) -> bool:
        """Are all the leg's entry points on disk already?"""
        return all(cached(f, self._qualname(role), self._key)
                   for role, f in self._entries.items())

    def _qualname(self, role: str) -> str:
        return f"{role}_{self._name}"

    def _make(self, role: str):
        with self._lock:
            if role not in self._made:
                f, q = self._entries[role], self._qualname(role)
                if not cached(f, q, self._key) and not self._noticed:
                    self._noticed = True  # one line for a leg's entries, not one each
                    compile_notice(f"{self._name} reference",
                                   COMPILE_SECONDS[self._functions.memory.dense])
                # without reference counting where the leg's hooks allocate nothing (the
                # callers pass the work arrays): counting the array views a stance makes
                # at every step was a third of a SLIP stride's time
                nrt = self._functions.memory.allocates
                d = specialised(f, q, self._key, _nrt=nrt)
                if role == "map" and hasattr(d, "disable_compile"):  # not with NUMBA_DISABLE_JIT
                    # its one signature, made now; a call converts its arguments to it
                    d.compile(MAP_SIGNATURE)
                    d.disable_compile()
                self._made[role] = d
            return self._made[role]

    @property
    def map(self):
        return self._made.get("map") or self._make("map")

    @property
    def simulate(self):
        return self._made.get("simulate") or self._make("simulate")


@functools.cache
def kernels(name: str, functions) -> Kernels:
    """The entry points of the leg ``name`` whose compiled reference functions are
    ``functions`` (its :func:`bipedmj.legs.base.reference_leg` record)."""
    return Kernels(name, functions)
