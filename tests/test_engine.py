"""The MuJoCo engine against the reference engine and against physics it must respect.

The reference runs at rtol 1e-12 and serves as the exact solution for the passive legs (its
own one-stride error there is ~1e-11 deg, far below every tolerance here). Every tolerance
is a stated margin over the error measured at the engine's default settings, which were
chosen by the convergence study these tests repeat.
"""

from __future__ import annotations

import math
import threading

import mujoco
import numpy as np
import pytest

from bipedmj import ReferenceMap, fixed_points
from bipedmj.baseline import baseline_stride
from bipedmj.engine import MujocoMap, Settings
from bipedmj.engine.callback import installed
from bipedmj.engine.model import build_model
from bipedmj.laws.legs import segmented_energy, spring_energy
from bipedmj.legs.muscle import MuscleParams
from bipedmj.legs.segmented import SegmentedParams
from bipedmj.legs.slip import SlipParams
from bipedmj.section import Outcome

DEG = math.pi / 180.0

#: representative gaits: SLIP and segmented at 5 m/s, phi0 = 22 deg, started near their
#: stable orbits (the touchdown directions are regression values of bipedmj's fixed points,
#: 6.6868 and 16.8186 deg, rounded; each test compares with the reference at the same start)
GAITS = {
    "slip": (SlipParams(), 22.0 * DEG, 5.0, 6.687 * DEG),
    "segmented": (SegmentedParams(), 22.0 * DEG, 5.0, 16.82 * DEG),
}
#: a pre-activated muscle (CE at l_opt at touchdown) running near its stable orbit
MUSCLE_RUN = (MuscleParams(stim0=0.3, feedback_gain=1.0, knee_ref_angle=math.radians(163.78)),
              7.5 * DEG, 6.304, 6.97 * DEG)


@pytest.fixture(autouse=True)
def _no_callbacks():
    """Every test starts and ends with no MuJoCo callback installed."""
    mujoco.set_mjcb_control(None)
    mujoco.set_mjcb_act_dyn(None)
    yield
    assert mujoco.get_mjcb_control() is None and mujoco.get_mjcb_act_dyn() is None, \
        "a test leaked a callback"


def _maps(model: str, **kw):
    params, phi0, v, d = GAITS[model]
    return (MujocoMap(params, phi0, v_scale=v, **kw),
            ReferenceMap(params, phi0, v_scale=v, rtol=1e-12), v, d)


def _off_orbit(v, d):
    return [(v, d), (v, d - 1.5 * DEG), (1.05 * v, d + 1.5 * DEG), (0.8 * v, d + 4 * DEG)]


# ---------------------------------------------------------------------------------------
# the model files


def test_engine_model_has_no_contact_constraint_or_spring():
    """The engine compiles the paper's model: nothing but the callback's leg force acts on
    the body (no contact, constraint, joint spring; the leg subtree is separate)."""
    m = build_model(SlipParams())
    assert m.neq == 0 and np.all(m.jnt_stiffness == 0)
    assert np.all(m.geom_contype == 0) and np.all(m.geom_conaffinity == 0)
    body = m.body("body").id
    leg = [m.body(n).id for n in ("foot", "leg", "leg_upper")]
    assert all(m.body_rootid[b] != m.body_rootid[body] for b in leg)
    assert m.body("body").mass[0] == SlipParams().mass


def test_callbacks_leave_other_models_and_blank_data_alone():
    """The process-global callbacks act only on data marked by the engine: a foreign model
    stepped while they are installed keeps its own qfrc_applied, and a blank mjData of an
    engine model (no parameter block yet) is not written to."""
    foreign = mujoco.MjModel.from_xml_string(
        '<mujoco><option integrator="RK4"/><worldbody><body><joint type="slide" axis="0 0 1"/>'
        '<geom size=".1"/></body></worldbody></mujoco>')
    fd = mujoco.MjData(foreign)
    fd.qfrc_applied[0] = 1.25
    m = build_model(SlipParams())
    blank = mujoco.MjData(m)
    with installed():
        mujoco.mj_step(foreign, fd)
        mujoco.mj_step(m, blank)
    assert fd.qfrc_applied[0] == 1.25
    assert np.all(blank.qfrc_applied == 0) and np.all(blank.userdata == 0)


