"""Robustness to a step or an obstacle, in both engines."""

from __future__ import annotations

import json
import math

import pytest

from bipedmj import SlipParams
from bipedmj.analysis.robustness import RESOLUTION, robustness, stable_orbit, survives
from bipedmj.cli.main import main

PHI0 = math.radians(22.0)


@pytest.fixture(scope="module")
def slip_steps():
    p = SlipParams()
    return {eng: robustness(p, 5.0, PHI0, engine=eng) for eng in ("reference", "mujoco")}


def test_both_engines_find_the_same_largest_steps(slip_steps):
    # the must-show of the robustness study: the SLIP on its orbit at 5 m/s, 22 deg; the
    # reference changes the touchdown height, MuJoCo's terrain has the step (a box, or a
    # lowered floor) and touchdown is the foot meeting it. Same answer to the 1 mm resolution.
    ref, mj = slip_steps["reference"], slip_steps["mujoco"]
    assert abs(ref.max_step_down - mj.max_step_down) <= RESOLUTION
    assert abs(ref.max_step_up - mj.max_step_up) <= RESOLUTION
    assert ref.max_step_down > 0.05  # a runner survives a real step down


def test_the_largest_step_up_is_the_flight_apex(slip_steps):
    # an independent fact: the leg is held at phi0 in flight, so its foot rises above the
    # touchdown height by the flight's apex v^2 sin^2(delta) / 2g and no higher; a step up
    # beyond it can't be met (and the conservative SLIP survives any step it can meet here)
    o = slip_steps["reference"].orbit
    apex = (o.v * math.sin(o.delta)) ** 2 / (2 * 9.81)
    for r in slip_steps.values():
        assert apex - RESOLUTION <= r.max_step_up <= apex


def test_a_step_down_adds_the_fall_energy_to_the_next_touchdown():
    # conservative: after a step down by h the touchdown speed is sqrt(v^2 + 2 g h)
    from bipedmj.reference.map import ReferenceMap

    p = SlipParams()
    o = stable_orbit(p, 5.0, PHI0)
    s = ReferenceMap(p, PHI0, v_scale=5.0).step(o.v, o.delta, ground=-0.1)
    assert s.v == pytest.approx(math.sqrt(o.v ** 2 + 2 * p.gravity * 0.1), rel=1e-9)


def test_an_obstacle_is_survived_no_better_than_a_step_up(slip_steps):
    # an obstacle of height h is a step up followed by a step down by h: the first stride is
    # the step's, so whatever the step's first touchdown can't meet, the obstacle can't either
    p = SlipParams()
    o = slip_steps["reference"].orbit
    h = slip_steps["reference"].max_step_up + 2 * RESOLUTION
    assert survives(p, PHI0, o, h, kind="obstacle") == "STUMBLED"


def test_cli_json_and_a_gait_without_an_orbit(capsys):
    assert main(["robustness", "slip", "--v0", "5", "--phi0", "22", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert set(doc) >= {"model", "engine", "kind", "v0", "phi0_deg", "params", "orbit",
                        "max_step_down_m", "max_step_up_m"}
    assert doc["orbit"]["v"] == pytest.approx(5.0) and doc["max_step_up_m"] > 0
    assert main(["robustness", "slip", "--v0", "3", "--phi0", "22"]) == 2
    assert "no stable period-1 orbit" in capsys.readouterr().err


def test_a_result_at_the_scans_limit_is_printed_and_flagged_as_a_bound(capsys):
    # over 1 s the SLIP at 5 m/s, 22 deg survives every step down the scan tries, up to its
    # 50 cm limit (a fall of 0.5 m adds energy the spring takes in one stance): that is a
    # lower bound, printed as one and flagged in JSON; the step up (the flight apex, 1.7 cm)
    # is measured and not flagged
    from bipedmj.analysis.robustness import MAX_HEIGHT

    argv = ["robustness", "slip", "--v0", "5", "--phi0", "22", "--time", "1"]
    assert main(argv) == 0
    out = capsys.readouterr().out
    assert "largest step down survived: ≥ 50.0 cm (the scan's limit)" in out
    assert "(the scan's limit)" not in out.split("largest step up survived:")[1]
    assert main(argv + ["--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["max_step_down_m"] == MAX_HEIGHT and doc["max_step_down_at_limit"] is True
    assert doc["max_step_up_at_limit"] is False and doc["scan_limit_m"] == MAX_HEIGHT


def test_a_sweep_flags_its_robustness_results_at_the_scans_limit(tmp_path, monkeypatch):
    # the dataset carries the same flag per grid point. Over 3 s (the point converges:
    # PERIODIC) the step down survived is 26.6 cm; with the scan stopped at 20 cm it is
    # reported as 20 cm and flagged 1, the step up (1.7 cm, measured) 0
    from bipedmj.analysis import robustness as R
    from bipedmj.sweep import SweepSpec, run_sweep
    from bipedmj.sweep.dataset import load

    monkeypatch.setattr(R, "MAX_HEIGHT", 0.2)
    spec = SweepSpec(params=SlipParams(), v0=(5.0,), phi0_deg=(22.0,), time=3.0, robustness=True)
    run_sweep(spec, str(tmp_path / "r.nc"), workers=1, progress=False)
    ds = load(str(tmp_path / "r.nc"))
    assert float(ds["max_step_down"].values.ravel()[0]) == 0.2
    assert int(ds["max_step_down_at_limit"].values.ravel()[0]) == 1
    assert 0 < float(ds["max_step_up"].values.ravel()[0]) < 0.05
    assert int(ds["max_step_up_at_limit"].values.ravel()[0]) == 0
