"""The paper's claims, judged: pure functions from sweep datasets to verdict records.

Each ``judge_*`` function takes datasets (xarray, as saved by the sweeps of :mod:`.plan`) and
returns a frozen record of the numbers it measured and its final verdict (``verdict``: one of
the constants below); nothing here formats text or touches files (the writer is
:mod:`.report`). Rows of a record are small frozen records too, read by name. To change a
claim's criterion, change its function and the constant it names.
"""

from __future__ import annotations

import dataclasses
import json
import math
from dataclasses import dataclass

import numpy as np

from .. import legs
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
#: claim 3 on the Fig. 5 grid: the band of leg angles in which the default muscle's slow
#: starts (v0 < SLOW_SPEED) reach an orbit is about this wide (deg; measured in 3b of the full
#: run); a grid whose leg angles lie farther apart cannot decide the claim
MUSCLE_BAND_DEG = 1.25
#: claim 4: "no particular impact" of mass: relative range of the stable area below this
MASS_IMPACT_TOL = 0.25

#: the verdicts: a criterion holds or not; a claim whose data cannot decide it, or whose study
#: was not run (quick run); the engine comparison's; a study without a criterion
REPRODUCED, DIFFERS, NOT_DECIDED = "REPRODUCED", "DIFFERS", "NOT DECIDED"
AGREES, DISAGREES, MEASURED = "AGREES", "DISAGREES", "MEASURED"


def reading(ok: bool) -> str:
    """What a criterion reads: REPRODUCED if it holds, else DIFFERS."""
    return REPRODUCED if ok else DIFFERS


def verdict_of(record) -> str:
    """A claim's verdict; NOT DECIDED for a study that was not run (its record is None)."""
    return NOT_DECIDED if record is None else record.verdict


@dataclass(frozen=True)
class Range:
    lo: float
    hi: float


@dataclass(frozen=True)
class Fig5Row:
    model: str
    counts: str                  #: outcome counts
    area: float                  #: stable area (m/s x deg)
    vmin: float                  #: slowest stable v0 (m/s)


@dataclass(frozen=True)
class Fig5Summary:
    rows: tuple[Fig5Row, ...]


def summarize_fig5(main: dict) -> Fig5Summary:
    return Fig5Summary(tuple(Fig5Row(m, outcome_counts(ds), stable_area(ds),
                                     stable_speed_range(ds)[0]) for m, ds in main.items()))


@dataclass(frozen=True)
class EnergyRow:
    model: str
    n_stable: int                #: stable grid points
    deviation: float             #: max |v_TD - v0| / v0 over them


@dataclass(frozen=True)
class EnergyClaim:
    """Claim 1: conservative models keep v_TD = v0 where running is stable (eq. 16)."""

    rows: tuple[EnergyRow, ...]
    ok: bool
    verdict: str

    @property
    def deviation(self) -> float:
        return max(r.deviation for r in self.rows)


def judge_energy(main: dict) -> EnergyClaim:
    rows = tuple(EnergyRow(m, *v_td_deviation(main[m])) for m in ("slip", "segmented"))
    ok = all(r.n_stable > 0 and r.deviation < ENERGY_TOL for r in rows)
    return EnergyClaim(rows, ok, reading(ok))


@dataclass(frozen=True)
class AreaWindow:
    vmax: float                  #: upper v0 limit of the window (m/s)
    ratio: float                 #: segmented / SLIP stable area in it


@dataclass(frozen=True)
class KneeRow:
    """One knee of the sensitivity study."""

    stiffness: float             #: c (N m/rad)
    rest_angle: float            #: psi0 (deg)
    area: float                  #: stable area (m/s x deg)
    ratio: float                 #: to the SLIP's on the same grid
    vmin: float                  #: slowest stable v0 (m/s)
    vmax: float                  #: fastest stable v0 (m/s)


@dataclass(frozen=True)
class Band:
    """Stable leg angles at one speed (metrics.band)."""

    width: float                 #: deg (points x spacing)
    lo: float                    #: deg
    hi: float                    #: deg
    pieces: int
    dphi: float                  #: phi0 resolution (deg)


@dataclass(frozen=True)
class AreaClaim:
    """Claim 2: the two-segment leg enlarges the stable area at least by a factor of two."""

    area_slip: float
    area_seg: float
    ratio: float
    windows: tuple[AreaWindow, ...]
    sens_area_slip: float
    sens: tuple[KneeRow, ...]
    best: KneeRow | None                               #: the knee with the largest ratio
    bands: dict[tuple[str, float], Band]               #: (model, v0) -> band
    speed_ranges: dict[str, Range]                     #: model -> stable v0 range on Fig. 5
    ok: bool
    verdict: str

    @property
    def band_ratio(self) -> float:
        slip = self.bands[("slip", 5.0)].width
        return self.bands[("segmented", 5.0)].width / slip if slip > 0 else math.nan


def judge_area(main: dict, sens_slip, sens: list, bands: dict) -> AreaClaim:
    a_slip, a_seg = stable_area(main["slip"]), stable_area(main["segmented"])
    ratio = a_seg / a_slip if a_slip > 0 else math.nan
    windows = []
    for vcut in AREA_WINDOWS:
        a1 = stable_area(main["slip"].sel(v0=slice(None, vcut + 1e-9)))
        a2 = stable_area(main["segmented"].sel(v0=slice(None, vcut + 1e-9)))
        windows.append(AreaWindow(vcut, a2 / a1 if a1 > 0 else math.nan))
    a0 = stable_area(sens_slip)
    rows, best = [], None
    for c, psi, ds in sens:
        a = stable_area(ds)
        row = KneeRow(c, psi, a, a / a0 if a0 > 0 else math.nan, *stable_speed_range(ds))
        rows.append(row)
        if math.isfinite(row.ratio) and (best is None or row.ratio > best.ratio):
            best = row
    b = {(m, v): Band(**band(bands[m], v)) for m in ("slip", "segmented") for v in (3.0, 5.0)}
    ranges = {m: Range(*stable_speed_range(main[m])) for m in ("slip", "segmented")}
    ok = math.isfinite(ratio) and ratio >= LIT["paper_area_ratio"]
    return AreaClaim(a_slip, a_seg, ratio, tuple(windows), a0, tuple(rows), best, b, ranges,
                     ok, reading(ok))


