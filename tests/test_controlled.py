"""Claim 3e's measurement (bipedmj.analysis.controlled): the stride-to-stride controller
holds orbits the open-loop muscle cannot, checked by forward iteration (not by the
linearisation the controller is designed on), and its study's verdict logic."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import xarray as xr

from bipedmj import MuscleParams
from bipedmj.analysis.control import ControlledMap
from bipedmj.analysis.controlled import (
    ControlledOrbit,
    column_orbits,
    controlled_orbit,
    controlled_run,
    fastest,
)
from bipedmj.analysis.fixed_points import jacobian, nearest_fixed_point
from bipedmj.analysis.iterate import simulate_map
from bipedmj.analysis.robustness import stable_orbit, survives
from bipedmj.maps import make_map
from bipedmj.reproduce.claims import judge_control, judge_limited_tuning
from bipedmj.section import OUTCOME_NAMES

P = MuscleParams()
#: on the default's branch past its flip: a fast orbit with multipliers -1.496 and 1.0003
#: open loop (measured), which the open-loop muscle leaves within 20 strides
FAST = (math.radians(6.2), 13.2, math.radians(1.07))


@pytest.fixture(scope="module")
def fast():
    phi0, v, d = FAST
    fp = nearest_fixed_point(P, phi0, v, d)
    assert fp is not None
    return controlled_orbit(P, phi0, fp.v, fp.delta)


def test_a_fast_orbit_the_open_loop_leaves_decays_under_the_controller_at_its_multiplier(fast):
    """Start 1e-4 off the orbit along the closed loop's slow eigenvector: after 100 strides
    the distance has shrunk as |lambda|^100 of the closed loop's leading multiplier (the
    per-stride rate within 1e-3 of it: measured 2.5e-4, the linearisation's own error), while
    the open-loop map from the same start fails (a flip mode of -1.5)."""
    assert not fast.stable_open and max(abs(m) for m in fast.open_loop) > 1.4
    assert fast.stable_closed
    cm = ControlledMap(P, fast.phi0, fast.controller(P))
    lam, vec = np.linalg.eig(jacobian(cm, fast.v, fast.delta))
    k = int(np.argmax(np.abs(lam)))
    x0 = np.array([math.log(fast.v), fast.delta])
    x = x0 + 1e-4 * np.real(vec[:, k]) / np.linalg.norm(np.real(vec[:, k]))
    v, d = math.exp(x[0]), x[1]
    for _ in range(100):
        code, v, d = cm(v, d)
        assert code == 0
    rate = (np.linalg.norm([math.log(v) - x0[0], d - x0[1]]) / 1e-4) ** 0.01
    assert rate < 1.0 and abs(rate - abs(lam[k])) < 1e-3
    om = make_map(P, fast.phi0, v_scale=fast.v)
    v, d, failed = math.exp(x[0]), x[1], False
    for _ in range(100):
        code, v, d = om(v, d)
        if code != 0:
            failed = True
            break
    assert failed


def test_a_controlled_run_from_a_grid_start_reaches_an_orbit_the_open_loop_cannot():
    """At phi0 = 6 deg the open-loop orbit is flip-unstable: a horizontal touchdown at
    6.5 m/s falls without the controller and runs next to its orbit with it."""
    phi0 = math.radians(6.0)
    open_run = simulate_map(make_map(P, phi0, v_scale=6.5), 6.5, 0.0)
    assert open_run.outcome.name in ("STUMBLED", "BACKDROPPED")
    branch = [controlled_orbit(P, math.radians(p), *_fp(math.radians(p), 6.6, 3.8))
              for p in (5.9, 6.1)]
    targets = column_orbits(P, branch, phi0)
    assert len(targets) == 1 and targets[0].stable_closed and not targets[0].stable_open
    r = controlled_run(P, phi0, 6.5, targets)
    assert r.runs and abs(r.target_v - 6.598) < 0.01


def _fp(phi0, v, d_deg):
    fp = nearest_fixed_point(P, phi0, v, math.radians(d_deg))
    return fp.v, fp.delta


def test_the_controller_survives_a_step_down_the_open_loop_gait_does_not():
    """At the default's gait (7.5 deg) the open-loop orbit survives at most a 13.8 mm step
    down (measured); under the controller a 20 mm step down is survived."""
    phi0 = math.radians(7.5)
    orbit = stable_orbit(P, 6.045, phi0)
    from bipedmj.analysis.control import design

    c = design(P, phi0, orbit.v, orbit.delta, method="lqr")
    assert survives(P, phi0, orbit, -0.02) not in ("PERIODIC", "RUNNING")
    assert survives(P, phi0, orbit, -0.02, controller=c) in ("PERIODIC", "RUNNING")


def _orbit(v, stable_open, radius_closed, td=3.6, peak=4.6):
    return ControlledOrbit(0.1, v, 0.05, (0.5 if stable_open else 1.5, 0.1),
                           None if radius_closed is None else (radius_closed, 0.1),
                           (0.1, 0.2), td, peak)


def test_fastest_picks_by_loop_and_limits():
    orbits = [_orbit(5.0, True, 0.9), _orbit(7.0, False, 0.99), _orbit(9.0, False, 0.9995),
              _orbit(6.0, True, 0.9, td=0.4, peak=3.5)]
    assert fastest(orbits, closed=False).v == 6.0
    assert fastest(orbits, closed=True).v == 7.0  # 0.9995 is above the 0.999 radius
    assert fastest(orbits, closed=True, touchdown_bw=0.5, peak_bw=4.0).v == 6.0
    assert fastest(orbits, closed=False, peak_bw=3.0) is None


def _study(outcome, dist, target_v, edges=None):
    v0, phi = np.array([4.0, 6.0]), np.array([5.0, 6.0])
    open_ds = xr.Dataset({"outcome": (("v0", "phi0_deg"), np.array([[1, 3], [3, 3]], np.int8)),
                          "orbit_distance": (("v0", "phi0_deg"), np.full((2, 2), np.nan))},
                         coords={"v0": v0, "phi0_deg": phi},
                         attrs={"outcome_names": json.dumps(
                             {str(k): n for k, n in OUTCOME_NAMES.items()})})
    ds = xr.Dataset(
        {"outcome": (("v0", "phi0_deg"), np.array(outcome, np.int8)),
         "orbit_distance": (("v0", "phi0_deg"), np.array(dist, float)),
         "target_v": (("v0", "phi0_deg"), np.array(target_v, float)),
         "n_targets": ("phi0_deg", np.array([0, 1])),
         "orbit_v": ("orbit", np.array([6.2, 9.0])),
         "orbit_phi0_deg": ("orbit", np.array([6.5, 6.1])),
         "orbit_delta_deg": ("orbit", np.array([4.0, 2.0])),
         "orbit_radius_open": ("orbit", np.array([0.98, 1.5])),
         "orbit_radius_closed": ("orbit", np.array([0.97, 0.998])),
         "orbit_touchdown_bw": ("orbit", np.array([3.6, 3.6])),
         "orbit_peak_bw": ("orbit", np.array([4.6, 4.7]))},
        coords={"v0": v0, "phi0_deg": phi},
        attrs={"model": "muscle", "params_json": json.dumps(P.cli_dict()),
               "stable_radius": 0.999, "gait_v": 6.0, "gait_phi0_deg": 7.5,
               "step_open_down": 0.01, "step_open_up": 0.01, "step_closed_down": 0.04,
               "step_closed_up": 0.015})
    if edges is not None:
        for name, values in zip(("edge_type", "edge_phi0_deg", "edge_v", "edge_bounds_stable"),
                                edges):
            ds[name] = ("edge", np.array(values))
    return judge_control(ds, open_ds)


def test_judge_control_counts_cells_and_moves_the_limit_only_by_more_than_the_slack():
    # column 5 deg has no controller: its open-loop cells stand (one runs); in column 6 deg
    # a converged run and one ending 0.5 % from a 9 m/s orbit both run
    c = _study([[-1, 1], [-1, 2]], [[np.nan, 0.0], [np.nan, 0.005]], [[np.nan, 6.2], [np.nan, 9.0]])
    assert (c.n_open, c.n_closed, c.cells, c.columns) == (1, 3, 4, 1)
    assert c.fastest_open == 6.2 and c.fastest_closed == 9.0 and c.fastest_run == 9.0
    assert c.ok and c.n_within_limits == 0
    # a survivor 2 % from its orbit does not run; the fastest reached is then 6.2: no move
    c = _study([[-1, 1], [-1, 2]], [[np.nan, 0.0], [np.nan, 0.02]], [[np.nan, 6.2], [np.nan, 9.0]])
    assert c.n_closed == 2 and c.fastest_run == 6.2 and not c.ok
    # the open loop's limit is the located flip that ends its stable part when that is faster
    # than its fastest sampled stable point; an edge between unstable points is not
    c = _study([[-1, 1], [-1, 2]], [[np.nan, 0.0], [np.nan, 0.005]], [[np.nan, 6.2], [np.nan, 9.0]],
               edges=(["flip", "fold"], [6.4, 5.8], [6.3, 7.5], [1, 0]))
    assert c.fastest_open == 6.3 and c.fastest_open_phi == 6.4


def test_judge_limited_tuning_no_stable_orbit_answers_the_claim():
    h = xr.Dataset({"vmax": ("evaluation", np.zeros(3)), "vmax_near": ("evaluation", np.zeros(3)),
                    "n_running": ("evaluation", np.array([0, 5, 2]))})
    t = judge_limited_tuning(h, (0.5, 4.0))
    assert t.ok and t.n_with_stable == 0 and t.n_running_sets == 2 and t.max_running == 5
    assert math.isnan(t.fastest)
    h["vmax"] = ("evaluation", np.array([0.0, 9.0, 0.0]))
    assert not judge_limited_tuning(h, (0.5, 4.0)).ok
    assert judge_limited_tuning(None, (0.5, 4.0)) is None


def test_simulate_controller_option(capsys):
    """simulate --controller lqr: the run from 6.5 m/s at 6 deg, which falls open loop, runs
    the 100 s under the controller about the orbit next to the start; its record names the
    orbit and the gain; a leg without STIM0 is refused with exit 2."""
    from bipedmj.cli import main

    code = main(["simulate", "muscle", "--v0", "6.5", "--phi0", "6", "--controller", "lqr",
                 "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    doc = json.loads(out)
    assert doc["outcome"] in ("RUNNING", "PERIODIC") and doc["time"] >= 100.0
    ctl = doc["controller"]
    assert ctl["param"] == "stim0" and ctl["u0"] == P.stim0 and len(ctl["gain"]) == 2
    assert ctl["orbit"]["v"] == pytest.approx(6.5977, abs=1e-3)
    main(["simulate", "muscle", "--v0", "6.5", "--phi0", "6", "--json"])
    assert json.loads(capsys.readouterr().out)["outcome"] in ("STUMBLED", "BACKDROPPED")
    assert main(["simulate", "slip", "--v0", "5", "--phi0", "22", "--controller", "lqr"]) == 2
    assert "stim0" in capsys.readouterr().err


#: a slower orbit of the branch the controller holds (open loop flip-unstable, radius 1.21):
#: its stance (36 ms) outlasts the feedback delay (29.23 ms); a seed for the orbit's search
SLOWER = (math.radians(5.791449), 7.0988, math.radians(3.2642))


def _stance_activation(phi0, v, d):
    fp = nearest_fixed_point(P, phi0, v, d)
    assert fp is not None
    stride, rows = make_map(P, phi0, v_scale=fp.v, rtol=1e-12).stance_trajectory(fp.v, fp.delta)
    return stride.t_stance, rows[:, 0], rows[:, 5]


def test_the_reflex_acts_on_a_credited_orbit_only_if_its_stance_outlasts_the_delay(fast):
    # the fact behind 3e's sentence on the reflex: with the stance shorter than the delay the
    # feedback term G f(t - tau) never enters, so the activation relaxes from STIM0 toward
    # STIM0 and stays there to rounding; with a longer stance it rises after t = tau
    t_fast, t, act = _stance_activation(*FAST)
    assert t_fast < P.delay
    assert np.abs(act - P.stim0).max() < 1e-12
    t_slow, t, act = _stance_activation(*SLOWER)
    assert t_slow > P.delay
    assert np.abs(act[t < P.delay] - P.stim0).max() < 1e-12
    assert act[-1] > P.stim0 + 1e-3  # the force feedback has raised it by lift-off


def test_judge_control_says_where_the_reflex_acts():
    from bipedmj.reproduce.report import _reflex

    c = _study([[-1, 1], [-1, 2]], [[np.nan, 0.0], [np.nan, 0.005]], [[np.nan, 6.2], [np.nan, 9.0]])
    # the 9 m/s orbit is the one credited (faster than the open loop's 6.2): its stance is
    # one stride of the dataset's set from the orbit's touchdown state, 29.33 ms, just past
    # the 29.23 ms delay, so the reflex acts on it (late in stance)
    (v, stance), = c.credited
    want = make_map(P, math.radians(6.1), v_scale=9.0).step(9.0, math.radians(2.0)).t_stance
    assert v == 9.0 and stance == want and c.delay == P.delay
    assert stance > c.delay and c.reflex_speeds[0] == 9.0 and math.isnan(c.reflex_speeds[1])
    assert "Every stance outlasts it" in _reflex(c)
