"""The compiled reference stance against independent facts: energy, scipy, symmetry, scaling."""

import math

import numpy as np
import pytest

from bipedmj import MuscleParams, Outcome, ReferenceMap, SegmentedParams, SlipParams, fixed_points
from bipedmj.baseline import baseline_stride
from bipedmj.laws.legs import segmented_energy, spring_energy
from bipedmj.legs import params_for

#: Geyer et al. 2003's hopping muscle
GEYER = params_for("muscle", "geyer2003")


def _energy(params, rows, v_scale):
    """Total energy (J) along stance rows (t, rho, phi, rho', phi', ...) in SI."""
    r0 = params.touchdown_length
    r = rows[:, 1] * r0
    vr, vt = rows[:, 3] * v_scale, rows[:, 1] * rows[:, 4] * v_scale
    kin = 0.5 * params.mass * (vr**2 + vt**2)
    grav = params.mass * params.gravity * r * np.cos(rows[:, 2])
    if isinstance(params, SlipParams):
        el = np.array([spring_energy(x, r0, params.stiffness, params.exponent) for x in r])
    else:
        el = np.array([segmented_energy(x, params.segment_length, params.knee_stiffness,
                                        params.knee_rest_angle) for x in r])
    return kin + grav + el


@pytest.mark.parametrize("delta_deg", [0.0, 5.0, 15.0])
def test_energy_is_conserved_over_a_stride(conservative_gait, delta_deg):
    params, v0, phi0 = conservative_gait
    rmap = ReferenceMap(params, phi0, v_scale=v0, rtol=1e-10)
    stride, rows = rmap.stance_trajectory(v0, math.radians(delta_deg))
    assert stride.outcome is Outcome.OK
    # v_TD = v0 (eq. 16): the stride's energy error is bounded by the tolerance per step
    # times the number of steps (~30): 1e-10 * 30 << 1e-8
    assert stride.v == pytest.approx(v0, rel=1e-8)
    E = _energy(params, rows, v0)
    assert np.ptp(E) / E[0] < 1e-8


def test_error_shrinks_with_the_tolerance():
    params, v0, phi0 = SlipParams(), 5.0, math.radians(22.0)
    exact = ReferenceMap(params, phi0, v_scale=v0, rtol=1e-14)(v0, 0.1)[2]
    errs = [abs(ReferenceMap(params, phi0, v_scale=v0, rtol=tol)(v0, 0.1)[2] - exact)
            for tol in (1e-6, 1e-8, 1e-10)]
    assert errs[0] > errs[1] > errs[2]
    assert errs[2] < 1e-9


@pytest.mark.parametrize("delta_deg", [0.0, 10.0, 25.0])
def test_events_match_a_tight_scipy_solution(conservative_gait, delta_deg):
    # independent formulation: Cartesian SI coordinates, scipy DOP853 at rtol 1e-13,
    # flight integrated numerically. Agreement to 1e-8 is set by our rtol = 1e-10 times the
    # ~30 steps and the conditioning of the event (|d rho/dt| ~ 1 at lift-off).
    params, v0, phi0 = conservative_gait
    d = math.radians(delta_deg)
    ours = ReferenceMap(params, phi0, v_scale=v0, rtol=1e-10).step(v0, d)
    ref = baseline_stride(params, phi0, v0, d, rtol=1e-13, atol=1e-14)
    assert ours.outcome is Outcome.OK and ref.ok
    assert ours.t_stance == pytest.approx(ref.t_stance, rel=1e-8, abs=1e-10)
    assert ours.t_flight == pytest.approx(ref.t_flight, rel=1e-8, abs=1e-10)
    assert ours.delta == pytest.approx(ref.delta, abs=1e-8)
    assert ours.v == pytest.approx(ref.v, rel=1e-9)
    # the lift-off state, mapped to Cartesian
    lo = ours.liftoff
    r0 = params.touchdown_length
    x, y = lo.rho * r0 * math.sin(lo.phi), lo.rho * r0 * math.cos(lo.phi)
    assert x == pytest.approx(ref.liftoff[0], abs=1e-9)
    assert y == pytest.approx(ref.liftoff[1], abs=1e-9)