@dataclass(frozen=True)
class MultiplierRow:
    model: str
    n_v0: int
    n_phi0: int
    n_stable: int                #: grid points with a stable fixed point
    lowest: float                #: smallest max |lambda| over them
    median: float                #: median max |lambda|


@dataclass(frozen=True)
class Agreement:
    """Forward simulation against the fixed-point analysis on one grid."""

    model: str
    share: float                 #: of the points where both say stable or both not
    n: int                       #: points
    running: int                 #: disagreeing, RUNNING (not converged within the span)
    failed: int                  #: disagreeing, fail from delta0 = 0 beside a stable fixed point
    unfound: int                 #: disagreeing, converge without a stable fixed point found


@dataclass(frozen=True)
class MultiplierSummary:
    """Beyond the paper: how stable the orbits are, and whether the fixed-point analysis and
    forward simulation agree."""

    rows: tuple[MultiplierRow, ...]
    agreement: tuple[Agreement, ...]


def summarize_multipliers(fp: dict) -> MultiplierSummary:
    rows, agree = [], []
    for m, ds in fp.items():
        lam = stable_multiplier(ds)
        ok = np.isfinite(lam)
        rows.append(MultiplierRow(m, ds.sizes["v0"], ds.sizes["phi0_deg"], int(ok.sum()),
                                  float(np.nanmin(lam)) if ok.any() else math.nan,
                                  float(np.nanmedian(lam)) if ok.any() else math.nan))
        if legs.get(m).map_dim == 2:  # the sweep's outcome criterion is the 1-D maps' only
            continue
        st = periodic(ds)
        same = st == ok
        running = surviving(ds) & ~st
        fell = outcome_mask(ds, "STUMBLED", "BACKDROPPED")
        agree.append(Agreement(m, float(same.mean()), int(same.size),
                               int((~same & running).sum()), int((~same & fell).sum()),
                               int((~same & st).sum())))
    return MultiplierSummary(tuple(rows), tuple(agree))


@dataclass(frozen=True)
class FixedPointRow:
    v0: float                    #: grid point (m/s)
    phi0: float                  #: grid point (deg)
    v: float                     #: fixed point's touchdown speed (m/s)
    delta: float                 #: its touchdown direction (deg)
    max_abs_multiplier: float


@dataclass(frozen=True)
class FixedPointScan:
    n_v0: int
    n_phi0: int
    n_fixed_points: int
    n_stable: int
    rows: tuple[FixedPointRow, ...]  #: the first few fixed points found


@dataclass(frozen=True)
class PresetRow:
    """One muscle preset on the coarse grid."""

    name: str
    n_stable: int
    vmax: float                  #: fastest stable v_TD (m/s)
    n_survive: int               #: survive the time span
    n_near: int                  #: next to an orbit
    counts: str                  #: outcome counts


@dataclass(frozen=True)
class MuscleClaim:
    """Claim 3: slow starts accelerated to periodic running; none stable above ~7.5 m/s.

    ``ok`` is what the criterion reads on the Fig. 5 grid (``reading``); ``verdict`` is NOT
    DECIDED unless that grid resolves the band of slow starts (``decided``)."""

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
    fixed_points: FixedPointScan | None
    sets: tuple[PresetRow, ...]  #: per preset
    ok: bool
    phi_spacing: float           #: leg angles of the Fig. 5 grid lie this far apart (deg)
    decided: bool                #: phi_spacing <= MUSCLE_BAND_DEG
    reading: str                 #: reading(ok), decided or not
    verdict: str
    #: the fastest stable orbit of the default's branch (m/s) when continuation decided a
    #: grid too coarse for the band (nan otherwise)
    limit: float = math.nan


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


def phi_spacing(ds) -> float:
    """Spacing of a grid's leg angles (deg; inf with a single one)."""
    phi = ds.phi0_deg.values
    return float((phi[-1] - phi[0]) / (phi.size - 1)) if phi.size > 1 else math.inf


def resolves_band(ds) -> bool:
    """Can this grid decide the muscle's claim? Only if its leg angles are no farther apart
    than the band is wide: a coarser grid (the quick run's) hits it by chance, and the runs at
    its edge end by chance too (near-neutral orbits, 1e-7 apart in two engines)."""
    return phi_spacing(ds) <= MUSCLE_BAND_DEG


def _fastest(values) -> float:
    values = [v for v in values if math.isfinite(v)]
    return max(values) if values else math.nan


