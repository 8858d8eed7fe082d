"""The paper's claims, judged: pure functions from sweep datasets to verdict records.

Each ``judge_*`` function takes datasets (xarray, as saved by the sweeps of :mod:`.plan`) and
returns a frozen record of the numbers it measured and its verdict; nothing here formats
text or touches files (the writer is :mod:`.report`). To change a claim's criterion, change
its function and the constant it names.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..analysis.metrics import (
    ACCELERATED,
    band,
    near_orbit,
    outcome_counts,
    outcome_mask,
    periodic,
    stable_area,
    stable_area_per_mass,
    stable_multiplier,
    stable_speed_range,
    surviving,
    v_td_deviation,
)

#: literature values compared with (quoted, not measured)
LIT = {"rs_band_slip_5": 2.0, "rs_band_seg_5": 17.0, "rs_vmin_slip": 3.5, "rs_vmin_seg": 1.5,
       "paper_vmax_muscle": 7.5, "paper_area_ratio": 2.0}
#: claim 1: v_TD = v0 "to the integration tolerance": largest relative deviation allowed
ENERGY_TOL = 1e-6
#: claim 2: area ratio windows (upper speed limits, m/s)
AREA_WINDOWS = (6.0, 8.0, 10.0)
#: claim 3: "slow" initial speeds (m/s)
SLOW_SPEED = 3.0
#: the paper's "no stable solutions with velocities higher than ca. 7.5 m/s", read as 7.5 m/s
#: to within the +-1 m/s that "ca." and the paper's coarse Fig. 5 allow
VMAX_SLACK = 1.0
#: claim 4: "no particular impact" of mass: relative range of the stable area below this
MASS_IMPACT_TOL = 0.25


@dataclass(frozen=True)
class Fig5Summary:
    rows: tuple[tuple[str, str, float, float], ...]  #: (model, outcome counts, area, vmin)


def summarize_fig5(main: dict) -> Fig5Summary:
    return Fig5Summary(tuple((m, outcome_counts(ds), stable_area(ds), stable_speed_range(ds)[0])
                             for m, ds in main.items()))


@dataclass(frozen=True)
class EnergyClaim:
    """Claim 1: conservative models keep v_TD = v0 where running is stable (eq. 16)."""

    rows: tuple[tuple[str, int, float], ...]  #: (model, stable points, max |v_TD - v0|/v0)
    ok: bool


def judge_energy(main: dict) -> EnergyClaim:
    rows = tuple((m, *v_td_deviation(main[m])) for m in ("slip", "segmented"))
    return EnergyClaim(rows, all(n > 0 and dev < ENERGY_TOL for _, n, dev in rows))


@dataclass(frozen=True)
class AreaClaim:
    """Claim 2: the two-segment leg enlarges the stable area at least by a factor of two."""

    area_slip: float
    area_seg: float
    ratio: float
    windows: tuple[tuple[float, float], ...]          #: (v0 upper limit, ratio)
    sens_area_slip: float
    sens: tuple[tuple[float, float, float, float, float, float], ...]  #: c, psi0, area, ratio, vmin, vmax
    best: tuple[float, float, float] | None           #: (ratio, c, psi0) of the largest ratio
    bands: dict                                        #: (model, v0) -> band record
    speed_ranges: dict                                 #: model -> (vmin, vmax) on Fig. 5
    ok: bool

    @property
    def band_ratio(self) -> float:
        slip = self.bands[("slip", 5.0)]["width"]
        return self.bands[("segmented", 5.0)]["width"] / slip if slip > 0 else math.nan


def judge_area(main: dict, sens_slip, sens: list, bands: dict) -> AreaClaim:
    a_slip, a_seg = stable_area(main["slip"]), stable_area(main["segmented"])
    ratio = a_seg / a_slip if a_slip > 0 else math.nan
    windows = []
    for vcut in AREA_WINDOWS:
        a1 = stable_area(main["slip"].sel(v0=slice(None, vcut + 1e-9)))
        a2 = stable_area(main["segmented"].sel(v0=slice(None, vcut + 1e-9)))
        windows.append((vcut, a2 / a1 if a1 > 0 else math.nan))
    a0 = stable_area(sens_slip)
    rows, best = [], None
    for c, psi, ds in sens:
        a = stable_area(ds)
        r = a / a0 if a0 > 0 else math.nan
        rows.append((c, psi, a, r, *stable_speed_range(ds)))
        if math.isfinite(r) and (best is None or r > best[0]):
            best = (r, c, psi)
    b = {(m, v): band(bands[m], v) for m in ("slip", "segmented") for v in (3.0, 5.0)}
    ranges = {m: stable_speed_range(main[m]) for m in ("slip", "segmented")}
    return AreaClaim(a_slip, a_seg, ratio, tuple(windows), a0, tuple(rows), best, b, ranges,
                     math.isfinite(ratio) and ratio >= LIT["paper_area_ratio"])


@dataclass(frozen=True)
class MultiplierSummary:
    """Beyond the paper: how stable the orbits are, and whether the fixed-point analysis and
    forward simulation agree."""

    rows: tuple[tuple[str, int, int, int, float, float], ...]  #: model, nv, nphi, n, min, median
    agreement: tuple[tuple[str, float, int, int, int, int], ...]  #: model, share, n, running, failed, unfound


def summarize_multipliers(fp: dict) -> MultiplierSummary:
    rows, agree = [], []
    for m, ds in fp.items():
        lam = stable_multiplier(ds)
        ok = np.isfinite(lam)
        rows.append((m, ds.sizes["v0"], ds.sizes["phi0_deg"], int(ok.sum()),
                     float(np.nanmin(lam)) if ok.any() else math.nan,
                     float(np.nanmedian(lam)) if ok.any() else math.nan))
        if m == "muscle":
            continue
        st = periodic(ds)
        same = st == ok
        running = surviving(ds) & ~st
        fell = outcome_mask(ds, "STUMBLED", "BACKDROPPED")
        agree.append((m, float(same.mean()), int(same.size), int((~same & running).sum()),
                      int((~same & fell).sum()), int((~same & st).sum())))
    return MultiplierSummary(tuple(rows), tuple(agree))


@dataclass(frozen=True)
class MuscleClaim:
    """Claim 3: slow starts accelerated to periodic running; none stable above ~7.5 m/s."""

    counts: str
    n_stable: int
    n_near: int                  #: survivors next to a periodic orbit (metrics.near_orbit)
    vmax: float                  #: fastest stable steady touchdown speed (m/s)
    vmax_near: float             #: fastest orbit next to which a survivor ended (m/s)
    n_slow: int                  #: grid points with v0 < SLOW_SPEED
    slow_survive: int
    slow_accelerated: int        #: slow starts ending on or next to an orbit faster than v0
    slip_slow_survive: int       #: the SLIP's surviving slow starts, for comparison
    longest_time: float
    most_strides: int
    fixed_points: tuple | None   #: (nv, nphi, n_fp, n_stable, rows (v0, phi0, v, delta, |lambda|))
    #: per preset: name, stable points, vmax, survivors, next to an orbit, outcome counts
    sets: tuple[tuple[str, int, float, int, int, str], ...]
    ok: bool


def _on_or_near(ds) -> tuple[np.ndarray, np.ndarray]:
    """(mask of points that end on or next to a periodic orbit, that orbit's speed)."""
    st, near = periodic(ds), near_orbit(ds)
    speed = np.where(st, ds.v_td.values, np.where(near, ds.orbit_v.values if "orbit_v" in ds
                                                  else np.nan, np.nan))
    return st | near, speed


def _slow_accelerated(ds) -> np.ndarray:
    """Slow starts that end on or next to an orbit faster than they started."""
    mask, speed = _on_or_near(ds)
    v0 = ds.v0.values[:, None]
    return mask & (v0 < SLOW_SPEED) & (np.nan_to_num(speed) > ACCELERATED * v0)


def _fastest(values) -> float:
    values = [v for v in values if math.isfinite(v)]
    return max(values) if values else math.nan


def judge_muscle(ds, slip, presets: list, fpm=None) -> MuscleClaim:
    st, near = periodic(ds), near_orbit(ds)
    _, speed = _on_or_near(ds)
    vmax = float(ds.v_td.values[st].max()) if st.any() else math.nan
    vmax_near = float(np.nanmax(speed[near])) if near.any() else math.nan
    slow = ds.v0.values < SLOW_SPEED
    sets = []
    for name, d in presets:
        s = periodic(d)
        sets.append((name, int(s.sum()), float(d.v_td.values[s].max()) if s.any() else math.nan,
                     int(surviving(d).sum()), int(near_orbit(d).sum()), outcome_counts(d)))
    fps = None
    if fpm is not None:
        sel = np.argwhere(np.isfinite(fpm.fp_v.values))[:8]
        fps = (fpm.sizes["v0"], fpm.sizes["phi0_deg"], int(fpm.n_fp.values.sum()),
               int((fpm.fp_stable.values == 1).sum()),
               tuple((float(fpm.v0[i]), float(fpm.phi0_deg[j]), float(fpm.fp_v[i, j, q]),
                      float(fpm.fp_delta_deg[i, j, q]), float(fpm.fp_mult_abs[i, j, q]))
                     for i, j, q in sel))
    acc = _slow_accelerated(ds)
    fastest = _fastest([vmax, vmax_near])
    ok = bool((st | near).any() and fastest <= LIT["paper_vmax_muscle"] + VMAX_SLACK
              and acc.any())
    return MuscleClaim(outcome_counts(ds), int(st.sum()), int(near.sum()), vmax, vmax_near,
                       int(slow.sum() * ds.sizes["phi0_deg"]), int(surviving(ds)[slow].sum()),
                       int(acc.sum()),
                       int(surviving(slip)[slip.v0.values < SLOW_SPEED].sum()),
                       float(ds.sim_time.max()), int(ds.strides.max()), fps, tuple(sets), ok)


def stable_orbits(fpd) -> list[tuple[float, float, float, float]]:
    """(phi0 deg, v m/s, delta deg, max |lambda|) of every stable fixed point of a one-speed
    fixed-point sweep."""
    st = fpd.fp_stable.values[0] == 1
    return [(float(fpd.phi0_deg.values[j]), float(fpd.fp_v.values[0, j, q]),
             float(fpd.fp_delta_deg.values[0, j, q]), float(fpd.fp_mult_abs.values[0, j, q]))
            for j, q in np.argwhere(st)]


@dataclass(frozen=True)
class BandClaim:
    """Claim 3 at the resolution the muscle needs: its band of leg angles, the orbits in it
    (fixed points and multipliers), and forward runs from every speed of the Fig. 5 grid."""

    ce_length: float              #: touchdown CE length of the default muscle (l_opt)
    fl: float                     #: its force-length factor
    phi_fp: tuple[float, ...]     #: leg angles of the fixed-point scan (deg; () not scanned)
    v_search: tuple[float, float]  #: speed range of that search (m/s)
    n_fixed_points: int
    orbits: tuple[tuple[float, float, float, float], ...]  #: stable orbits (stable_orbits)
    grid: tuple                   #: (v0 min, max, phi0 min, max, nv, nphi) of the forward runs
    counts: str
    n_survive: int
    n_periodic: int
    n_near: int                   #: survivors next to a periodic orbit
    band_phi: tuple[float, float]  #: leg angles of the points on or next to an orbit
    n_accelerated: int            #: slow starts accelerated onto or next to an orbit
    vmax: float                   #: fastest orbit reached (stable or next to) (m/s)
    #: the same forward runs with the exact force-velocity inverse: (counts, on or next to an
    #: orbit, fastest, points whose outcome differs)
    exact_fv: tuple[str, int, float, int] | None  #: None: not run (quick)
    ok: bool

    @property
    def vmax_fp(self) -> float:
        return max((o[1] for o in self.orbits), default=math.nan)


def _exact_fv(ds, exact) -> tuple[str, int, float, int]:
    """(outcomes, runs on or next to an orbit, fastest, points ending differently)."""
    emask, espeed = _on_or_near(exact)
    common = ds.sel(v0=exact.v0.values) if ds.sizes["v0"] != exact.sizes["v0"] else ds
    return (outcome_counts(exact), int(emask.sum()),
            float(np.nanmax(espeed[emask])) if emask.any() else math.nan,
            int((common.outcome.values != exact.outcome.values).sum()))


def judge_band(ds, exact, fpd, ce: tuple[float, float], v_search: tuple[float, float]
               ) -> BandClaim:
    """``fpd``: the fixed-point scan along the band, ``exact`` the band with the exact
    force-velocity inverse (either None: not run)."""
    orbits = stable_orbits(fpd) if fpd is not None else []
    mask, speed = _on_or_near(ds)
    phis = np.broadcast_to(ds.phi0_deg.values[None, :], mask.shape)[mask]
    vmax = _fastest([float(np.nanmax(speed[mask])) if mask.any() else math.nan])
    ex = None if exact is None else _exact_fv(ds, exact)
    acc = _slow_accelerated(ds)
    ok = bool(mask.any() and vmax <= LIT["paper_vmax_muscle"] + VMAX_SLACK and acc.any())
    return BandClaim(
        ce[0], ce[1], tuple(float(x) for x in fpd.phi0_deg.values) if fpd is not None else (),
        v_search, int(np.isfinite(fpd.fp_v.values[0]).sum()) if fpd is not None else 0,
        tuple(orbits),
        (float(ds.v0.min()), float(ds.v0.max()), float(ds.phi0_deg.min()),
         float(ds.phi0_deg.max()), ds.sizes["v0"], ds.sizes["phi0_deg"]),
        outcome_counts(ds), int(surviving(ds).sum()), int(periodic(ds).sum()),
        int(near_orbit(ds).sum()),
        (float(phis.min()), float(phis.max())) if phis.size else (math.nan, math.nan),
        int(acc.sum()), vmax, ex, ok)


@dataclass(frozen=True)
class ActivationClaim:
    """The paper: the ~7.5 m/s limit "could not be moved to higher velocities by changing the
    parameters of the activation model"."""

    phi: tuple[float, ...]
    v_search: tuple[float, float]
    sets: tuple[tuple[float, float, tuple], ...]   #: (stim0, a, stable orbits)
    ok: bool

    @property
    def fastest(self) -> list[float]:
        return [max(o[1] for o in orb) for _, _, orb in self.sets if orb]

    @property
    def vmax(self) -> float:
        return max(self.fastest, default=math.nan)


def judge_activation(runs: list, v_search: tuple[float, float]) -> ActivationClaim | None:
    if not runs:
        return None
    sets = tuple((s0, a, tuple(stable_orbits(d))) for s0, a, d in runs)
    fastest = [max(o[1] for o in orb) for _, _, orb in sets if orb]
    ok = bool(fastest) and max(fastest) <= LIT["paper_vmax_muscle"] + VMAX_SLACK
    return ActivationClaim(tuple(float(x) for x in runs[0][2].phi0_deg.values), v_search, sets, ok)


@dataclass(frozen=True)
class TuningClaim:
    """The paper's claim tested by a global search: no parameter set within the bounds runs
    stably faster than ~7.5 m/s."""

    evaluations: int
    n_with_stable: int            #: evaluated sets with a stable orbit on the search's grid
    fastest: float                #: fastest stable orbit over every evaluation (m/s)
    fastest_lambda: float         #: its max |Floquet multiplier|
    fastest_params: dict          #: the set that ran it
    fastest_converged: float      #: fastest orbit a run converged to within the span (m/s)
    fastest_near: float           #: fastest orbit next to which a survivor ended (m/s)
    coverage: tuple[tuple[str, float, float, float, float], ...]  #: name, lo, hi, min, max
    ok: bool


def judge_tuning(history) -> TuningClaim | None:
    """From a search's history dataset (tune.search.history_dataset), objective vmax."""
    if history is None:
        return None
    from ..tune.space import SPACE

    vmax = history["vmax"].values
    i = int(np.argmax(vmax))
    cover = tuple((b.name, b.lo, b.hi, float(history[b.name].min()),
                   float(history[b.name].max())) for b in SPACE)
    fastest = float(vmax[i]) if vmax[i] > 0 else math.nan
    return TuningClaim(int(history.sizes["evaluation"]), int((history["vmax"] > 0).sum()),
                       fastest, float(history["vmax_lambda"][i]),
                       {b.name: float(history[b.name][i]) for b in SPACE},
                       float(history["vmax_converged"].max()),
                       float(history["vmax_near"].max()), cover,
                       bool(math.isfinite(fastest)
                            and fastest <= LIT["paper_vmax_muscle"] + VMAX_SLACK))


@dataclass(frozen=True)
class NuStudy:
    """Beyond the paper: the non-linear spring of eq. (4), f = (1 - rho)^nu."""

    #: per exponent: nu, stiffness (N/m), stable area and 5 m/s band (deg) by the reference,
    #: the same by the MuJoCo engine (nan: not run)
    rows: tuple[tuple[float, float, float, float, float, float], ...]
    segmented: tuple[float, float]  #: the segmented leg's area and 5 m/s band, same grids
    best_area: float                #: the exponent with the largest stable area
    best_band: float                #: ... with the widest band at 5 m/s
    engines_agree: bool | None      #: MuJoCo's areas and bands equal the reference's


def judge_nu(runs: dict, bands: dict, seg, seg_band) -> NuStudy:
    """``runs``/``bands``: nu -> (reference dataset, MuJoCo dataset or None)."""
    rows = []
    for nu in sorted(runs):
        ref, mj = runs[nu]
        bref, bmj = bands[nu]
        k = float(ref.attrs["param_stiffness"])
        rows.append((nu, k, stable_area(ref), band(bref, 5.0)["width"],
                     stable_area(mj) if mj is not None else math.nan,
                     band(bmj, 5.0)["width"] if bmj is not None else math.nan))
    agree = None
    if all(math.isfinite(r[4]) for r in rows):
        agree = all(r[2] == r[4] and r[3] == r[5] for r in rows)
    return NuStudy(tuple(rows), (stable_area(seg), band(seg_band, 5.0)["width"]),
                   max(rows, key=lambda r: r[2])[0], max(rows, key=lambda r: r[3])[0], agree)


@dataclass(frozen=True)
class RobustnessStudy:
    """Beyond the paper (its future work): steps, obstacles and basins of the three legs."""

    #: (model, engine, kind, orbit v, orbit delta deg, max step down m, max step up m)
    rows: tuple[tuple[str, str, str, float, float, float, float], ...]
    gaits: dict                      #: model -> (v0, phi0 deg)
    #: model -> (basin size, units, orbit max |lambda|)
    basins: dict
    #: passive legs over the coarse grid: model -> (stable points, median step down, median
    #: step up, median basin deg)
    grid: dict
    engines_agree: bool | None       #: both engines within 1 mm wherever both ran

    def get(self, model: str, engine: str, kind: str):
        for r in self.rows:
            if r[:3] == (model, engine, kind):
                return r
        return None


def judge_robustness(perturb: dict, grids: dict) -> RobustnessStudy:
    from ..analysis.robustness import RESOLUTION

    rows = tuple((m, e, k, r.orbit.v, r.orbit.delta_deg, r.max_step_down, r.max_step_up)
                 for (m, e, k), r in perturb.get("records", {}).items())
    agree = None
    pairs = [(r, o) for r in rows for o in rows
             if r[0] == o[0] and r[2] == o[2] and r[1] == "reference" and o[1] == "mujoco"]
    if pairs:
        agree = all(abs(r[5] - o[5]) <= RESOLUTION and abs(r[6] - o[6]) <= RESOLUTION
                    for r, o in pairs)
    basins = {m: (float(ds.attrs["basin_size"]), ds.attrs["basin_units"],
                  float(ds.attrs["orbit_max_abs_multiplier"]))
              for m, ds in perturb.get("basins", {}).items()}
    grid = {}
    for m, ds in grids.items():
        st = periodic(ds)

        def med(var, st=st, ds=ds):
            return float(np.nanmedian(ds[var].values[st])) if st.any() else math.nan
        grid[m] = (int(st.sum()), med("max_step_down"), med("max_step_up"), med("basin_deg"))
    return RobustnessStudy(rows, dict(perturb.get("gaits", {})), basins, grid, agree)


@dataclass(frozen=True)
class MassClaim:
    """Claim 4: variations of the body mass have no particular impact."""

    masses: tuple[float, ...]
    rows: tuple[tuple[str, tuple, float, float], ...]  #: model, areas, relative range, changed share
    ok: bool


def judge_mass(mass_ds: dict, reference_mass: float = 80.0) -> MassClaim:
    rows, ok = [], True
    masses = ()
    for m, d in mass_ds.items():
        areas = stable_area_per_mass(d)
        masses = tuple(float(x) for x in d.mass.values)
        rr = float((areas.max() - areas.min()) / areas.mean()) if areas.mean() > 0 else math.nan
        ref = int(np.argmin(np.abs(d.mass.values - reference_mass)))
        s = periodic(d)
        changed = float((s != s[..., ref:ref + 1]).any(axis=-1).mean())
        if math.isfinite(rr):
            ok &= rr <= MASS_IMPACT_TOL
        rows.append((m, tuple(float(a) for a in areas), rr, changed))
    return MassClaim(masses, tuple(rows), ok)


def default_ce_state(params) -> tuple[float, float]:
    """(CE length at touchdown in l_opt, its force-length factor) of a muscle parameter set."""
    from ..laws.muscle import force_length, isometric_ce_length

    lam = isometric_ce_length(params) / params.ce_opt_length
    fl = force_length(lam * params.ce_opt_length, params.ce_opt_length, params.fl_width,
                      math.log(params.fl_residual))
    return lam, float(fl)


#: beyond the paper: the MuJoCo engine reproduces the reference's Fig. 5 if at least this
#: share of the grid points end with the same outcome
ENGINE_AGREEMENT = 0.995


@dataclass(frozen=True)
class EngineComparison:
    """Fig. 5 computed by both engines on one grid: outcomes, steady states, disagreements."""

    rows: tuple[tuple, ...]  #: model, points, same outcome, max |dv| (m/s), max |d delta| (deg)
    #: per disagreeing point: model, v0, phi0, (reference outcome, reason), (engine ditto)
    disagreements: tuple[tuple, ...]
    wall: tuple[tuple[str, float, float], ...]  #: model, reference s, engine s
    ok: bool

    @property
    def share(self) -> float:
        n = sum(r[1] for r in self.rows)
        return sum(r[2] for r in self.rows) / n if n else math.nan


def judge_engines(pairs: dict) -> EngineComparison:
    """``pairs``: model -> (reference dataset, MuJoCo dataset) on the same grid."""
    from ..analysis.metrics import outcome_names

    rows, dis, wall = [], [], []
    for m, (ref, eng) in pairs.items():
        same = ref["outcome"].values == eng["outcome"].values
        both = periodic(ref) & periodic(eng)
        dv = np.abs(ref.v_td.values - eng.v_td.values)[both]
        dd = np.abs(ref.delta_td_deg.values - eng.delta_td_deg.values)[both]
        rows.append((m, int(same.size), int(same.sum()),
                     float(dv.max()) if dv.size else math.nan,
                     float(dd.max()) if dd.size else math.nan))
        on, rn = outcome_names(ref), _reason_names(ref)
        for i, j in np.argwhere(~same):
            dis.append((m, float(ref.v0[i]), float(ref.phi0_deg[j]),
                        (on[int(ref.outcome[i, j])], rn.get(int(ref.reason[i, j]), "")),
                        (on[int(eng.outcome[i, j])], rn.get(int(eng.reason[i, j]), ""))))
        wall.append((m, float(ref.attrs.get("wall_time_s", math.nan)),
                     float(eng.attrs.get("wall_time_s", math.nan))))
    n = sum(r[1] for r in rows)
    ok = n > 0 and sum(r[2] for r in rows) / n >= ENGINE_AGREEMENT and all(
        r[2] / r[1] >= ENGINE_AGREEMENT for r in rows)
    return EngineComparison(tuple(rows), tuple(dis), tuple(wall), ok)


def _reason_names(ds) -> dict[int, str]:
    import json

    return {int(k): v for k, v in json.loads(ds.attrs.get("reason_names", "{}")).items()}
