"""The claims' verdict records on small hand-made sweeps, and the writer reading them by name."""

import json
import math
from types import SimpleNamespace

import numpy as np
import pytest
import xarray as xr

from bipedmj.analysis.robustness import RESOLUTION
from bipedmj.reproduce import claims as C
from bipedmj.reproduce import report as R
from bipedmj.reproduce.plan import make_plan
from bipedmj.reproduce.run import muscle_gait

NAMES = {0: "OK", 1: "PERIODIC", 2: "RUNNING", 3: "STUMBLED", 4: "BACKDROPPED"}
REASONS = {0: "NONE", 1: "GROUND", 11: "CONVERGED"}
CODE = {v: k for k, v in NAMES.items()}
#: grid letters: P periodic, R running, S stumbled
LETTER = {"P": "PERIODIC", "R": "RUNNING", "S": "STUMBLED"}


def sweep(v0, phi, grid: str, **fields):
    """A sweep over v0 x phi0 whose outcomes are ``grid`` (one row of letters per speed)."""
    rows = grid.split()
    assert len(rows) == len(v0) and all(len(r) == len(phi) for r in rows)
    codes = np.array([[CODE[LETTER[c]] for c in r] for r in rows])
    ds = xr.Dataset({"outcome": (("v0", "phi0_deg"), codes)},
                    coords={"v0": np.asarray(v0, float), "phi0_deg": np.asarray(phi, float)},
                    attrs={"outcome_names": json.dumps(NAMES), "reason_names": json.dumps(REASONS),
                           "model": "muscle"})
    ds["reason"] = (("v0", "phi0_deg"), np.where(codes == CODE["PERIODIC"], 11, 1))
    ds["v_td"] = (("v0", "phi0_deg"), np.broadcast_to(ds.v0.values[:, None], codes.shape).copy())
    ds["delta_td_deg"] = (("v0", "phi0_deg"), np.zeros(codes.shape))
    ds["sim_time"] = (("v0", "phi0_deg"), np.full(codes.shape, 5.0))
    ds["strides"] = (("v0", "phi0_deg"), np.full(codes.shape, 7))
    for k, v in fields.items():
        ds[k] = (("v0", "phi0_deg"), np.asarray(v, float))
    return ds


def muscle_sweep(phi, fast=False):
    """A muscle on the Fig. 5 grid: the slow start at the second leg angle accelerates onto a
    5.5 m/s orbit (or, ``fast``, a 9 m/s one: above ~7.5 m/s + the slack)."""
    ds = sweep((2.0, 5.0), phi, "SPS SPS")
    ds["v_td"].values[0, 1] = 9.0 if fast else 5.5
    ds["v_td"].values[1, 1] = 5.2
    return ds


SLIP = sweep((2.0, 5.0), (10.0, 20.0), "SS PP")


@pytest.mark.parametrize("fast", [False, True])
def test_claim_3_is_not_decided_on_a_grid_coarser_than_the_band(fast):
    reads = C.DIFFERS if fast else C.REPRODUCED
    fine = C.judge_muscle(muscle_sweep((6.0, 7.0, 8.0), fast), SLIP, [])
    assert fine.phi_spacing == 1.0 and fine.decided
    assert fine.ok is not fast and fine.reading == fine.verdict == reads
    assert fine.slow_accelerated == 1 and fine.vmax == (9.0 if fast else 5.5)
    # the same runs 2 deg apart: the grid misses the band, so the criterion cannot decide
    coarse = C.judge_muscle(muscle_sweep((6.0, 8.0, 10.0), fast), SLIP, [])
    assert coarse.phi_spacing == 2.0 > C.MUSCLE_BAND_DEG and not coarse.decided
    assert coarse.ok is not fast and coarse.reading == reads
    assert coarse.verdict == C.NOT_DECIDED