def judge_muscle(ds, slip, presets: list, fpm=None, band=None, limit: float | None = None
                 ) -> MuscleClaim:
    """Claim 3 on the Fig. 5 grid ``ds``. A grid too coarse for the muscle's band is
    decided instead by continuation when ``limit`` (the fastest stable orbit of the
    default's branch, m/s, at the bifurcation that ends it) and a ``band`` sweep that
    resolves the band (for the slow starts) are given."""
    st, near = periodic(ds), near_orbit(ds)
    _, speed = _on_or_near(ds)
    vmax = float(ds.v_td.values[st].max()) if st.any() else math.nan
    vmax_near = float(np.nanmax(speed[near])) if near.any() else math.nan
    slow = ds.v0.values < SLOW_SPEED
    sets = []
    for name, d in presets:
        s = periodic(d)
        sets.append(PresetRow(name, int(s.sum()),
                              float(d.v_td.values[s].max()) if s.any() else math.nan,
                              int(surviving(d).sum()), int(near_orbit(d).sum()),
                              outcome_counts(d)))
    fps = None
    if fpm is not None:
        sel = np.argwhere(np.isfinite(fpm.fp_v.values))[:8]
        fps = FixedPointScan(
            fpm.sizes["v0"], fpm.sizes["phi0_deg"], int(fpm.n_fp.values.sum()),
            int((fpm.fp_stable.values == 1).sum()),
            tuple(FixedPointRow(float(fpm.v0[i]), float(fpm.phi0_deg[j]),
                                float(fpm.fp_v[i, j, q]), float(fpm.fp_delta_deg[i, j, q]),
                                float(fpm.fp_mult_abs[i, j, q])) for i, j, q in sel))
    acc = _slow_accelerated(ds)
    fastest = _fastest([vmax, vmax_near])
    ok = bool((st | near).any() and fastest <= LIT["paper_vmax_muscle"] + VMAX_SLACK
              and acc.any())
    decided, by_branch = resolves_band(ds), math.nan
    if not decided and limit is not None and band is not None and resolves_band(band):
        by_branch = float(limit)
        # by continuation: the branch's located end, and the band sweep's slow starts
        ok = bool(math.isfinite(limit) and limit <= LIT["paper_vmax_muscle"] + VMAX_SLACK
                  and _slow_accelerated(band).any())
        decided = True
    return MuscleClaim(outcome_counts(ds), int(st.sum()), int(near.sum()), vmax, vmax_near,
                       int(slow.sum() * ds.sizes["phi0_deg"]), int(surviving(ds)[slow].sum()),
                       int(acc.sum()),
                       int(surviving(slip)[slip.v0.values < SLOW_SPEED].sum()),
                       float(ds.sim_time.max()), int(ds.strides.max()), fps, tuple(sets), ok,
                       phi_spacing(ds), decided, reading(ok),
                       reading(ok) if decided else NOT_DECIDED, by_branch)


@dataclass(frozen=True)
class Orbit:
    """A stable fixed point of a one-speed fixed-point sweep."""

    phi0: float                  #: leg angle (deg)
    v: float                     #: touchdown speed (m/s)
    delta: float                 #: touchdown direction (deg)
    max_abs_multiplier: float


def stable_orbits(fpd) -> list[Orbit]:
    """Every stable fixed point of a one-speed fixed-point sweep."""
    st = fpd.fp_stable.values[0] == 1
    return [Orbit(float(fpd.phi0_deg.values[j]), float(fpd.fp_v.values[0, j, q]),
                  float(fpd.fp_delta_deg.values[0, j, q]), float(fpd.fp_mult_abs.values[0, j, q]))
            for j, q in np.argwhere(st)]


@dataclass(frozen=True)
class Grid:
    """A (v0, phi0) grid's extent and size."""

    v0_lo: float
    v0_hi: float
    phi0_lo: float
    phi0_hi: float
    n_v0: int
    n_phi0: int


@dataclass(frozen=True)
class ExactFV:
    """The band's forward runs with the exact force-velocity inverse."""

    counts: str                  #: outcome counts
    n_on_or_near: int            #: runs on or next to an orbit
    vmax: float                  #: fastest of those orbits (m/s)
    n_differ: int                #: points whose outcome differs from the regularised runs


@dataclass(frozen=True)
class BandClaim:
    """Claim 3 at the resolution the muscle needs: its band of leg angles, the orbits in it
    (fixed points and multipliers), and forward runs from every speed of the Fig. 5 grid."""

    ce_length: float              #: touchdown CE length of the default muscle (l_opt)
    fl: float                     #: its force-length factor
    phi_fp: tuple[float, ...]     #: leg angles of the fixed-point scan (deg; () not scanned)
    v_search: Range               #: speed range of that search (m/s)
    n_fixed_points: int
    orbits: tuple[Orbit, ...]     #: stable orbits (stable_orbits)
    grid: Grid                    #: of the forward runs
    counts: str
    n_survive: int
    n_periodic: int
    n_near: int                   #: survivors next to a periodic orbit
    band_phi: Range               #: leg angles of the points on or next to an orbit (deg)
    n_accelerated: int            #: slow starts accelerated onto or next to an orbit
    vmax: float                   #: fastest orbit reached (stable or next to) (m/s)
    exact_fv: ExactFV | None      #: None: not run (quick)
    ok: bool
    verdict: str

    @property
    def vmax_fp(self) -> float:
        return max((o.v for o in self.orbits), default=math.nan)


def _exact_fv(ds, exact) -> ExactFV:
    emask, espeed = _on_or_near(exact)
    common = ds.sel(v0=exact.v0.values) if ds.sizes["v0"] != exact.sizes["v0"] else ds
    return ExactFV(outcome_counts(exact), int(emask.sum()),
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
        Range(*v_search), int(np.isfinite(fpd.fp_v.values[0]).sum()) if fpd is not None else 0,
        tuple(orbits),
        Grid(float(ds.v0.min()), float(ds.v0.max()), float(ds.phi0_deg.min()),
             float(ds.phi0_deg.max()), ds.sizes["v0"], ds.sizes["phi0_deg"]),
        outcome_counts(ds), int(surviving(ds).sum()), int(periodic(ds).sum()),
        int(near_orbit(ds).sum()),
        Range(float(phis.min()), float(phis.max())) if phis.size else Range(math.nan, math.nan),
        int(acc.sum()), vmax, ex, ok, reading(ok))


@dataclass(frozen=True)
class ActivationSet:
    stim0: float
    feedback_gain: float         #: a
    orbits: tuple[Orbit, ...]    #: its stable orbits (the scan)
    #: by continuation: where its branch's stable part ends (None: no stable part on it)
    end: BranchEnd | None = None


