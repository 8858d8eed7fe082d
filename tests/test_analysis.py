"""Return map, forward iteration, fixed points and multipliers."""

import math

import numpy as np
import pytest

from bipedmj import Outcome, ReferenceMap, SlipParams, fixed_points, simulate, simulate_map
from bipedmj.legs import params_for

#: Geyer et al. 2003's hopping muscle
GEYER = params_for("muscle", "geyer2003")


def test_fixed_point_residual_and_multiplier_match_forward_iteration(conservative_gait):
    params, v0, phi0 = conservative_gait
    fps = fixed_points(params, v0, phi0)
    stable = [f for f in fps if f.stable]
    assert len(stable) == 1
    fp = stable[0]
    rmap = ReferenceMap(params, phi0, v_scale=v0, rtol=1e-12)
    _, v1, d1 = rmap(fp.v, fp.delta)
    assert abs(d1 - fp.delta) < 1e-10 and fp.residual < 1e-10
    # independent estimate of the multiplier: the contraction of a small perturbation
    # under forward iteration, e_{k+1}/e_k -> lambda. e0 = 1e-4 rad keeps the quadratic term
    # (~ P'' e^2 / 2) at ~1e-4 relative to the linear one; 6 iterations stay above noise
    e = 1e-4
    d = fp.delta + e
    ratios = []
    for _ in range(6):
        _, _, dn = rmap(v0, d)
        ratios.append((dn - fp.delta) / (d - fp.delta))
        d = dn
        if abs(d - fp.delta) < 1e-8:
            break
    lam = fp.multipliers[0].real
    assert ratios[-1] == pytest.approx(lam, abs=2e-3)


def test_unstable_fixed_point_repels():
    params, v0, phi0 = SlipParams(), 5.0, math.radians(22.0)
    fps = fixed_points(params, v0, phi0)
    un = [f for f in fps if not f.stable]
    assert un, "the SLIP has a second, unstable orbit at a steeper touchdown"
    fp = un[0]
    rmap = ReferenceMap(params, phi0, v_scale=v0, rtol=1e-12)
    e = 1e-6
    _, _, d1 = rmap(v0, fp.delta + e)
    assert (d1 - fp.delta) / e == pytest.approx(fp.multipliers[0].real, rel=1e-3)


def test_multiplier_is_insensitive_to_the_difference_step(conservative_gait):
    # FD_STEP balances rounding (rtol/h) and truncation (h^2): a 4x change of h must not move it
    from bipedmj.analysis import fixed_points as poincare

    params, v0, phi0 = conservative_gait
    lam = fixed_points(params, v0, phi0)[0].multipliers[0].real
    old = poincare.FD_STEP
    try:
        poincare.FD_STEP = old * 4
        lam4 = fixed_points(params, v0, phi0)[0].multipliers[0].real
    finally:
        poincare.FD_STEP = old
    assert lam4 == pytest.approx(lam, abs=1e-6)


def test_compiled_and_python_iteration_agree(conservative_gait):
    params, v0, phi0 = conservative_gait
    fast = simulate(params, v0, phi0, delta0=0.0, time=100.0)
    slow = simulate_map(ReferenceMap(params, phi0, v_scale=v0), v0, 0.0, time=100.0)
    assert fast.outcome is slow.outcome is Outcome.PERIODIC
    assert fast.strides == slow.strides
    np.testing.assert_allclose(fast.touchdowns, slow.touchdowns, rtol=0, atol=1e-12)


def test_simulation_converges_to_the_stable_fixed_point(conservative_gait):
    params, v0, phi0 = conservative_gait
    fp = [f for f in fixed_points(params, v0, phi0) if f.stable][0]
    res = simulate(params, v0, phi0)
    assert res.outcome is Outcome.PERIODIC
    v, d = res.steady
    assert v == pytest.approx(v0, rel=1e-8)           # eq. (16): v_TD = v0
    assert d == pytest.approx(fp.delta, abs=1e-7)


