"""Flip bifurcations classified (bipedmj.analysis.flips) and the class checked against what
the normal form predicts and what forward iteration does, not against stored numbers."""

from __future__ import annotations

import math

import pytest

from bipedmj import legs
from bipedmj.analysis.continuation import continue_fixed_points
from bipedmj.analysis.flips import CLASS_STEP, classify_flip, normal_form


class _Cubic:
    """A 1-D 'map' P(d) = d* - x + a x^2 + b x^3, x = d - d*, in the ReturnMap's call form."""

    def __init__(self, d0, a, b):
        self.d0, self.a, self.b = d0, a, b

    def __call__(self, v, d):
        x = d - self.d0
        return 0, v, self.d0 - x + self.a * x * x + self.b * x ** 3


def test_normal_form_recovers_a_known_cubic():
    """For a cubic the differences are exact up to rounding: a and b to 1e-6 (the third
    difference divides rounding ~1e-16 by h^3 = 1e-9), lambda's central difference -1 + b h^2
    (its truncation error, exactly)."""
    lam, a, b = normal_form(_Cubic(0.3, -3.9, -59.0), 5.0, 0.3)
    assert lam == pytest.approx(-1.0 - 59.0 * CLASS_STEP ** 2, abs=1e-9)
    assert a == pytest.approx(-3.9, rel=1e-6) and b == pytest.approx(-59.0, rel=1e-6)
    lam, a, b = normal_form(_Cubic(0.3, 2.0, 1.0), 5.0, 0.3)  # a supercritical one: c = 5
    assert a * a + b == pytest.approx(5.0, rel=1e-6)


@pytest.mark.parametrize("leg", ["slip", "segmented"])
def test_the_passive_legs_flips_at_5_m_s_are_subcritical_and_checked(leg):
    """At 5 m/s each passive leg's stable band ends below at a flip. Its normal-form
    coefficient c < 0 (subcritical), and two independent checks agree with it: on the
    stable side, where |lambda| = 1 - 1e-3, the map has an unstable period-2 cycle whose
    half-amplitude is sqrt(|eps| / |c|) to 5 % (the normal form's leading order: measured
    0.2 % SLIP, 0.3 % segmented), and a run started 1e-4 rad off the orbit on the unstable
    side (|lambda| = 1 + 1e-3) leaves it and fails instead of settling on a cycle."""
    P = legs.get(leg).params()
    br = continue_fixed_points(P, 5.0, start=(math.radians(22.0), math.radians(10.0)),
                               lo=math.radians(5.0), hi=math.radians(35.0))
    flip = br.of_type("flip")[0]
    below = [p for p in br.points if p.param < flip.param_value]
    assert below and not min(below, key=lambda p: flip.param_value - p.param).stable
    fc = classify_flip(P, 5.0, flip.delta, flip.param_value, unstable_side=-1)
    assert fc.kind == "subcritical" and fc.coefficient < -10.0
    assert fc.eps == pytest.approx(1e-3, rel=0.1)
    assert fc.amplitude == pytest.approx(fc.predicted, rel=0.05)
    assert fc.outcome in ("STUMBLED", "BACKDROPPED") and fc.period == 0
    assert fc.confirmed
    # the flip's own multiplier by the normal form's differences: -1 to their truncation
    # b h^2 (~6e-5 at h = 1e-3)
    from bipedmj.maps import make_map

    lam, _, b = normal_form(make_map(P, flip.param_value, v_scale=5.0, rtol=1e-12), 5.0,
                            flip.delta)
    assert abs(lam + 1.0) <= 2 * abs(b) * CLASS_STEP ** 2 + 1e-6


def test_the_muscle_flip_that_ends_its_band_is_subcritical():
    """The default muscle's stable orbits end at a flip at phi0 = 6.4139 deg (6.2845 m/s);
    just past it (|lambda| = 1 + 1e-3) a run from next to the orbit does not settle on a
    period-2 cycle but fails: subcritical by the forward check (2-D: no normal form)."""
    from bipedmj.analysis.fixed_points import nearest_fixed_point

    P = legs.get("muscle").params()
    phi = math.radians(6.413927893051388)
    fp = nearest_fixed_point(P, phi, 6.2845, math.radians(4.38))
    assert fp is not None and min(abs(m + 1.0) for m in fp.multipliers) < 1e-4
    fc = classify_flip(P, fp.v, fp.delta, phi, unstable_side=-1, two_d=True)
    assert fc.kind == "subcritical" and fc.period != 2 and fc.confirmed
    assert fc.outcome not in ("PERIODIC", "RUNNING")