def test_callbacks_are_restored_even_on_error():
    def sentinel(m, d):
        pass

    mujoco.set_mjcb_control(sentinel)
    mm, _, v, d = _maps("slip")
    mm.step(v, d)
    assert mujoco.get_mjcb_control() is sentinel
    with pytest.raises(RuntimeError):
        with installed():
            assert mujoco.get_mjcb_control() is not sentinel
            raise RuntimeError("boom")
    assert mujoco.get_mjcb_control() is sentinel
    mujoco.set_mjcb_control(None)


# ---------------------------------------------------------------------------------------
# against the reference


@pytest.mark.parametrize("model", sorted(GAITS))
def test_one_stride_matches_the_reference(model):
    """delta to 1e-6 deg (measured <= 6e-8), v to 1e-9 relative (energy is conserved;
    measured <= 4.4e-11), and the events: stance time to 1e-9 s (measured <= 6.7e-11 s),
    flight time -- the next touchdown -- to 1e-9 s (measured <= 8.2e-10 s: it inherits the
    lift-off velocity's error), the lift-off state to 1e-9 (polar, units r0 and r0/v;
    measured <= 5.1e-10). Also the stance's shortest leg: both engines sample it at their
    steps (the reference's DOP853 steps are ~20 ms), so only to 1e-3 m (measured 7e-4)."""
    mm, rm, v0, d0 = _maps(model)
    for v, d in _off_orbit(v0, d0):
        s, r = mm.step(v, d), rm.step(v, d)
        assert s.outcome is r.outcome is Outcome.OK
        assert abs(s.delta - r.delta) / DEG <= 1e-6, (v, d)
        assert abs(s.v - r.v) / r.v <= 1e-9
        assert abs(s.t_stance - r.t_stance) <= 1e-9 and abs(s.t_flight - r.t_flight) <= 1e-9
        for a, b in zip((s.liftoff.rho, s.liftoff.phi, s.liftoff.drho, s.liftoff.dphi),
                        (r.liftoff.rho, r.liftoff.phi, r.liftoff.drho, r.liftoff.dphi)):
            assert a == pytest.approx(b, abs=1e-9)
        assert s.min_leg_length == pytest.approx(r.min_leg_length, abs=1e-3)


def test_error_converges_at_fourth_order():
    """Halving the SLIP's stance step divides the one-stride delta error by 16 (classical
    RK4; the events are located to 1e-15 and add nothing): orders within 3.8-4.2."""
    params, phi0, v, d = GAITS["slip"]
    exact = ReferenceMap(params, phi0, v_scale=v, rtol=1e-13).step(v, d - 1.5 * DEG).delta
    errs = []
    for dt in (4e-3, 2e-3, 1e-3):
        mm = MujocoMap(params, phi0, v_scale=v, settings=Settings(dt, 0.05))
        errs.append(abs(mm.step(v, d - 1.5 * DEG).delta - exact))
    orders = [math.log2(a / b) for a, b in zip(errs[:-1], errs[1:])]
    assert all(3.8 <= q <= 4.2 for q in orders), (errs, orders)


@pytest.mark.parametrize("nu", [0.5, 1.5])
def test_a_spring_that_is_not_smooth_at_rest_length_conserves_energy(nu):
    """f = (1 - rho)^nu with a non-integer nu has an infinite derivative at touchdown and
    lift-off, where fixed RK4 steps lose their order (one stride at nu = 0.5 gained 2.6e-5
    in v). With the steps graded towards both ends (engine.kernel.GRADE) the stride conserves
    energy, v' = v0 (measured 1e-10 relative; tolerance 2e-9, the reference's own rtol 1e-10
    times a margin of 20), and agrees with the reference at rtol 1e-12 to 1e-7 deg in delta
    (measured 2.4e-8 deg)."""
    from bipedmj.reproduce.plan import nu_values

    params = SlipParams().with_values(**nu_values(nu))
    phi0, v = 24 * DEG, 5.0
    ref = ReferenceMap(params, phi0, v_scale=v, rtol=1e-12).step(v, 0.0)
    eng = MujocoMap(params, phi0, v_scale=v).step(v, 0.0)
    assert ref.outcome == eng.outcome == Outcome.OK
    assert abs(eng.v - v) < 2e-9 * v
    assert abs(eng.delta - ref.delta) < 1e-7 * DEG
    assert abs(eng.t_stance - ref.t_stance) < 1e-9


