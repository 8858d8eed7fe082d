"""Physics facts that each catch a one-line mutation of a force law or its packing on
their own (not through a stored number, not through a cross-check that shares the law):

* the two-segment leg at rest angles other than the default: its spring is relaxed at
  touchdown and lift-off, so a stride returns the touchdown speed (energy conserved, the
  same height) in both engines, and its force is -dE/dr of its energy;
* Geyer et al.'s force-velocity relation at values written out from the published
  formula (K = 5, N = 1.5): the isometric 1, zero at -v_max, the eccentric asymptote;
* the GRF off the periodic orbit, where the horizontal impulse is not zero: it is the
  momentum change for every leg, and fx brakes first and propels last.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from bipedmj import legs
from bipedmj.analysis.grf import stance_grf
from bipedmj.laws.muscle import ECC_SHAPE, force_velocity, fv_asymptote
from bipedmj.legs.segmented import SegmentedParams, energy, force
from bipedmj.maps import make_map

DEG = math.pi / 180


@pytest.mark.parametrize("engine, tol", [("reference", 1e-9), ("mujoco", 1e-6)])
@pytest.mark.parametrize("psi0", [150.0, 160.0, 178.0])
def test_the_segmented_leg_at_other_rest_angles_returns_its_touchdown_speed(psi0, engine, tol):
    # the spring is relaxed at touchdown and at lift-off (the leg's rest length is its
    # touchdown length), so no energy stays in it: v' = v. A pack that ignored the rest
    # angle (the default 170 deg hard-wired) leaves the spring loaded at lift-off and misses
    # this by >1e-3. Tolerances: the reference at rtol 1e-10 (measured <1e-11), MuJoCo's
    # RK4 at its default steps (measured <1e-7)
    P = SegmentedParams(knee_rest_angle=psi0 * DEG)
    phi0 = 28.0 * DEG  # where strides from these starts lift off for all three angles
    rmap = make_map(P, phi0, engine=engine, v_scale=5.0)
    ran = 0
    for v, d in ((5.0, 0.0), (5.0, 3.0 * DEG), (5.0, 6.0 * DEG)):
        s = rmap.step(v, d)
        if s.outcome.name != "OK":
            continue
        ran += 1
        assert abs(s.v - v) <= tol * v, (psi0, v, d, s.v)
    assert ran == 3


@pytest.mark.parametrize("psi0", [150.0, 178.0])
def test_the_segmented_force_is_minus_the_energys_derivative(psi0):
    P = SegmentedParams(knee_rest_angle=psi0 * DEG)
    r0 = P.touchdown_length
    assert force(P, r0) == 0.0 and energy(P, r0) == 0.0
    for x in (0.99, 0.95, 0.9, 0.8):
        r, h = x * r0, 1e-6 * r0
        dE = (energy(P, r + h) - energy(P, r - h)) / (2 * h)
        assert force(P, r) > 0
        assert force(P, r) == pytest.approx(-dE, rel=1e-6)


def test_the_force_velocity_relation_is_geyers_published_one():
    # f_v = (vmax + v) / (vmax - K v) shortening, N + (N - 1)(v - vmax)/(7.56 K v + vmax)
    # lengthening (Geyer, Seyfarth & Blickhan 2003), K = 5, N = 1.5: values written out
    vmax, K, N = 1.2, 5.0, 1.5
    assert ECC_SHAPE == 7.56
    cases = {0.0: 1.0, -vmax: 0.0, -0.5 * vmax: 0.5 / 3.5, 0.5 * vmax: 1.5 - 0.25 / 19.9,
             vmax: 1.5, 10 * vmax: 1.5 + 0.5 * 9 / 379.0}
    for v, want in cases.items():
        assert force_velocity(v, vmax, K, N) == pytest.approx(want, rel=1e-14, abs=1e-15), v
    assert fv_asymptote(K, N) == pytest.approx(1.5 + 0.5 / 37.8, rel=1e-15)
    assert force_velocity(1e9 * vmax, vmax, K, N) == pytest.approx(1.5 + 0.5 / 37.8, rel=1e-8)
    assert force_velocity(-2 * vmax, vmax, K, N) == 0.0  # faster than vmax: no force
    # monotonic through the isometric point
    vs = np.linspace(-vmax, 3 * vmax, 401)
    f = np.array([force_velocity(x, vmax, K, N) for x in vs])
    assert (np.diff(f) > 0).all()


@pytest.mark.parametrize("leg", ["slip", "segmented", "damped", "muscle"])
def test_the_grf_off_the_orbit_is_the_momentum_change_and_brakes_then_propels(leg):
    # 3 deg steeper than the leg's gait: the stride is not symmetric and its horizontal
    # impulse is not zero (at a periodic orbit it is, which hid a wrong sign of fx). The
    # impulse matches m dv to the GRF test's MOMENTUM_RTOL (1e-9 of m v); fx < 0 at the
    # start of stance (the leg ahead of the mass) and > 0 at its end (behind it)
    P = legs.get(leg).params()
    v, phi0, delta = legs.get(leg).gait
    g = stance_grf(P, v, math.radians(delta + 3.0), math.radians(phi0), n=401)
    m = P.mass
    jx, jz = g.impulse()
    assert abs(jx) > 1e-3 * m * v  # a real horizontal impulse
    assert abs(jx - m * (g.v_lo[0] - g.v_td[0])) <= 1e-9 * m * v
    assert abs(jz - m * P.gravity * g.stance_time - m * (g.v_lo[1] - g.v_td[1])) <= 1e-9 * m * v
    if leg != "damped":  # (its hip torque pushes forward through the whole stance)
        k = len(g.t) // 10
        assert (g.fx[1:k] < 0).all() and (g.fx[-k:-1] > 0).all()


@pytest.mark.parametrize("psi0", [150.0, 160.0, 178.0])
def test_the_segmented_stance_conserves_the_energy_of_its_own_rest_angle(psi0):
    # along the compiled stance, kinetic + gravitational + the knee spring's energy (the
    # Python law, c (psi0 - psi)^2 / 2 at this rest angle) stays constant. The kernel
    # conserves whatever potential its packed force has, so a v' = v check cannot see a
    # wrong packed rest angle (the spring then holds the same energy at both ends); this
    # one does (the default 170 deg hard-wired in the pack: a drift of ~1e-2 of the
    # kinetic energy). Tolerance: rtol 1e-12 integration, measured <1e-11; 1e-9
    from bipedmj import ReferenceMap

    P = SegmentedParams(knee_rest_angle=psi0 * DEG)
    v, r0, m = 5.0, P.touchdown_length, P.mass
    stride, rows = ReferenceMap(P, 28.0 * DEG, v_scale=v, rtol=1e-12).stance_trajectory(
        v, 3.0 * DEG)
    assert stride.outcome.name == "OK"
    r, phi = rows[:, 1] * r0, rows[:, 2]
    rdot, phidot = rows[:, 3] * v, rows[:, 4] * v / r0
    e = 0.5 * m * (rdot ** 2 + (r * phidot) ** 2) + m * P.gravity * r * np.cos(phi) \
        + np.array([energy(P, x) for x in r])
    assert np.ptp(e) <= 1e-9 * 0.5 * m * v * v
    # relaxed at touchdown: zero to the rounding of psi = 2 asin(r / 2s) (~1e-15 rad, x c)
    assert abs(force(P, r[0])) <= 1e-9 and energy(P, r[0]) <= 1e-18