@pytest.mark.parametrize("limit,reads", [(6.28, C.REPRODUCED), (9.0, C.DIFFERS)])
def test_claim_3_on_a_coarse_grid_is_decided_by_the_continued_branch(limit, reads):
    """The coarse grid alone cannot decide; the default's branch end (the fastest stable
    orbit, located by continuation) and a band sweep that resolves the band (for the slow
    starts) do; the speed limit is the branch's, not the grid's."""
    band = muscle_sweep((6.0, 7.0, 8.0))
    rec = C.judge_muscle(muscle_sweep((6.0, 8.0, 10.0)), SLIP, [], band=band, limit=limit)
    assert rec.decided and rec.limit == limit and rec.verdict == reads
    # no band sweep that resolves the band: still not decided
    rec = C.judge_muscle(muscle_sweep((6.0, 8.0, 10.0)), SLIP, [],
                         band=muscle_sweep((6.0, 8.0, 10.0)), limit=limit)
    assert rec.verdict == C.NOT_DECIDED and math.isnan(rec.limit)


def test_the_writer_takes_claim_3s_verdict_from_the_record_not_the_plan():
    """The full plan's grid resolves the band; the record's grid does not: the record wins."""
    rec = C.judge_muscle(muscle_sweep((6.0, 8.0, 10.0)), SLIP,
                         [("geyer2003", sweep((2.0, 5.0), (6.0, 8.0, 10.0), "SSS SRS"))])
    lines = []
    R._muscle(lines.append, SimpleNamespace(muscle=rec, plan=make_plan(False)))
    text = "\n".join(lines)
    assert "**NOT DECIDED** on this grid" in text and "(it would read REPRODUCED)" in text
    assert "the Fig. 5 grid (2 deg apart)" in text
    assert rec.sets[0].name == "geyer2003" and rec.sets[0].n_stable == 0
    assert rec.sets[0].n_survive == 1
    assert "| `geyer2003` | 0 | n/a | 1 | 0 | RUNNING 1, STUMBLED 5 |" in text


def test_studies_not_run_are_not_decided_and_only_run_ones_are_tuned():
    assert C.verdict_of(None) == C.NOT_DECIDED == R.tuned(C.NOT_DECIDED)
    assert R.tuned(C.reading(True)) == "REPRODUCED (tuned)"
    assert R.tuned(C.reading(False)) == "DIFFERS (tuned)"
    assert C.judge_activation([], (1.8, 15.0)) is None and C.judge_tuning(None) is None


def test_energy_claim_names_its_rows_and_fails_beyond_the_tolerance():
    slip = sweep((4.0, 5.0), (20.0, 22.0), "PS PP")
    seg = sweep((4.0, 5.0), (20.0, 22.0), "PP SS")
    seg["v_td"].values[0, 1] = 4.0 * (1 + 3 * C.ENERGY_TOL)
    e = C.judge_energy({"slip": slip, "segmented": seg})
    assert [(r.model, r.n_stable) for r in e.rows] == [("slip", 3), ("segmented", 2)]
    assert e.rows[0].deviation == 0.0
    assert e.rows[1].deviation == pytest.approx(3 * C.ENERGY_TOL)
    assert e.deviation == e.rows[1].deviation
    assert not e.ok and e.verdict == C.DIFFERS
    lines = []
    R._energy(lines.append, e)
    assert lines[2] == "- segmented: 2 stable grid points, max |v_TD - v0| / v0 = 3.00e-06"


def test_area_claim_keeps_the_best_knee_and_the_bands_by_name():
    v, phi = (3.0, 5.0, 7.0), (10.0, 20.0, 30.0, 40.0)
    slip = sweep(v, phi, "SSSS SPSS SPSS")                    # 2 cells
    seg = sweep(v, phi, "PPSS PPPS SPPS")                     # 7 cells
    knees = [(400.0, 170.0, sweep(v, phi, "SSSS PPPP SSSS")),  # ratio 2
             (1000.0, 160.0, sweep(v, phi, "PPPP PPPP SSSS")),  # ratio 4
             (705.0, 175.0, sweep(v, phi, "SSSS SSSS SSSS"))]  # ratio 0
    a = C.judge_area({"slip": slip, "segmented": seg}, slip, knees,
                     {"slip": slip, "segmented": seg})
    assert a.ratio == 3.5 and a.ok and a.verdict == C.REPRODUCED
    assert [(w.vmax, w.ratio) for w in a.windows] == [(6.0, 5.0), (8.0, 3.5), (10.0, 3.5)]
    assert a.best == a.sens[1] and (a.best.stiffness, a.best.rest_angle) == (1000.0, 160.0)
    assert [k.ratio for k in a.sens] == [2.0, 4.0, 0.0]
    assert (a.sens[0].vmin, a.sens[0].vmax) == (5.0, 5.0)
    b5 = a.bands[("segmented", 5.0)]
    assert (b5.width, b5.lo, b5.hi, b5.pieces, b5.dphi) == (30.0, 10.0, 30.0, 1, 10.0)
    assert a.bands[("slip", 3.0)].width == 0.0 and a.band_ratio == 3.0
    assert (a.speed_ranges["segmented"].lo, a.speed_ranges["segmented"].hi) == (3.0, 7.0)