@dataclass(frozen=True)
class ActivationClaim:
    """The paper: the ~7.5 m/s limit "could not be moved to higher velocities by changing the
    parameters of the activation model"."""

    phi: tuple[float, ...]       #: the scan's leg angles (deg; () by continuation)
    v_search: Range
    sets: tuple[ActivationSet, ...]
    ok: bool
    verdict: str
    #: "scan" (fixed-point scans over leg angles at one speed), or "continuation" (each
    #: set's branch through the default's gait, to the end of its stable part)
    source: str = "scan"

    @property
    def fastest(self) -> list[float]:
        """The fastest stable orbit of each set that has one (m/s)."""
        if self.source == "continuation":
            return [s.end.fastest for s in self.sets if s.end is not None]
        return [max(o.v for o in s.orbits) for s in self.sets if s.orbits]

    @property
    def vmax(self) -> float:
        return max(self.fastest, default=math.nan)


def judge_activation(runs: list, v_search: tuple[float, float],
                     continued: list | None = None) -> ActivationClaim | None:
    """From the sets' fixed-point scans ``runs`` [(stim0, a, dataset)], or without them from
    their branches ``continued`` [(stim0, a, BranchEnd or None)]; None if neither ran."""
    if runs:
        sets = tuple(ActivationSet(s0, a, tuple(stable_orbits(d))) for s0, a, d in runs)
        phi, source = tuple(float(x) for x in runs[0][2].phi0_deg.values), "scan"
    elif continued:
        sets = tuple(ActivationSet(s0, a, (), end) for s0, a, end in continued)
        phi, source = (), "continuation"
    else:
        return None
    claim = ActivationClaim(phi, Range(*v_search), sets, False, "", source)
    ok = bool(claim.fastest) and claim.vmax <= LIT["paper_vmax_muscle"] + VMAX_SLACK
    return dataclasses.replace(claim, ok=ok, verdict=reading(ok))


@dataclass(frozen=True)
class Coverage:
    """How much of one parameter's bounds the search sampled."""

    name: str
    lo: float                    #: bounds
    hi: float
    sampled_lo: float            #: sampled values
    sampled_hi: float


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
    coverage: tuple[Coverage, ...]
    ok: bool
    verdict: str
    #: "search" (the history of the global search), or "continuation" (no search run: the
    #: fastest set found by one (preset vmax), its branch continued to its end)
    source: str = "search"


def judge_tuning(history, branch_end=None) -> TuningClaim | None:
    """From a search's history dataset (tune.search.history_dataset), objective vmax; with
    no search run, from the continued branch of the fastest set found by one (a BranchEnd;
    None: not decided)."""
    if history is None:
        if branch_end is None:
            return None
        ok = bool(branch_end.fastest <= LIT["paper_vmax_muscle"] + VMAX_SLACK)
        return TuningClaim(0, 1, branch_end.fastest, max(branch_end.multipliers),
                           dict(branch_end.values), math.nan, math.nan, (), ok, reading(ok),
                           "continuation")
    from ..tune.space import SPACE

    vmax = history["vmax"].values
    i = int(np.argmax(vmax))
    cover = tuple(Coverage(b.name, b.lo, b.hi, float(history[b.name].min()),
                           float(history[b.name].max())) for b in SPACE)
    fastest = float(vmax[i]) if vmax[i] > 0 else math.nan
    ok = bool(math.isfinite(fastest) and fastest <= LIT["paper_vmax_muscle"] + VMAX_SLACK)
    return TuningClaim(int(history.sizes["evaluation"]), int((history["vmax"] > 0).sum()),
                       fastest, float(history["vmax_lambda"][i]),
                       {b.name: float(history[b.name][i]) for b in SPACE},
                       float(history["vmax_converged"].max()),
                       float(history["vmax_near"].max()), cover, ok, reading(ok))


@dataclass(frozen=True)
class LimitedSearch:
    """3d under the physiological limits (``tune --physiological``): the same search with
    the leg force at touchdown and the GRF peak bounded (body weights)."""

    evaluations: int
    touchdown_bw: float           #: limit on the force at the instant of touchdown
    peak_bw: float                #: limit on the vertical GRF peak of the orbits counted
    n_with_stable: int            #: sets with a stable orbit within the limits
    n_near: int                   #: sets with a survivor next to an orbit
    n_running_sets: int           #: sets with runs that survived the span without settling
    max_running: int              #: most such runs of one set (of the search grid's points)
    fastest: float                #: fastest stable orbit within the limits (nan: none)
    ok: bool
    verdict: str


def judge_limited_tuning(history, limits: tuple[float, float]) -> LimitedSearch | None:
    """From the constrained search's history (None: not run); ``limits`` = (touchdown BW,
    peak BW). The paper's claim holds if no set runs stably faster than the criterion (a
    search that finds no stable orbit at all answers it so too)."""
    if history is None:
        return None
    vmax = history["vmax"].values
    fastest = float(vmax.max()) if (vmax > 0).any() else math.nan
    ok = not fastest > LIT["paper_vmax_muscle"] + VMAX_SLACK
    return LimitedSearch(int(history.sizes["evaluation"]), float(limits[0]), float(limits[1]),
                         int((vmax > 0).sum()), int((history["vmax_near"] > 0).sum()),
                         int((history["n_running"] > 0).sum()), int(history["n_running"].max()),
                         fastest, ok, reading(ok))


