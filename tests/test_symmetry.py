"""Touchdown/lift-off symmetry residuals (bipedmj.analysis.symmetry) on strides whose symmetry
is known by construction: the vertical hop (mirror symmetry), a passive leg's stance run
backwards (time reversibility), the passive legs' fixed points (symmetric about mid-stance),
and the muscle, whose force-velocity relation and knee lock break the symmetry."""

import dataclasses
import math

import pytest

from bipedmj import SegmentedParams, SlipParams
from bipedmj.analysis.fixed_points import nearest_fixed_point, search
from bipedmj.analysis.symmetry import (
    CONDITIONS,
    ORBIT_RTOL,
    StanceSymmetry,
    default_tol,
    orbit_symmetry,
    stride_symmetry,
)
from bipedmj.errors import InputError
from bipedmj.legs import params_for
from bipedmj.maps import make_map

TOL = default_tol(ORBIT_RTOL)


def test_record_is_frozen_and_names_its_conditions():
    s = orbit_symmetry(SlipParams(), math.radians(22.0), 5.0, math.radians(10.0))
    assert isinstance(s, StanceSymmetry)
    assert s.residuals == tuple(getattr(s, name) for name in CONDITIONS)
    assert s.max_residual == max(abs(r) for r in s.residuals)
    assert s.tol == TOL
    with pytest.raises(dataclasses.FrozenInstanceError):
        s.phi = 0.0


@pytest.mark.parametrize("params", [SlipParams(), SegmentedParams()], ids=["slip", "segmented"])
def test_passive_vertical_hop_is_symmetric(params):
    # phi0 = 0, delta = 90 deg: phi stays 0 (mirror symmetry), and the conservative stance
    # lifts off at rest length with the touchdown's radial speed reversed
    s = orbit_symmetry(params, 0.0, 3.0, 0.5 * math.pi)
    assert s.symmetric, s
    assert s.max_residual <= TOL


def test_muscle_hop_is_mirror_symmetric_but_not_time_reversible():
    # Geyer et al.'s vertical hop (a period-1 orbit, README: 1.78 m/s): phi and phi' vanish
    # by mirror symmetry; the leg lifts off at its knee lock, longer than at touchdown and
    # slower, so the rho and rho' conditions fail
    s = orbit_symmetry(params_for("muscle", "geyer2003"), 0.0, 1.7828, 0.5 * math.pi)
    assert abs(s.phi) <= TOL and abs(s.dphi) <= TOL
    assert s.rho > 1e-3 and abs(s.drho) > 1e-3
    assert not s.symmetric


@pytest.mark.parametrize("params", [SlipParams(), SegmentedParams()], ids=["slip", "segmented"])
def test_passive_stance_run_backwards_mirrors_the_residuals(params):
    """Time reversibility: start a stance at the mirrored lift-off angle with the lift-off
    velocity reversed (rho' -> -rho', phi' unchanged: time and mirror both flip it); it ends
    at the first stance's touchdown, so every residual changes sign."""
    phi0, v, delta = math.radians(22.0), 5.0, math.radians(14.0)  # no fixed point
    fwd_stride = make_map(params, phi0, v_scale=v, rtol=ORBIT_RTOL).step(v, delta)
    fwd = stride_symmetry(fwd_stride, phi0, tol=TOL)
    assert fwd.max_residual > 1e-3 and not fwd.symmetric  # clearly asymmetric
    lo = fwd_stride.liftoff
    assert abs(lo.rho - 1.0) <= TOL  # a passive leg lifts off at rest length
    phi, drho, dphi = -lo.phi, -lo.drho, lo.dphi  # reversed start, at rho = 1
    vx = drho * math.sin(phi) + dphi * math.cos(phi)  # units of v
    vy = drho * math.cos(phi) - dphi * math.sin(phi)
    v_back = v * math.hypot(vx, vy)
    g, r0 = params.gravity, params.touchdown_length  # energy: the lift-off's height differs
    assert v_back**2 + 2 * g * r0 * math.cos(lo.phi) == pytest.approx(
        v**2 + 2 * g * r0 * math.cos(phi0), rel=1e-9)
    back = orbit_symmetry(params, float(lo.phi), v_back, math.atan2(-vy, vx))
    scale = {"phi": 1.0, "rho": 1.0, "drho": v_back / v, "dphi": v_back / v}  # rates in v_s
    for name in CONDITIONS:
        assert getattr(back, name) * scale[name] == pytest.approx(-getattr(fwd, name),
                                                                  abs=TOL), name


@pytest.mark.parametrize("params", [SlipParams(), SegmentedParams()], ids=["slip", "segmented"])
def test_every_passive_fixed_point_is_symmetric_stable_or_not(params):
    """The conservative legs' period-1 orbits at 5 m/s, 22 deg: a stable and an unstable one,
    both symmetric to the integration tolerance -- symmetry does not tell them apart."""
    phi0 = math.radians(22.0)
    points = search(params, 5.0, phi0).points
    assert {fp.stable for fp in points} == {True, False}
    for fp in points:
        s = orbit_symmetry(params, phi0, fp.v, fp.delta)
        assert s.symmetric, (fp, s)


def test_slip_stride_off_its_fixed_point_is_asymmetric():
    phi0 = math.radians(22.0)
    s = orbit_symmetry(SlipParams(), phi0, 5.0, math.radians(20.0))  # fixed points: 6.7, 31 deg
    assert not s.symmetric
    assert abs(s.phi) > 1e-3 and abs(s.drho) > 1e-3
    assert abs(s.rho) <= TOL  # lift-off at rest length still holds


def test_muscle_stable_orbit_is_asymmetric():
    """The muscle's stable orbit at 7.5 deg (README: 6.045 m/s, 5.24 deg) lifts off ~2.4 deg
    beyond phi0, at the knee lock: stable without the paper's symmetry."""
    params, phi0 = params_for("muscle"), math.radians(7.5)
    fp = nearest_fixed_point(params, phi0, 6.045, math.radians(5.24))
    assert fp is not None and fp.stable
    s = orbit_symmetry(params, phi0, fp.v, fp.delta)
    assert not s.symmetric
    assert s.phi > math.radians(1.0)
    assert s.rho > 1e-3 and abs(s.drho) > 1e-3 and abs(s.dphi) > 1e-3


def test_tolerance_follows_the_integration_tolerance():
    s = orbit_symmetry(SlipParams(), 0.0, 3.0, 0.5 * math.pi, rtol=1e-8)
    assert s.tol == default_tol(1e-8)
    assert orbit_symmetry(SlipParams(), 0.0, 3.0, 0.5 * math.pi, tol=1e-3).tol == 1e-3


def test_refuses_what_it_cannot_judge():
    phi0 = math.radians(40.0)
    failed = make_map(SlipParams(), phi0, v_scale=0.5).step(0.5, math.radians(80.0))
    assert failed.liftoff is None
    with pytest.raises(InputError, match="lifted off"):
        stride_symmetry(failed, phi0, tol=1e-6)
    ok = make_map(SlipParams(), 0.0, v_scale=3.0).step(3.0, 0.5 * math.pi)
    for bad in (0.0, -1.0, math.nan, math.inf):
        with pytest.raises(InputError, match="tol"):
            stride_symmetry(ok, 0.0, tol=bad)
    with pytest.raises(InputError, match="give tol"):
        orbit_symmetry(SlipParams(), 0.0, 3.0, 0.5 * math.pi, engine="mujoco")
