"""The runner in MuJoCo's own loop (bipedmj.runner): plain ``mj_step`` loops from the packaged
files run the paper's gaits, whose touchdown states converge to the reference's fixed points
within the loop's event resolution, which shrinks at the order the event handling predicts
(second for the passive legs, first for the muscle); the state survives ``mj_resetData``
and threads do not interfere."""

from __future__ import annotations

import math
import threading

import mujoco
import numpy as np
import pytest

import bipedmj
from bipedmj import legs
from bipedmj.engine.model import model_file
from bipedmj.errors import InputError
from bipedmj.runner import callbacks, run, set_touchdown


def _plain(leg: str) -> mujoco.MjModel:
    """The leg's scene as a MuJoCo user loads it."""
    with model_file(legs.get(leg).scene) as path:
        return mujoco.MjModel.from_xml_path(str(path))


def _errors(tds, v0, delta0):
    ev = np.array([t.v - v0 for t in tds]) / v0
    ed = np.array([t.delta - delta0 for t in tds])
    return ev, ed


def test_slip_runs_100_s_in_a_plain_loop_and_converges_to_the_reference_orbit():
    """From the file's `touchdown` keyframe moved off the orbit (horizontal touchdown,
    delta 0 instead of 6.69 deg), 100 s of plain mj_step (dt 1e-4 s, RK4) with the
    callbacks: about 367 strides, no fall, and the last 100 touchdowns at the reference's
    fixed point (5 m/s, 22 deg) within the loop's event resolution. Measured at dt 1e-4:
    |dv|/v <= 2.0e-8 and |d delta| <= 3.2e-6 deg; the bounds (1e-7, 2e-5 deg) leave 5-6x,
    far below the 0.75 deg of a Fig. 5 pixel. The speed's agreement is energy conservation
    through ~370 touchdowns and lift-offs."""
    m = _plain("slip")
    d = mujoco.MjData(m)
    v0, phi0, delta = legs.get("slip").gait
    with callbacks(m):
        set_touchdown(m, d, v0, 0.0)
        tds = run(m, d, time=100.0)
    assert d.sensor("fallen").data[0] == 0.0
    assert 360 <= len(tds) <= 372
    ev, ed = _errors(tds[-100:], v0, math.radians(delta))
    assert np.max(np.abs(ev)) <= 1e-7
    assert np.degrees(np.max(np.abs(ed))) <= 2e-5
    # and it got there from 6.7 deg away: the first touchdown after the start is off
    assert abs(math.degrees(tds[0].delta) - delta) > 0.1
    assert [w.number for w in d.warning] == [0] * len(d.warning)


#: (leg, timesteps, simulated seconds, least error ratio over the two halvings): second
#: order predicts 16, first order 4; measured slip 30, segmented 71, damped 18 (the event
#: phases inside the steps scatter single strides), muscle 3.1
ORDERS = [("slip", (4e-4, 2e-4, 1e-4), 6.0, 8.0), ("segmented", (4e-4, 2e-4, 1e-4), 6.0, 8.0),
          ("damped", (4e-4, 2e-4, 1e-4), 6.0, 8.0), ("muscle", (2e-4, 1e-4, 5e-5), 4.0, 2.5)]


@pytest.mark.parametrize("leg,dts,span,ratio", ORDERS)
def test_touchdown_error_shrinks_at_the_expected_order(leg, dts, span, ratio):
    """Started on the reference's stable orbit, the loop's touchdowns stay on it to an
    RMS error (relative speed and direction in rad) that falls by `ratio` or more over two
    halvings of the timestep: second order for the passive legs (the touchdown dated back
    into its step, the pin where the toe crossed the ground, the leg's impulse over that
    time added; lift-off is force-free), first for the muscle (its feedback switches on
    inside a step)."""
    v0, phi0, delta0 = legs.get(leg).gait
    rms = []
    for dt in dts:
        m, d = bipedmj.mujoco_runner(leg, v0=v0, phi0_deg=phi0, delta0_deg=delta0, timestep=dt)
        tds = run(m, d, time=span)
        assert len(tds) >= 10 and d.sensor("fallen").data[0] == 0.0
        assert [w.number for w in d.warning] == [0] * len(d.warning)
        ev, ed = _errors(tds, v0, math.radians(delta0))
        rms.append(math.sqrt(np.mean(ev ** 2) + np.mean(ed ** 2)))
    assert rms[0] / rms[2] >= ratio, rms
    assert rms[2] < 3e-4  # at the finest step, within 3e-4 (rad, relative) of the orbit