def test_time_span_and_stride_count_are_honoured():
    params, v0, phi0 = SlipParams(), 5.0, math.radians(22.0)
    r = simulate(params, v0, phi0, strides=3)
    assert r.strides == 3 and r.outcome is Outcome.RUNNING
    r = simulate(params, v0, phi0, time=1.0)
    assert r.outcome is Outcome.RUNNING and 1.0 <= r.time < 1.0 + 0.5


def test_slip_is_not_self_stable_at_3_m_s():
    # Seyfarth et al. 2002: self-stable SLIP running needs v >= 3.5 m/s at k = 20 kN/m
    params = SlipParams()
    for phi in np.arange(10.0, 35.01, 0.5):
        assert not any(f.stable for f in fixed_points(params, 3.0, math.radians(phi), n_delta=91))


def test_slip_stable_band_at_5_m_s_is_about_two_degrees_wide_near_22():
    # Seyfarth et al. 2002 / Rummel & Seyfarth 2008: ~2 deg of tolerated landing angles at 5 m/s
    params = SlipParams()
    phis = np.arange(18.0, 26.01, 0.25)
    stable = [p for p in phis
              if any(f.stable for f in fixed_points(params, 5.0, math.radians(p), n_delta=91))]
    width = stable[-1] - stable[0] + 0.25
    assert stable[0] <= 22.0 <= stable[-1]
    assert 1.5 <= width <= 3.0, width
    assert len(stable) == round(width / 0.25)  # one contiguous band


def test_muscle_hop_settles_and_compares_with_geyer_2003():
    # vertical hopping (phi0 = 0, delta0 = 90 deg) from two drop speeds converges to one hop.
    # Geyer, Seyfarth & Blickhan 2003: positive force feedback hops up to 16.3 cm; leg
    # stiffness of hopping 9-27 kN/m. The hop height here is the apex above touchdown height.
    params = GEYER
    finals = []
    for v in (0.8, 2.5):
        r = simulate(params, v, 0.0, delta0=math.pi / 2, time=30.0)
        assert r.outcome is Outcome.PERIODIC
        finals.append(r.steady[0])
    assert finals[0] == pytest.approx(finals[1], rel=1e-6)
    v = finals[0]
    s = ReferenceMap(params, 0.0, v_scale=v).step(v, math.pi / 2)
    height = v * v / (2 * params.gravity)
    k_leg = s.peak_force / (params.leg_length - s.min_leg_length)
    freq = 1 / (s.t_stance + s.t_flight)
    print(f"muscle hop: height {100 * height:.2f} cm, frequency {freq:.3f} Hz, "
          f"leg stiffness {k_leg / 1e3:.2f} kN/m, peak force {s.peak_force:.0f} N")
    assert 0.10 < height <= 0.163 * 1.02
    assert 9e3 <= k_leg <= 27e3
    assert 1.0 < freq < 3.0


def test_failures_are_outcomes_not_exceptions():
    params = SlipParams()
    r = simulate(params, 1.0, math.radians(35.0))
    assert r.outcome is Outcome.BACKDROPPED and r.steady is None
    r = simulate(params, 8.0, math.radians(5.0))
    assert r.outcome is Outcome.STUMBLED
    assert not any(f.stable for f in fixed_points(params, 8.0, math.radians(5.0)))


def test_muscle_hop_fixed_point_and_its_speed_multiplier():
    # on the invariant line delta = 90 deg the hop is a fixed point; its speed multiplier
    # equals the contraction of the speed error under forward iteration (errors shrink by
    # ~0.2 per hop, so 3 hops from 1e-3 stay far above the 1e-9 integration noise)
    params = GEYER
    fps = fixed_points(params, 1.8, 0.0, n_v=12, n_delta=7)
    hop = [f for f in fps if f.delta == pytest.approx(math.pi / 2)]
    assert len(hop) == 1
    fp = hop[0]
    lam_v = min((z.real for z in fp.multipliers), key=abs)
    rmap = ReferenceMap(params, 0.0, v_scale=fp.v, rtol=1e-12)
    v = fp.v * (1 + 1e-3)
    ratios = []
    for _ in range(3):
        _, v1, d1 = rmap(v, math.pi / 2)
        assert d1 == pytest.approx(math.pi / 2, abs=1e-12)
        ratios.append((v1 - fp.v) / (v - fp.v))
        v = v1
    assert ratios[-1] == pytest.approx(lam_v, abs=5e-3)
    # a vertical leg can't hold a forward perturbation: the direction multiplier exceeds 1
    assert max(abs(z) for z in fp.multipliers) > 1 and not fp.stable


