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

from bipedmj import Outcome, legs, simulate, simulate_map
from bipedmj.errors import InputError
from bipedmj.section import Reason, Stride

PHI0 = math.radians(22.0)


# ---------------------------------------------------------------------------------------
# non-finite states

@pytest.mark.parametrize("engine", ["reference", "mujoco"])
@pytest.mark.parametrize("model", legs.names())
def test_a_speed_beyond_the_floating_point_range_is_numerical_nonfinite(model, engine):
    # at 1e300 m/s the reference's dimensionless gravity g r0 / v^2 underflows to 0 (its
    # flight time is inf), and MuJoCo can't hold a velocity above mjMAXVAL = 1e10
    r = simulate(legs.get(model).params(), 1e300, PHI0, engine=engine)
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

    params, v, d = legs.get("slip").params(), 5.0, math.radians(6.687)
    mm = MujocoMap(params, PHI0, v_scale=v)
    for bad in (1e300, 2e10, math.inf, math.nan):
        s = mm.step(bad, 0.0)
        assert (s.outcome, s.reason) == (Outcome.NUMERICAL, Reason.NONFINITE), bad
    assert mm.step(v, d) == MujocoMap(params, PHI0, v_scale=v).step(v, d)
    assert mm.warnings == 0


@pytest.mark.parametrize("bad", [math.inf, math.nan])
def test_the_reference_stride_of_a_nonfinite_state_is_nonfinite(bad):
    from bipedmj import ReferenceMap

    rmap = ReferenceMap(legs.get("slip").params(), PHI0)
    for v, d in ((bad, 0.1), (5.0, bad)):
        s = rmap.step(v, d)
        assert (s.outcome, s.reason) == (Outcome.NUMERICAL, Reason.NONFINITE)
        assert rmap(v, d)[0] == Outcome.NUMERICAL


def test_forward_iteration_stops_at_a_nonfinite_stride_of_any_engine():
    # an engine whose stride reports success with a non-finite state (speed, direction or
    # duration): the run ends there as NUMERICAL / NONFINITE, not as a RUNNING with NaNs
    class Blowup:
        params, phi0, engine = legs.get("slip").params(), PHI0, "toy"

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


# ---------------------------------------------------------------------------------------
# library arguments: refused at the call, naming the value

SLIP = legs.get("slip").params()


@pytest.mark.parametrize("kwargs, error, needle", [
    ({"bogus": 1}, TypeError, "'bogus'"),
    ({"atol": 1e-2}, InputError, "atol must lie in (0, 1e-2), got 0.01"),
    ({"atol": -1.0}, InputError, "atol"),
    ({"rtol": 0.5}, InputError, "rtol must lie in (0, 1e-2), got 0.5"),
    ({"engine": "mujoco", "rtol": 1e-9}, TypeError, "'rtol'"),
    ({"engine": "mujoco", "atol": 1e-9}, TypeError, "'atol'"),
    ({"engine": "mujoco", "bogus": 1}, TypeError, "'bogus'"),
    ({"engine": "bullet"}, InputError, "'bullet'"),
    ({"tol": -1}, InputError, "tol must lie in (0, 1), got -1"),
    ({"tol": math.nan}, InputError, "got nan"),
    ({"tol": "1e-8"}, InputError, "got '1e-8'"),
    ({"max_period": 0}, InputError, "max_period must be a whole number >= 1, got 0"),
    ({"max_period": 2.5}, InputError, "got 2.5"),
    ({"strides": 2.5}, InputError, "strides must be a whole number >= 1, got 2.5"),
    ({"strides": 0}, InputError, "got 0"),
    ({"strides": True}, InputError, "got True"),
    ({"time": math.inf}, InputError, "time must be a finite number of seconds > 0, got inf"),
    ({"time": math.nan}, InputError, "got nan"),
    ({"time": -1.0}, InputError, "got -1.0"),
])
def test_simulate_refuses_an_unusable_argument_naming_it(kwargs, error, needle, monkeypatch):
    # nothing may run before the refusal: the engines' maps are out of reach
    import bipedmj.engine.map as E
    import bipedmj.reference.map as R

    def boom(*a, **k):
        raise AssertionError("a stride ran despite the bad argument")

    monkeypatch.setattr(R.ReferenceMap, "_run", boom)
    monkeypatch.setattr(E.MujocoMap, "_run", boom)
    with pytest.raises(error) as e:
        simulate(SLIP, 5.0, PHI0, **kwargs)
    assert needle in str(e.value)


def test_a_model_name_instead_of_its_parameters_is_a_type_error():
    from bipedmj import fixed_points

    for call in (lambda: simulate("slip", 5.0, PHI0),
                 lambda: fixed_points("slip", 5.0, PHI0)):
        with pytest.raises(TypeError, match=r"got 'slip'; use params_for\('slip'\)"):
            call()


def test_the_integrator_tolerances_reach_the_reference_map():
    # atol used to be dropped on the way: a looser one gives other touchdowns (integrated
    # at that tolerance, within ~1e-4 of the default run), exactly those of a map built
    # with it
    from bipedmj import ReferenceMap
    from bipedmj.convergence import CONVERGENCE_TOL, MAX_PERIOD

    default = simulate(SLIP, 5.0, PHI0, strides=5)
    loose = simulate(SLIP, 5.0, PHI0, strides=5, atol=1e-4)
    by_hand = ReferenceMap(SLIP, PHI0, v_scale=5.0, atol=1e-4).iterate(
        5.0, 0.0, time=100.0, strides=5, tol=CONVERGENCE_TOL, max_period=MAX_PERIOD)
    np.testing.assert_array_equal(loose.touchdowns, by_hand.touchdowns)
    assert not np.array_equal(loose.touchdowns, default.touchdowns)
    np.testing.assert_allclose(loose.touchdowns[:, 1:], default.touchdowns[:, 1:], atol=1e-3)


def test_fixed_points_pass_their_options_or_refuse_them():
    from bipedmj import fixed_points

    with pytest.raises(TypeError, match="'bogus'"):
        fixed_points(SLIP, 5.0, PHI0, bogus=1)
    with pytest.raises(InputError, match="n_delta must be a whole number >= 3, got 2"):
        fixed_points(SLIP, 5.0, PHI0, n_delta=2)
    with pytest.raises(InputError, match="n_v must be a whole number >= 2, got 1"):
        fixed_points(legs.get("muscle").params(), 5.0, PHI0, n_v=1)


def test_a_sweep_refuses_an_empty_fixed_point_grid():
    from bipedmj import SweepSpec

    with pytest.raises(InputError, match="fp_grid"):
        SweepSpec(params=SLIP, v0=(5.0,), phi0_deg=(22.0,), fixed_points=True, fp_grid=(0, 0))
