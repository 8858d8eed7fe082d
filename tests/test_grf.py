"""Ground-reaction forces (bipedmj.analysis.grf, simulate --grf) against facts that do not
come from the same computation: the GRF's impulse is the body's change of momentum over the
stance (Newton's second law, with gravity), a symmetric periodic orbit's vertical GRF is
symmetric in time and its horizontal GRF antisymmetric, and a leg unloaded at rest length
lands with zero force while the muscle's lands loaded (its resting force at touchdown)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from bipedmj import legs
from bipedmj.analysis.grf import stance_grf
from bipedmj.cli import main

#: the momentum balance's tolerance, relative to m v, for every leg: the impulse is each
#: step's 4-point Gauss-Legendre rule on the integrator's own dense output (exact to degree 7
#: per step, the states good to the stance's rtol 1e-13 times its ~20-120 steps); measured
#: <= 1.3e-15 (SLIP, muscle), 3.3e-14 (damped), 3.6e-13 (segmented: its knee's stiff end of
#: stance); the issue's 1e-9 is the bound. A wrong sign or a missing cos/sin in the GRF's
#: projection, or the hip torque's force across the leg left out, misses it by orders of magnitude.
MOMENTUM_RTOL = 1e-9
LEGS = ["slip", "segmented", "damped", "muscle"]


def _grf(leg, n=401):
    P = legs.get(leg).params()
    v, phi0, delta = legs.get(leg).gait
    return P, stance_grf(P, v, math.radians(delta), math.radians(phi0), n=n)


@pytest.mark.parametrize("leg", LEGS)
def test_grf_impulse_is_the_momentum_change(leg):
    """int GRF_x dt = m dv_x and int (GRF_z - m g) dt = m dv_z over the stance, the
    velocities at touchdown and lift-off taken from the stride's states (not from the
    force); the hip torque's force across the leg included for the damped leg."""
    P, g = _grf(leg)
    m, v = P.mass, legs.get(leg).gait[0]
    tol = MOMENTUM_RTOL
    jx, jz = g.impulse()
    assert abs(jx - m * (g.v_lo[0] - g.v_td[0])) <= tol * m * v
    assert abs(jz - m * P.gravity * g.stance_time - m * (g.v_lo[1] - g.v_td[1])) <= tol * m * v


@pytest.mark.parametrize("leg", ["slip", "segmented"])
def test_symmetric_orbit_has_a_symmetric_grf(leg):
    """The passive legs' stable orbits are symmetric about mid-stance (the lift-off state
    mirrors the touchdown state): fz(t) = fz(T - t), fx(t) = -fx(T - t) to 5e-7 BW (the
    samples' cubic Hermite interpolation between the steps and their Gauss nodes: measured
    4.9e-8 BW), the vertical peak at mid-stance, and the horizontal impulse zero to 1e-11 of
    m v (the node quadrature: measured 3.6e-13)."""
    P, g = _grf(leg)
    assert np.max(np.abs(g.fz_bw - g.fz_bw[::-1])) <= 5e-7
    assert np.max(np.abs(g.fx_bw + g.fx_bw[::-1])) <= 5e-7
    assert abs(g.t_peak - 0.5 * g.stance_time) <= g.stance_time / 400
    assert abs(g.impulse()[0]) <= 1e-11 * P.mass * legs.get(leg).gait[0]
    assert g.touchdown_bw == 0.0 and g.fz_bw[-1] == pytest.approx(0.0, abs=1e-9)


def test_muscle_lands_loaded_and_bw_is_the_body_weight():
    """The default muscle's leg force jumps at touchdown to its resting MTC force through
    the knee's lever (the issue's 3.7 body weights; vertical part 3.63 BW): positive and
    above 3 BW; BW normalises by m g."""
    P, g = _grf("muscle")
    assert g.touchdown_bw > 3.0
    assert g.weight == P.mass * P.gravity
    np.testing.assert_allclose(g.fz_bw * g.weight, g.fz, rtol=1e-15)
    leg_force = legs.get("muscle").force(P, P.touchdown_length, P.ce_touchdown_length)
    phi0 = math.radians(legs.get("muscle").gait[1])
    assert g.fz[0] == pytest.approx(leg_force * math.cos(phi0), rel=1e-6)