def test_oscillating_convergence_is_periodic_not_a_period_2_cycle():
    # the segmented leg at 5 m/s has multipliers near -0.9 at phi0 ~ 12 deg: there the
    # iterates alternate about the fixed point and touchdowns two strides apart agree long
    # before successive ones do. Find such a gait on the band and check the outcome.
    from bipedmj import SegmentedParams

    params, v0 = SegmentedParams(), 5.0
    for phi in np.arange(11.0, 16.0, 0.5):
        fps = [f for f in fixed_points(params, v0, math.radians(phi), n_delta=91) if f.stable]
        if fps and fps[0].multipliers[0].real < -0.8:
            break
    else:
        pytest.fail("no strongly oscillating stable orbit found on the band")
    for sim in (simulate(params, v0, math.radians(phi), delta0=fps[0].delta + 0.01),
                simulate_map(ReferenceMap(params, math.radians(phi), v_scale=v0), v0,
                             fps[0].delta + 0.01)):
        assert sim.outcome is Outcome.PERIODIC and sim.period == 1
        assert sim.steady[1] == pytest.approx(fps[0].delta, abs=1e-6)


def test_a_stride_of_zero_duration_is_not_a_gait():
    # a contact that never loads the leg returns the same touchdown state after no time; the
    # iteration must not call that PERIODIC (it would never advance in time either)
    from bipedmj.section import Stride

    class Grazing:
        params, phi0, engine = SlipParams(), 0.0, "test"

        def step(self, v, delta):
            return Stride(Outcome.OK, v, delta, 0.0, 0.0, None, 0.0, 0.0, 0.0, 1.0, 1.0)

    r = simulate_map(Grazing(), 5.0, 0.0, time=1.0)
    assert r.outcome is Outcome.STUMBLED and r.strides == 0


class _Toy:
    """A linear 1-D map delta' = c + 0.5 (delta - c) + offset that fails (STUMBLED) for
    delta in the open interval ``hole``."""

    engine = "toy"

    def __init__(self, offset=0.0, hole=(9.0, 9.0), c=0.3):
        self.params, self.phi0 = SlipParams(), 0.3
        self.offset, self.hole, self.c = offset, hole, c

    def __call__(self, v, d):
        if self.hole[0] < d < self.hole[1]:
            return int(Outcome.STUMBLED), math.nan, math.nan
        return int(Outcome.OK), v, self.c + 0.5 * (d - self.c) + self.offset


def test_a_failed_refinement_is_recorded_not_hidden():
    # the fine map's root lies 2 * offset from the coarse one (slope 1/2): 4e-8 is inside the
    # refinement bracket (+-1e-7), 1.6e-7 outside it. The second root is kept (its residual
    # 8e-8 is below the jump limit 1e-7) but flagged, and counted
    from bipedmj.analysis import fixed_points as F

    for offset, refined in ((2e-8, True), (8e-8, False)):
        rec = F.FixedPointSearch()
        (fp,), _ = F._fixed_points_1d(_Toy(), _Toy(offset), 5.0, 31, rec)
        assert fp.refined is refined and rec.unrefined == (0 if refined else 1)
        assert fp.multipliers[0].real == pytest.approx(0.5, abs=1e-9)
        expect = 0.3 + 2 * offset if refined else 0.3
        assert fp.delta == pytest.approx(expect, abs=1e-12)