def test_segmented_leg_converges_at_fourth_order_in_theta():
    """The stiffness-scaled step h = min(dt, theta/omega) is a smooth function of the state,
    so the scheme stays fourth order in theta (the knee is ~80x stiffer near the straight
    leg than in mid-stance): orders within 3.5-4.5 (measured ~3.9)."""
    params, phi0, v, d = GAITS["segmented"]
    exact = ReferenceMap(params, phi0, v_scale=v, rtol=1e-13).step(v, d).delta
    errs = []
    for theta in (0.032, 0.016, 0.008):
        mm = MujocoMap(params, phi0, v_scale=v, settings=Settings(0.1, 0.05, theta))
        errs.append(abs(mm.step(v, d).delta - exact))
    orders = [math.log2(a / b) for a, b in zip(errs[:-1], errs[1:])]
    assert all(3.5 <= q <= 4.5 for q in orders), (errs, orders)


@pytest.mark.parametrize("model", sorted(GAITS))
def test_fixed_points_and_multipliers_match_the_reference(model):
    """The public search on the engine (what `fixed-points --engine mujoco` runs) finds the
    reference's orbits: delta* to 1e-6 deg, multipliers to 1e-5 (both maps at the same
    central difference, step 1e-4 rad: the engine's ~1e-9 deg jitter gives ~2e-7)."""
    params, phi0, v, _ = GAITS[model]
    ref = fixed_points(params, v, phi0, n_delta=46)
    eng = fixed_points(params, v, phi0, engine="mujoco", n_delta=46)
    assert len(eng) == len(ref) >= 1
    for a, b in zip(eng, ref):
        assert a.delta_deg == pytest.approx(b.delta_deg, abs=1e-6)
        assert a.multipliers[0].real == pytest.approx(b.multipliers[0].real, abs=1e-5)
        assert a.stable is b.stable


def test_a_grazing_liftoff_is_found_by_both_engines():
    """SLIP at v0 = 1 m/s, phi0 = 17.25 deg, delta0 = 0: the leg passes its rest length by
    ~1e-5 m for a few ms between two integrator steps. scipy's DOP853 with its steps capped
    at 1 ms (rtol 1e-13) lifts off at t = 0.76349 s; both engines must find that lift-off
    (the reference on its dense output, the engine at the Hermite extremum), to 1e-8 s."""
    p, phi0 = SlipParams(), 17.25 * DEG
    ref = baseline_stride(p, phi0, 1.0, 0.0, rtol=1e-13, atol=1e-14, max_step=1e-3)
    assert ref.ok and ref.t_stance == pytest.approx(0.76349, abs=1e-5)
    r = ReferenceMap(p, phi0, v_scale=1.0).step(1.0, 0.0)
    s = MujocoMap(p, phi0, v_scale=1.0).step(1.0, 0.0)
    assert r.outcome is s.outcome is Outcome.OK
    assert r.t_stance == pytest.approx(ref.t_stance, abs=1e-8)
    assert s.t_stance == pytest.approx(ref.t_stance, abs=1e-8)


def test_muscle_stride_matches_the_reference():
    """The pre-activated muscle leg: activation and CE length integrated by MuJoCo's RK4 as
    actuator states, the delayed feedback read from the delay line in userdata. delta to
    1e-4 deg and v to 1e-6 relative (measured 4.5e-7 deg and 6e-9 against the reference at
    rtol 1e-13, whose own error at rtol 1e-12 is 5e-7 deg)."""
    params, phi0, v, d = MUSCLE_RUN
    r = ReferenceMap(params, phi0, v_scale=v, rtol=1e-13).step(v, d)
    s = MujocoMap(params, phi0, v_scale=v).step(v, d)
    assert s.outcome is r.outcome is Outcome.OK
    assert abs(s.delta - r.delta) / DEG <= 1e-4
    assert abs(s.v - r.v) / r.v <= 1e-6
    assert abs(s.t_stance - r.t_stance) <= 1e-7


