"""The root of an event on one step, for both engines: Illinois iteration on a bracket.

Each engine locates its events (lift-off, touchdown, the muscle's mode switches) as the
root of an event function inside one step: the reference on the step's dense output
(:func:`bipedmj.reference.history.dense_root`), the MuJoCo engine by re-taking the step
with a shorter length (:mod:`bipedmj.engine.events`). Both search with this one function;
what differs is only how a point of the step is evaluated, a record of :mod:`bipedmj._static`
whose ``value(ctx, x)`` is the event function at x.

Illinois iteration (Dowell & Jarratt 1971, BIT 11:168) is regula falsi whose retained end's
value is halved when the same end is kept twice, so the bracket shrinks from both ends and
convergence is superlinear; it never leaves the bracket, so a root is found wherever the
event function is continuous.
"""

from __future__ import annotations

from ._inner import inner


@inner(error_model="numpy")
def illinois(fn, ctx, bracket, guess, stop):
    """Root of g(x) = ``fn.value(ctx, x)`` in ``bracket = (xa, ga, xb, gb)``, ga and gb of
    opposite signs. ``guess`` in (xa, xb) replaces the first secant point (outside: none);
    ``stop = (g_tol, x_tol, x_rel, max_iter)``: done when |g| <= g_tol or the bracket is no
    wider than x_tol + x_rel |xb|.

    Returns (x, g, x_far): the last point evaluated and g there (an engine that evaluates by
    moving its state is left there), and the bracket's end on the far side of the sign
    change from xa (for lift-off: unloaded).
    """
    xa, ga, xb, gb = bracket
    g_tol, x_tol, x_rel, max_iter = stop
    side = 0
    xc, gc = xb, gb
    for it in range(max_iter):
        xc = xb - gb * (xb - xa) / (gb - ga) if gb != ga else 0.5 * (xa + xb)
        if it == 0 and xa < guess < xb:
            xc = guess
        if not (xa < xc < xb):
            xc = 0.5 * (xa + xb)
        gc = fn.value(ctx, xc)
        if abs(gc) <= g_tol:
            # on the root (to g_tol): it is both ends. Kept as xa instead (g = 0 is not
            # > 0), the far end xb would stay wherever the bracket last left it, up to the
            # whole step away: a muscle stride whose mode switch met an exact 0 of q - 1
            # was cut at half its step (tests/test_smooth.py)
            xb, gb = xc, gc
            break
        if (gc > 0.0) == (ga > 0.0):
            xa, ga = xc, gc
            if side == 1:
                gb *= 0.5  # Illinois: keep the bracket shrinking from both ends
            side = 1
        else:
            xb, gb = xc, gc
            if side == -1:
                ga *= 0.5
            side = -1
        if abs(gc) <= g_tol or xb - xa <= x_tol + x_rel * abs(xb):
            break
    return xc, gc, xb