@dataclass(frozen=True)
class ControlClaim:
    """3e, "a feedback controller moves the limit": the default muscle with and without the
    stride-to-stride controller of STIM0 (analysis.controlled), on its branch of orbits and
    over the Fig. 5(e, f) grid."""

    cells: int                    #: grid cells
    columns: int                  #: leg angles with a controller-stabilised orbit
    n_open: int                   #: cells that run open loop (stable or next to an orbit)
    n_closed: int                 #: ... under the controller (its columns), else open loop
    fastest_open: float           #: fastest stable orbit of the branch, open loop (m/s)
    fastest_open_phi: float       #: its leg angle (deg)
    fastest_closed: float         #: fastest orbit of the branch the controller makes stable
    fastest_closed_phi: float
    fastest_closed_radius: float  #: its closed-loop spectral radius
    fastest_run: float            #: fastest target orbit a controlled run of the grid reaches
    min_touchdown_bw: float       #: smallest touchdown force of the branch's orbits (BW)
    min_peak_bw: float            #: smallest GRF peak of the branch's orbits (BW)
    limits: tuple[float, float]   #: the physiological limits (touchdown, peak BW)
    n_within_limits: int          #: branch orbits within both limits
    gait: tuple[float, float]     #: (v m/s, phi0 deg) of the step study
    steps_open: tuple[float, float]    #: largest step (down, up) survived, m, open loop
    steps_closed: tuple[float, float]  #: ... under the controller
    ok: bool
    verdict: str
    #: the feedback delay (s) and the stance times (s; min, max) of the orbits the controller
    #: credits (stable with it and faster than the open loop's fastest stable one): shorter
    #: than the delay, the reflex never acts on them, the stimulation stays at STIM0
    delay: float = math.nan
    credited: tuple[tuple[float, float], ...] = ()  #: (v m/s, stance s) of each, by speed

    @property
    def credited_stance(self) -> tuple[float, float]:
        t = [s for _, s in self.credited]
        return (min(t), max(t)) if t else (math.nan, math.nan)

    @property
    def reflex_speeds(self) -> tuple[float, float]:
        """(the fastest credited orbit whose stance outlasts the delay: the reflex acts in
        its stance; the slowest whose stance is shorter: it never acts), m/s; NaN: none."""
        acts = [v for v, s in self.credited if s > self.delay]
        never = [v for v, s in self.credited if s <= self.delay]
        return (max(acts) if acts else math.nan, min(never) if never else math.nan)


def judge_control(ds, open_ds, limits: tuple[float, float] = (0.5, 4.0)
                  ) -> ControlClaim | None:
    """From the controlled study's dataset (analysis.controlled.controlled_region, with the
    step study in its attributes) and the open-loop Fig. 5 muscle sweep on the same grid
    (None: not run). The claim holds if the controller runs an orbit faster than the
    open-loop branch's fastest stable one by more than the speed slack."""
    if ds is None:
        return None
    from ..analysis.metrics import is_near_orbit
    from ..section import PERIODIC, RUNNING

    open_runs = periodic(open_ds) | near_orbit(open_ds)
    out, dist = ds["outcome"].values, ds["orbit_distance"].values
    runs = (out == PERIODIC) | is_near_orbit(out == RUNNING, dist)
    closed = np.where(out >= 0, runs, open_runs)
    ro, rc = ds["orbit_radius_open"].values, ds["orbit_radius_closed"].values
    v, phi = ds["orbit_v"].values, ds["orbit_phi0_deg"].values
    td, pk = ds["orbit_touchdown_bw"].values, ds["orbit_peak_bw"].values
    so, sc = ro < 1.0, np.nan_to_num(rc, nan=np.inf) < float(ds.attrs["stable_radius"])
    # the open loop's limit: the fastest stable branch point, or the located bifurcation
    # that ends a stable part of the branch (a flip, a fold) if it is faster
    if "edge_v" in ds and ds.sizes.get("edge", 0):
        ev, eb = ds["edge_v"].values, ds["edge_bounds_stable"].values.astype(bool)
        v = np.concatenate([v, ev[eb]])
        phi = np.concatenate([phi, ds["edge_phi0_deg"].values[eb]])
        so = np.concatenate([so, np.ones(int(eb.sum()), bool)])
        sc = np.concatenate([sc, np.zeros(int(eb.sum()), bool)])
        rc = np.concatenate([rc, np.full(int(eb.sum()), np.nan)])
    io = int(np.argmax(np.where(so, v, -np.inf))) if so.any() else None
    ic = int(np.argmax(np.where(sc, v, -np.inf))) if sc.any() else None
    run_v = ds["target_v"].values[runs & (out >= 0)]
    fastest_run = float(run_v.max()) if run_v.size else math.nan
    f_open = float(v[io]) if io is not None else math.nan
    ok = bool(fastest_run > f_open + VMAX_SLACK)
    a = ds.attrs
    # the orbits that move the limit: stable with the controller, faster than the open loop's
    credited = _credited_stance(ds, sc[:ro.size] & (v[:ro.size] > f_open))
    return ControlClaim(
        int(out.size), int((ds["n_targets"].values > 0).sum()), int(open_runs.sum()),
        int(closed.sum()), f_open, float(phi[io]) if io is not None else math.nan,
        float(v[ic]) if ic is not None else math.nan,
        float(phi[ic]) if ic is not None else math.nan,
        float(rc[ic]) if ic is not None else math.nan, fastest_run,
        float(np.nanmin(td)), float(np.nanmin(pk)), tuple(limits),
        int(((td <= limits[0]) & (pk <= limits[1])).sum()),
        (float(a["gait_v"]), float(a["gait_phi0_deg"])),
        (float(a["step_open_down"]), float(a["step_open_up"])),
        (float(a["step_closed_down"]), float(a["step_closed_up"])), ok, reading(ok),
        *credited)


def _credited_stance(ds, credited: np.ndarray) -> tuple[float, tuple[tuple[float, float], ...]]:
    """(delay s, ((v, stance time s), ...) by speed) of the branch orbits marked
    ``credited``, each stance from one stride of the dataset's own parameter set."""
    from ..maps import make_map

    params = legs.saved_params(ds.attrs)
    times = []
    for i in np.flatnonzero(credited):
        v = float(ds["orbit_v"].values[i])
        phi0 = math.radians(float(ds["orbit_phi0_deg"].values[i]))
        s = make_map(params, phi0, v_scale=v).step(
            v, math.radians(float(ds["orbit_delta_deg"].values[i])))
        times.append((v, float(s.t_stance)))
    return float(getattr(params, "delay", math.nan)), tuple(sorted(times))


