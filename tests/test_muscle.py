import json
import math
from pathlib import Path

import numpy as np
import pytest

from bipedmj.laws.delay import history_value
from bipedmj.laws.muscle import (
    ce_velocity,
    force_length,
    force_velocity,
    fv_asymptote,
    isometric_ce_length,
    se_force,
    stimulation,
)
from bipedmj.legs import params_for
from bipedmj.legs.muscle import MuscleParams

P = params_for("muscle", "geyer2003")  # Geyer et al.'s hopping muscle
VMAX, K, N = P.ce_max_velocity, P.fv_curvature, P.fv_eccentric
C = math.log(P.fl_residual)


def test_fig4_limits():
    assert force_velocity(-VMAX, VMAX, K, N) == 0.0          # fast shortening: no force
    assert force_velocity(-2 * VMAX, VMAX, K, N) == 0.0
    assert force_velocity(0.0, VMAX, K, N) == 1.0            # isometric
    big = force_velocity(1e9, VMAX, K, N)
    assert big == pytest.approx(fv_asymptote(K, N), rel=1e-8)
    assert fv_asymptote(K, N) == pytest.approx(1.5, abs=0.02)  # the paper's "~1.5"
    # continuous at v = 0 from both sides, monotone everywhere
    e = 1e-9
    assert force_velocity(-e, VMAX, K, N) == pytest.approx(1.0, abs=1e-7)
    assert force_velocity(e, VMAX, K, N) == pytest.approx(1.0, abs=1e-7)
    v = np.linspace(-VMAX, 20 * VMAX, 2001)
    f = np.array([force_velocity(x, VMAX, K, N) for x in v])
    assert np.all(np.diff(f) > 0)


def test_force_length_peaks_at_optimum():
    lo = P.ce_opt_length
    x = np.linspace(0.3 * lo, 1.7 * lo, 1401)
    f = np.array([force_length(v, lo, P.fl_width, C) for v in x])
    assert x[np.argmax(f)] == pytest.approx(lo, abs=1e-12) and f.max() == 1.0
    for side in (1 - P.fl_width, 1 + P.fl_width):
        assert force_length(side * lo, lo, P.fl_width, C) == pytest.approx(P.fl_residual, rel=1e-12)


def test_se_is_quadratic_in_normalised_strain():
    ls, er = P.se_slack_length, P.se_ref_strain
    assert se_force(ls * (1 + er), ls, er) == pytest.approx(1.0, rel=1e-12)       # F_max at eps_ref
    assert se_force(ls * (1 + er / 2), ls, er) == pytest.approx(0.25, rel=1e-12)
    assert se_force(ls * 0.99, ls, er) == 0.0                                    # slack


def test_inverse_force_velocity_is_exact_where_it_exists():
    q_lin = P.fv_regularization * fv_asymptote(K, N)
    for v in np.concatenate([np.linspace(-0.999 * VMAX, 0, 50), np.linspace(0, 0.14 * VMAX, 50)]):
        q = force_velocity(v, VMAX, K, N)
        assert q <= q_lin
        assert ce_velocity(q, VMAX, K, N, P.fv_regularization) == pytest.approx(v, abs=1e-12)


def test_regularised_inverse_is_c1_monotone_and_finite():
    reg = P.fv_regularization
    q_lin = reg * fv_asymptote(K, N)
    q = np.linspace(0.0, 50.0, 50001)
    v = np.array([ce_velocity(x, VMAX, K, N, reg) for x in q])
    assert np.all(np.isfinite(v)) and np.all(np.diff(v) > 0)
    h = 1e-6
    left = (ce_velocity(q_lin, VMAX, K, N, reg) - ce_velocity(q_lin - h, VMAX, K, N, reg)) / h
    right = (ce_velocity(q_lin + h, VMAX, K, N, reg) - ce_velocity(q_lin, VMAX, K, N, reg)) / h
    assert right == pytest.approx(left, rel=1e-4)  # one-sided differences: O(h) apart
    assert ce_velocity(0.0, VMAX, K, N, reg) == -VMAX


@pytest.mark.parametrize("stim0", [0.01, 0.3])
def test_touchdown_state_is_a_rest_state_of_the_integrated_ce(stim0):
    # the muscle state at touchdown is where the CE, as integrated (act * f_l floored at
    # activation_floor), does not move: v_ce = 0 there to rounding (~1e-12 m/s). With
    # Geyer's geometry at stim0 = 0.01 the floor is active (act f_l = 7.7e-4 < 1e-3); a
    # balance without it left the CE moving at -0.057 m/s at touchdown.
    from bipedmj.laws.muscle import ce_velocity_of_state

    p = MuscleParams(stim0=stim0)
    l_ce = isometric_ce_length(p)
    l_mtc = p.touchdown_mtc_length
    v = ce_velocity_of_state(l_mtc, l_ce, p.stim0, (p.se_slack_length, p.se_ref_strain),
                             (p.ce_opt_length, p.fl_width, C, VMAX, K, N, p.fv_regularization,
                              p.activation_floor))
    assert abs(v) < 1e-12
    f_se = se_force(l_mtc - l_ce, P.se_slack_length, P.se_ref_strain)
    f_ce = max(p.stim0 * force_length(l_ce, P.ce_opt_length, P.fl_width, C), p.activation_floor)
    assert f_se == pytest.approx(f_ce, rel=1e-9) and f_se > 0


def test_stimulation_is_clipped():
    assert stimulation(0.0, 0.01, 2.64) == 0.01
    assert stimulation(1.0, 0.01, 2.64) == 1.0
    assert stimulation(-1.0, 0.01, 2.64) == 0.0


