"""The stride-to-stride controller of the muscle's activation (bipedmj.analysis.control):
an orbit the open-loop muscle leaves (a flip-unstable orbit at phi0 = 6 deg: multipliers
-1.100 and 0.995) is stable under the controller, in both engines, by the closed-loop map's
own multipliers (central differences on it, not the design's linear model), and forward
iteration from off the orbit stays next to it with the controller and leaves it without."""

from __future__ import annotations

import math

import numpy as np
import pytest

from bipedmj import MuscleParams
from bipedmj.analysis.control import ControlledMap, design
from bipedmj.analysis.fixed_points import jacobian, nearest_fixed_point
from bipedmj.maps import make_map

PHI0 = math.radians(6.0)


@pytest.mark.parametrize("engine", ["reference", "mujoco"])
def test_lqr_controller_stabilises_an_orbit_the_open_loop_leaves(engine):
    P = MuscleParams()
    fp = nearest_fixed_point(P, PHI0, 6.5977, math.radians(3.825), engine=engine)
    assert fp is not None and max(abs(m) for m in fp.multipliers) > 1.05  # open loop unstable
    c = design(P, PHI0, fp.v, fp.delta, method="lqr", engine=engine)
    cm = ControlledMap(P, PHI0, c, engine=engine)
    closed = np.abs(np.linalg.eigvals(jacobian(cm, fp.v, fp.delta)))
    assert closed.max() < 0.999  # measured 0.9930 and 0.4957 in both engines
    code, v1, d1 = cm(fp.v, fp.delta)  # the orbit is still a fixed point (u = u* on it)
    assert code == 0 and abs(v1 - fp.v) < 1e-7 * fp.v and abs(d1 - fp.delta) < 1e-7

    def run(rmap, n=25):
        v, d = fp.v, fp.delta + math.radians(0.05)
        for _ in range(n):
            code, v, d = rmap(v, d)
            if code != 0:
                return math.inf
        return abs(d - fp.delta)

    assert run(cm) < math.radians(0.05)                      # stays next to it
    open_loop = make_map(P, PHI0, engine=engine, v_scale=fp.v)
    assert run(open_loop) > 2 * math.radians(0.05)           # the flip mode grows (x1.1 a stride)


#: the controller's fast orbit (phi0, v, delta) and a start off it, where the LQR sets a
#: STIM0 several 1e-3 away from the nominal one
FAST_PHI0, FAST_V, FAST_D = math.radians(6.1355692), 11.925, math.radians(1.28398)
START = (11.8, math.radians(1.6))


@pytest.mark.parametrize("engine", ["reference", "mujoco"])
def test_a_controlled_stride_is_the_nominal_leg_at_the_controllers_stimulation(engine):
    # the controller changes STIM0 only: psi_ref (the tendon's attachment) and every length
    # stay those of the nominal set, so the controlled stride is, to the bit, an
    # uncontrolled stride of the leg with stim0 = u and knee_ref_angle = the nominal psi_ref
    # (and not the leg whose psi_ref is derived again from u)
    from bipedmj.analysis.control import actuated

    P = MuscleParams()
    c = design(P, FAST_PHI0, FAST_V, FAST_D, method="lqr", engine=engine)
    cm = ControlledMap(P, FAST_PHI0, c, engine=engine)
    u = c.u(*START)
    assert abs(u - P.stim0) > 1e-3  # off the orbit: a different stimulation
    leg = cm.params_at(*START)
    assert leg.reference_knee_angle == P.reference_knee_angle
    assert leg.touchdown_mtc_length == pytest.approx(P.touchdown_mtc_length, rel=1e-15)
    assert leg == actuated(P, "stim0", u) and leg.stim0 == u
    fixed = P.with_values(stim0=u, knee_ref_angle=P.reference_knee_angle)
    want = make_map(fixed, FAST_PHI0, engine=engine, v_scale=FAST_V,
                    **({"rtol": 1e-12} if engine == "reference" else {}))(*START)
    assert cm(*START) == want
    moved = make_map(P.with_values(stim0=u), FAST_PHI0, engine=engine, v_scale=FAST_V,
                     **({"rtol": 1e-12} if engine == "reference" else {}))(*START)
    # psi_ref derived from u would move the tendon: a stride measurably different (1e-6
    # is 100x the engines' agreement with themselves at these settings)
    assert abs(moved[1] - want[1]) > 1e-6 or abs(moved[2] - want[2]) > 1e-6


def test_simulate_grf_under_the_controller_is_the_controlled_stance(capsys):
    # simulate --grf --controller: each stance's GRF is the stance of the controlled stride
    # (stim0 = u, psi_ref nominal), so its stance time is the stride's own to the stance
    # solver's event accuracy, and it equals an uncontrolled run's at the same u
    import json

    from bipedmj.cli import main

    P = MuscleParams()
    argv = ["simulate", "muscle", "--v0", str(START[0]), "--phi0", "6.1355692", "--delta0",
            repr(math.degrees(START[1])), "--strides", "1", "--grf", "--json", "-q"]
    assert main(argv + ["--controller", "lqr"]) == 0
    doc = json.loads(capsys.readouterr().out)
    u = doc["controller"]["u"][0]
    (grf,) = doc["grf"]
    (ev,) = doc["stride_events"]
    assert grf["stance_time"] == pytest.approx(ev["stance_time"], abs=1e-9)
    fixed = ["--set", f"stim0={u!r}", "--set",
             f"knee_ref_angle_deg={math.degrees(P.reference_knee_angle)!r}"]
    assert main(argv + fixed) == 0
    plain = json.loads(capsys.readouterr().out)
    # the same stance: GRF summaries to 1e-9 (the degree round trip of psi_ref is 1e-16)
    for k in ("stance_time", "touchdown_bw", "peak_bw"):
        assert grf[k] == pytest.approx(plain["grf"][0][k], rel=1e-9), k
    assert main(argv) == 0  # the base STIM0's stance differs
    base = json.loads(capsys.readouterr().out)["grf"][0]
    assert abs(base["peak_bw"] - grf["peak_bw"]) > 1e-4