def test_periodic_orbit_is_symmetric(conservative_gait):
    # at the fixed point the stance is symmetric about the vertical: phi_LO = -phi_TD,
    # rho'_LO = -rho'_TD, phi'_LO = phi'_TD (time reversal of a conservative system)
    params, v0, phi0 = conservative_gait
    fp = [f for f in fixed_points(params, v0, phi0) if f.stable][0]
    s = ReferenceMap(params, phi0, v_scale=v0, rtol=1e-12).step(fp.v, fp.delta)
    lo = s.liftoff
    assert lo.phi == pytest.approx(phi0, abs=1e-9)
    assert lo.rho == pytest.approx(1.0, abs=1e-12)
    assert lo.drho == pytest.approx(-s.touchdown_drho, abs=1e-8)
    assert lo.dphi == pytest.approx(s.touchdown_dphi, abs=1e-8)


def test_same_orbit_in_si_and_in_kappa_gamma():
    # the map depends on (kappa, gamma, phi0) only: a heavy, long-legged runner on another
    # planet with the same groups has the same delta*, and so has the dimensionless SLIP
    # (m = r0 = v0 = 1, k = kappa, g = gamma)
    base = SlipParams()
    v0, phi0 = 5.0, math.radians(22.0)
    kappa, gamma = base.kappa(v0), base.gamma(v0)
    other_v = 7.0
    other = SlipParams(mass=120.0, leg_length=1.3, gravity=gamma * other_v**2 / 1.3,
                       stiffness=kappa * 120.0 * other_v**2 / 1.3**2)
    unit = SlipParams(mass=1.0, leg_length=1.0, gravity=gamma, stiffness=kappa)
    assert other.kappa(other_v) == pytest.approx(kappa) and other.gamma(other_v) == pytest.approx(gamma)
    d = [fixed_points(p, v, phi0)[0].delta for p, v in ((base, v0), (other, other_v), (unit, 1.0))]
    assert d[1] == pytest.approx(d[0], abs=1e-10) and d[2] == pytest.approx(d[0], abs=1e-10)


def test_stumbling_and_backdropping_are_classified():
    slip = SlipParams()
    # steep leg at low speed: the mass can't vault over the foot and falls back
    s = ReferenceMap(slip, math.radians(35.0), v_scale=1.0).step(1.0, 0.0)
    assert s.outcome is Outcome.BACKDROPPED
    # flat leg, fast: the stance sends the mass down; it can't reach touchdown height again
    s = ReferenceMap(slip, math.radians(5.0), v_scale=5.0).step(5.0, 0.0)
    assert s.outcome is Outcome.STUMBLED
    # a velocity pointing backwards is a backdrop before any stance
    s = ReferenceMap(slip, math.radians(20.0), v_scale=5.0).step(5.0, math.radians(95.0))
    assert s.outcome is Outcome.BACKDROPPED


#: a pre-activated muscle with its CE at the optimum at touchdown (the knee's reference angle
#: at the touchdown angle): strong from the first instant of stance
STRONG_MUSCLE = dict(stim0=0.3, feedback_gain=1.0, knee_ref_angle=math.radians(163.78))


def test_muscle_delay_line_is_as_accurate_as_the_integration_for_any_step():
    # the delay line stores each step's 7th-order dense output, so steps up to the delay
    # (15 ms) read the delayed force to the integration tolerance: bounding them at a
    # sixteenth of the delay must not move the stride beyond it (measured 3e-12 at rtol
    # 1e-11; the cubic Hermite delay line it replaced moved it by ~1e-7 rad)
    from bipedmj.legs import muscle as R

    params = MuscleParams(**STRONG_MUSCLE)
    rmap = ReferenceMap(params, math.radians(7.5), v_scale=6.3, rtol=1e-11)
    base = rmap(6.304, math.radians(6.97))
    rmap.p[R.P_MAXSTEP] = params.delay / 16
    fine = rmap(6.304, math.radians(6.97))
    assert base[0] == fine[0] == 0
    assert base[1] == pytest.approx(fine[1], rel=1e-10)
    assert base[2] == pytest.approx(fine[2], abs=1e-10)