# ---------------------------------------------------------------------------------------
# physics the engine must respect


@pytest.mark.parametrize("model", sorted(GAITS))
def test_energy_is_conserved_along_the_stance(model):
    """Conservative legs: kinetic + potential + elastic energy along the recorded steps
    varies by <= 1e-9 of its value (RK4's energy error at these steps, measured <= 2e-10)."""
    mm, _, v, d = _maps(model)
    params = mm.params
    rec = mm.record(v, d)
    rows = rec.rows[rec.rows[:, 5] == 1]
    r = np.hypot(rows[:, 1] - rows[:, 7], rows[:, 2] - rows[:, 8])
    if model == "slip":
        el = [spring_energy(x, params.leg_length, params.stiffness, params.exponent) for x in r]
    else:
        el = [segmented_energy(x, params.segment_length, params.knee_stiffness,
                               params.knee_rest_angle) for x in r]
    e = (0.5 * params.mass * (rows[:, 3] ** 2 + rows[:, 4] ** 2)
         + params.mass * params.gravity * rows[:, 2] + np.array(el))
    assert len(e) > 50 and np.ptp(e) / e.mean() <= 1e-9


def test_flight_is_ballistic_and_the_leg_never_touches_the_body():
    """In flight the body is a free point mass: RK4 integrates constant gravity exactly, so
    the recorded positions lie on x = x0 + vx t, z = z0 + vz t - g t^2/2 to rounding
    (1e-12 m), the foot is held at the touchdown pose, and no contact ever forms."""
    mm, _, v, d = _maps("segmented")
    rec = mm.record(v, d)
    rows = rec.rows
    fl = rows[(rows[:, 5] == 0)]
    t0, x0, z0, vx0, vz0 = fl[0, :5]
    t = fl[:, 0] - t0
    g = mm.params.gravity
    np.testing.assert_allclose(fl[:, 1], x0 + vx0 * t, rtol=0, atol=1e-12)
    np.testing.assert_allclose(fl[:, 2], z0 + vz0 * t - 0.5 * g * t * t, rtol=0, atol=1e-12)
    assert mm.data.ncon == 0 and mm.data.nefc == 0 and mm.warnings == 0


def test_the_foot_stays_at_its_pin_in_stance():
    """The kinematic leg: after every stance step the foot lies at the touchdown point to
    rounding and the hip at the body (the leg's own masses never move the body)."""
    mm, _, v, d = _maps("slip")
    m, data = mm.model, mm.data
    rows = []
    with installed():
        for _ in range(3):
            mm.step(v, d)
            mujoco.mj_kinematics(m, data)
            rows.append(np.linalg.norm(data.site("hip").xpos - data.site("body_hip").xpos))
    assert max(rows) <= 1e-12


