"""The MuJoCo engine against the reference engine and against physics it must respect.

Every tolerance is tied to the engine's timestep: MuJoCo's semi-implicit Euler and the
step-resolution lift-off make the engine first order, so its error at the default timestep
dt = 1e-5 s is ~dt * (rate of the stance dynamics) and the tests state the budget they use.
The reference runs at rtol 1e-12 and serves as the exact solution.
"""

from __future__ import annotations

import contextlib
import io
import json
import math

import mujoco
import numpy as np
import pytest
from scipy.optimize import brentq

from bipedmj import Outcome, ReferenceMap, engine, fixed_points, simulate
from bipedmj.cli import main as cli_main
from bipedmj.engine.callback import control_callback
from bipedmj.laws.legs import segmented_energy, spring_energy
from bipedmj.params import MuscleParams, SegmentedParams, SlipParams

DEG = math.pi / 180.0

# Representative gaits (reference engine, default parameters): SLIP v0 = 5 m/s, phi0 = 22 deg
# (delta* = 6.687 deg); segmented v0 = 5, phi0 = 22 (delta* = 16.82 deg); muscle: vertical
# hopping (phi0 = 0, delta = 90 deg) near its periodic hop v = 1.78 m/s.
GAITS = {
    "slip": (SlipParams(), 22.0 * DEG, 5.0, 6.687 * DEG),
    "segmented": (SegmentedParams(), 22.0 * DEG, 5.0, 16.82 * DEG),
    "muscle": (MuscleParams(), 0.0, 1.78, 90.0 * DEG),
}
#: one-stride tolerances (delta in deg, relative v); the measured errors at dt = 1e-5 s
#: are ~1e-3 deg and ~1e-9 (passive: energy is conserved) and 1e-3 (muscle)
STRIDE_TOL = {"slip": (0.02, 5e-4), "segmented": (0.02, 5e-4), "muscle": (0.1, 3e-3)}


@pytest.fixture(autouse=True)
def _no_callback():
    """Every test starts and ends with no control callback installed."""
    mujoco.set_mjcb_control(None)
    yield
    assert mujoco.get_mjcb_control() is None, "a test leaked the control callback"
    mujoco.set_mjcb_control(None)


_MAPS: dict = {}


def mj_map(model: str, dt: float = engine.DEFAULT_TIMESTEP) -> engine.MujocoMap:
    key = (model, dt)
    if key not in _MAPS:
        params, phi0, _, _ = GAITS[model]
        _MAPS[key] = engine.MujocoMap(params, phi0, timestep=dt)
    return _MAPS[key]


def ref_map(model: str) -> ReferenceMap:
    params, phi0, v, _ = GAITS[model]
    return ReferenceMap(params, phi0, v_scale=v, rtol=1e-12)


def off_orbit(model: str):
    """The gait's touchdown state and two off-orbit ones."""
    _, _, v, d = GAITS[model]
    if model == "muscle":  # vertical hopping: vary the speed, the direction stays vertical
        return [(v, d), (0.9 * v, d), (1.1 * v, d)]
    return [(v, d), (v, d - 1.5 * DEG), (1.05 * v, d + 1.5 * DEG)]


# ---------------------------------------------------------------------------------------
# Models and the callback

@pytest.mark.parametrize("model", sorted(GAITS))
def test_model_loads_and_steps_without_warnings(model):
    params = GAITS[model][0]
    m = engine.build_model(params)
    d = mujoco.MjData(m)
    mujoco.mj_step(m, d, nstep=2000)
    assert sum(w.number for w in d.warning) == 0
    # geometry from the parameters, not from the file
    assert m.body("body").mass + engine.LEG_BODY_MASS == pytest.approx(params.mass, rel=1e-12)
    assert m.opt.gravity[2] == -params.gravity
    rmap = mj_map(model)
    s = rmap.step(*GAITS[model][2:])
    assert s.outcome is Outcome.OK and rmap.warnings == 0


