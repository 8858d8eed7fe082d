"""The fixed-point search is complete on its window, or says what it could not search.

Facts used: a synthetic map whose fixed points and multipliers are known in closed form
(a product of two 1-D maps, with roots placed closer together than the scan's spacing and
next to the window's edges); the orbits of the muscle leg that an independent model
(scipy DOP853 at rtol 1e-12, written from the paper) found and that an earlier search
missed; the fact that a fixed point is one (its stride returns it, checked on a fresh
map); that a search's answer cannot depend on how wide a window around it is searched.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from bipedmj import Outcome, legs
from bipedmj.analysis import fixed_points as F
from bipedmj.maps import make_map
from bipedmj.section import OK

DEG = math.pi / 180.0
#: roots of the synthetic map: in v, a pair 1.7% apart (the scan's rows are 21% apart) and
#: one 1.6% inside the default window's top (12.5 m/s at v0 = 5); in delta, a pair 0.3 deg
#: apart (the scan's directions are 1.49 deg apart) and one 0.5 deg inside its top
V_ROOTS = (3.0, 3.05, 12.3)
D_ROOTS = (10.6 * DEG, 10.9 * DEG, 89.0 * DEG)


def _a(v):  # ln(v'/v) = a(v): its roots are V_ROOTS
    return 0.02 * np.prod([v - r for r in V_ROOTS]) / v ** 2


def _b(d):  # delta' - delta = b(delta): its roots are D_ROOTS
    return 0.5 * np.prod([d - r for r in D_ROOTS])


def _derivative(f, x, h=1e-6):
    return (f(x + h) - f(x - h)) / (2 * h)


class _Product:
    """P(v, delta) = (v exp(a(v)), delta + b(delta)): its fixed points are V_ROOTS x
    D_ROOTS, with multipliers 1 + v a'(v) (in ln v) and 1 + b'(delta). Strides fail above
    ``v_fail`` (a failure region next to the window's edge)."""

    engine = "toy"

    def __init__(self, v_fail=math.inf):
        self.v_fail = v_fail
        self.calls = 0

    def __call__(self, v, d):
        self.calls += 1
        if v > self.v_fail:
            return int(Outcome.STUMBLED), math.nan, math.nan
        return OK, v * math.exp(_a(v)), d + _b(d)


def _search_product(window, rmap=None, n_v=F.GRID_2D[0], n_delta=F.GRID_2D[1]):
    rmap = rmap or _Product()
    rec = F.FixedPointSearch()
    found, extra = F._fixed_points_2d(rmap, rmap, F._rows(window, n_v), n_delta, rec)
    return found, extra, rec


def _expected(window):
    return sorted((v, d) for v in V_ROOTS for d in D_ROOTS if window[0] <= v <= window[1])


@pytest.mark.parametrize("window", [(1.5, 12.5), (2.9, 12.4), (1.0, 60.0)])
def test_a_synthetic_map_yields_every_fixed_point_with_its_multipliers(window):
    # nine fixed points, four of them in two close pairs in each coordinate, and three 1.6%
    # from the window's top: each found, each once, on every window that holds them
    found, _, rec = _search_product(window)
    got = sorted((fp.v, fp.delta) for fp in found)
    want = _expected(window)
    assert len(got) == len(want), (got, want)
    # the tolerance: the Newton polish stops at a residual of 1e-12, and the roots are simple
    np.testing.assert_allclose(np.array(got), np.array(want), rtol=0, atol=1e-8)
    for fp in found:
        # the multipliers come from central differences (step 1e-4): their error is
        # O(h^2 f''') ~ 1e-7 for these cubics
        lam = sorted([1 + fp.v * _derivative(_a, fp.v), 1 + _derivative(_b, fp.delta)])
        got_lam = sorted(z.real for z in fp.multipliers)
        np.testing.assert_allclose(got_lam, lam, rtol=0, atol=1e-6)
        assert fp.stable is all(abs(x) < 1 for x in lam)
    assert not rec.families


def test_a_failure_region_next_to_the_edge_is_searched_around_and_counted():
    # strides fail above 12.4 m/s: the roots at 12.3 m/s are still found, and the curves'
    # ends say that they ended in the failure region, not at the window's edge
    rmap = _Product(v_fail=12.4)
    found, extra, _ = _search_product((1.5, 12.5), rmap)
    assert len(found) == 9
    assert dict(extra["curve_ends"]).get("failure", 0) >= 3


def test_a_family_of_fixed_points_is_reported_as_one():
    # v' = v on the whole plane and a root of delta' - delta: every point of that line is
    # fixed (a multiplier 1), so no member may be reported as an isolated fixed point
    class _Line(_Product):
        def __call__(self, v, d):
            return OK, v, d + 0.3 * (d - 0.4) * (1 + 0.1 * v)

    found, _, rec = _search_product((1.5, 12.5), _Line())
    assert found == []
    (fam,) = rec.families
    assert fam.delta == pytest.approx((0.4, 0.4), abs=1e-8)
    # traced across the window, a step (one row, ratio 1.21) at most beyond it
    assert fam.v[0] <= 1.5 * 1.22 and fam.v[1] >= 12.5 / 1.22


def test_every_stride_failing_is_said_so():
    rec = F.search(legs.get("slip").params(), 1e308, 20 * DEG)
    assert rec.points == [] and rec.coverage.all_failed
    assert rec.coverage.strides == F.N_DELTA_1D
    assert "every stride failed" in rec.describe()


MUSCLE = legs.get("muscle").params()


def _is_fixed(fp, phi0):
    # a fixed point is one: a fresh map at rtol 1e-12 returns it to 1e-9 (the search
    # accepts a polished residual of 1e-8 and reaches about 1e-12)
    code, v1, d1 = make_map(MUSCLE, phi0, v_scale=fp.v, rtol=1e-12)(fp.v, fp.delta)
    return code == OK and abs(v1 / fp.v - 1) < 1e-9 and abs(d1 - fp.delta) < 1e-9


def _points(phi0_deg, v0, v_range=None):
    rec = F.search(MUSCLE, v0, phi0_deg * DEG, v_range=v_range)
    assert all(_is_fixed(fp, phi0_deg * DEG) for fp in rec.points)
    return rec


def _same(a, b):
    # the same orbits: each polished to 1e-12 from its own seeds on its own window
    assert len(a.points) == len(b.points), (a.points, b.points)
    for p, q in zip(sorted(a.points, key=lambda f: f.v), sorted(b.points, key=lambda f: f.v)):
        assert p.v == pytest.approx(q.v, rel=1e-9) and p.delta == pytest.approx(q.delta, abs=1e-9)


def test_the_stable_orbit_at_7_5_deg_is_found_on_any_window_around_it():
    # missed before on 2-100 m/s (1464 strides whatever the window: a coarse search of a
    # wide window). The independent model: a stable orbit at 6.0452 m/s and an unstable one
    # near 2.77 m/s (delta 38.7 deg). Windows 0.3-2.5 v0, 1-50 and 2-100 m/s must agree
    default, wide, wider = _points(7.5, 6.0), _points(7.5, 6.0, (1.0, 50.0)), \
        _points(7.5, 6.0, (2.0, 100.0))
    stable = [fp for fp in default.points if fp.stable]
    assert len(stable) == 1 and stable[0].v == pytest.approx(6.0452, abs=1e-4)
    assert any(not fp.stable and fp.v == pytest.approx(2.77, abs=0.01) for fp in default.points)
    _same(default, wide)
    _same(default, wider)


def test_both_orbits_next_to_the_fold_are_found():
    # a little below the fold at phi0 ~ 13.03 deg a stable and an unstable orbit lie about
    # 0.06 m/s and 0.4 deg apart, closer than the scan's rows and directions. A saddle-node
    # pair: one real multiplier on each side of 1, the other multipliers alike
    rec = _points(13.025, 5.0)
    assert len(rec.points) == 2
    lo, hi = sorted(min((z.real for z in fp.multipliers), key=lambda x: abs(x - 1))
                    for fp in rec.points)
    assert lo < 1 < hi and hi - lo < 0.2
    assert sorted(fp.stable for fp in rec.points) == [False, True]
    _same(rec, _points(13.025, 5.0, (4.5, 5.5)))


def test_the_low_speed_orbit_at_6_39_deg_is_found():
    # the independent model's unstable orbit near 2.55 m/s, delta 44.5 deg, missed before
    # even on 2-3 m/s: found on the default window around 5 m/s and on 2-3 m/s alike
    rec = _points(6.39, 5.0)
    low = [fp for fp in rec.points if fp.v < 3.0]
    assert len(low) == 1 and not low[0].stable
    assert low[0].v == pytest.approx(2.55, abs=0.01) and low[0].delta_deg == pytest.approx(44.5, abs=0.1)
    narrow = _points(6.39, 5.0, (2.0, 3.0))
    _same(type(rec)(points=low), narrow)