def test_mj_resetData_rearms_the_runner():
    """mj_resetData zeroes userdata; the next step re-arms the runner from the model's
    block, and a run after the reset repeats the first one bit for bit."""
    v0, phi0, delta0 = legs.get("segmented").gait
    m, d = bipedmj.mujoco_runner("segmented", v0=v0, phi0_deg=phi0, delta0_deg=delta0)
    first = run(m, d, time=1.5)
    mujoco.mj_resetData(m, d)
    assert not d.userdata.any()
    with callbacks(m):
        set_touchdown(m, d, v0, delta0)
    again = run(m, d, time=1.5)
    assert len(first) >= 3 and again == first


def test_two_threads_running_two_legs_match_sequential_runs():
    """Two runners (different legs and parameters) stepped in two threads at once give
    the touchdowns they give one after the other: the process-global callbacks take
    everything from the data they are called with."""
    cases = [("slip", bipedmj.SlipParams(stiffness=21000.0)), ("muscle", None)]

    def one(leg, params):
        v0, phi0, delta0 = legs.get(leg).gait
        m, d = bipedmj.mujoco_runner(params or leg, v0=v0, phi0_deg=phi0, delta0_deg=delta0)
        return run(m, d, time=1.5)

    seq = [one(*c) for c in cases]
    out: list = [None, None]
    threads = [threading.Thread(target=lambda i=i: out.__setitem__(i, one(*cases[i])))
               for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert out == seq and all(len(s) >= 4 for s in seq)


def test_models_without_the_runner_block_or_with_a_wrong_toe_are_refused():
    """A model with no runner block, and parameters whose touchdown length is not the
    toe's distance, are refused with an error naming the problem."""
    foreign = mujoco.MjModel.from_xml_string("<mujoco><worldbody/></mujoco>")
    with pytest.raises(InputError, match="runner block"):
        with callbacks(foreign):
            pass
    m = _plain("slip")
    with pytest.raises(InputError, match="toe lies"):
        with callbacks(m, bipedmj.SlipParams(leg_length=1.1)):
            pass


def test_rollout_row_outcomes_equal_the_reference():
    """mujoco.rollout on two threads over the 61-point Fig. 5 row of the SLIP at 5 m/s (phi0
    10-40 deg, horizontal touchdown, 3 s each, dt 2e-4 s): each run's outcome equals the
    reference's: the class (runs, STUMBLED, BACKDROPPED) and, for a failure, the stride it
    failed in. A disagreement would be allowed only where the reference's own verdict flips
    within 1e-3 deg of the point (a boundary within the loop's event resolution); there is
    none on this row."""
    from bipedmj.analysis.iterate import simulate
    from bipedmj.runner import FAILURES, rollout_row

    phis = np.linspace(10.0, 40.0, 61)
    res = rollout_row("slip", 5.0, phis, time=3.0, timestep=2e-4, nthread=2)
    assert res.warnings == 0
    P = bipedmj.SlipParams()

    def verdict(phi):
        r = simulate(P, 5.0, math.radians(phi), delta0=0.0, time=3.0)
        if r.outcome.name in ("PERIODIC", "RUNNING"):
            return ("runs", None)
        return (r.outcome.name, r.strides)

    kinds = set()
    for phi, code, tds in zip(phis, res.fallen, res.touchdowns):
        got = ("runs", None) if code == 0 else (FAILURES[code][0], len(tds) - 1)
        want = verdict(phi)
        kinds.add(want[0])
        if got != want:
            assert verdict(phi - 1e-3) != want or verdict(phi + 1e-3) != want, (phi, got, want)
    assert kinds == {"runs", "STUMBLED", "BACKDROPPED"}  # the row crosses both edges


def test_a_step_added_to_the_scene_is_ground_the_runner_lands_on():
    """A MuJoCo user's terrain: a 1 cm high, 10 m long step added to the scene's world body
    (its top 0.02 m, one toe radius, below where the foot point stands, as the floor's) is
    ground for the toe's touchdown sensor. The SLIP climbs it, runs along it and steps down:
    the pins lie at z = 0.01 m on the step and at 0 off it (to 1e-9 m), and the touchdown
    speed on it is the energy's, sqrt(v0^2 - 2 g h), back to v0 after it (to 1e-6)."""
    from bipedmj.runner import compile_spec, load_spec

    h = 0.01
    spec, P, phi0 = load_spec("slip", phi0_deg=22.0)
    spec.worldbody.add_geom(name="step", type=mujoco.mjtGeom.mjGEOM_BOX, size=[5.0, 0.5, 0.5],
                            pos=[6.0, 0.0, h - 0.02 - 0.5])
    m = compile_spec(spec, P, phi0)
    d = mujoco.MjData(m)
    v0, _, delta0 = legs.get("slip").gait
    rows = []
    with callbacks(m):
        set_touchdown(m, d, v0, delta0)
        seen = d.sensor("touchdown").data[0]
        while d.time < 4.0:
            mujoco.mj_step(m, d)
            if d.sensor("touchdown").data[0] != seen:
                seen = d.sensor("touchdown").data[0]
                rows.append((*d.body("foot").xpos[[0, 2]], d.sensor("touchdown").data[2]))
    x, z, v = np.array(rows).T
    on = (x > 1.0) & (x < 11.0)
    assert on.sum() >= 5 and (x > 11.0).sum() >= 2 and d.sensor("fallen").data[0] == 0.0
    np.testing.assert_allclose(z[on], h, rtol=0, atol=1e-9)
    np.testing.assert_allclose(z[~on], 0.0, rtol=0, atol=1e-9)
    np.testing.assert_allclose(v[on], math.sqrt(v0 ** 2 - 2 * P.gravity * h), rtol=1e-6)
    np.testing.assert_allclose(v[x > 11.0], v0, rtol=1e-6)


def test_a_step_retaken_from_the_integration_state_repeats_bit_for_bit():
    """mj_getState/mj_setState with mjSTATE_INTEGRATION (which holds userdata) mid-stance:
    the steps taken again from the saved state repeat the first ones bit for bit, the
    touchdowns included."""
    v0, phi0, delta0 = legs.get("muscle").gait
    m, d = bipedmj.mujoco_runner("muscle", v0=v0, phi0_deg=phi0, delta0_deg=delta0)
    spec = mujoco.mjtState.mjSTATE_INTEGRATION
    with callbacks(m):
        for _ in range(300):  # into the first stance
            mujoco.mj_step(m, d)
        assert d.sensor("phase").data[0] == 1.0
        saved = np.empty(mujoco.mj_stateSize(m, spec))
        mujoco.mj_getState(m, d, saved, spec)
        first = run(m, d, time=1.0)
        q1 = d.qpos.copy()
        mujoco.mj_setState(m, d, saved, spec)
        again = run(m, d, time=1.0)
    assert len(first) >= 2 and again == first and np.array_equal(d.qpos, q1)


@pytest.mark.parametrize("leg", ["slip", "segmented"])
def test_a_scene_saved_with_to_xml_runs_with_its_own_parameters(leg):
    # MjSpec.to_xml writes numbers (the toe's position, the runner's numeric block) to 6
    # digits or not at all: reloading the shipped scene raised "the toe lies 1 m from the
    # body; these parameters touch down at r0 = 1 m", and an edited k = 30 kN/m ran with the
    # default. The scene keeps its parameters and phi0 in a custom text, written verbatim:
    # reloaded, its body runs bit for bit as in the scene it was saved from, not as the default
    import dataclasses

    from bipedmj import legs as L
    from bipedmj.runner import callbacks, compile_spec, load_spec, set_touchdown

    base = L.get(leg).params()
    field = "stiffness" if leg == "slip" else "knee_stiffness"
    edited = dataclasses.replace(base, **{field: 1.5 * getattr(base, field)})

    def run(m, steps=20000):
        with callbacks(m):
            d = mujoco.MjData(m)
            set_touchdown(m, d, 5.0, 0.0)
            for _ in range(steps):
                mujoco.mj_step(m, d)
            # the body's state (the drawn leg's joints, placed by the callbacks from rounded
            # visual geometry, differ at 1e-25 in their velocities)
            return np.array([d.joint(j).qpos[0] for j in ("body_x", "body_z")]
                            + [d.joint(j).qvel[0] for j in ("body_x", "body_z")])

    for params in (base, edited):
        spec, p, phi0 = load_spec(params, phi0_deg=24.0)
        direct = run(compile_spec(spec, p, phi0))
        saved = run(mujoco.MjSpec.from_string(spec.to_xml()).compile())
        assert np.array_equal(direct, saved)
    spec, p, phi0 = load_spec(base, phi0_deg=24.0)
    assert not np.array_equal(run(compile_spec(spec, p, phi0)), direct)  # k mattered


def test_stepping_unlike_the_files_is_warned_once(caplog):
    # MuJoCo's defaults (Euler, 2 ms) drift the SLIP by 0.041 m/s in 60 s; RK4 at 5 ms
    # drops the muscle after a stride: the callbacks say so once per model and setting,
    # and nothing for the files' RK4 at 1e-4 s
    import logging

    from bipedmj.runner import callbacks, load

    m = load("slip")
    with caplog.at_level(logging.WARNING, logger="bipedmj"):
        with callbacks(m):
            pass
        assert not caplog.records
        m.opt.integrator = mujoco.mjtIntegrator.mjINT_EULER
        m.opt.timestep = 0.002
        for _ in range(2):
            with callbacks(m):
                pass
    (rec,) = caplog.records
    assert "EULER integrator" in rec.getMessage() and "timestep of 0.002 s" in rec.getMessage()