def test_callback_is_restored_even_on_error():
    def sentinel(m, d):
        pass

    mujoco.set_mjcb_control(sentinel)
    rmap = mj_map("slip")
    rmap.step(5.0, 6.687 * DEG)
    assert mujoco.get_mjcb_control() is sentinel
    with pytest.raises(RuntimeError):
        with control_callback(rmap._callback):
            assert mujoco.get_mjcb_control() is not sentinel
            raise RuntimeError("boom")
    assert mujoco.get_mjcb_control() is sentinel
    mujoco.set_mjcb_control(None)


# ---------------------------------------------------------------------------------------
# Against the reference

@pytest.mark.parametrize("model", sorted(GAITS))
def test_one_stride_matches_reference(model):
    tol_d, tol_v = STRIDE_TOL[model]
    rm, mm = ref_map(model), mj_map(model)
    for v, d in off_orbit(model):
        r, s = rm.step(v, d), mm.step(v, d)
        assert r.outcome is Outcome.OK and s.outcome is Outcome.OK
        assert abs(s.delta - r.delta) / DEG <= tol_d, (v, d)
        assert abs(s.v - r.v) / r.v <= tol_v, (v, d)
        # phase durations: passive legs within a few steps (events resolved to a step); the
        # muscle's first-order state error moves its lift-off by ~60 steps (measured 63)
        k = 100 if model == "muscle" else 5
        assert abs(s.t_stance - r.t_stance) <= k * mm.timestep
        assert abs(s.t_flight - r.t_flight) <= k * mm.timestep


@pytest.mark.parametrize("model", ["slip", "segmented", "muscle"])
def test_error_converges_at_first_order(model):
    """Halving dt halves the error: semi-implicit Euler with events at step resolution."""
    rm = ref_map(model)
    v, d = off_orbit(model)[1]
    r = rm.step(v, d)
    dts = (4e-5, 2e-5, 1e-5)
    if model == "muscle":
        errs = [abs(mj_map(model, dt).step(v, d).v - r.v) / r.v for dt in dts]
    else:
        errs = [abs(mj_map(model, dt).step(v, d).delta - r.delta) for dt in dts]
    orders = [math.log2(a / b) for a, b in zip(errs[:-1], errs[1:])]
    # order 1 expected; +-0.3 allows the step-resolution jitter of the lift-off event
    assert all(0.7 <= q <= 1.3 for q in orders), (errs, orders)


def _fixed_point_1d(fun, lo, hi):
    return brentq(fun, lo, hi, xtol=1e-12)


@pytest.mark.parametrize("model", ["slip", "segmented"])
def test_fixed_point_and_multiplier_match_reference(model):
    params, phi0, v0, d_star = GAITS[model]
    rm, mm = ref_map(model), mj_map(model)

    def g(rmap):
        return lambda d: rmap.step(v0, d).delta - d

    lo, hi = d_star - 0.5 * DEG, d_star + 0.5 * DEG
    dr = _fixed_point_1d(g(rm), lo, hi)
    dm = _fixed_point_1d(g(mm), lo, hi)
    assert abs(dm - dr) / DEG <= 0.05
    assert abs(mm.step(v0, dm).v - v0) / v0 <= 1e-3  # v* = v0: energy conservation
    # multiplier: the same central difference on both maps (h = 0.2 deg: far above the
    # engine's step jitter, ~1e-7 rad, and the same truncation error in both)
    h = 0.2 * DEG
    lam_r = (rm.step(v0, dr + h).delta - rm.step(v0, dr - h).delta) / (2 * h)
    lam_m = (mm.step(v0, dm + h).delta - mm.step(v0, dm - h).delta) / (2 * h)
    assert abs(lam_m - lam_r) <= 0.02, (lam_m, lam_r)