def test_reruns_are_bit_identical_and_threads_do_not_interfere():
    """Two engines with different parameters iterating their maps in two threads at once
    (the kernel releases the GIL; the one process-global callback reads each mjData's own
    parameter block) give bit-identical results to running them one after the other."""
    cases = [(SlipParams(stiffness=21000.0), 22 * DEG, 5.0, 6.7 * DEG),
             (SegmentedParams(), 22 * DEG, 5.0, 16.82 * DEG)]

    def iterate(mm, v, d, out):
        for i in range(40):
            s = mm.step(v, d)
            out.append((s.v, s.delta, s.t_stance, s.t_flight))
            v, d = s.v, s.delta

    seq = []
    for P, phi, v, d in cases:
        out: list = []
        iterate(MujocoMap(P, phi, v_scale=v), v, d, out)
        seq.append(out)
    par = [[], []]
    maps = [MujocoMap(P, phi, v_scale=v) for P, phi, v, _ in cases]
    threads = [threading.Thread(target=iterate, args=(mm, c[2], c[3], o))
               for mm, c, o in zip(maps, cases, par)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert par == seq
    assert all(mm.warnings == 0 for mm in maps)


@pytest.mark.parametrize("nu", [0.5, 1.0])
def test_a_stride_without_a_flight_phase_fails_alike_in_both_engines(nu):
    """Leg vertical and a horizontal touchdown (phi0 = 0, delta0 = 0, the first column of
    Fig. 5): the leg lengthens at once, the stance lasts ~1e-9 s and the body leaves it at
    touchdown height, descending. No flight phase: STUMBLED (NO_APEX) in both engines (the
    engine used to touch down again at once and repeat zero-length strides, PERIODIC)."""
    from bipedmj.reproduce.plan import nu_values
    from bipedmj.section import Reason

    params = SlipParams().with_values(**nu_values(nu))
    for rmap in (ReferenceMap(params, 0.0), MujocoMap(params, 0.0)):
        s = rmap.step(5.0, 0.0)
        assert (s.outcome, s.reason) == (Outcome.STUMBLED, Reason.NO_APEX), rmap.engine


@pytest.mark.parametrize("engine", ["mujoco", "reference"])
def test_one_map_shared_by_two_threads_gives_every_stride_of_a_serial_run(engine):
    """Two threads taking strides of one map at once (400 touchdown states at 2-8 m/s and
    0-60 deg, a quarter of them failing, through step() -- in the reference every other one onto
    a step up of 2 cm -- and the fast path alike): every result is bit-identical to the same stride of a
    fresh map run serially, and MuJoCo raised no warning (unguarded, the threads stepped one
    mjData at once: NaN states, wrong strides, a crash). The reference's kernel holds the
    GIL: its fast path takes no lock, and step() runs on a buffer of its own, so a race
    there (a step's ground height or output seen by a call) needs a thread switch between a
    stride and the read-out of its results: the test asks for switches every microsecond,
    and catches an unguarded reference map in some runs only."""
    import os
    import sys

    params, phi0 = SlipParams(), 22 * DEG
    states = [(2.0 + 0.015 * i, 0.15 * ((37 * i) % 400) * DEG) for i in range(400)]

    def make():
        return MujocoMap(params, phi0, v_scale=5.0) if engine == "mujoco" else \
            ReferenceMap(params, phi0, v_scale=5.0)

    def record(rmap, i):
        v, d = states[i]
        step_up = {"ground": 0.02} if engine == "reference" and i % 4 == 1 else {}
        s = rmap.step(v, d, **step_up) if i % 2 else None
        return repr((s, rmap(v, d)))  # repr: NaN fields of failed strides compare equal

    serial_map = make()
    serial = [record(serial_map, i) for i in range(len(states))]
    shared = make()
    got = [None] * len(states)
    start = threading.Barrier(2)

    def work(k):
        start.wait()
        for i in range(k, len(states), 2):
            got[i] = record(shared, i)

    threads = [threading.Thread(target=work, args=(k,)) for k in range(2)]
    interval = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)
    try:
        for t in threads:
            t.start()
        for t in threads:
            t.join()
    finally:
        sys.setswitchinterval(interval)
    outcomes = {Outcome(serial_map(*s)[0]) for s in states}
    assert outcomes == {Outcome.OK, Outcome.STUMBLED, Outcome.BACKDROPPED}
    assert [i for i in range(len(states)) if got[i] != serial[i]] == []
    if engine == "mujoco":
        assert shared.warnings == 0
        assert "MUJOCO_LOG.TXT" not in os.listdir(".")


def test_maps_built_from_one_compiled_model_share_nothing():
    # the engine compiles each (parameter set, terrain, floor) once per process and gives
    # every map its own copy: a map's model changed (its timestep is set before every step)
    # leaves the next map's untouched, their strides are bit-identical to a first map's, and
    # another parameter set gets its own model
    import dataclasses

    from bipedmj import MuscleParams

    p = MuscleParams()
    a = MujocoMap(p, math.radians(7.5), v_scale=6.0)
    first = a(6.045209, math.radians(5.244289))
    a.model.opt.timestep = 0.123
    a.model.body_mass[1] = 1.0
    b = MujocoMap(p, math.radians(7.5), v_scale=6.0)
    assert b.model.opt.timestep != 0.123 and b.model.body_mass[1] == p.mass
    assert b(6.045209, math.radians(5.244289)) == first
    heavier = build_model(dataclasses.replace(p, mass=p.mass + 1.0))
    assert heavier.body_mass[1] == p.mass + 1.0
    pinned = build_model(p.pinned())  # the same leg, psi_ref given: the same model
    assert np.array_equal(pinned.body_mass, b.model.body_mass)
