"""The reference hooks of a leg without memory or modes: one whose rates read no past and
whose force law is smooth in stance (the SLIP, the passive two-segment leg, most legs a
user brings). Every hook is a constant or a no-op, so after specialisation a memoryless
leg's stance kernel holds none of the muscle's delay line, breakpoints or mode switches.

:data:`MEMORYLESS` is the ``memory`` field of such a leg's
:class:`bipedmj.legs.base.ReferenceLeg`; a leg with memory fills the same fields
(:mod:`bipedmj.legs.muscle`).
"""

from __future__ import annotations

import numpy as np

from .._inner import inner, shared
from .._static import Static
from ..reference.layout import W_Y0
from ..slots import P_R0


def memory(name: str, *, line, clock, store, rate, dense: bool, mode, switch,
           allocates: bool = True, work_rows: int = 0) -> Static:
    """A leg's memory and modes in the reference stance, as a record of compiled functions:

    * ``line(work) -> (times, rows, count)``: an empty delay line for a new stance;
    * ``clock(p, tscale, work) -> (breaks, h_max, t_on, tau, n_breaks)``: the pending
      breakpoints array, the largest step, the time the delayed feedback switches on, the
      delay (dimensionless) and how many breakpoints are pending at touchdown;
    * ``store(p, t, h, dn, brk, x_end, tau, line) -> (line, n_breaks)``: keep the accepted
      part [0, x_end] of a step (dense output dn = (y, F7, n, tmp)) in the line and push
      the breakpoints it causes (brk = (breaks, n_breaks)); n_breaks < 0: the line is full
      (the stance fails NUMERICAL, too many steps);
    * ``rate(p, vs, y, dy)``: the rate of the quantity whose minimum can end the stance
      inside a step without its ends showing it (the muscle's force; 0: none);
    * ``dense``: does every accepted step need its dense output (the line stores it)?
    * ``mode(p, y)``: the mode the leg is in at state y (0: a leg without modes);
    * ``switch(p, md, dn, ynew) -> (fraction, new mode)``: the first mode switch inside an
      accepted step frozen in mode md, or (2, md);
    * ``allocates``: do these hooks allocate arrays (the muscle's growing delay line)? A leg
      whose hooks do not has its stance compiled without numba's reference counting
      (:mod:`bipedmj.reference.kernels`);
    * ``work_rows``: rows of the work array the hooks keep their scratch in, past the
      stance's own (``reference.layout.W_ROWS``, ``W_COLS`` columns).
    """
    return Static(f"{name}.memory", inline=True, line=line, clock=clock, store=store, rate=rate,
                  dense=bool(dense), mode=mode, switch=switch, allocates=bool(allocates),
                  work_rows=int(work_rows))


# The integer constants below are typed int64, not as numba's literal 0: a literal in a
# returned tuple keeps its literal type, and every kernel it is passed to would be compiled
# twice, once for the literal and once for the int64 the stance later stores there.
@inner(cache=True)
def _line(work):
    return work[W_Y0], work[W_Y0:W_Y0 + 1], np.int64(0)


@inner(cache=True)
def _clock(p, tscale, work):
    return work[W_Y0][:0], 1e300, 1e300, 1e300, np.int64(0)


@inner
def _store(p, t, h, dn, brk, x_end, tau, line):
    return line, brk[1]


@inner(cache=True)
def _rate(p, vs, y, dy):
    return 0.0


@inner(cache=True)
def _mode(p, y):
    return np.int64(0)


@inner
def _switch(p, md, dn, ynew):
    return 2.0, md


MEMORYLESS = memory("memoryless", line=_line, clock=_clock, store=_store, rate=_rate,
                    dense=False, mode=_mode, switch=_switch, allocates=False)


@inner(cache=True)
def no_tangential(p, vs, y):
    """The reference's tangential-force hook of a leg without a hip torque."""
    return 0.0


@inner(cache=True)
def smooth(p):
    """A force law smooth where the leg unloads: a step across lift-off is kept."""
    return False


@inner(cache=True)
def no_engine_tangential(p, r, rdot, s):
    """The engine's tangential-force hook of a leg without a hip torque."""
    return 0.0


@inner(cache=True)
def no_states(p, y):
    """The touchdown hook of a leg without states of its own."""


@inner(cache=True)
def no_report(p, y):
    """The report hook of a leg without states of its own."""
    return 0.0, 0.0


# ---------------------------------------------------------------------------------------
# the MuJoCo engine's hooks of a leg without states of its own (legs.base.engine_leg)

@inner(cache=True, error_model="numpy")
def compression_liftoff(p, r, rdot, s):
    """Lift-off of a passive leg: the compression 1 - r/r0 (unloaded at rest length)."""
    return 1.0 - r / p[P_R0], -rdot / p[P_R0]


@inner(cache=True)
def no_step(p, r, rdot, t, s, theta):
    return 1e300


@inner(cache=True)
def no_land(p, t, h):
    return h


@shared(cache=True)
def no_touchdown(p, r, rdot, s, ext):
    pass


@inner(cache=True)
def no_feedback(p, t, ext):
    pass


@inner(cache=True)
def no_after_step(p, t, h, r, rdot, s, ext):
    return True


@inner(cache=True)
def no_finite(s):
    return True


@inner(cache=True)
def no_act_dyn(p, r, t, s, sdot, ext):
    pass