def test_muscle_vertical_hop_fixed_point_matches_reference():
    """Vertical hopping stays vertical: a 1-D map of the touchdown speed."""
    rm, mm = ref_map("muscle"), mj_map("muscle")
    d = 90.0 * DEG

    def g(rmap):
        return lambda v: rmap.step(v, d).v - v

    vr = _fixed_point_1d(g(rm), 1.5, 2.1)
    vm = _fixed_point_1d(g(mm), 1.5, 2.1)
    assert abs(vm - vr) / vr <= 5e-3
    h = 0.02
    lam_r = (rm.step(vr + h, d).v - rm.step(vr - h, d).v) / (2 * h)
    lam_m = (mm.step(vm + h, d).v - mm.step(vm - h, d).v) / (2 * h)
    assert abs(lam_m - lam_r) <= 0.05, (lam_m, lam_r)


# ---------------------------------------------------------------------------------------
# Physics the engine must respect

@pytest.mark.parametrize("model", ["slip", "segmented"])
def test_energy_is_conserved(model):
    """Conservative legs: relative energy change per stride <= 1e-4 (touchdown to touchdown)
    and, within stance, the symplectic integrator's O(dt) energy oscillation <= 1e-4."""
    params, phi0, v0, d = GAITS[model]
    mm = mj_map(model)
    tr = mm.trajectory(v0, d, strides=3, sample_every=20)
    g, m, r0 = params.gravity, params.mass, params.touchdown_length
    e_td = [0.5 * v0 ** 2 + g * r0 * math.cos(phi0)]
    for s in tr.strides:
        assert s.outcome is Outcome.OK
        e_td.append(0.5 * s.v ** 2 + g * r0 * math.cos(phi0))
    assert np.max(np.abs(np.diff(e_td))) / e_td[0] <= 1e-4
    # within stance: body kinetic + potential + leg spring along the samples. Velocities by
    # central differences of the sampled positions (spacing 2e-4 s: error ~ h^2 |x'''| / 6
    # ~ 1e-5 m/s, i.e. ~1e-6 of the kinetic energy), away from the phase switches
    if model == "slip":
        spring = np.array([spring_energy(r, r0, params.stiffness, params.exponent)
                           for r in tr.leg_length])
    else:
        spring = np.array([segmented_energy(r, params.segment_length, params.knee_stiffness,
                                            params.knee_rest_angle) for r in tr.leg_length])
    assert np.all(spring[tr.phase == 0] == 0.0)
    vx = np.gradient(tr.x, tr.time)
    vz = np.gradient(tr.z, tr.time)
    energy = m * (0.5 * (vx ** 2 + vz ** 2) + g * tr.z) + spring
    stance = tr.phase == 1
    interior = stance & np.roll(stance, 2) & np.roll(stance, -2)
    assert interior.sum() > 100
    e = energy[interior]
    print(f"{model}: stance energy variation {np.ptp(e) / e.mean():.2e}")
    assert np.ptp(e) / e.mean() <= 1e-4


@pytest.mark.parametrize("model", sorted(GAITS))
def test_foot_is_a_fixed_pivot(model):
    """Pitfalls (a), (c): the stance pin holds the foot; slip <= 0.1 mm, sinking <= 0.5 mm."""
    mm = mj_map(model)
    for v, d in off_orbit(model):
        assert mm.step(v, d).outcome is Outcome.OK
        assert mm.last_slip <= 1e-4
        assert mm.last_penetration <= 5e-4


def test_contact_is_frictionless_and_torque_free():
    """A frictional foot contact torques the leg through the sphere radius (pitfall seen when
    prototyping: 3e-4 energy loss per stride); both geoms must be condim 1."""
    m = mj_map("slip").model
    assert m.geom("foot").condim == 1 and m.geom("floor").condim == 1