@dataclass(frozen=True)
class CurveRow:
    """One passive leg's stable region from its continued boundary curves (analysis.curves)."""

    model: str
    area: float                  #: m/s x deg over the Fig. 5 window, from the curves
    grid_area: float             #: the grid's stable cells x cell area
    points: tuple[int, int]      #: points of the (flip, fold) curves
    stable_inside: int           #: PERIODIC cells inside the region
    n_stable: int                #: PERIODIC cells
    misplaced: int               #: cells inside whose start did not converge (or stable outside)
    beyond_one_step: int         #: ... of them more than one grid step from a curve
    flip: tuple[float, str, float] | None  #: at 5 m/s: (phi0 deg, class, normal-form c)
    fold: float                  #: at 5 m/s: phi0 deg
    mujoco: tuple[tuple[float, float, float], ...]  #: (v, |d phi0| flip, fold; deg) vs MuJoCo
    seconds: float               #: the curves' computing time
    #: the misplaced cells more than one grid step from a curve: (v0, phi0 deg, outcome,
    #: distance in grid steps)
    far: tuple[tuple[float, float, str, float], ...] = ()
    #: the engine comparisons that failed numerically: (v m/s, why), reported as failed items
    engine_failures: tuple[tuple[float, str], ...] = ()


@dataclass(frozen=True)
class BranchEnd:
    """Where a muscle set's branch of stable orbits ends (continuation2d in phi0)."""

    label: str                   #: the parameter set
    fastest: float               #: fastest stable orbit of the branch (m/s): at an end
    type: str                    #: the bifurcation there (flip, fold, neimark_sacker)
    phi0: float                  #: deg
    multipliers: tuple[float, float]  #: |lambda| there
    flip_class: str              #: the class of the flip ending it ("" if not a flip)
    band: tuple[float, float]    #: the stable band's leg angles (deg)
    values: tuple[tuple[str, float], ...] = ()  #: the set's activation parameters


@dataclass(frozen=True)
class BoundaryStudy:
    """Stability boundaries by continuation: the passive legs' curves and the muscle's
    branch ends; claim 2's ratio from the curves."""

    rows: tuple[CurveRow, ...]
    ratio: float                 #: segmented / SLIP area from the curves
    branches: tuple[BranchEnd, ...]
    seconds: float


def judge_boundaries(record: dict | None) -> BoundaryStudy | None:
    """The study's record from :func:`bipedmj.reproduce.run._boundaries`'s results."""
    if record is None:
        return None
    rows = tuple(record["rows"])
    # claim 2's pair, in the plan's order: the segmented leg's area over the SLIP's
    ratio = rows[1].area / rows[0].area if len(rows) >= 2 and rows[0].area > 0 else math.nan
    return BoundaryStudy(rows, ratio, tuple(record["branches"]), float(record["seconds"]))


@dataclass(frozen=True)
class GrfRow:
    """One leg's ground-reaction force over a stance of its stable gait (analysis.grf)."""

    model: str
    v: float                     #: m/s, its gait's touchdown speed
    phi0: float                  #: deg
    touchdown_bw: float          #: the vertical GRF's jump at touchdown (body weights)
    peak_bw: float               #: its peak
    t_peak: float                #: when (s from touchdown)
    stance_time: float           #: s
    momentum_error: float        #: |impulse - momentum change| / (m v), the vector's norm


@dataclass(frozen=True)
class GrfStudy:
    rows: tuple[GrfRow, ...]
    human_peak_bw: float         #: the human running reference peak (body weights)
    human_speed: float           #: at this speed (m/s)


def judge_grf(rows: list | None, human: tuple[float, float]) -> GrfStudy | None:
    """The GRF rows (run._grf_study), beside the human running peak (BW, m/s)."""
    return None if rows is None else GrfStudy(tuple(rows), *human)


@dataclass(frozen=True)
class NuRow:
    """One exponent: stable area and 5 m/s band by the reference and by MuJoCo (nan: not run)."""

    nu: float
    stiffness: float             #: N/m
    area: float                  #: m/s x deg
    band: float                  #: deg
    area_mujoco: float
    band_mujoco: float


@dataclass(frozen=True)
class AreaBand:
    area: float                  #: stable area (m/s x deg)
    band: float                  #: band at 5 m/s (deg)


@dataclass(frozen=True)
class NuStudy:
    """Beyond the paper: the non-linear spring of eq. (4), f = (1 - rho)^nu."""

    rows: tuple[NuRow, ...]         #: per exponent
    segmented: AreaBand             #: the segmented leg's, on the same grids
    best_area: float                #: the exponent with the largest stable area
    best_band: float                #: ... with the widest band at 5 m/s
    engines_agree: bool | None      #: MuJoCo's areas and bands equal the reference's
    verdict: str = MEASURED         #: no criterion: measured only


def judge_nu(runs: dict, bands: dict, seg, seg_band) -> NuStudy:
    """``runs``/``bands``: nu -> (reference dataset, MuJoCo dataset or None)."""
    rows = []
    for nu in sorted(runs):
        ref, mj = runs[nu]
        bref, bmj = bands[nu]
        k = float(ref.attrs["param_stiffness"])
        rows.append(NuRow(nu, k, stable_area(ref), band(bref, 5.0)["width"],
                          stable_area(mj) if mj is not None else math.nan,
                          band(bmj, 5.0)["width"] if bmj is not None else math.nan))
    agree = None
    if all(math.isfinite(r.area_mujoco) for r in rows):
        agree = all(r.area == r.area_mujoco and r.band == r.band_mujoco for r in rows)
    return NuStudy(tuple(rows), AreaBand(stable_area(seg), band(seg_band, 5.0)["width"]),
                   max(rows, key=lambda r: r.area).nu, max(rows, key=lambda r: r.band).nu, agree)


@dataclass(frozen=True)
class RobustnessRow:
    model: str
    engine: str
    kind: str                    #: step or obstacle
    orbit_v: float               #: m/s
    orbit_delta: float           #: deg
    step_down: float             #: largest step down survived (m)
    step_up: float               #: largest step up survived (m)