def test_engine_comparison_records_each_disagreement_with_both_endings():
    ref = sweep((4.0, 5.0), (20.0, 22.0), "PP PS")
    eng = sweep((4.0, 5.0), (20.0, 22.0), "PP SS")
    eng["delta_td_deg"].values[0, 0] = 2e-6
    ref.attrs["wall_time_s"], eng.attrs["wall_time_s"] = 1.5, 9.0
    en = C.judge_engines({"slip": (ref, eng)})
    (row,) = en.rows
    assert (row.model, row.points, row.same, row.max_dv, row.max_ddelta) == ("slip", 4, 3, 0.0, 2e-6)
    (d,) = en.disagreements
    assert (d.model, d.v0, d.phi0) == ("slip", 5.0, 20.0)
    assert (d.reference.outcome, d.reference.reason) == ("PERIODIC", "CONVERGED")
    assert (d.engine.outcome, d.engine.reason) == ("STUMBLED", "GROUND")
    assert (en.wall[0].reference, en.wall[0].engine) == (1.5, 9.0)
    assert en.points == 4 and en.share == 0.75 and en.verdict == C.DISAGREES
    assert C.judge_engines({"slip": (ref, ref)}).verdict == C.AGREES


def _record(v, delta, down, up):
    return SimpleNamespace(orbit=SimpleNamespace(v=v, delta_deg=delta), max_step_down=down,
                           max_step_up=up)


def test_robustness_rows_are_found_by_name_and_engines_compared_to_the_resolution():
    recs = {("slip", "reference", "step"): _record(5.0, 6.7, 0.26, 0.017),
            ("slip", "mujoco", "step"): _record(5.0, 6.7, 0.26, 0.017 + 0.5 * RESOLUTION)}
    r = C.judge_robustness({"records": recs, "gaits": {"slip": (5.0, 22.0)}}, {})
    row = r.get("slip", "mujoco", "step")
    assert (row.orbit_v, row.orbit_delta, row.step_down) == (5.0, 6.7, 0.26)
    assert r.get("slip", "mujoco", "obstacle") is None and r.engines_agree
    assert (r.gaits["slip"].v0, r.gaits["slip"].phi0) == (5.0, 22.0)
    recs[("slip", "mujoco", "step")] = _record(5.0, 6.7, 0.26, 0.017 + 2 * RESOLUTION)
    assert C.judge_robustness({"records": recs}, {}).engines_agree is False


def test_muscle_gait_is_the_most_stable_orbit_of_the_band_scan():
    phi = np.array([6.0, 7.0, 8.0])
    stable = np.array([[[1, 0], [1, 1], [0, 0]]])
    fpd = xr.Dataset({"fp_stable": (("v0", "phi0_deg", "fp"), stable),
                      "fp_v": (("v0", "phi0_deg", "fp"), [[[5.6, 9.0], [5.9, 6.2], [7.0, 7.0]]]),
                      "fp_delta_deg": (("v0", "phi0_deg", "fp"), np.ones((1, 3, 2))),
                      "fp_mult_abs": (("v0", "phi0_deg", "fp"),
                                      [[[0.99, 0.5], [0.98, 0.97], [0.1, 0.1]]])},
                     coords={"v0": [6.0], "phi0_deg": phi})
    orbits = C.stable_orbits(fpd)
    assert [(o.phi0, o.v, o.max_abs_multiplier) for o in orbits] == [
        (6.0, 5.6, 0.99), (7.0, 5.9, 0.98), (7.0, 6.2, 0.97)]
    assert muscle_gait({"fp-muscle-band": fpd}) == (6.2, 7.0)
    assert math.isnan(C.BandClaim.vmax_fp.fget(SimpleNamespace(orbits=())))