def test_delay_line_interpolant_converges_at_fourth_order():
    # cubic Hermite from values and rates: error ~ h^4
    f = lambda t: math.sin(7 * t) + 0.3 * t * t
    df = lambda t: 7 * math.cos(7 * t) + 0.6 * t
    errs = []
    for n in (20, 40, 80):
        ht = np.linspace(0, 1, n + 1)
        hf = np.array([f(t) for t in ht])
        hdf = np.array([df(t) for t in ht])
        tq = np.linspace(0, 1, 997)
        errs.append(max(abs(history_value(ht, hf, hdf, n + 1, t) - f(t)) for t in tq))
    orders = np.log2(np.array(errs[:-1]) / np.array(errs[1:]))
    assert np.all(orders > 3.7), orders


def test_a_force_step_reaches_stim_exactly_one_delay_later():
    # history with a step at t_s (two samples straddling it by 1e-12 s); the stimulation read
    # through the delay line at t switches from stim0 to stim0 + a f exactly at t_s + delay
    delay, ts, f1 = P.delay, 0.05, 0.2
    ht = np.array([0.0, ts - 1e-12, ts + 1e-12, 1.0])
    hf = np.array([0.0, 0.0, f1, f1])
    hdf = np.zeros(4)
    stim = lambda t: stimulation(history_value(ht, hf, hdf, 4, t - delay) if t >= delay else 0.0,
                                 P.stim0, P.feedback_gain)
    assert stim(ts + delay - 1e-9) == pytest.approx(P.stim0, abs=1e-12)
    assert stim(ts + delay + 1e-9) == pytest.approx(P.stim0 + P.feedback_gain * f1, abs=1e-12)


BEST_VMAX = Path(__file__).resolve().parents[1] / "renders" / "tune-vmax" / "best.json"


@pytest.mark.skipif(not BEST_VMAX.exists(), reason="the committed search results are not here")
def test_the_vmax_preset_is_the_search_result_and_reproduces_its_orbit():
    """The preset holds the committed search's best set to the last bit, and the orbit the
    search scored is a fixed point of the preset's map: same speed (the search located it on
    its coarse map, 1e-4 m/s), same leading multiplier (1e-5; it is 1 - 1.3e-3, so the
    orbit moves ~750x any change of the map: a rounded preset would miss it by ~0.1 m/s)."""
    from bipedmj.analysis.fixed_points import nearest_fixed_point
    from bipedmj.maps import make_map

    best = json.loads(BEST_VMAX.read_text())
    p = params_for("muscle", "vmax")
    assert {k: getattr(p, k) for k in best["params"]} == best["params"]
    phi0 = math.radians(9.25)
    fp = nearest_fixed_point(p, phi0, best["value"], math.radians(3.9))
    assert fp is not None and fp.stable
    assert fp.v == pytest.approx(best["value"], abs=1e-4)
    assert max(abs(complex(z)) for z in fp.multipliers) == pytest.approx(
        best["best"]["vmax_lambda"], abs=1e-5)
    s = make_map(p, phi0, v_scale=fp.v, rtol=1e-12).step(fp.v, fp.delta)
    assert abs(s.v - fp.v) / fp.v < 1e-8 and abs(s.delta - fp.delta) < 1e-8
    # rounded to the README's old 2-4 digits, the orbit is elsewhere
    rounded = p.with_values(stim0=0.37, feedback_gain=0.94, activation_time=0.0082,
                            delay=0.0055, ce_touchdown_length=1.02)
    other = nearest_fixed_point(rounded, phi0, fp.v, fp.delta)
    assert other is None or abs(other.v - fp.v) > 0.05


def test_a_full_delay_line_drops_only_the_rows_no_later_read_reaches():
    """The reference's delay line has a fixed capacity (the stance allocates nothing): when
    it fills, the rows before the one holding t - delay move out. Every delayed read from a
    later step (at or after t - delay) must return the same value as before, bit for bit;
    a line full within one delay reports -1 (the stance then fails NUMERICAL)."""
    from bipedmj.legs.muscle import N_HC, _append, delayed_force, pack

    p = pack(params_for("muscle"))
    cap, tau = 8, 0.25
    ht, hc = np.zeros(cap), np.zeros((cap, N_HC))
    rng = np.random.default_rng(1)
    line, y, h = (ht, hc, 0), np.zeros(6), 0.1
    for i in range(cap):  # steps of 0.1 from t = 0: the line is full at t = 0.7
        y[5] = 1e-3 * (1 + i)
        line = _append(line, 0.1 * i, h, y, rng.normal(0, 1e-4, (7, 6)), 0.1 * i - tau)
    assert line[2] == cap
    reads = np.linspace(0.8 - tau, 0.79, 11)  # what the rows held before the new one
    before = [delayed_force(p, ht, hc, cap, tq) for tq in reads]
    y[5] = 9e-3
    line = _append(line, 0.8, h, y, rng.normal(0, 1e-4, (7, 6)), 0.8 - tau)
    kept = line[2]
    assert kept == cap - 5 + 1  # rows from t = 0.5 (holding 0.55) on, and the new one
    assert ht[0] == 0.5 and ht[kept - 1] == 0.8
    assert [delayed_force(p, ht, hc, kept, tq) for tq in reads] == before
    # a line whose rows all lie within one delay cannot drop any
    ht2, hc2 = np.zeros(4), np.zeros((4, N_HC))
    line2 = (ht2, hc2, 0)
    for i in range(4):
        line2 = _append(line2, 0.01 * i, 0.01, y, np.zeros((7, 6)), 0.01 * i - tau)
    assert _append(line2, 0.04, 0.01, y, np.zeros((7, 6)), 0.04 - tau)[2] == -1