@dataclass(frozen=True)
class Gait:
    v0: float                    #: m/s
    phi0: float                  #: deg


@dataclass(frozen=True)
class Basin:
    size: float
    units: str
    max_abs_multiplier: float    #: of the orbit
    bound: bool = False          #: the basin reaches the scan's window: size a lower bound


@dataclass(frozen=True)
class GridRobustness:
    """A passive leg over the coarse grid: medians over its stable points."""

    n_stable: int
    step_down: float             #: m
    step_up: float               #: m
    basin: float                 #: deg


@dataclass(frozen=True)
class RobustnessStudy:
    """Beyond the paper (its future work): steps, obstacles and basins of the three legs."""

    rows: tuple[RobustnessRow, ...]
    gaits: dict[str, Gait]               #: model -> gait
    basins: dict[str, Basin]             #: model -> its basin
    grid: dict[str, GridRobustness]      #: passive leg -> its grid
    engines_agree: bool | None           #: both engines within 1 mm wherever both ran

    def get(self, model: str, engine: str, kind: str) -> RobustnessRow | None:
        for r in self.rows:
            if (r.model, r.engine, r.kind) == (model, engine, kind):
                return r
        return None


def judge_robustness(perturb: dict, grids: dict) -> RobustnessStudy:
    from ..analysis.robustness import RESOLUTION

    rows = tuple(RobustnessRow(m, e, k, r.orbit.v, r.orbit.delta_deg, r.max_step_down,
                               r.max_step_up)
                 for (m, e, k), r in perturb.get("records", {}).items())
    agree = None
    pairs = [(r, o) for r in rows for o in rows if r.model == o.model and r.kind == o.kind
             and r.engine == "reference" and o.engine == "mujoco"]
    if pairs:
        agree = all(abs(r.step_down - o.step_down) <= RESOLUTION
                    and abs(r.step_up - o.step_up) <= RESOLUTION for r, o in pairs)
    basins = {m: Basin(float(ds.attrs["basin_size"]), ds.attrs["basin_units"],
                       float(ds.attrs["orbit_max_abs_multiplier"]),
                       bool(ds.attrs.get("basin_size_is_bound", 0)))
              for m, ds in perturb.get("basins", {}).items()}
    grid = {}
    for m, ds in grids.items():
        st = periodic(ds)

        def med(var, st=st, ds=ds):
            return float(np.nanmedian(ds[var].values[st])) if st.any() else math.nan
        grid[m] = GridRobustness(int(st.sum()), med("max_step_down"), med("max_step_up"),
                                 med("basin_deg"))
    gaits = {m: Gait(float(v0), float(phi)) for m, (v0, phi) in perturb.get("gaits", {}).items()}
    return RobustnessStudy(rows, gaits, basins, grid, agree)


@dataclass(frozen=True)
class MassRow:
    model: str
    areas: tuple[float, ...]     #: stable area per mass
    relative_range: float        #: (max - min) / mean of the areas
    changed: float               #: share of points whose classification changes vs the reference mass


@dataclass(frozen=True)
class MassClaim:
    """Claim 4: variations of the body mass have no particular impact."""

    masses: tuple[float, ...]
    rows: tuple[MassRow, ...]
    ok: bool
    verdict: str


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
        rows.append(MassRow(m, tuple(float(a) for a in areas), rr, changed))
    return MassClaim(masses, tuple(rows), ok, reading(ok))


#: claim 5: fixed points per leg whose symmetry is measured (one stride each); a scan with more
#: distinct fixed points is cut to those at the grid speed nearest SYMMETRY_V0, then thinned
#: evenly to this many
SYMMETRY_SAMPLE = 50
#: claim 5: the grid speed of a cut sample (m/s)
SYMMETRY_V0 = 5.0


@dataclass(frozen=True)
class SymmetryClass:
    """Fixed points of one class (stable or not, symmetric or not)."""

    n: int
    max_residual: float          #: largest of their max |residual| (nan: none)


@dataclass(frozen=True)
class SymmetryRow:
    """One leg's sample of fixed points and their touchdown/lift-off symmetry."""

    model: str
    n: int                       #: fixed points measured
    n_scan: int                  #: distinct fixed points in the scan
    speed: float | None          #: the grid speed the sample was cut to (None: all of them)
    phi0: Range                  #: leg angles of the sample (deg)
    tol: float                   #: the symmetry verdict's tolerance on the max |residual|
    stable_symmetric: SymmetryClass
    stable_asymmetric: SymmetryClass
    unstable_symmetric: SymmetryClass
    unstable_asymmetric: SymmetryClass
    unmeasured: int              #: strides that never lifted off (not counted above)


@dataclass(frozen=True)
class SymmetryClaim:
    """Claim 5: symmetry between touchdown and lift-off is the sufficient condition for
    stable period-1 orbits (paper, Sect. 3, without proof)."""

    rows: tuple[SymmetryRow, ...]
    sufficient: bool             #: no symmetric fixed point is unstable
    necessary: bool              #: no stable fixed point is asymmetric
    verdict: str                 #: NOT DECIDED without any symmetric fixed point

    @property
    def n_symmetric(self) -> int:
        return sum(r.stable_symmetric.n + r.unstable_symmetric.n for r in self.rows)


@dataclass(frozen=True)
class _Candidate:
    v0: float                    #: grid speed (m/s)
    phi0: float                  #: deg
    v: float                     #: m/s
    delta: float                 #: deg
    stable: bool