def test_touchdown_detector_rearms_only_after_foot_leaves_ground():
    """Pitfall (b): right after lift-off the foot (placed at phi0) still touches the ground,
    yet the touchdown is the later, descending crossing of the touchdown height."""
    params, phi0, v0, d = GAITS["slip"]
    mm = mj_map("slip")
    tr = mm.trajectory(v0, d, sample_every=1)
    s = tr.strides[0]
    flight = tr.phase == 0
    first = np.argmax(flight)
    # the pitfall is real: at lift-off the foot is in MuJoCo's contact list
    assert tr.foot_contact[first - 1] > 0 or tr.foot_contact[first] > 0
    r = ref_map("slip").step(v0, d)
    assert abs(s.t_flight - r.t_flight) <= 5 * mm.timestep
    assert s.t_flight > 100 * mm.timestep


def test_leg_exchanges_no_momentum_with_body_in_flight():
    """Pitfall (d): in flight the body is ballistic to rounding: x linear, z parabolic at g."""
    params, phi0, v0, d = GAITS["segmented"]
    mm = mj_map("segmented")
    tr = mm.trajectory(v0, d, sample_every=5)
    f = (tr.phase == 0) & (tr.time > tr.time[np.argmax(tr.phase == 0)] + 1e-3)
    t, x, z = tr.time[f], tr.x[f], tr.z[f]
    px = np.polyfit(t, x, 1)
    pz = np.polyfit(t, z, 2)
    assert np.max(np.abs(np.polyval(px, t) - x)) <= 1e-9
    # semi-implicit Euler integrates constant gravity exactly up to an O(dt) offset
    assert pz[0] == pytest.approx(-0.5 * params.gravity, rel=1e-6)
    # leg at the touchdown pose throughout the flight
    assert np.allclose(tr.leg_angle[f], phi0, atol=1e-12)
    assert np.allclose(tr.knee_angle[f], params.knee_rest_angle, atol=1e-12)


def test_reruns_are_bit_identical():
    mm = mj_map("muscle")
    v, d = off_orbit("muscle")[1]
    a = mm.step(v, d)
    b = mm.step(v, d)
    c = engine.MujocoMap(*GAITS["muscle"][:2]).step(v, d)
    assert a == b == c


# ---------------------------------------------------------------------------------------
# Through the library and the CLI

def test_simulate_and_cli_with_mujoco_engine():
    params, phi0, v0, d = GAITS["slip"]
    res = simulate(params, v0, phi0, delta0=d, strides=3, engine="mujoco")
    assert res.engine == "mujoco" and res.strides == 3
    ref = simulate(params, v0, phi0, delta0=d, strides=3)
    assert np.allclose(res.touchdowns[:, 2], ref.touchdowns[:, 2], atol=0.02 * DEG)
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        rc = cli_main(["simulate", "slip", "--v0", "5", "--phi0", "22", "--strides", "2",
                       "--engine", "mujoco", "--json"])
    assert rc == 0
    doc = json.loads(buf.getvalue())
    assert doc["engine"] == "mujoco" and doc["model"] == "slip"


def test_public_fixed_point_search_runs_on_the_engine():
    """`fixed_points(..., engine="mujoco")` (what the CLI calls) finds the SLIP's stable and
    unstable orbits where the reference does: delta* within 0.05 deg, multiplier within 0.02
    (the validation tolerances; the engine's first-order error at dt = 1e-5 s is ~6e-4 deg).
    A 10-point bracketing grid keeps this to ~50 engine strides."""
    params, phi0, v0, _ = GAITS["slip"]
    ref = fixed_points(params, v0, phi0, n_delta=10)
    eng = fixed_points(params, v0, phi0, engine="mujoco", n_delta=10)
    assert len(eng) == len(ref) == 2
    for a, b in zip(eng, ref):
        assert a.delta_deg == pytest.approx(b.delta_deg, abs=0.05)
        assert a.multipliers[0].real == pytest.approx(b.multipliers[0].real, abs=0.02)
        assert a.stable == b.stable
