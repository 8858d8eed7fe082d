"""The spring-damper leg with a hip torque (bipedmj/legs/damped.py, after Shen & Seipel 2012)
against facts: it is the SLIP without damper and torque, its stance keeps the energy
balance of its forces, both engines agree, a periodic orbit exists whose multipliers forward
iteration confirms, the command line reports what the Python API computes, and its other
commands (a sweep with fixed points, Fig. 5, robustness to steps, a video) run it in both
engines, which agree.

Every tolerance is stated with the error measured when it was set.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from bipedmj import ReferenceMap, legs, simulate
from bipedmj.analysis.fixed_points import search
from bipedmj.cli import main
from bipedmj.engine import MujocoMap
from bipedmj.legs.damped import DampedParams
from bipedmj.legs.slip import SlipParams
from bipedmj.section import Outcome

DEG = math.pi / 180.0
PHI0 = 22.0 * DEG
V_SCALE = 5.0
#: the default leg's stable periodic orbit at phi0 = 22 deg (test_a_periodic_orbit_...),
#: rounded: the touchdown states below are taken next to it and off it
ORBIT = (4.966, 7.167 * DEG)
STATES = [ORBIT, (5.0, 5.0 * DEG), (4.5, 9.0 * DEG), (5.5, 6.0 * DEG)]
#: touchdown states of the SLIP at 5 m/s, phi0 = 22 deg around its orbit (6.687 deg)
SLIP_STATES = [(5.0, 6.687 * DEG), (5.0, 5.187 * DEG), (5.25, 8.187 * DEG),
               (4.0, 10.687 * DEG)]


@pytest.fixture(scope="module")
def params():
    return DampedParams()


@pytest.fixture(scope="module")
def reference(params):
    return ReferenceMap(params, PHI0, v_scale=V_SCALE, rtol=1e-12)


def test_the_registry_finds_it():
    leg = legs.get("damped")
    assert leg.params is DampedParams and leg.map_dim == 2 and not leg.has_states
    assert leg.joints == ("leg_angle", "leg_length")


# ---------------------------------------------------------------------------------------
# 1. no damper, no torque: the SLIP

def _relative(a, b):
    return abs(a - b) / abs(b)


def _same_strides(a, b):
    assert a.outcome is b.outcome is Outcome.OK
    # 1e-10 relative (the brief's bound): the spring part is the SLIP's own law and the
    # lift-off event is 1 - r/r0 to the last bit at c = 0 (measured: 0, bit-identical)
    for x, y in ((a.v, b.v), (a.delta, b.delta), (a.t_stance, b.t_stance),
                 (a.t_flight, b.t_flight)):
        assert _relative(x, y) <= 1e-10


def test_without_damper_and_torque_it_is_the_slip_in_the_reference():
    bare = ReferenceMap(DampedParams(damping=0.0, hip_torque=0.0), PHI0, v_scale=V_SCALE,
                        rtol=1e-12)
    slip = ReferenceMap(SlipParams(), PHI0, v_scale=V_SCALE, rtol=1e-12)
    for v, d in SLIP_STATES:
        _same_strides(bare.step(v, d), slip.step(v, d))


def test_without_damper_and_torque_it_is_the_slip_in_mujoco():
    bare = MujocoMap(DampedParams(damping=0.0, hip_torque=0.0), PHI0, v_scale=V_SCALE)
    slip = MujocoMap(SlipParams(), PHI0, v_scale=V_SCALE)
    assert bare.settings == slip.settings
    for v, d in SLIP_STATES:
        _same_strides(bare.step(v, d), slip.step(v, d))


# ---------------------------------------------------------------------------------------
# 2. the energy balance of a stance and of a stride

def _cartesian(params, row):
    """(x, z, vx, vz) of the mass relative to the foot (m, m/s) from a stance row (t [s],
    rho, phi, rho', phi'; rates per r0 / v_scale)."""
    r0 = params.leg_length
    _, rho, phi, drho, dphi = row[:5]
    r, rdot, phidot = rho * r0, drho * V_SCALE, dphi * V_SCALE / r0
    return np.array([r * math.sin(phi), r * math.cos(phi),
                     rdot * math.sin(phi) + r * phidot * math.cos(phi),
                     rdot * math.cos(phi) - r * phidot * math.sin(phi)])


def _energy(params, s):
    """Kinetic + gravitational (height over the foot) + spring energy (J)."""
    x, z, vx, vz = s[:4]
    r = math.hypot(x, z)
    return (0.5 * params.mass * (vx * vx + vz * vz) + params.mass * params.gravity * z
            + 0.5 * params.stiffness * (params.leg_length - r) ** 2)


def _cartesian_stance(params, s0, t_end):
    """An independent integration of the stance: Cartesian coordinates about the foot,
    the same force law (spring, damper, hip torque as tau / r across the leg, gravity), and
    the torque's work and the damper's dissipation as two quadrature states. scipy's
    DOP853 at rtol = atol = 1e-13 (above its floor of 100 eps); its own error is ~1e-13 of
    the ~1e3 J of kinetic energy."""
    m, g, k, c, tau, r0 = (params.mass, params.gravity, params.stiffness, params.damping,
                           params.hip_torque, params.leg_length)

    def f(t, s):
        x, z, vx, vz, _, _ = s
        r = math.hypot(x, z)
        rdot = (x * vx + z * vz) / r
        F = k * (r0 - r) - c * rdot
        T = tau / r  # along (z, -x) / r: forwards, increasing phi
        phidot = (z * vx - x * vz) / (r * r)
        return [vx, vz, (F * x + T * z) / (m * r), (F * z - T * x) / (m * r) - g,
                tau * phidot, c * rdot * rdot]

    sol = solve_ivp(f, (0.0, t_end), [*s0, 0.0, 0.0], method="DOP853", rtol=1e-13,
                    atol=1e-13)
    assert sol.success
    return sol.y[:, -1]


@pytest.mark.parametrize("state", STATES)
def test_stance_energy_change_is_the_torque_work_minus_the_dissipation(params, reference,
                                                                       state):
    v, d = state
    stride, rows = reference.stance_trajectory(v, d)
    assert stride.outcome is Outcome.OK
    # the reference keeps only its ~12 accepted steps of a stance: too sparse to integrate
    # the dissipation on (a cubic Hermite of rho' through them misses it by ~5e-6 of the
    # energy change), so the power is integrated by the independent integrator, over the
    # reference's stance time
    s0, s_lo = _cartesian(params, rows[0]), _cartesian(params, rows[-1])
    assert rows[-1, 0] == pytest.approx(stride.t_stance, abs=1e-15)
    end = _cartesian_stance(params, s0, stride.t_stance)
    work, dissipated = end[4], end[5]
    # the two integrations of the same stance meet: lift-off state to 1e-9 m, m/s
    # (measured <= 1.1e-12: each is good to ~1e-12 over a 0.1 s stance)
    assert np.max(np.abs(end[:4] - s_lo)) <= 1e-9
    # a constant torque's work is tau times the angle swept: the quadrature confirms it,
    # to 1e-9 relative (measured <= 2e-13)
    swept = rows[-1, 2] - rows[0, 2]
    assert work == pytest.approx(params.hip_torque * swept, rel=1e-9)
    # the reference's energy change from touchdown to lift-off is the work minus the
    # dissipation to 1e-9 of itself (measured <= 1.6e-11: a change of ~20 J, the
    # difference of ~140 J and ~120 J, each good to ~1e-12 relative)
    change = _energy(params, s_lo) - _energy(params, s0)
    assert abs(change - (work - dissipated)) <= 1e-9 * abs(change)
    # and on the independent integration's own trajectory (measured <= 1e-13)
    own = _energy(params, end) - _energy(params, s0)
    assert abs(own - (work - dissipated)) <= 1e-9 * abs(change)


@pytest.mark.parametrize("state", STATES)
def test_lift_off_is_where_the_force_vanishes_before_rest_length(params, reference, state):
    v, d = state
    lo = reference.step(v, d).liftoff
    r0, k, c = params.leg_length, params.stiffness, params.damping
    rdot = lo.drho * V_SCALE
    assert lo.rho < 1.0 and rdot > 0.0  # still compressed, lengthening
    # F = k (r0 - r) - c rdot = 0 there, to 1e-12 of k r0: the event g = F / (k r0) is
    # located on the dense output to rounding (measured <= 1e-16)
    assert abs(k * (r0 - lo.rho * r0) - c * rdot) <= 1e-12 * k * r0


@pytest.mark.parametrize("state", STATES)
def test_stride_energy_change_loses_the_spring_energy_left_at_lift_off(params, reference,
                                                                       state):
    v, d = state
    stride, rows = reference.stance_trajectory(v, d)
    s0 = _cartesian(params, rows[0])
    end = _cartesian_stance(params, s0, stride.t_stance)
    work, dissipated = end[4], end[5]
    r_lo = stride.liftoff.rho * params.leg_length
    assert r_lo < params.leg_length
    spring = 0.5 * params.stiffness * (params.leg_length - r_lo) ** 2
    # touchdown to the next touchdown: the same height and the spring at rest both times, so
    # the change is kinetic; the flight is ballistic, and the massless leg comes back to
    # r0 without the energy it still held at lift-off. To 1e-9 of that spring energy (~20
    # J; the stride's own change is ~0 near the orbit); measured <= 1.4e-11
    change = 0.5 * params.mass * (stride.v ** 2 - v ** 2)
    assert abs(change - (work - dissipated - spring)) <= 1e-9 * spring


# ---------------------------------------------------------------------------------------
# 3. both engines

@pytest.mark.parametrize("state", [ORBIT, (ORBIT[0], ORBIT[1] - 1.5 * DEG),
                                   (5.2, ORBIT[1] + 1.5 * DEG), (4.0, ORBIT[1] + 4.0 * DEG)])
def test_the_engines_agree_on_one_stride(params, reference, state):
    """MuJoCo at the leg's settings (RK4 at 1e-3 s in stance) against the reference at rtol
    1e-12. delta to 1e-6 deg (measured <= 2.4e-9 deg), stance and flight time to 1e-9 s
    (measured <= 1.8e-11 s and <= 1.3e-10 s), v to 1e-9 relative (measured <= 6e-11), the
    lift-off state to 1e-9 (polar, units r0 and r0/v; measured <= 1.8e-10)."""
    v, d = state
    s = MujocoMap(params, PHI0, v_scale=V_SCALE).step(v, d)
    r = reference.step(v, d)
    assert s.outcome is r.outcome is Outcome.OK
    assert abs(s.delta - r.delta) / DEG <= 1e-6
    assert abs(s.t_stance - r.t_stance) <= 1e-9 and abs(s.t_flight - r.t_flight) <= 1e-9
    assert _relative(s.v, r.v) <= 1e-9
    for a, b in zip((s.liftoff.rho, s.liftoff.phi, s.liftoff.drho, s.liftoff.dphi),
                    (r.liftoff.rho, r.liftoff.phi, r.liftoff.drho, r.liftoff.dphi)):
        assert a == pytest.approx(b, abs=1e-9)


# ---------------------------------------------------------------------------------------
# 4. a periodic orbit and its multipliers

@pytest.fixture(scope="module")
def orbit(params):
    found = search(params, 5.0, PHI0).points
    stable = [fp for fp in found if fp.stable]
    assert len(stable) == 1, found
    return stable[0]


def test_a_periodic_orbit_exists_at_5_m_s(orbit, reference):
    fp = orbit
    # the defaults were chosen for an orbit near 5 m/s at phi0 = 22 deg
    assert abs(fp.v - 5.0) < 0.05 and fp.delta == pytest.approx(ORBIT[1], abs=0.01 * DEG)
    code, v1, d1 = reference(fp.v, fp.delta)
    # a fixed point of the map at rtol 1e-12 to 1e-10 (measured <= 4e-16)
    assert code == 0 and abs(v1 - fp.v) <= 1e-10 * fp.v and abs(d1 - fp.delta) <= 1e-10
    assert all(abs(complex(z).imag) == 0.0 for z in fp.multipliers)


def test_its_multipliers_are_those_of_forward_iteration(orbit, reference):
    """Deviations from the orbit iterated by the map itself (8 strides from each of three
    starts 1e-6 off it in (ln v, delta)) define the linear map e_{k+1} = A e_k by least
    squares; its eigenvalues are the multipliers, independently of the search's central
    differences. Agreement to 5e-6: the iterates' nonlinear part is ~eps |P''| ~ 1e-6
    (measured 4e-8 and 6e-7; both shrink tenfold with eps)."""
    fp = orbit
    x_star = np.array([math.log(fp.v), fp.delta])
    before, after = [], []
    for start in ((1e-6, 0.0), (0.0, 1e-6), (1e-6, -1e-6)):
        x = x_star + start
        for _ in range(8):
            code, v1, d1 = reference(math.exp(x[0]), x[1])
            assert code == 0
            nxt = np.array([math.log(v1), d1])
            before.append(x - x_star)
            after.append(nxt - x_star)
            x = nxt
    A = np.linalg.lstsq(np.array(before), np.array(after), rcond=None)[0].T
    estimated = sorted(np.linalg.eigvals(A), key=lambda z: -abs(z))
    for z, w in zip(estimated, fp.multipliers):
        assert abs(z - w) <= 5e-6, (estimated, fp.multipliers)
    # the speed's multiplier is just below one, the direction's negative: a slow monotone
    # approach in speed with an alternating one in direction (the defaults' orbit)
    assert 0.9 < fp.multipliers[0].real < 1.0 and -1.0 < fp.multipliers[1].real < 0.0


# ---------------------------------------------------------------------------------------
# 5. the command line

def _cli(capsys, *argv):
    code = main(list(argv))
    out, err = capsys.readouterr()
    assert code == 0, err
    return json.loads(out)


def test_cli_params(capsys, params):
    doc = _cli(capsys, "params", "damped", "--json")
    rows = {r["name"]: r for r in doc["params"]}
    assert set(rows) == set(params.as_dict())
    for name, value in params.as_dict().items():
        assert rows[name]["default"] == value == rows[name]["value"]
        assert rows[name]["source"]
    assert rows["damping"]["unit"] == "N s/m" and rows["hip_torque"]["unit"] == "N m"


def test_cli_simulate(capsys, params):
    runs = {}
    for engine in ("reference", "mujoco"):
        doc = _cli(capsys, "simulate", "damped", "--v0", "5", "--phi0", "22", "--delta0",
                   "7", "--strides", "10", "--engine", engine, "--json")
        res = simulate(params, 5.0, PHI0, delta0=7.0 * DEG, strides=10, engine=engine)
        assert doc["engine"] == engine and doc["outcome"] == res.outcome.name == "RUNNING"
        assert doc["strides"] == res.strides == 10
        assert doc["params"] == params.cli_dict()
        # the same computation: JSON floats read back exactly, so equal to rounding (1e-12)
        rows = np.array([[r["t"], r["v"], r["delta_deg"]] for r in doc["touchdowns"]])
        expected = np.column_stack([res.touchdowns[:, 0], res.touchdowns[:, 1],
                                    np.degrees(res.touchdowns[:, 2])])
        assert rows.shape == (11, 3)
        assert np.allclose(rows, expected, rtol=1e-12, atol=0.0)
        events = np.array([[e["stance_time"], e["flight_time"]] for e in doc["stride_events"]])
        assert np.allclose(events, res.events[:, 2:4], rtol=1e-12, atol=0.0)
        runs[engine] = rows, events
    (ref, ref_ev), (eng, eng_ev) = runs["reference"], runs["mujoco"]
    # the engines' ten strides agree to the one-stride bounds of
    # test_the_engines_agree_on_one_stride, those that add up over the run times its ten
    # strides (the speed's multiplier, 0.976, hardly damps them): touchdown times to 1e-8 s
    # (measured 1.3e-10 s), v to 1e-8 relative (measured 6.7e-10), delta to 1e-6 deg
    # (measured 1.1e-8 deg), each stride's stance and flight time to 1e-9 s (measured 7e-11 s)
    assert np.max(np.abs(eng[:, 0] - ref[:, 0])) <= 1e-8
    assert np.max(np.abs(eng[:, 1] - ref[:, 1]) / ref[:, 1]) <= 1e-8
    assert np.max(np.abs(eng[:, 2] - ref[:, 2])) <= 1e-6
    assert np.max(np.abs(eng_ev - ref_ev)) <= 1e-9
    # the run approaches the orbit (4.966 m/s, 7.167 deg) from 5 m/s, 7 deg
    assert abs(ref[-1, 1] - ORBIT[0]) < abs(ref[0, 1] - ORBIT[0])


def test_cli_fixed_points(capsys, params, orbit):
    doc = _cli(capsys, "fixed-points", "damped", "--v0", "5", "--phi0", "22", "--json", "-q")
    assert doc["params"] == params.cli_dict() and doc["v_range"] == [1.5, 12.5]
    stable = [p for p in doc["fixed_points"] if p["stable"]]
    assert len(stable) == 1
    p = stable[0]
    # the command runs the same search: the same numbers
    assert p["v"] == pytest.approx(orbit.v, rel=1e-12)
    assert p["delta_deg"] == pytest.approx(orbit.delta_deg, rel=1e-12)
    assert p["multipliers"] == pytest.approx([z.real for z in orbit.multipliers], rel=1e-12)


# ---------------------------------------------------------------------------------------
# 6. the other commands, in both engines: a sweep with its fixed points, its Fig. 5, the
#    robustness to steps (the MuJoCo engine's terrain is a real step of its floor) and a video

#: a sweep next to the orbit: (4.966, 22 deg) converges, (5.166, 22 deg) runs the span out
SWEEP = ["--v0", "4.966:5.166:2", "--phi0", "22:22:1", "--delta0", "7.167", "--time", "60"]


@pytest.fixture(scope="module")
def sweeps(tmp_path_factory):
    from bipedmj.sweep.dataset import load

    d = tmp_path_factory.mktemp("damped-sweeps")
    out = {}
    for engine in ("reference", "mujoco"):
        path = d / f"{engine}.nc"
        assert main(["sweep", "damped", *SWEEP, "--engine", engine, "--fixed-points",
                     "--workers", "1", "--no-progress", "-q", "--out", str(path)]) == 0
        out[engine] = (str(path), load(str(path)))
    return out


def test_cli_sweep_finds_the_orbit_forward_and_by_its_fixed_points(sweeps, orbit):
    ds = sweeps["reference"][1]
    assert [Outcome(int(o)).name for o in ds["outcome"].values.ravel()] == ["PERIODIC",
                                                                           "RUNNING"]
    # --fixed-points at (4.966, 22 deg) runs the search of `orbit`: the same numbers (1e-12)
    fv = ds["fp_v"].values[0, 0]
    stable = ds["fp_stable"].values[0, 0] == 1
    assert stable.sum() == 1
    assert fv[stable][0] == pytest.approx(orbit.v, rel=1e-12)
    assert ds["fp_delta_deg"].values[0, 0][stable][0] == pytest.approx(orbit.delta_deg,
                                                                        rel=1e-12)
    # the forward run stopped where successive touchdowns differ by < 1e-8 (CONVERGENCE_TOL);
    # with the slow multiplier 0.976 that leaves it up to 1e-8 / (1 - 0.976) = 4.3e-7 from
    # the fixed point (a geometric series), to 1e-6 with the eigenvectors' skew (measured
    # 9.7e-8 relative in v, 2.0e-8 rad in delta)
    lam = max(abs(z) for z in orbit.multipliers)
    assert 1e-8 / (1 - lam) < 1e-6
    assert abs(ds["v_td"].values[0, 0] - orbit.v) / orbit.v <= 1e-6
    assert abs(math.radians(ds["delta_td_deg"].values[0, 0]) - orbit.delta) <= 1e-6
    # the run that did not converge in 60 s is the same orbit found from its last touchdown
    assert ds["orbit_v"].values[1, 0] == pytest.approx(orbit.v, rel=1e-10)


def test_cli_sweeps_of_the_engines_agree(sweeps):
    ref, eng = sweeps["reference"][1], sweeps["mujoco"][1]
    for name in ("outcome", "strides", "n_fp", "fp_stable"):
        np.testing.assert_array_equal(eng[name].values, ref[name].values)
    # over the whole run: the touchdown times to the one-stride bound (1e-9 s) times the
    # strides (measured 1.4e-7 s over 288), v to 1e-8 relative and delta to 1e-6 deg as over
    # the ten strides of test_cli_simulate (measured 3.8e-9, 5.0e-8 deg): the orbit's
    # multipliers (< 1) keep the differences from growing
    n = ref["strides"].values
    assert np.all(np.abs(eng["sim_time"].values - ref["sim_time"].values) <= 1e-9 * n)
    assert np.max(np.abs(eng["v_last"].values / ref["v_last"].values - 1)) <= 1e-8
    assert np.max(np.abs(eng["delta_last_deg"].values - ref["delta_last_deg"].values)) <= 1e-6
    # the fixed points: v to 1e-8 relative and delta to 1e-6 deg (measured 1.8e-9, 2.1e-8
    # deg; each engine's Newton solves its own map to 1e-12), the multipliers, central
    # differences of each map, to 1e-7 (measured 2.5e-9)
    ok = ref["fp_stable"].values >= 0
    assert np.max(np.abs(eng["fp_v"].values[ok] / ref["fp_v"].values[ok] - 1)) <= 1e-8
    assert np.max(np.abs(eng["fp_delta_deg"].values[ok] - ref["fp_delta_deg"].values[ok])) \
        <= 1e-6
    assert np.nanmax(np.abs(eng["fp_mult_re"].values - ref["fp_mult_re"].values)) <= 1e-7


def test_cli_figure_fig5_draws_each_sweep_where_it_converged(sweeps, tmp_path):
    from matplotlib.collections import QuadMesh

    from bipedmj.figures import make_figure

    for engine in ("reference", "mujoco"):
        path, ds = sweeps[engine]
        assert main(["figure", "fig5", "--data", path, "--out", str(tmp_path / "f.png")]) == 0
        fig = make_figure("fig5", [path], str(tmp_path / "g.png"), keep=True)
        axes = [a for a in fig.axes if a.get_title()]
        assert len(axes) == 2  # delta and v at touchdown
        st = (ds["outcome"].values == int(Outcome.PERIODIC)).T  # the mesh is (phi0, v0)
        assert st.sum() == 1
        for ax, var in zip(axes, ("delta_td_deg", "v_td"), strict=True):
            meshes = [c for c in ax.collections if isinstance(c, QuadMesh)]
            drawn = meshes[1].get_array().reshape(st.shape)
            assert np.array_equal(np.ma.getmaskarray(drawn), ~st)  # drawn where it converged
            np.testing.assert_array_equal(drawn[st], ds[var].values.T[st])
            assert f"1 of {st.size} points stable" in ax.get_title()


def test_cli_robustness_the_engines_survive_the_same_steps(capsys, orbit):
    """The reference changes the ground's height in its map; the MuJoCo engine moves a real
    floor. Both find the same largest step down and up (scanned by 1 cm, bisected to 1 mm;
    measured equal) over a 10 s span, from the same orbit."""
    docs = {e: _cli(capsys, "robustness", "damped", "--v0", "5", "--phi0", "22", "--time",
                    "10", "--engine", e, "--json", "-q") for e in ("reference", "mujoco")}
    ref, eng = docs["reference"], docs["mujoco"]
    assert ref["orbit"]["v"] == pytest.approx(orbit.v, rel=1e-12)
    assert eng["orbit"]["v"] == pytest.approx(orbit.v, rel=1e-8)
    assert ref["max_step_down_m"] > 0.01 and ref["max_step_up_m"] > 0.01
    for key in ("max_step_down_m", "max_step_up_m"):
        assert abs(eng[key] - ref[key]) <= 1e-3, (key, eng[key], ref[key])


def test_cli_render_one_stride_is_as_long_as_the_stride(tmp_path, capsys, orbit):
    import imageio_ffmpeg

    from bipedmj.trajectory import sample_reference

    out, fps, slowmo = tmp_path / "damped.mp4", 50.0, 2.0
    assert main(["render", "damped", "--v0", f"{orbit.v!r}", "--phi0", "22", "--delta0",
                 f"{orbit.delta_deg!r}", "--strides", "1", "--fps", "50", "--slowmo", "2",
                 "--width", "96", "--height", "64", "--out", str(out), "-q"]) == 0
    # one frame per 1 / (fps * slowmo) s of the reference stride from the orbit's touchdown
    expect = sample_reference(DampedParams(), orbit.v, PHI0, delta0=orbit.delta,
                              dt=1 / (fps * slowmo), strides=1)
    gen = imageio_ffmpeg.read_frames(str(out))
    assert next(gen)["size"] == (96, 64)
    assert sum(1 for _ in gen) == len(expect)
    assert [p.name for p in tmp_path.iterdir()] == [out.name]
