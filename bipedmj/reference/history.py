"""The reference stance's memory and its discontinuities, for any leg: the delay line's
window, the breakpoints, and the root of an event on a step's dense output.

* **Delay line**: a leg whose rates read its own past (the muscle's delayed feedback) keeps
  every accepted step's dense output in a line ``(times, rows, count)`` it defines
  (:class:`bipedmj.legs.base.ReferenceLeg`'s ``memory``); a step reads only the
  :func:`window` of rows its delayed arguments can reach.
* **Breakpoints**: instants where a derivative of the right-hand side jumps and a step must
  end (for the muscle: the feedback's switch-on at t = delay, its echoes one delay later),
  an ascending list the leg's memory pushes to.
* **Events on the dense output**: :func:`dense_root`, the root (the engines' shared
  Illinois iteration, :mod:`bipedmj.roots`) that locates lift-off and the leg's mode
  switches inside an accepted step.
"""

from __future__ import annotations

import numba as nb

from .._inner import inner
from .._static import Static
from ..laws.delay import row_at
from ..roots import illinois
from .dop853 import interp

#: pending breakpoints held at once (later ones are dropped: they only refine accuracy)
N_BREAKS = 32
#: no pending breakpoint
NO_BREAK = 1e300


# inlined into its caller (numba's IR), so it is compiled with the caller's flags: the
# views it returns are reference-counted in a leg's kernel that counts them and not in one
# compiled without (:mod:`.kernels`); a shared compiled copy would serve one of them wrongly
@nb.njit(inline="always")
def window(ht, hc, nh, t_from, on):
    """The rows of the delay line a step starting at t can read (its delayed arguments lie
    at or after t_from = t - delay), as views, so each read searches a few rows, not all;
    none while the feedback is off."""
    if not on or nh == 0:
        return ht[:0], hc[:0], 0
    lo = row_at(ht, nh, t_from)
    return ht[lo:nh], hc[lo:nh], nh - lo


@inner(cache=True)
def push_break(bp, nbp, tb):
    """Insert breakpoint tb into the ascending pending list bp[:nbp]; returns the count."""
    if nbp == bp.shape[0]:
        if tb >= bp[nbp - 1]:
            return nbp
        nbp -= 1  # drop the latest to make room
    i = nbp
    while i > 0 and bp[i - 1] > tb:
        bp[i] = bp[i - 1]
        i -= 1
    bp[i] = tb
    return nbp + 1


@inner(cache=True)
def pop_break(bp, nbp):
    """Remove the earliest pending breakpoint; returns the count."""
    for i in range(nbp - 1):
        bp[i] = bp[i + 1]
    return nbp - 1


@inner(cache=True)
def next_break(bp, nbp):
    return bp[0] if nbp > 0 else NO_BREAK


@inner(error_model="numpy", _nrt=False)
def _on_dense(ctx, x):
    """The event ``ev.value(gp, y)`` at the fraction x of the step, ``ctx = (ev, gp, dn)``."""
    ev, gp, dn = ctx
    y, F7, n, tmp = dn
    interp(y, F7, x, n, tmp)
    return ev.value(gp, tmp)


#: an event's value at a fraction of the step, from its dense output
_DENSE = Static("dense output", inline=True, value=_on_dense)
#: done when g is exactly zero or the bracket of fractions is 1e-15 wide
_DENSE_STOP = (0.0, 1e-15, 0.0, 100)


@inner(error_model="numpy", _nrt=False)
def dense_root(ev, gp, dn, xa, ga, xb, gb):
    """Fraction in (xa, xb] of the step where the event ``ev.value(gp, y)`` (``ev`` a record
    of :mod:`bipedmj._static`) changes sign on the step's dense output ``dn = (y, F7, n,
    tmp)`` (y the step's start state, n the states, tmp scratch), given its values ga, gb at
    the ends (:func:`bipedmj.roots.illinois`); the result lies on the far side of the sign
    change (for lift-off: unloaded)."""
    return illinois(_DENSE, (ev, gp, dn), (xa, ga, xb, gb), -1.0, _DENSE_STOP)[2]