def symmetry_sample(fpd) -> tuple[list[_Candidate], int, float | None]:
    """The fixed points of a scan whose symmetry claim 5 measures: (sample, distinct fixed
    points in the scan, the grid speed the sample was cut to or None). Distinct: a fixed
    point found from several grid points of one leg angle counts once."""
    v, d, st = fpd.fp_v.values, fpd.fp_delta_deg.values, fpd.fp_stable.values
    seen, cands = set(), []
    for i, j, q in np.argwhere(np.isfinite(v) & np.isfinite(d) & np.isin(st, (0, 1))):
        key = (int(j), round(float(v[i, j, q]), 6), round(float(d[i, j, q]), 6))
        if key not in seen:
            seen.add(key)
            cands.append(_Candidate(float(fpd.v0.values[i]), float(fpd.phi0_deg.values[j]),
                                    float(v[i, j, q]), float(d[i, j, q]), bool(st[i, j, q] == 1)))
    n_scan, speed = len(cands), None
    if n_scan > SYMMETRY_SAMPLE:
        grid = fpd.v0.values
        speed = float(grid[int(np.argmin(np.abs(grid - SYMMETRY_V0)))])
        cands = [c for c in cands if c.v0 == speed]
        if len(cands) > SYMMETRY_SAMPLE:
            keep = np.unique(np.round(np.linspace(0, len(cands) - 1, SYMMETRY_SAMPLE)).astype(int))
            cands = [cands[k] for k in keep]
    return cands, n_scan, speed


def _symmetry_class(residuals: list[float]) -> SymmetryClass:
    return SymmetryClass(len(residuals), max(residuals) if residuals else math.nan)


def judge_symmetry(scans: dict, measure=None) -> SymmetryClaim:
    """``scans``: leg -> (its parameters, its fixed-point scan). ``measure(params, phi0, v,
    delta)`` (radians, m/s) gives a fixed point's symmetry record (default
    :func:`bipedmj.analysis.symmetry.orbit_symmetry`, one stride)."""
    from ..errors import InputError

    if measure is None:
        from ..analysis.symmetry import orbit_symmetry as measure
    rows = []
    for m, (params, fpd) in scans.items():
        sample, n_scan, speed = symmetry_sample(fpd)
        classes = {(s, y): [] for s in (True, False) for y in (True, False)}
        tol, unmeasured = math.nan, 0
        for c in sample:
            try:
                r = measure(params, math.radians(c.phi0), c.v, math.radians(c.delta))
            except InputError:  # the stride never lifted off: no stance to compare
                unmeasured += 1
                continue
            tol = r.tol
            classes[(c.stable, bool(r.symmetric))].append(float(r.max_residual))
        phis = [c.phi0 for c in sample]
        rows.append(SymmetryRow(
            m, len(sample) - unmeasured, n_scan, speed,
            Range(min(phis), max(phis)) if phis else Range(math.nan, math.nan), tol,
            *(_symmetry_class(classes[k]) for k in ((True, True), (True, False),
                                                    (False, True), (False, False))),
            unmeasured))
    sufficient = all(r.unstable_symmetric.n == 0 for r in rows)
    necessary = all(r.stable_asymmetric.n == 0 for r in rows)
    claim = SymmetryClaim(tuple(rows), sufficient, necessary, NOT_DECIDED)
    if claim.n_symmetric == 0:
        return claim
    return SymmetryClaim(claim.rows, sufficient, necessary, reading(sufficient))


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
class EngineRow:
    model: str
    points: int
    same: int                    #: points with the same outcome
    max_dv: float                #: max |dv| where both are stable (m/s)
    max_ddelta: float            #: max |d delta| there (deg)


@dataclass(frozen=True)
class Ending:
    outcome: str
    reason: str


@dataclass(frozen=True)
class Disagreement:
    model: str
    v0: float                    #: m/s
    phi0: float                  #: deg
    reference: Ending
    engine: Ending


@dataclass(frozen=True)
class EngineWall:
    model: str
    reference: float             #: wall time (s)
    engine: float                #: s


@dataclass(frozen=True)
class EngineComparison:
    """Fig. 5 computed by both engines on one grid: outcomes, steady states, disagreements."""

    rows: tuple[EngineRow, ...]
    disagreements: tuple[Disagreement, ...]
    wall: tuple[EngineWall, ...]
    ok: bool
    verdict: str                 #: AGREES or DISAGREES

    @property
    def points(self) -> int:
        return sum(r.points for r in self.rows)

    @property
    def share(self) -> float:
        n = self.points
        return sum(r.same for r in self.rows) / n if n else math.nan


def judge_engines(pairs: dict) -> EngineComparison:
    """``pairs``: model -> (reference dataset, MuJoCo dataset) on the same grid."""
    from ..analysis.metrics import outcome_names

    rows, dis, wall = [], [], []
    for m, (ref, eng) in pairs.items():
        same = ref["outcome"].values == eng["outcome"].values
        both = periodic(ref) & periodic(eng)
        dv = np.abs(ref.v_td.values - eng.v_td.values)[both]
        dd = np.abs(ref.delta_td_deg.values - eng.delta_td_deg.values)[both]
        rows.append(EngineRow(m, int(same.size), int(same.sum()),
                              float(dv.max()) if dv.size else math.nan,
                              float(dd.max()) if dd.size else math.nan))
        on, rn = outcome_names(ref), _reason_names(ref)
        for i, j in np.argwhere(~same):
            dis.append(Disagreement(
                m, float(ref.v0[i]), float(ref.phi0_deg[j]),
                Ending(on[int(ref.outcome[i, j])], rn.get(int(ref.reason[i, j]), "")),
                Ending(on[int(eng.outcome[i, j])], rn.get(int(eng.reason[i, j]), ""))))
        wall.append(EngineWall(m, float(ref.attrs.get("wall_time_s", math.nan)),
                               float(eng.attrs.get("wall_time_s", math.nan))))
    n = sum(r.points for r in rows)
    ok = n > 0 and sum(r.same for r in rows) / n >= ENGINE_AGREEMENT and all(
        r.same / r.points >= ENGINE_AGREEMENT for r in rows)
    return EngineComparison(tuple(rows), tuple(dis), tuple(wall), ok,
                            AGREES if ok else DISAGREES)


def _reason_names(ds) -> dict[int, str]:

    return {int(k): v for k, v in json.loads(ds.attrs.get("reason_names", "{}")).items()}
