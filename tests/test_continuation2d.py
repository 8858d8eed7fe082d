"""Continuation of the muscle's 2-D touchdown map in phi0 (bipedmj.analysis.continuation2d):
from its stable orbit at 7.5 deg the branch's stability ends at a flip below and a fold
above; at each located point a multiplier is -1 resp. +1 to 1e-6 (the map's own central
differences at the point), the stable points lie between them, and the fastest stable
orbit of the branch is the one next to the flip."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bipedmj import MuscleParams
from bipedmj.analysis.continuation2d import continue_2d
from bipedmj.analysis.fixed_points import jacobian
from bipedmj.maps import make_map


@pytest.fixture(scope="module")
def branch():
    return continue_2d(MuscleParams(), math.radians(7.5), 6.045209, math.radians(5.244289),
                       lo=math.radians(4.0), hi=math.radians(16.0))


def test_the_stable_band_ends_at_a_flip_and_a_fold(branch):
    pts, bifs = branch
    stable = [p for p in pts if p.stable]
    lo_edge, hi_edge = min(p.phi0 for p in stable), max(p.phi0 for p in stable)
    flip = min((b for b in bifs if b.type == "flip"), key=lambda b: abs(b.phi0 - lo_edge))
    fold = min((b for b in bifs if b.type == "fold"), key=lambda b: abs(b.phi0 - hi_edge))
    assert flip.phi0 < math.radians(7.5) < fold.phi0
    assert flip.phi0 <= lo_edge and hi_edge <= fold.phi0
    # the grid's band (README: 6.25-13 deg) lies within the located edges' cells
    assert 6.0 < math.degrees(flip.phi0) < 6.75 and 12.75 < math.degrees(fold.phi0) < 13.25
    for b, target in ((flip, -1.0), (fold, 1.0)):
        J = jacobian(make_map(MuscleParams(), b.phi0, v_scale=b.v, rtol=1e-12), b.v, b.delta)
        lam = np.linalg.eigvals(J)
        assert min(abs(lam - target)) < 1e-6
    fastest = max(stable, key=lambda p: p.v)
    assert abs(fastest.phi0 - flip.phi0) < math.radians(0.1) and fastest.v < flip.v + 1e-3


def test_a_speed_window_cuts_the_branch_at_its_first_step_outside(branch):
    """Bounded in speed (the reproduction's branches: 1.8-15 m/s), the branch is the
    unbounded one's points up to the first outside the window on either side of its
    start, bit for bit (the same steps in the same order), with the bifurcations located
    between them."""
    pts, bifs = branch
    cap = 6.5  # m/s: between the start's 6.05 m/s and the fastest point of the branch
    assert max(p.v for p in pts) > cap
    start = next(k for k, p in enumerate(pts) if p.phi0 == math.radians(7.5))
    lo = start
    while lo > 0 and pts[lo - 1].v <= cap:
        lo -= 1
    hi = start
    while hi < len(pts) - 1 and pts[hi + 1].v <= cap:
        hi += 1
    cut, cut_bifs = continue_2d(MuscleParams(), math.radians(7.5), 6.045209,
                                math.radians(5.244289), lo=math.radians(4.0),
                                hi=math.radians(16.0), speeds=(0.0, cap))
    assert cut == pts[lo:hi + 1] and len(cut) < len(pts)
    # the flip (6.28 m/s) and the upper fold (5.01 m/s) inside, the lower fold (7.50) not
    assert cut_bifs == [b for b in bifs if b.v <= cap] and len(cut_bifs) == len(bifs) - 1


#: (phi0 deg, v m/s, delta deg) ranges of touchdown states around each leg's orbit, the last
#: three angles drawn up to 40 deg, beyond its band
_AIM_RANGES = {"slip": ((20.0, 24.0), (4.5, 6.0), (4.0, 10.0)),
               "muscle": ((4.0, 24.0), (3.0, 7.0), (2.0, 12.0))}


@pytest.mark.parametrize("model", ["slip", "muscle"])
def test_a_map_aimed_in_place_strides_as_a_new_map_bit_for_bit(model):
    """The continuation moves one reference map to each (phi0, v) (ReferenceMap.aim)
    instead of making a map per stride. Its buffer still holds the strides before (the
    muscle's delay line, the stance's work): every stride, and the locked methods' one
    (``step``, on a buffer of their own), must be a new map's exactly, failures included.
    Compared by repr, which is exact for floats and equal for NaNs."""
    import bipedmj

    params = bipedmj.params_for(model)
    (a, b), (v_lo, v_hi), (d_lo, d_hi) = _AIM_RANGES[model]
    rng = np.random.default_rng(7)
    aimed = make_map(params, math.radians(7.5), v_scale=5.0, rtol=1e-12)
    codes = []
    for k in range(12):
        phi0 = math.radians(rng.uniform(a, b if k < 9 else 40.0))
        v, delta = rng.uniform(v_lo, v_hi), math.radians(rng.uniform(d_lo, d_hi))
        new = make_map(params, phi0, v_scale=v, rtol=1e-12)
        result = aimed.aim(phi0, v)(v, delta)
        assert repr(result) == repr(new(v, delta))
        assert repr(aimed.step(v, delta)) == repr(new.step(v, delta))
        codes.append(result[0])
    assert codes.count(0) >= 3 and len(codes) - codes.count(0) >= 2, codes  # both kinds