def fp_scan(v0, phi, fps):
    """A fixed-point scan over v0 x phi0; ``fps``: {(i, j): [(v, delta_deg, stable), ...]}."""
    shape = (len(v0), len(phi), 2)
    v, d, st = np.full(shape, np.nan), np.full(shape, np.nan), np.full(shape, -1, np.int8)
    for (i, j), found in fps.items():
        for q, (fv, fd, s) in enumerate(found):
            v[i, j, q], d[i, j, q], st[i, j, q] = fv, fd, int(s)
    dims = ("v0", "phi0_deg", "fp")
    return xr.Dataset({"fp_v": (dims, v), "fp_delta_deg": (dims, d), "fp_stable": (dims, st)},
                      coords={"v0": np.asarray(v0, float), "phi0_deg": np.asarray(phi, float)})


def symmetry_of(residual_by_delta: dict):
    """A stand-in for orbit_symmetry: the residual of a fixed point by its delta (deg)."""
    calls = []

    def measure(params, phi0, v, delta):
        calls.append((params, round(math.degrees(phi0), 9), v, round(math.degrees(delta), 9)))
        res = residual_by_delta[round(math.degrees(delta), 9)]
        return SimpleNamespace(max_residual=res, tol=1e-9, symmetric=res <= 1e-9)
    return measure, calls


def test_symmetry_claim_differs_on_an_unstable_symmetric_orbit():
    scan = fp_scan((4.0, 5.0), (20.0, 22.0), {(1, 0): [(5.0, 3.0, True), (5.0, 40.0, False)],
                                              (1, 1): [(5.0, 6.0, True)]})
    measure, calls = symmetry_of({3.0: 1e-12, 40.0: 2e-12, 6.0: 5e-2})
    sy = C.judge_symmetry({"slip": ("P", scan)}, measure)
    (r,) = sy.rows
    assert (r.n, r.n_scan, r.speed, r.phi0.lo, r.phi0.hi) == (3, 3, None, 20.0, 22.0)
    assert (r.stable_symmetric.n, r.stable_symmetric.max_residual) == (1, 1e-12)
    assert (r.unstable_symmetric.n, r.unstable_symmetric.max_residual) == (1, 2e-12)
    assert (r.stable_asymmetric.n, r.stable_asymmetric.max_residual) == (1, 5e-2)
    assert r.unstable_asymmetric.n == 0 and math.isnan(r.unstable_asymmetric.max_residual)
    assert not sy.sufficient and not sy.necessary and sy.verdict == C.DIFFERS
    assert sorted(c[1:] for c in calls) == [(20.0, 5.0, 3.0), (20.0, 5.0, 40.0),
                                            (22.0, 5.0, 6.0)]
    assert all(c[0] == "P" for c in calls)
    lines = []
    R._symmetry(lines.append, sy)
    text = "\n".join(lines)
    assert "| slip | 3 of 3 (all, phi0 20-22 deg) | 1 (1.0e-12) | 1 (5.0e-02) | 1 (2.0e-12) | 0 |" \
        in text
    assert "**DIFFERS**" in text and "1 of the slip's 2 symmetric ones" in text
    assert "Nor is it necessary" in text


