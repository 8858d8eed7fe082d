import dataclasses
import math

import pytest

from bipedmj import legs
from bipedmj.legs.muscle import MuscleParams
from bipedmj.legs.segmented import SegmentedParams
from bipedmj.legs.slip import SlipParams
from bipedmj.params import check_gait


def test_defaults_are_the_documented_values():
    s = SlipParams()
    assert (s.mass, s.gravity, s.leg_length, s.stiffness, s.exponent) == (80.0, 9.81, 1.0, 2e4, 1.0)
    g = SegmentedParams()
    assert g.segment_length == 0.5 and math.isclose(math.degrees(g.knee_rest_angle), 170.0)
    m = MuscleParams()
    assert (m.max_force, m.lever_arm, m.ce_opt_length, m.se_slack_length) == (22000.0, 0.04, 0.1, 0.4)


def test_dimensionless_groups_round_trip():
    # kappa = r0 F_hat / (m v0^2), gamma = g r0 / v0^2; for the SLIP F_hat = k r0
    s = SlipParams()
    v0 = 5.0
    assert math.isclose(s.kappa(v0), 2e4 * 1.0 / (80 * 25))
    assert math.isclose(s.gamma(v0), 9.81 / 25)
    # back: a unit-mass, unit-length, unit-speed SLIP with k = kappa and g = gamma
    d = SlipParams(mass=1.0, leg_length=1.0, stiffness=s.kappa(v0), gravity=s.gamma(v0))
    assert math.isclose(d.kappa(1.0), s.kappa(v0)) and math.isclose(d.gamma(1.0), s.gamma(v0))


@pytest.mark.parametrize("cls, field, value, fragment", [
    (SlipParams, "mass", 0.0, "mass"),
    (SlipParams, "mass", -80.0, "mass"),
    (SlipParams, "leg_length", 0.0, "leg_length"),
    (SlipParams, "stiffness", -1.0, "stiffness"),
    (SlipParams, "gravity", float("nan"), "gravity"),
    (SegmentedParams, "knee_rest_angle", math.pi, "knee_rest_angle"),
    (SegmentedParams, "knee_rest_angle", 0.0, "knee_rest_angle"),
    (SegmentedParams, "segment_length", 0.0, "segment_length"),
    (MuscleParams, "max_force", 0.0, "max_force"),
    (MuscleParams, "leg_length", 1.0, "leg_length"),   # two 0.5 m segments can't reach 1.0 m
    (MuscleParams, "stim0", 1.5, "stim0"),
    (MuscleParams, "activation_time", 0.0, "activation_time"),
    (MuscleParams, "feedback_gain", -1.0, "feedback_gain"),
    (MuscleParams, "fv_eccentric", 1.0, "fv_eccentric"),
    (MuscleParams, "delay", float("inf"), "delay"),
])
def test_invalid_values_name_the_field(cls, field, value, fragment):
    with pytest.raises(ValueError, match=fragment):
        cls(**{field: value})


def test_replace_revalidates():
    with pytest.raises(ValueError, match="stiffness"):
        dataclasses.replace(SlipParams(), stiffness=0.0)


@pytest.mark.parametrize("v0, phi0, delta0, fragment", [
    (0.0, 0.3, 0.0, "v0"), (-1.0, 0.3, 0.0, "v0"), (5.0, math.pi / 2, 0.0, "phi0"),
    (5.0, -0.1, 0.0, "phi0"), (5.0, 0.3, float("nan"), "delta0"), (5.0, 0.3, 2.0, "delta0"),
    (5.0, 0.3, -0.2, "delta0"),  # an upward velocity is not a touchdown
])
def test_bad_gaits(v0, phi0, delta0, fragment):
    with pytest.raises(ValueError, match=fragment):
        check_gait(v0, phi0, delta0)


def test_vertical_hopping_is_a_valid_gait():
    check_gait(1.8, 0.0, math.pi / 2)


def test_cli_names_and_degrees():
    p = SegmentedParams.from_cli({"knee_rest_angle_deg": "160", "knee_stiffness": "600"})
    assert math.isclose(p.knee_rest_angle, math.radians(160)) and p.knee_stiffness == 600
    with pytest.raises(ValueError, match="knee_rest_angle"):
        SegmentedParams.from_cli({"knee_rest_angle": "160"})  # radians field is addressed in deg
    with pytest.raises(ValueError, match="unknown parameter 'bogus'"):
        SlipParams.from_cli({"bogus": "1"})
    with pytest.raises(ValueError, match="'abc'"):
        SlipParams.from_cli({"stiffness": "abc"})
    for cls in (legs.get(n).params for n in legs.names()):
        names = [r["name"] for r in cls.describe()]
        assert len(names) == len(set(names))
