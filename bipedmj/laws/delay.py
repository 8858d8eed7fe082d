"""The delay line of the muscle's positive force feedback, eq. (11): stim = stim0 + a f(t - tau).

The MTC force is stored with its rate at every accepted integrator step (times ``ht``,
values ``hf``, rates ``hdf``, ``n`` entries) and read back by cubic Hermite interpolation,
fourth order in the step (tests/test_muscle.py). A caller must only ask for the past:
``tq <= ht[n - 1]``; the integrators bound their step by the delay so every stage's delayed
argument is at or before the last accepted step.
"""

from __future__ import annotations

from .._inner import shared


@shared(cache=True)
def row_at(ht, n, tq):
    """Index of the last of the ascending times ht[:n] at or before tq (0 if none is):
    bisection, so a read of a long delay line costs log n."""
    lo, hi = 0, n - 1
    if tq >= ht[hi]:
        return hi
    while hi - lo > 1:
        mid = (lo + hi) >> 1
        if ht[mid] <= tq:
            lo = mid
        else:
            hi = mid
    return lo


@shared(cache=True, error_model="numpy")
def history_value(ht, hf, hdf, n, tq):
    """Cubic Hermite interpolation of the stored force history at time tq (ht[0] <= tq)."""
    lo = row_at(ht, n, tq)
    if lo == n - 1:
        return hf[n - 1]
    hi = lo + 1
    h = ht[hi] - ht[lo]
    s = (tq - ht[lo]) / h
    s2 = s * s
    s3 = s2 * s
    return ((2.0 * s3 - 3.0 * s2 + 1.0) * hf[lo] + (s3 - 2.0 * s2 + s) * h * hdf[lo]
            + (-2.0 * s3 + 3.0 * s2) * hf[hi] + (s3 - s2) * h * hdf[hi])