def test_symmetry_claim_is_reproduced_when_every_symmetric_orbit_is_stable():
    # the same fixed point found from two grid points counts once
    scan = fp_scan((4.0, 5.0), (20.0, 22.0), {(0, 0): [(5.0, 3.0, True), (5.0, 40.0, False)],
                                              (1, 0): [(5.0, 3.0, True)],
                                              (1, 1): [(5.0, 6.0, True)]})
    measure, calls = symmetry_of({3.0: 1e-12, 40.0: 2e-3, 6.0: 3e-10})
    sy = C.judge_symmetry({"segmented": (None, scan), "muscle": (None, fp_scan((5.0,), (10.0,),
                                                                               {}))}, measure)
    r, empty = sy.rows
    assert len(calls) == 3 and r.n == r.n_scan == 3 and empty.n == 0
    assert (r.stable_symmetric.n, r.stable_symmetric.max_residual) == (2, 3e-10)
    assert (r.unstable_asymmetric.n, r.unstable_asymmetric.max_residual) == (1, 2e-3)
    assert r.unstable_symmetric.n == r.stable_asymmetric.n == 0
    assert sy.sufficient and sy.necessary and sy.n_symmetric == 2
    assert sy.verdict == C.REPRODUCED
    # a stable asymmetric orbit shows the condition is not necessary, which the claim is not
    measure, _ = symmetry_of({3.0: 1e-12, 40.0: 2e-3, 6.0: 0.1})
    sy = C.judge_symmetry({"segmented": (None, scan)}, measure)
    assert sy.sufficient and not sy.necessary and sy.verdict == C.REPRODUCED
    # no symmetric fixed point at all: nothing to test the claim on
    measure, _ = symmetry_of({3.0: 1.0, 40.0: 1.0, 6.0: 1.0})
    assert C.judge_symmetry({"segmented": (None, scan)}, measure).verdict == C.NOT_DECIDED


def test_symmetry_sample_is_cut_to_one_speed_and_thinned(monkeypatch):
    monkeypatch.setattr(C, "SYMMETRY_SAMPLE", 3)
    phi = (10.0, 12.0, 14.0, 16.0, 18.0)
    scan = fp_scan((3.0, 4.5, 6.0), phi,
                   {(i, j): [(v, 1.0 + j, j % 2 == 0)] for i, v in enumerate((3.0, 4.5, 6.0))
                    for j in range(5)})
    sample, n_scan, speed = C.symmetry_sample(scan)
    assert n_scan == 15 and speed == 4.5
    assert [(c.v0, c.phi0, c.stable) for c in sample] == [(4.5, 10.0, True), (4.5, 14.0, True),
                                                          (4.5, 18.0, True)]
    assert C.symmetry_sample(scan) == (sample, n_scan, speed)


def test_the_new_sections_are_written_from_their_records():
    """3d under the limits, 3e, the boundaries: the writer prints the records' numbers, and
    a study not run (quick) is NOT DECIDED or absent."""
    lim = C.LimitedSearch(196, 0.5, 4.0, 0, 0, 14, 60, math.nan, True, C.REPRODUCED)
    ctl = C.ControlClaim(3721, 17, 118, 555, 6.2845, 6.4139, 11.92, 6.136, 0.9977, 10.0,
                         3.57, 4.60, (0.5, 4.0), 0, (5.74, 11.0), (0.0331, 0.0294),
                         (0.0819, 0.030), True, C.REPRODUCED)
    row = C.CurveRow("slip", 55.791, 51.97, (201, 247), 378, 378, 38, 7,
                     (20.9231, "subcritical", -44.05), 23.1865, ((5.0, 6.8e-9, 8.3e-9),), 9.7)
    end = C.BranchEnd("default", 6.2845, "flip", 6.4139, (0.9906, 1.0), "subcritical",
                      (6.4139, 13.0268))
    bd = C.judge_boundaries({"rows": [row, row], "branches": [end], "seconds": 35.0})
    lines = []
    R._limited_tuning(lines.append, lim)
    R._control(lines.append, ctl)
    R._boundaries(lines.append, bd, {})
    text = "\n".join(lines)
    assert "196 sets evaluated: 0 with a stable orbit" in text and "no stable orbit at all" in text
    assert "| 6.285 (6.414) | 11.92 (6.136; spectral radius 0.9977) |" in text
    assert "118 | 555 (17 leg angles controlled)" in text and "33.1 / 29.4 | 81.9 / 30.0" in text
    assert "| slip | 55.7910 | 51.97 | 378 of 378 | 38 (7) | 20.923100, subcritical, -44.05 |" in text
    assert "| default | 6.4139-13.0268 | 6.284500 | subcritical flip | 6.413900 |" in text
    assert bd.ratio == 1.0 and "**1**" in text
    lines = []
    R._limited_tuning(lines.append, None)
    R._control(lines.append, None)
    assert text.count("NOT DECIDED") == 0 and "\n".join(lines).count("NOT DECIDED") == 2
