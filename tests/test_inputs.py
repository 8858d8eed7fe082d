"""Absurd inputs: a state beyond the floating-point range is one classified outcome in both
engines (NUMERICAL, NONFINITE) and writes nothing; unusable arguments are refused at the
call, naming the value."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from bipedmj import Outcome, simulate, simulate_map
from bipedmj.params import MODELS
from bipedmj.section import Reason, Stride

PHI0 = math.radians(22.0)


# ---------------------------------------------------------------------------------------
# non-finite states

@pytest.mark.parametrize("engine", ["reference", "mujoco"])
@pytest.mark.parametrize("model", sorted(MODELS))
def test_a_speed_beyond_the_floating_point_range_is_numerical_nonfinite(model, engine):
    # at 1e300 m/s the reference's dimensionless gravity g r0 / v^2 underflows to 0 (its
    # flight time is inf), and MuJoCo can't hold a velocity above mjMAXVAL = 1e10
    r = simulate(MODELS[model](), 1e300, PHI0, engine=engine)
    assert (r.outcome, r.reason) == (Outcome.NUMERICAL, Reason.NONFINITE)
    assert r.steady is None and r.strides == 0
    assert np.isfinite(r.touchdowns).all()  # no NaN touchdown is reported
    assert int(r.events[-1, 4]) == Outcome.NUMERICAL


@pytest.mark.parametrize("engine", ["reference", "mujoco"])
def test_the_command_classifies_it_and_writes_nothing_in_the_working_directory(tmp_path,
                                                                              engine):
    p = subprocess.run([sys.executable, "-m", "bipedmj", "simulate", "slip", "--v0", "1e300",
                        "--phi0", "22", "--engine", engine, "--json"], cwd=tmp_path,
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    doc = json.loads(p.stdout)
    assert (doc["outcome"], doc["reason"]) == ("NUMERICAL", "NONFINITE")
    assert p.stderr == ""  # no MuJoCo warning on the console either
    assert list(tmp_path.iterdir()) == []  # no MUJOCO_LOG.TXT


def test_a_map_is_unharmed_by_a_nonfinite_stride():
    """After a stride MuJoCo could not take, the same engine gives the stride of a fresh one,
    bit for bit, and has raised no MuJoCo warning."""
    from bipedmj.engine import MujocoMap

    params, v, d = MODELS["slip"](), 5.0, math.radians(6.687)
    mm = MujocoMap(params, PHI0, v_scale=v)
    for bad in (1e300, 2e10, math.inf, math.nan):
        s = mm.step(bad, 0.0)
        assert (s.outcome, s.reason) == (Outcome.NUMERICAL, Reason.NONFINITE), bad
    assert mm.step(v, d) == MujocoMap(params, PHI0, v_scale=v).step(v, d)
    assert mm.warnings == 0


@pytest.mark.parametrize("bad", [math.inf, math.nan])
def test_the_reference_stride_of_a_nonfinite_state_is_nonfinite(bad):
    from bipedmj import ReferenceMap

    rmap = ReferenceMap(MODELS["slip"](), PHI0)
    for v, d in ((bad, 0.1), (5.0, bad)):
        s = rmap.step(v, d)
        assert (s.outcome, s.reason) == (Outcome.NUMERICAL, Reason.NONFINITE)
        assert rmap(v, d)[0] == Outcome.NUMERICAL


def test_forward_iteration_stops_at_a_nonfinite_stride_of_any_engine():
    # an engine whose stride reports success with a non-finite state (speed, direction or
    # duration): the run ends there as NUMERICAL / NONFINITE, not as a RUNNING with NaNs
    class Blowup:
        params, phi0, engine = MODELS["slip"](), PHI0, "toy"

        def __init__(self, field):
            self.field, self.n = field, 0

        def step(self, v, delta):
            self.n += 1
            bad = self.n == 3
            return Stride(Outcome.OK, math.inf if bad and self.field == "v" else v,
                          math.nan if bad and self.field == "delta" else delta, 0.1,
                          math.inf if bad and self.field == "t" else 0.3, None, 0.0, 0.0,
                          0.0, 1.0, 1.0)

    for field in ("v", "delta", "t"):
        r = simulate_map(Blowup(field), 5.0, 0.1, time=10.0, stop_when_periodic=False)
        assert (r.outcome, r.reason, r.strides) == (Outcome.NUMERICAL, Reason.NONFINITE, 2)
        assert np.isfinite(r.touchdowns).all() and len(r.events) == 3


@pytest.mark.parametrize("value", ["inf", "nan", "-inf"])
def test_a_nonfinite_speed_is_refused_on_the_command_line(capsys, value):
    from bipedmj.cli import main

    assert main(["simulate", "slip", f"--v0={value}", "--phi0", "22"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and "v0" in err and value.lstrip("-") in err