def test_simulate_grf_json(capsys):
    """simulate --grf --json: one record per stance with the touchdown jump, the peak and
    the impulse, and the last stance's profile in N and BW."""
    code = main(["simulate", "slip", "--v0", "5", "--phi0", "22", "--strides", "3", "--grf",
                 "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    doc = json.loads(out)
    assert len(doc["grf"]) >= 1 and len(doc["grf_profile"]["t"]) == 101
    rec = doc["grf"][-1]
    prof = doc["grf_profile"]
    assert rec["peak_bw"] == pytest.approx(max(prof["fz_bw"]), rel=1e-3)
    assert prof["fz_n"][50] == pytest.approx(prof["fz_bw"][50] * prof["weight_n"], rel=1e-12)
    # the MuJoCo engine's GRF, at its steps: the same stances; the peak to 1e-4 of itself
    # (its 1 ms steps sample the peak: measured 1.7e-5 off the orbit)
    code = main(["simulate", "slip", "--v0", "5", "--phi0", "22", "--strides", "3", "--grf",
                 "--engine", "mujoco", "--json"])
    out, err = capsys.readouterr()
    assert code == 0, err
    eng = json.loads(out)["grf"][-1]
    assert eng["peak_bw"] == pytest.approx(rec["peak_bw"], rel=1e-4)
    assert eng["stance_time"] == pytest.approx(rec["stance_time"], rel=1e-6)


#: (leg, the MuJoCo engine's momentum balance relative to m v): Simpson's rule on the
#: engine's steps (1-2 ms, fixed-step RK4 with exact events) of the GRF from its states;
#: measured 5.0e-10 (SLIP), 1.7e-8 (segmented), 2.3e-10 (damped), 2.1e-6 (muscle: the delayed
#: feedback switching on inside a step, a kink Simpson's rule integrates to first order);
#: the bounds are 10x those. The reference meets 1e-9 on all four (above).
ENGINE_MOMENTUM = [("slip", 5e-9), ("segmented", 2e-7), ("damped", 5e-9), ("muscle", 2e-5)]


@pytest.mark.parametrize("leg,tol", ENGINE_MOMENTUM)
def test_engine_grf_impulse_is_the_engines_momentum_change(leg, tol):
    """The MuJoCo engine's GRF integrates to the change of its body's momentum, and it
    lands (touchdown jump) and peaks where the reference's does: the jump to 1e-9 BW (the
    same force law at the same touchdown state), the peak to 2e-3 of itself (the engine
    samples the stance at its steps: the muscle's 0.27 ms steps miss its sharp peak by
    measured 1.0e-3 BW of 4.64; the passive legs' by <= 3e-7)."""
    from bipedmj.analysis.grf import engine_stance_grf

    P = legs.get(leg).params()
    v, phi0, delta = legs.get(leg).gait
    g = engine_stance_grf(P, v, math.radians(delta), math.radians(phi0))
    m = P.mass
    jx, jz = g.impulse()
    assert abs(jx - m * (g.v_lo[0] - g.v_td[0])) <= tol * m * v
    assert abs(jz - m * P.gravity * g.stance_time - m * (g.v_lo[1] - g.v_td[1])) <= tol * m * v
    ref = stance_grf(P, v, math.radians(delta), math.radians(phi0))
    assert g.touchdown_bw == pytest.approx(ref.touchdown_bw, abs=1e-9)
    assert g.peak_bw == pytest.approx(ref.peak_bw, rel=2e-3)
    assert g.stance_time == pytest.approx(ref.stance_time, rel=1e-6)


def test_sweep_grf_records_each_stable_orbits_touchdown_and_peak_force(tmp_path, capsys):
    """sweep --grf: at every stable point the orbit's vertical GRF at touchdown and its peak
    (body weights), equal to stance_grf of the point's steady touchdown state; nan where the
    point has no stable orbit."""
    import xarray as xr

    out = tmp_path / "g.nc"
    code = main(["sweep", "segmented", "--v0", "4.5:5.5:2", "--phi0", "21:24:2", "--grf",
                 "--workers", "1", "--no-progress", "--out", str(out)])
    assert code == 0, capsys.readouterr().err
    ds = xr.open_dataset(out)
    P = legs.get("segmented").params()
    stable = ds.outcome.values == 1
    assert stable.any() and (~stable).any()
    for i, v0 in enumerate(ds.v0.values):
        for j, phi in enumerate(ds.phi0_deg.values):
            peak, td = float(ds.grf_peak_bw[i, j]), float(ds.grf_touchdown_bw[i, j])
            if not stable[i, j]:
                assert math.isnan(peak) and math.isnan(td)
                continue
            g = stance_grf(P, float(ds.v_td[i, j]), math.radians(float(ds.delta_td_deg[i, j])),
                           math.radians(float(phi)))
            assert (td, peak) == (g.touchdown_bw, g.peak_bw)
    ds.close()