@pytest.mark.parametrize("case", ["hop", "run"])
def test_muscle_stance_matches_an_independent_scipy_solution(case):
    # scipy's DOP853 in Cartesian coordinates with the CE length as state, natural branches
    # and the delay by the method of steps (tests/scipy_muscle.py), against the reference's
    # SE-elongation state, frozen branches located as events and dense delay line. Measured
    # at rtol 1e-12: 2e-12 s, 3e-11 m/s; at the default rtol 1e-9: 1.3e-9 s, 8e-9 m/s.
    from scipy_muscle import muscle_stance

    if case == "hop":
        params, phi0, v, delta = GEYER, 0.0, 1.7828, math.pi / 2
    else:
        params, phi0, v, delta = (MuscleParams(**STRONG_MUSCLE), math.radians(7.5), 6.304,
                                  math.radians(6.97))
    t_ref, v_ref = muscle_stance(params, v, delta, phi0)
    for rtol, tol_t, tol_v in ((1e-12, 1e-10, 1e-9), (None, 1e-8, 5e-8)):
        s, _ = ReferenceMap(params, phi0, v_scale=v, rtol=rtol).stance_trajectory(v, delta)
        lo = s.liftoff
        vx = (lo.drho * math.sin(lo.phi) + lo.rho * lo.dphi * math.cos(lo.phi)) * v
        vy = (lo.drho * math.cos(lo.phi) - lo.rho * lo.dphi * math.sin(lo.phi)) * v
        assert s.t_stance == pytest.approx(t_ref, abs=tol_t)
        assert math.hypot(vx - v_ref[0], vy - v_ref[1]) < tol_v


def test_muscle_feedback_starts_exactly_one_delay_after_touchdown():
    # eq. (11) with a true delay: for t < tau_delay the stimulation is stim0 = act(0), so the
    # activation stays exactly at stim0; right after tau_delay the fed-back force raises it
    params = GEYER
    v0 = 1.8
    rmap = ReferenceMap(params, 0.0, v_scale=v0)
    s, rows = rmap.stance_trajectory(v0, math.pi / 2)
    t, act = rows[:, 0], rows[:, 5]
    before = t <= params.delay * (1 - 1e-9)
    assert np.any(before) and np.all(act[before] == params.stim0)
    after = (t > params.delay) & (t < params.delay + 0.01)
    assert np.all(act[after] > params.stim0)
    # a step lands on the switch-on instant (breakpoint), to rounding
    assert np.min(np.abs(t - params.delay)) < 1e-12


def _linear_hop_stance_time(m, k, g, v):
    """Contact time of a mass dropping at speed v on a linear spring, from rest length back to it.

    Harmonic motion about the static sag mg/k: t = (pi + 2 atan(g / (omega v))) / omega.
    """
    w = math.sqrt(k / m)
    return (math.pi + 2 * math.atan(g / (w * v))) / w


@pytest.mark.parametrize("v", [0.5, 1.5, 3.0])
def test_vertical_slip_hop_matches_the_analytic_contact_time(v):
    p = SlipParams()
    s = ReferenceMap(p, 0.0, v_scale=v).step(v, math.pi / 2)
    assert s.outcome is Outcome.OK
    exact = _linear_hop_stance_time(p.mass, p.stiffness, p.gravity, v)
    assert s.t_stance == pytest.approx(exact, rel=1e-9)
    assert s.v == pytest.approx(v, rel=1e-9) and s.delta == pytest.approx(math.pi / 2, abs=1e-12)
    assert s.t_flight == pytest.approx(2 * v / p.gravity, rel=1e-9)


def test_segmented_leg_is_a_linear_spring_for_small_compression():
    # linearising eq. (6) about the rest angle gives k_eff = c / (s cos(psi0/2))^2. With a stiff
    # knee at psi0 = 120 deg the hop compresses the leg by ~0.5 %, the lever s cos(psi/2)
    # changes by ~1.5 % and the contact time by well under 2 %
    seg = SegmentedParams(knee_rest_angle=math.radians(120.0), knee_stiffness=5e4)
    k_eff = seg.knee_stiffness / (seg.segment_length * math.cos(seg.knee_rest_angle / 2)) ** 2
    v = 0.3
    s = ReferenceMap(seg, 0.0, v_scale=v).step(v, math.pi / 2)
    assert 1 - s.min_leg_length / seg.touchdown_length < 0.01
    exact = _linear_hop_stance_time(seg.mass, k_eff, seg.gravity, v)
    assert s.t_stance == pytest.approx(exact, rel=2e-2)
    assert s.t_stance != pytest.approx(exact, rel=1e-4)  # and the nonlinearity is visible