def test_a_bracket_interrupted_by_a_failed_stride_is_counted():
    # the residual changes sign across a failure region and has its root inside it: Brent
    # meets a failed stride; the search counts the bracket instead of hiding it
    from bipedmj.analysis import fixed_points as F

    rec = F.FixedPointSearch()
    toy = _Toy(hole=(0.29, 0.31))
    assert F._fixed_points_1d(toy, toy, 5.0, 31, rec)[0] == []
    assert rec.failed_brackets == 1


def test_muscle_multipliers_have_the_sign_of_forward_iteration():
    """The 2-D map's multipliers with their signs, against forward iteration: the README's
    default muscle orbit at phi0 = 7.5 deg (v ~ 6.045 m/s, delta ~ 5.24 deg, multipliers
    ~ +0.983 and -0.918). Along each eigen-direction of P's Jacobian (central differences
    of one stride here, in (v, delta)) a deviation of 1e-5 (relative in v, rad in delta)
    comes back after one stride multiplied by lambda -- the -0.918 one on the other side --
    and after two by lambda^2. The quadratic term is ~1e-4 of the linear one and the
    integration noise at rtol 1e-12 ~1e-7, so the ratios hold to 1e-3; the signs differ by
    1.8."""
    from bipedmj.analysis.fixed_points import nearest_fixed_point
    from bipedmj.legs.muscle import MuscleParams

    params, phi0 = MuscleParams(), math.radians(7.5)
    fp = nearest_fixed_point(params, phi0, 6.045, math.radians(5.24))
    assert fp is not None and fp.stable
    assert fp.v == pytest.approx(6.045, abs=1e-3)
    assert fp.delta_deg == pytest.approx(5.244, abs=1e-3)
    rmap = ReferenceMap(params, phi0, v_scale=fp.v, rtol=1e-12)
    x = np.array([fp.v, fp.delta])

    def P(y):
        code, v1, d1 = rmap(y[0], y[1])
        assert code == Outcome.OK
        return np.array([v1, d1])

    scale = np.array([fp.v, 1.0])  # deviations relative in v, absolute in delta
    J = np.zeros((2, 2))
    for j in range(2):
        e = np.zeros(2)
        e[j] = 1e-5 * scale[j]
        J[:, j] = (P(x + e) - P(x - e)) / (2 * e[j])
    lam, vecs = np.linalg.eig(J)
    assert np.isreal(lam).all()
    lam, vecs = lam.real, vecs.real
    for k in range(2):
        w = vecs[:, k] / np.linalg.norm(vecs[:, k] / scale)
        e0 = 1e-5 * w
        e1 = P(x + e0) - x
        e2 = P(x + e1) - x
        np.testing.assert_allclose(e1 / e0, [lam[k]] * 2, atol=1e-3)
        np.testing.assert_allclose(e2 / e0, [lam[k] ** 2] * 2, atol=2e-3)
    # the search's multipliers, signed, are forward iteration's
    got = sorted(z.real for z in fp.multipliers)
    assert all(abs(z.imag) < 1e-12 for z in fp.multipliers)
    np.testing.assert_allclose(got, sorted(lam), atol=1e-3)
    assert got[0] == pytest.approx(-0.918, abs=2e-3) and got[1] == pytest.approx(0.983, abs=2e-3)


def test_the_search_progress_bar_ends_at_its_total(capsys):
    """The bar counts the coarse grid's strides: the roots' refinement after it used to
    push it past its total (1595 of 1464), and the first stride's kernel loading gave it
    an ETA of hours."""
    import re

    from bipedmj.analysis.fixed_points import N_DELTA_1D, search

    search(params_for("slip"), 5.0, math.radians(22.0), progress=True)
    err = capsys.readouterr().err
    counts = [(int(a), int(b)) for a, b in re.findall(r"(\d+)/(\d+) \[", err)]
    assert counts and counts[-1] == (N_DELTA_1D, N_DELTA_1D)
    assert all(n <= total for n, total in counts)