@pytest.mark.parametrize("v0, phi_deg", [(1.0, 0.0), (1.0, 3.0), (3.0, 1.0), (5.5, 0.0)])
def test_muscle_stance_never_fails_numerically(v0, phi_deg):
    # two ways the stance integrator used to give up (NUMERICAL): the clock ending a hair
    # short of the feedback switch-on breakpoint (a 1e-17 s step), and the knee straightening
    # under load, where the lever s cos(psi/2) -> 0 makes the force diverge before the
    # full-extension event could be seen. Contact now ends at the locked knee angle.
    from bipedmj.legs import muscle as R

    params = MuscleParams(**STRONG_MUSCLE)
    rmap = ReferenceMap(params, math.radians(phi_deg), v_scale=v0)
    s, rows = rmap.stance_trajectory(v0, 0.0, n_max=100000)
    assert s.outcome is not Outcome.NUMERICAL
    if s.liftoff is not None and s.outcome is Outcome.OK:
        r = s.liftoff.rho * params.touchdown_length
        g = R.liftoff_value(rmap.p, r, rows[-1, 6] * params.ce_opt_length)
        assert abs(g) < 1e-9  # lift-off exactly on the event


def test_a_delay_shorter_than_the_step_limit_reads_only_the_past():
    # eq. (11) reads the MTC force tau_delay ago. With tau_delay = 0.5 ms below the 1 ms step
    # limit, a 1 ms step's stages would ask for times after the last accepted step, which the
    # delay line does not hold (it returned the last stored force: measured 6.5e-7 relative
    # error in the hop speed). The step is bounded by the delay, so the stride must agree with
    # one taken at 1/16 of it to the Hermite interpolant's error: measured 8e-10; 1e-8 allowed.
    from bipedmj.legs import muscle as R

    params = MuscleParams(delay=5e-4, **STRONG_MUSCLE)
    rmap = ReferenceMap(params, 0.0, v_scale=1.8, rtol=1e-11)
    coarse = rmap(1.8, math.pi / 2)
    rmap.p[R.P_MAXSTEP] = params.delay / 16
    fine = rmap(1.8, math.pi / 2)
    assert coarse[0] == fine[0] == 0
    assert coarse[1] == pytest.approx(fine[1], rel=1e-8)


def test_the_written_out_tableau_is_scipys_bit_for_bit():
    """bipedmj.reference.tableau spells out scipy's DOP853 coefficients (so a stance does not
    import scipy.integrate): every array equal to scipy's in shape and in every bit, and the
    method's defining sums hold (a row of A sums to its node c, the weights to 1)."""
    from scipy.integrate._ivp import dop853_coefficients as scipy_dop

    from bipedmj.reference import tableau

    for name in ("A", "B", "C", "E3", "E5", "D"):
        ours, theirs = getattr(tableau, name), getattr(scipy_dop, name)
        assert ours.dtype == theirs.dtype and ours.shape == theirs.shape, name
        assert np.array_equal(ours.view(np.uint64), theirs.view(np.uint64)), name
    for name in ("N_STAGES", "N_STAGES_EXTENDED", "INTERPOLATOR_POWER"):
        assert getattr(tableau, name) == getattr(scipy_dop, name), name
    n = tableau.N_STAGES
    assert np.allclose(tableau.A[:n, :n].sum(axis=1), tableau.C[:n], atol=1e-14)
    assert abs(tableau.B.sum() - 1.0) < 1e-14


def test_the_map_entry_holds_the_gil_and_has_one_signature():
    """ReferenceMap.__call__ takes no lock: its compiled stride must hold the GIL (compiled
    without nogil), or two threads would share one buffer at once; and it is compiled for
    its one signature, so an int or a numpy scalar is converted (the same stride), not
    compiled for."""
    rmap = ReferenceMap(SlipParams(), math.radians(22), v_scale=5.0)
    assert rmap(5, 0) == rmap(np.float64(5.0), np.int64(0)) == rmap(5.0, 0.0)
    entry = rmap._kernels.map
    assert not entry.targetoptions.get("nogil", False)
    assert len(entry.signatures) == 1
