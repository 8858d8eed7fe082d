"""The reproduction report's writer: verdict records (:mod:`.claims`) -> REPRODUCTION.md.

Formatting only: every number and every verdict comes from a record, every record from the
saved datasets. The summary table at the top has one row per claim; :func:`summary_rows`
gives those rows to the command line too.
"""

from __future__ import annotations

import math
import os
import platform
from dataclasses import dataclass
from typing import NamedTuple

from .. import __version__
from ..convergence import NEAR_ORBIT
from .claims import (
    ENGINE_AGREEMENT,
    LIT,
    MASS_IMPACT_TOL,
    MEASURED,
    MUSCLE_BAND_DEG,
    NOT_DECIDED,
    SLOW_SPEED,
    SYMMETRY_SAMPLE,
    VMAX_SLACK,
    ActivationClaim,
    AreaClaim,
    BandClaim,
    BoundaryStudy,
    ControlClaim,
    EnergyClaim,
    EngineComparison,
    Fig5Summary,
    Gait,
    GrfStudy,
    LimitedSearch,
    MassClaim,
    MultiplierSummary,
    MuscleClaim,
    NuStudy,
    RobustnessStudy,
    SymmetryClaim,
    TuningClaim,
    verdict_of,
)
from .plan import EXACT_FV, MODELS_3, Plan


@dataclass(frozen=True)
class Knee:
    """The default segmented leg's knee."""

    stiffness: float             #: c (N m/rad)
    rest_angle: float            #: psi0 (deg)
    segment_length: float        #: s (m)


class StudyRun(NamedTuple):
    """One line of the run log: a study's sweep (or another step) and what it took."""

    name: str                    #: a study's name, "tune-..." or a description with a space
    points: int                  #: grid points or evaluations
    wall: float                  #: s
    reused: bool                 #: its dataset was reused from an earlier run


class SummaryRow(NamedTuple):
    """One row of the summary table (unpacked as a tuple by the command line)."""

    claim: str
    measured: str
    verdict: str


@dataclass(frozen=True)
class Findings:
    """Every record the report is written from."""

    plan: Plan
    fig5: Fig5Summary
    energy: EnergyClaim
    area: AreaClaim
    multipliers: MultiplierSummary
    muscle: MuscleClaim
    band: BandClaim
    activation: ActivationClaim | None  #: None: not run (quick)
    tuning: TuningClaim | None          #: None: not run (quick)
    limited_tuning: LimitedSearch | None  #: 3d under physiological limits; None: not run
    control: ControlClaim | None        #: 3e; None: not run (quick)
    boundaries: BoundaryStudy | None    #: stability boundaries by continuation
    grf: GrfStudy | None                #: ground-reaction forces at the legs' gaits
    mass: MassClaim
    symmetry: SymmetryClaim
    nu: NuStudy
    robustness: RobustnessStudy
    engines: EngineComparison
    knee: Knee
    slip_stiffness: float             #: N/m


def fmt(x, spec: str = ".3g") -> str:
    return "n/a" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, spec)


def tuned(verdict: str) -> str:
    """A verdict on the tuned default muscle, labelled so (a study not run stays unlabelled)."""
    return verdict if verdict == NOT_DECIDED else verdict + " (tuned)"


def summary_rows(f: Findings) -> list[SummaryRow]:
    """(claim, measured, verdict) for every claim, in the report's order."""
    e, a, m, b, act, ms = f.energy, f.area, f.muscle, f.band, f.activation, f.mass
    slip5, seg5 = a.bands[("slip", 5.0)], a.bands[("segmented", 5.0)]
    rows = [
        SummaryRow("1. conservative models: v_TD = v0 where stable",
                   f"max relative deviation {fmt(e.deviation, '.1e')} ("
                   + " + ".join(str(r.n_stable) for r in e.rows) + " stable points)",
                   e.verdict),
        SummaryRow("2. segmented leg enlarges the stable area >= 2x",
                   f"ratio {fmt(a.ratio)} for the default knee; "
                   f"{fmt(a.best.ratio if a.best else math.nan)} at best in the sensitivity "
                   f"study; band at 5 m/s {seg5.width:.3g} vs {slip5.width:.3g} deg",
                   a.verdict + " (default knee)"),
        SummaryRow("3. muscle: slow starts accelerated, no stable solutions above ~7.5 m/s",
                   f"{m.n_stable} stable points, {m.n_near} next to an orbit; fastest "
                   f"{fmt(m.vmax)} / {fmt(m.vmax_near)} m/s; {m.slow_accelerated} slow starts "
                   "accelerated", m.verdict),
        SummaryRow("3b. the same, resolving the muscle's band of leg angles",
                   f"{b.n_periodic} stable + {b.n_near} next to an orbit at phi0 "
                   f"{fmt(b.band_phi.lo, '.3g')}-{fmt(b.band_phi.hi, '.3g')} deg, fastest "
                   f"{fmt(b.vmax)} m/s, {b.n_accelerated} slow starts accelerated",
                   tuned(b.verdict)),
        SummaryRow("3c. the speed limit does not move with (STIM0, a)",
                   "not run (quick)" if act is None else
                   f"fastest stable orbit over {len(act.sets)} sets {fmt(act.vmax)} m/s"
                   + (" (continuation)" if act.source == "continuation" else ""),
                   tuned(verdict_of(act))),
    ]
    rows.extend(_rows_3de(f))
    ranges = ", ".join(f"{r.model} {r.relative_range * 100:.0f} %" for r in ms.rows
                       if math.isfinite(r.relative_range))
    rows.append(SummaryRow("4. body mass has no particular impact",
                           f"stable area varies over {ms.masses[0]:g}-{ms.masses[-1]:g} kg by "
                           f"{ranges or 'n/a'}", ms.verdict))
    sy = f.symmetry
    rows.append(SummaryRow("5. symmetry between touchdown and lift-off is the sufficient "
                           "condition for stable period-1 orbits",
                           ("unstable of the symmetric fixed points: " + ", ".join(
                               f"{r.model} {r.unstable_symmetric.n}/"
                               f"{r.stable_symmetric.n + r.unstable_symmetric.n}"
                               for r in sy.rows) + "; asymmetric of the stable: " + ", ".join(
                               f"{r.model} {r.stable_asymmetric.n}/"
                               f"{r.stable_symmetric.n + r.stable_asymmetric.n}"
                               for r in sy.rows)) if sy.rows else "no fixed-point scans",
                           sy.verdict))
    return rows + _rows_beyond(f)


def boundary_row(bd: BoundaryStudy) -> SummaryRow:
    """The summary row of the stability boundaries by continuation."""
    return SummaryRow(
        "Beyond the paper: stability boundaries by continuation",
        "stable areas from the fold and flip curves " + ", ".join(
            f"{r.model} {r.area:.4g}" for r in bd.rows) + f" m/s x deg (ratio "
        f"{fmt(bd.ratio, '.4g')}); " + "; ".join(
            f"muscle {e.label}: stable to {e.fastest:.4f} m/s, ended by a "
            f"{(e.flip_class + ' ') if e.flip_class else ''}{e.type} at {e.phi0:.4f} deg"
            for e in bd.branches), MEASURED)


def _rows_beyond(f: Findings) -> list[SummaryRow]:
    """The summary rows of the studies beyond the paper."""
    rows = [] if f.boundaries is None else [boundary_row(f.boundaries)]
    n = f.nu
    rows.append(SummaryRow("Beyond the paper: the spring exponent nu of eq. (4)",
                           f"largest stable area at nu = {n.best_area:g}, widest 5 m/s band at "
                           f"nu = {n.best_band:g} (same force at 10 % compression)", n.verdict))
    en = f.engines
    rows.append(SummaryRow("Beyond the paper: Fig. 5 in MuJoCo equals the reference's",
                           f"{100 * en.share:.2f} % of {en.points} points with the same "
                           f"outcome; max |d delta| {fmt(max(r.max_ddelta for r in en.rows), '.1e')}"
                           " deg at the points both call stable", en.verdict))
    return rows


def _rows_3de(f: Findings) -> list[SummaryRow]:
    """The summary rows of 3d (unconstrained and under the physiological limits) and 3e."""
    t = f.tuning
    rows = [SummaryRow("3d. no activation within physiological bounds runs stably above "
                       "~7.5 m/s (global search)",
                       "not run (quick)" if t is None else
                       f"fastest stable orbit {fmt(t.fastest)} m/s over {t.evaluations} sets"
                       if t.source == "search" else
                       f"fastest stable orbit {fmt(t.fastest)} m/s on the branch of the "
                       "fastest set a search found (continuation)",
                       tuned(verdict_of(t)))]
    lt = f.limited_tuning
    rows.append(SummaryRow("3d. the same under physiological limits (leg force at touchdown, "
                           "GRF peak)",
                           "not run (quick)" if lt is None else
                           f"<= {lt.touchdown_bw:g} BW at touchdown, <= {lt.peak_bw:g} BW peak: "
                           + (f"fastest stable orbit {fmt(lt.fastest)} m/s" if lt.n_with_stable
                              else "no stable orbit") + f" over {lt.evaluations} sets",
                           verdict_of(lt)))
    c = f.control
    rows.append(SummaryRow("3e. a feedback controller (the paper's last sentence) moves the "
                           "limit",
                           "not run (quick)" if c is None else
                           f"fastest stable orbit {fmt(c.fastest_open)} m/s open loop, "
                           f"{fmt(c.fastest_run)} m/s under the controller; cells that run "
                           f"{c.n_open} -> {c.n_closed} of {c.cells}; within the physiological "
                           f"limits: {c.n_within_limits} orbits",
                           tuned(verdict_of(c))))
    return rows


def write(f: Findings, figs: dict, log: list, wall: float, *, workers, scheduler) -> str:
    """The whole report as markdown."""
    L: list[str] = []
    w = L.append
    _header(w, f, figs, wall, workers, scheduler, log)
    w("## Summary\n")
    w("| claim (paper, Sect. 3) | measured | verdict |")
    w("|---|---|---|")
    for claim, measured, v in summary_rows(f):
        w(f"| {claim} | {measured} | **{v}** |")
    w("")
    _fig5(w, f, figs)
    _energy(w, f.energy)
    _area(w, f, figs)
    _multipliers(w, f.multipliers, figs)
    _muscle(w, f)
    _band(w, f.band, f.plan, figs)
    if f.activation is not None:
        _activation(w, f.activation)
    else:
        w("### 3c. Does the speed limit move with the activation parameters?\n")
        w(f"**{verdict_of(f.activation)}** in a quick run: the fixed-point scans over "
          "activation sets run in the full reproduction only.\n")
    _tuning(w, f.tuning, f.plan, figs)
    _grf(w, f.grf, figs)
    _limited_tuning(w, f.limited_tuning)
    _control(w, f.control)
    _mass(w, f.mass, figs)
    _symmetry(w, f.symmetry)
    _nu(w, f.nu, figs)
    _robustness(w, f.robustness, figs, f.plan)
    _boundaries(w, f.boundaries, figs)
    _engines(w, f, figs)
    _closing(w, figs, log)
    return "\n".join(L)


def _header(w, f: Findings, figs, wall, workers, scheduler, log) -> None:
    plan = f.plan
    mode = "quick" if plan.quick else "full"
    n_workers = workers or os.cpu_count()
    sweeps = [r for r in log if " " not in r.name and not r.name.startswith("tune")]
    w("# Reproduction report: Bauer et al., \"Do Non-linearities Enhance Stability of Bipedal "
      "Locomotion?\"\n")
    flags = (" --quick" if plan.quick else "") + (f" --engine {plan.engine}"
                                                   if plan.engine != "reference" else "")
    w(f"Generated by `bipedmj reproduce{flags}` (bipedmj {__version__}, "
      f"{plan.engine} engine, {mode} run) from the datasets in `data/`; every number below is "
      f"computed from those files. Wall time of this run: **{wall:.1f} s** on "
      f"{n_workers} worker process(es){' via Dask ' + scheduler if scheduler else ''} "
      f"({platform.machine()}, {os.cpu_count()} cores)"
      + (f"; {sum(r.reused for r in sweeps)} of {len(sweeps)} datasets reused from an earlier "
         "run with the same sweep keys (the time each took then is its file's wall_time_s)"
         if any(r.reused for r in sweeps) else "") + ".\n")
    w("Stable = the forward simulation from the touchdown state (v0, delta0 = 0) converged to a "
      "period-1 orbit (outcome PERIODIC, successive touchdowns within 1e-8) inside the time "
      f"span: {plan.time:g} s for the conservative models, {plan.time_muscle:g} s for the muscle "
      f"model. Fig. 5 grids: v0 {plan.v_range[0]:g}-{plan.v_range[1]:g} m/s x phi0 "
      f"{plan.phi_range[0]:g}-{plan.phi_range[1]:g} deg, {plan.n_main} x {plan.n_main} points. "
      "Areas are counted in stable grid cells x cell area (m/s x deg), so they carry a "
      "discretisation error of about one cell row along the boundary.\n")


def _fig5(w, f: Findings, figs) -> None:
    w(f"![Fig. 5]({figs['fig5']})\n")
    w("| model | outcomes on the Fig. 5 grid | stable area (m/s x deg) | slowest stable v0 (m/s) |")
    w("|---|---|---|---|")
    for r in f.fig5.rows:
        w(f"| {r.model} | {r.counts} | {r.area:.3g} | {fmt(r.vmin)} |")
    w("")
    w("RUNNING: survived the whole time span without converging (slowly contracting or "
      "marginal orbits near the border of the stable region, or period-k cycles).\n")


def _energy(w, e) -> None:
    w("## 1. Conservative models: v_TD = v0 where running is stable\n")
    for r in e.rows:
        w(f"- {r.model}: {r.n_stable} stable grid points, max |v_TD - v0| / v0 = "
          f"{fmt(r.deviation, '.2e')}")
    w(f"\n**{e.verdict}**: energy conservation (eq. 16) holds to the integration tolerance "
      "(rtol 1e-10) at every stable point; the stable solutions form the incline "
      "v_TD = v0 of Fig. 5(b), (d). Criterion: max deviation < 1e-6.\n")


def _area(w, f: Findings, figs) -> None:
    a, plan = f.area, f.plan
    c, psi0, s = f.knee.stiffness, f.knee.rest_angle, f.knee.segment_length
    w("## 2. The two-segment leg enlarges the stable area at least by a factor of two\n")
    w(f"Default segmented leg (c = {c:g} N m/rad, psi0 = {psi0:g} deg, s = {s:g} m) against the "
      f"SLIP (k = {f.slip_stiffness:g} N/m) on the Fig. 5 grid: area ratio **{fmt(a.ratio)}** "
      f"({a.area_seg:.3g} / {a.area_slip:.3g}).\n")
    w("The same ratio over narrower speed windows (the SLIP's region runs on past the grid's "
      "top speed, the segmented leg's ends inside it): "
      + "; ".join(f"v0 <= {x.vmax:g} m/s: {fmt(x.ratio)}" for x in a.windows) + ".\n")
    w(f"Sensitivity (coarse {plan.n_coarse} x {plan.n_coarse} grid, same ranges; SLIP area "
      f"{a.sens_area_slip:.3g}):\n")
    w("| knee stiffness c (N m/rad) | rest angle psi0 (deg) | stable area | ratio to SLIP "
      "| slowest stable v0 (m/s) | fastest stable v0 (m/s) |")
    w("|---|---|---|---|---|---|")
    for k in a.sens:
        w(f"| {k.stiffness:g} | {k.rest_angle:g} | {k.area:.3g} | {fmt(k.ratio)} | "
          f"{fmt(k.vmin)} | {fmt(k.vmax)} |")
    w(f"\n![sensitivity]({figs['sensitivity']})\n")
    _bands(w, a)
    slip, seg = a.speed_ranges["slip"], a.speed_ranges["segmented"]
    why = ("" if a.ok else
           " With the default knee (a re-implementation's values; the paper gives none) the "
           f"segmented leg is stable from {fmt(seg.lo)} to {fmt(seg.hi)} m/s on this grid, the "
           f"SLIP from {fmt(slip.lo)} to {fmt(slip.hi)} m/s. ")
    b = a.bands
    w(f"**{a.verdict}** for the default parameters (ratio {fmt(a.ratio)}; criterion >= 2).{why}"
      f"The largest ratio in the sensitivity study is {fmt(a.best.ratio if a.best else math.nan)} "
      + (f"(c = {a.best.stiffness:g} N m/rad, psi0 = {a.best.rest_angle:g} deg). " if a.best
         else ". ")
      + f"At 5 m/s the band of stable leg angles is {fmt(a.band_ratio)} times the SLIP's "
      f"({b[('segmented', 5.0)].width:.3g} vs {b[('slip', 5.0)].width:.3g} deg; Rummel & "
      f"Seyfarth: 2 -> 17 deg), and at 3 m/s the SLIP has {b[('slip', 3.0)].width:.3g} deg, "
      f"the segmented leg {b[('segmented', 3.0)].width:.3g} deg. "
      + ("The segmented leg's band is wider at 5 m/s, so per speed it does enlarge the range of "
         "stable leg angles; " if a.band_ratio > 1 else
         "The segmented leg's band is not wider at 5 m/s; ")
      + "the area ratio over a (v0, phi0) window depends on where each region ends inside the "
      "window and on the knee parameters, which the paper does not report.\n")


def _bands(w, a) -> None:
    w(f"Band of stable leg angles at fixed speed (phi0 resolution "
      f"{a.bands[('slip', 5.0)].dphi:.3g} deg):\n")
    w("| model | v0 (m/s) | stable phi0 width (deg) | range (deg) | pieces | literature |")
    w("|---|---|---|---|---|---|")
    lit = {("slip", 3.0): "none at 3 m/s with k = 20 kN/m (Seyfarth et al. 2002)",
           ("slip", 5.0): f"about {LIT['rs_band_slip_5']:g} deg near 22 deg",
           ("segmented", 3.0): "stable (min. speed 1.5 m/s, Rummel & Seyfarth 2008)",
           ("segmented", 5.0): f"{LIT['rs_band_seg_5']:g} deg (Rummel & Seyfarth 2008)"}
    for (m, v), bb in a.bands.items():
        w(f"| {m} | {v:g} | {bb.width:.3g} | {fmt(bb.lo)}-{fmt(bb.hi)} | "
          f"{bb.pieces} | {lit[(m, v)]} |")
    w("")


def _multipliers(w, mu, figs) -> None:
    w("## Beyond the paper: how stable (Floquet multipliers)\n")
    w(f"![multipliers]({figs['multipliers']})\n")
    w("| model | grid | points with a stable fixed point | smallest max abs(lambda) | median |")
    w("|---|---|---|---|---|")
    for r in mu.rows:
        w(f"| {r.model} | {r.n_v0} x {r.n_phi0} | {r.n_stable} | {fmt(r.lowest)} | "
          f"{fmt(r.median)} |")
    if len(mu.rows) < len(MODELS_3):
        w("\nThe muscle model's 2-D fixed-point search (~5-8 s per grid point) is skipped in the "
          "quick run.")
    for g in mu.agreement:
        w(f"\n{g.model}: forward simulation and fixed-point analysis agree on stable/not stable "
          f"at {g.share * 100:.1f} % of the {g.n} points. Of the others, {g.running} are RUNNING "
          f"(not converged within the time span), {g.failed} fail from delta0 = 0 although a "
          "stable fixed point exists (delta0 = 0 lies outside its basin of attraction) and "
          f"{g.unfound} converge although no stable fixed point was found (probably missed by the "
          "search's delta grid).")
    w("")


def _muscle(w, f: Findings) -> None:
    m, plan = f.muscle, f.plan
    w("## 3. Muscle model: slow starts accelerated, no stable solutions above ~7.5 m/s\n")
    w(f"The default muscle ({_muscle_values()}) on the Fig. 5 grid, {plan.time_muscle:g} s "
      f"runs: {m.counts}.")
    w(f"- stable period-1 orbits: {m.n_stable} points, fastest steady touchdown speed "
      f"{fmt(m.vmax)} m/s; runs that survive next to a periodic orbit (within "
      f"{100 * NEAR_ORBIT:g} % of a fixed point found from their last touchdown, the paper's "
      f"Fig. 5(f)): {m.n_near}, next to orbits of up to {fmt(m.vmax_near)} m/s (paper: no "
      f"stable solutions above ~{LIT['paper_vmax_muscle']:g} m/s)")
    w(f"- slow starts (v0 < {SLOW_SPEED:g} m/s, {m.n_slow} points): {m.slow_survive} survive the "
      f"time span, {m.slow_accelerated} of them end on or next to an orbit faster than they "
      f"started; for comparison the SLIP survives at {m.slip_slow_survive} of its slow-start "
      "points")
    w(f"- longest simulated time: {m.longest_time:.3g} s; most strides: {m.most_strides}")
    if m.fixed_points is not None:
        fp = m.fixed_points
        w(f"- fixed-point search on a {fp.n_v0} x {fp.n_phi0} grid: {fp.n_fixed_points} fixed "
          f"points, {fp.n_stable} stable")
        for r in fp.rows:
            w(f"  - v0 = {r.v0:.3g} m/s, phi0 = {r.phi0:.3g} deg: v = {r.v:.4g} m/s, delta = "
              f"{r.delta:.4g} deg, max abs(lambda) = {r.max_abs_multiplier:.4g}")
    w("\nGeyer et al. 2003's muscle (psi_ref = 110 deg: the CE at 0.62 l_opt at touchdown) with "
      "the activation sets (STIM0, a = G F_max) of its re-implementations, coarse grid:\n")
    w("| preset | stable points | fastest stable v_TD (m/s) | survive the time span "
      "| next to an orbit | outcomes |")
    w("|---|---|---|---|---|---|")
    for r in m.sets:
        w(f"| `{r.name}` | {r.n_stable} | {fmt(r.vmax)} | {r.n_survive} | {r.n_near} | "
          f"{r.counts} |")
    w("")
    if math.isfinite(m.limit):
        head = (f"**{m.verdict}** by continuation: this grid's leg angles lie farther apart "
                "than the band of slow starts is wide, so the speed limit is the default's "
                f"branch of orbits continued to the bifurcation that ends it ({m.limit:.4f} "
                "m/s; Stability boundaries below) and the slow starts are the band sweep's "
                "(3b)")
    elif m.decided:
        head = f"**{m.verdict}** on the Fig. 5 grid"
    else:
        head = (f"**{m.verdict}** on this grid, whose leg angles lie farther apart than the "
                f"band of slow starts is wide (it would read {m.reading})")
    w(f"{head}. Criterion: runs end on or next to a periodic "
      f"orbit, none faster than {LIT['paper_vmax_muscle'] + VMAX_SLACK:g} m/s (\"ca. 7.5 m/s\" "
      f"read as +-{VMAX_SLACK:g} m/s), and some slow start is accelerated onto or next to one. "
      "The slow starts that reach an orbit do so in a band of leg angles about "
      f"{MUSCLE_BAND_DEG:g} deg wide (3b: phi0 6.25-7.5 deg at 2.5 m/s, widening to 6.75 deg at "
      f"5.4 m/s), which the Fig. 5 grid ({m.phi_spacing:.2g} deg apart) samples at one or "
      "two angles at best; 3b resolves it.\n")


def _muscle_values() -> str:
    from ..legs.muscle import MuscleParams

    p = MuscleParams()
    return (f"STIM0 {p.stim0:.3g}, a {p.feedback_gain:.3g}, T {1e3 * p.activation_time:.3g} ms, "
            f"delay {1e3 * p.delay:.3g} ms, CE at {p.ce_touchdown_length:.3g} l_opt at "
            f"touchdown, psi_ref {math.degrees(p.reference_knee_angle):.2f} deg")


def _band(w, b, plan, figs) -> None:
    w("### 3b. The default muscle's band of stable leg angles\n")
    w(f"At touchdown the default muscle's CE rests at {b.ce_length:.3g} l_opt (f_l = "
      f"{b.fl:.3g}): on the plateau of its force-length curve, where \"primarily the "
      "nonlinearity of the force-strain-rate dependency has an effect\" (paper, Sect. 2.3). "
      "Geyer et al.'s hopping geometry puts it at 0.62 l_opt (f_l 0.08): silent at touchdown.\n")
    if "muscle-band" in figs:
        w(f"![the muscle's band]({figs['muscle-band']})\n")
    g = b.grid
    w(f"Forward simulation, v0 {g.v0_lo:g}-{g.v0_hi:g} m/s x phi0 {g.phi0_lo:g}-{g.phi0_hi:g} "
      f"deg ({g.n_v0} x {g.n_phi0}), {plan.time_muscle:g} s: {b.counts}.")
    w(f"- {b.n_periodic} runs converge to a stable orbit, {b.n_near} more end next to one; "
      f"together at phi0 {fmt(b.band_phi.lo, '.4g')}-{fmt(b.band_phi.hi, '.4g')} deg, on orbits "
      f"of up to {fmt(b.vmax)} m/s")
    w(f"- {b.n_accelerated} slow starts (v0 < {SLOW_SPEED:g} m/s) are accelerated onto or next "
      f"to an orbit; {b.n_survive - b.n_periodic - b.n_near} other runs survive the span away "
      "from any orbit (slow drifts along a nearly neutral direction of the map)")
    if b.exact_fv is None:
        w(f"- with the exact force-velocity inverse (fv_regularization {EXACT_FV:g}): run in "
          "the full reproduction only")
    else:
        w(f"- with the exact force-velocity inverse (fv_regularization {EXACT_FV:g}: the CE "
          f"never reaches the tangent continuation): {b.exact_fv.counts}; "
          f"{b.exact_fv.n_on_or_near} on or next to an orbit, fastest {fmt(b.exact_fv.vmax)} "
          f"m/s; {b.exact_fv.n_differ} points end differently")
    if not b.phi_fp:
        w("\nThe fixed-point scan along the band runs in the full reproduction only.\n")
    else:
        w(f"\nFixed points of the 2-D map (speeds {b.v_search.lo:g}-{b.v_search.hi:g} m/s) at "
          f"{len(b.phi_fp)} leg angles {min(b.phi_fp):g}-{max(b.phi_fp):g} deg: "
          f"{b.n_fixed_points} fixed points, {len(b.orbits)} stable"
          + (":\n" if b.orbits else ".\n"))
    if b.orbits:
        w("| phi0 (deg) | v* (m/s) | delta* (deg) | max abs(lambda) |")
        w("|---|---|---|---|")
        for o in b.orbits:
            w(f"| {o.phi0:.4g} | {o.v:.4g} | {o.delta:.4g} | {o.max_abs_multiplier:.4f} |")
        w("")
    w(f"**{tuned(b.verdict)}** (with the tuned default): "
      + (f"{b.n_periodic + b.n_near} runs end on or next to a periodic orbit, the fastest at "
         f"{fmt(b.vmax)} m/s (paper: none above ~{LIT['paper_vmax_muscle']:g} m/s), and "
         f"{b.n_accelerated} slow starts are accelerated to one. " if b.n_periodic + b.n_near
         else "no run ends on or next to a periodic orbit. ")
      + "Same criterion as above.\n")


def _activation(w, a) -> None:
    from ..reproduce.plan import ORBIT_FP_GRID

    n_v, n_d = ORBIT_FP_GRID
    w("### 3c. Does the speed limit move with the activation parameters?\n")
    if a.source == "continuation":
        _activation_continued(w, a)
        return
    w(f"Stable fixed points of "
      f"the default muscle with {len(a.sets)} (STIM0, a) sets around its own at leg angles "
      f"{min(a.phi):g}-{max(a.phi):g} deg ({len(a.phi)} values; search over speeds "
      f"{a.v_search.lo:g}-{a.v_search.hi:g} m/s on a {n_v} x {n_d} grid):\n")
    w("| STIM0 | a | leg angles with a stable orbit | phi0 range (deg) | stable speeds (m/s) "
      "| max abs(lambda) |")
    w("|---|---|---|---|---|---|")
    for s in a.sets:
        if s.orbits:
            ph = [o.phi0 for o in s.orbits]
            vs = [o.v for o in s.orbits]
            lam = [o.max_abs_multiplier for o in s.orbits]
            w(f"| {s.stim0:.3g} | {s.feedback_gain:.3g} | {len(set(ph))} | "
              f"{min(ph):.3g}-{max(ph):.3g} | {min(vs):.3g}-{max(vs):.3g} | "
              f"{min(lam):.3f}-{max(lam):.3f} |")
        else:
            w(f"| {s.stim0:.3g} | {s.feedback_gain:.3g} | 0 | n/a | n/a | n/a |")
    w("")
    fastest = a.fastest
    w(f"**{tuned(a.verdict)}**: {len(fastest)} of {len(a.sets)} sets run stably "
      f"somewhere; across all of them the fastest stable orbit runs at {fmt(a.vmax)} m/s "
      f"(paper: the ~{LIT['paper_vmax_muscle']:g} m/s limit did not move with the activation "
      f"parameters; criterion: none faster than {LIT['paper_vmax_muscle'] + VMAX_SLACK:g} m/s).\n")


def _activation_continued(w, a) -> None:
    from .branches import ACT_WINDOW

    w(f"By continuation (the fixed-point scans run in the full reproduction only): each of "
      f"the {len(a.sets)} (STIM0, a) sets around the default's, its branch of fixed points "
      f"through the one next to the default's gait continued in phi0 over "
      f"{ACT_WINDOW[0]:g}-{ACT_WINDOW[1]:g} deg (the scans' leg angles), to where its stable "
      "part ends: the fastest bifurcation bounding it, or the branch's speed maximum inside "
      "it where that is faster (Stability boundaries below for the method).\n")
    w("| STIM0 | a | stable band (deg) | fastest stable orbit (m/s) | there | at phi0 (deg) "
      "| abs(lambda) there |")
    w("|---|---|---|---|---|---|---|")
    for s in a.sets:
        e = s.end
        if e is None:
            w(f"| {s.stim0:.3g} | {s.feedback_gain:.3g} | none on the branch | n/a | n/a | "
              "n/a | n/a |")
            continue
        w(f"| {s.stim0:.3g} | {s.feedback_gain:.3g} | {e.band[0]:.3f}-{e.band[1]:.3f} | "
          f"{e.fastest:.4f} | {e.type} | {e.phi0:.4f} | "
          + ", ".join(f"{m:.4f}" for m in e.multipliers) + " |")
    w("")
    w(f"**{tuned(a.verdict)}**: {len(a.fastest)} of {len(a.sets)} sets have a stable part on "
      f"their branch; the fastest stable orbit of them all runs at {fmt(a.vmax, '.4f')} m/s "
      f"(paper: the ~{LIT['paper_vmax_muscle']:g} m/s limit did not move with the activation "
      f"parameters; criterion: none faster than {LIT['paper_vmax_muscle'] + VMAX_SLACK:g} "
      "m/s). A set whose stable orbits lie on another branch than the one through the "
      "default's gait is not seen here; the full run's scans look at every leg angle.\n")


def _tuning(w, t, plan, figs) -> None:
    w("### 3d. Can any activation move the limit? A global search\n")
    if t is not None and t.source == "continuation":
        w(f"**{tuned(t.verdict)}** by continuation (the search runs in the full reproduction "
          "only): the fastest set a search found, the preset `vmax` ("
          + ", ".join(f"{k} = {v:.4g}" for k, v in t.fastest_params.items())
          + "), has stable orbits up to **" + fmt(t.fastest, ".4f") + " m/s**, where its "
          f"branch ends (max abs(lambda) there {fmt(t.fastest_lambda, '.4f')}; Stability "
          "boundaries below); criterion: none faster than "
          f"{LIT['paper_vmax_muscle'] + VMAX_SLACK:g} m/s.\n")
        return
    if t is None:
        w(f"**{verdict_of(t)}** in a quick run: the search for the fastest stable orbit (`bipedmj "
          "tune muscle --objective vmax`, differential evolution) runs in the full "
          "reproduction only.\n")
        return
    w(f"`bipedmj tune muscle --objective vmax --budget {plan.tune_budget}`: differential "
      "evolution over STIM0, a, T, the delay and the CE's touchdown operating point, each "
      "within its physiological bounds (README), maximising the touchdown speed of the "
      "fastest stable period-1 orbit on a grid of the Fig. 5 speeds and leg angles 0-25 deg "
      "(0.25 deg apart), 100 s runs: an orbit a run converges to, or a fixed point with "
      "Floquet multipliers inside the unit circle that a surviving run ends next to (the "
      "muscle's multipliers are 0.97-0.995: its stable runs approach for longer than 100 s). "
      f"{t.evaluations} parameter sets evaluated; {t.n_with_stable} of them have a stable "
      "orbit somewhere on the grid.\n")
    if "tuning" in figs:
        w(f"![convergence of the search]({figs['tuning']})\n")
    w("| parameter | bounds | sampled |")
    w("|---|---|---|")
    for c in t.coverage:
        w(f"| {c.name} | {c.lo:g}-{c.hi:g} | {c.sampled_lo:.3g}-{c.sampled_hi:.3g} |")
    w("")
    w(f"Fastest stable orbit found: **{fmt(t.fastest)} m/s** (max abs(lambda) "
      f"{fmt(t.fastest_lambda, '.4f')}), with "
      + ", ".join(f"{k} = {v:.3g}" for k, v in t.fastest_params.items())
      + f"; the fastest orbit a run converged to within the 100 s: "
      f"{fmt(t.fastest_converged)} m/s; the fastest fixed point (stable or not) a survivor "
      f"ended next to: {fmt(t.fastest_near)} m/s.\n")
    w(f"**{tuned(t.verdict)}**: " + (
        f"no parameter set within the bounds runs stably faster than "
        f"{LIT['paper_vmax_muscle'] + VMAX_SLACK:g} m/s" if t.ok else
        f"the search found a stable orbit at {fmt(t.fastest)} m/s, above the paper's limit "
        f"(weakly attracting: max abs(lambda) {fmt(t.fastest_lambda, '.4f')})")
      + " (paper: \"this limit could not be moved to higher velocities by changing the "
      "parameters of the activation model\"). A search covers what it sampled, not every set "
      "within the bounds.\n")


def _grf(w, g, figs) -> None:
    if g is None:
        return
    w("### Ground-reaction forces: what a runner's leg must bear\n")
    w("The ground's force on the massless leg over one stance of each leg's stable gait "
      "(`bipedmj.analysis.grf`, the reference's stance: its steps' Gauss-Legendre nodes), "
      "beside human running: a vertical peak of about "
      f"{g.human_peak_bw:g} BW at {g.human_speed:g} m/s, rising from zero (Cavanagh & "
      "Lafortune 1980). The impulse balances the momentum change, as a vector, to the "
      "last column:\n")
    w("| leg | gait (m/s, phi0 deg) | at touchdown (BW) | peak (BW) | at (ms of) | "
      "abs(impulse - m dv) / (m v) |")
    w("|---|---|---|---|---|---|")
    for r in g.rows:
        w(f"| {r.model} | {r.v:.4g}, {r.phi0:g} | {r.touchdown_bw:.3f} | {r.peak_bw:.3f} | "
          f"{1e3 * r.t_peak:.1f} ({1e3 * r.stance_time:.1f}) | {r.momentum_error:.1e} |")
    w("")
    if "grf" in figs:
        w(f"![ground-reaction forces]({figs['grf']})\n")


def _limited_tuning(w, t) -> None:
    w("### 3d under physiological limits\n")
    if t is None:
        w(f"**{verdict_of(t)}** in a quick run: the constrained search runs in the full "
          "reproduction only.\n")
        return
    w(f"The same search (`bipedmj tune muscle --objective vmax --physiological`) with the leg "
      f"force at the instant of touchdown at most {t.touchdown_bw:g} BW (a runner's vertical "
      "GRF rises from about zero; the default muscle lands with 3.6 BW) and the vertical GRF "
      f"peak of every orbit counted at most {t.peak_bw:g} BW (a third above human running's "
      "~3 BW at 4.5 m/s, Cavanagh & Lafortune 1980). The touchdown limit bounds STIM0 (the "
      f"force is linear in it). {t.evaluations} sets evaluated: {t.n_with_stable} with a "
      f"stable orbit within the limits, {t.n_near} with a survivor next to an orbit, "
      f"{t.n_running_sets} with runs that survived the 100 s without settling (at most "
      f"{t.max_running} of the grid's points).\n")
    w(f"**{t.verdict}**: " + (
        f"no stable orbit at all within the limits, so none faster than "
        f"{LIT['paper_vmax_muscle'] + VMAX_SLACK:g} m/s; the unconstrained answer above rests "
        "on a leg that lands with several body weights" if not t.n_with_stable else
        f"the fastest stable orbit within the limits runs at {fmt(t.fastest)} m/s") + ".\n")


def _control(w, c) -> None:
    w("### 3e. Does a feedback controller move the limit?\n")
    if c is None:
        w(f"**{verdict_of(c)}** in a quick run: the controller's study runs in the full "
          "reproduction only.\n")
        return
    w("The paper closes suggesting the activation be \"adapted during action by a feedback "
      "controller\". Here STIM0 is set at each touchdown by u = u* + K (ln v - ln v*, delta - "
      "delta*), K the discrete LQR gain (Q = I, R = 1) on the touchdown map's linearisation "
      "about an orbit (v*, delta*) of the default set (`bipedmj.analysis.controlled`). Along "
      "the default's branch of orbits, continued in phi0 from its gait, each orbit's "
      "closed-loop multipliers are central differences on the controlled map itself; an "
      "orbit counts as controller-stable below a spectral radius of 0.999. Over the Fig. 5 "
      "muscle grid each start runs under the controller about the controller-stable orbit "
      "at its leg angle nearest its speed (columns without one run open loop), and runs if "
      "it converges or ends next to that orbit.\n")
    w("| | open loop | with the controller |")
    w("|---|---|---|")
    w(f"| fastest stable orbit of the branch (m/s, at phi0 deg) | {fmt(c.fastest_open, '.4g')} "
      f"({fmt(c.fastest_open_phi, '.4g')}) | {fmt(c.fastest_closed, '.4g')} "
      f"({fmt(c.fastest_closed_phi, '.4g')}; spectral radius "
      f"{fmt(c.fastest_closed_radius, '.4f')}) |")
    w(f"| cells of the {c.cells}-cell grid that run | {c.n_open} | {c.n_closed} "
      f"({c.columns} leg angles controlled) |")
    w(f"| fastest orbit a grid run reaches (m/s) | - | {fmt(c.fastest_run, '.4g')} |")
    w(f"| largest step down / up survived at the gait ({fmt(c.gait[0], '.4g')} m/s, "
      f"{c.gait[1]:g} deg; mm) | {_mm(c.steps_open[0])} / {_mm(c.steps_open[1])} | "
      f"{_mm(c.steps_closed[0])} / {_mm(c.steps_closed[1])} |")
    w("")
    w(_reflex(c))
    w(f"Within the physiological limits (<= {c.limits[0]:g} BW at touchdown, <= "
      f"{c.limits[1]:g} BW peak): {c.n_within_limits} of the branch's orbits; every orbit "
      f"lands with at least {c.min_touchdown_bw:.2f} BW and peaks at at least "
      f"{c.min_peak_bw:.2f} BW, so under the limits the controller has no orbit to hold.\n")
    w(f"**{tuned(c.verdict)}** (criterion: a controlled run reaches an orbit more than "
      f"{VMAX_SLACK:g} m/s faster than the fastest open-loop stable one): " + (
        f"the controller holds orbits up to {fmt(c.fastest_run, '.4g')} m/s, against "
        f"{fmt(c.fastest_open, '.4g')} m/s without it" if c.ok else
        f"the fastest controlled orbit reached, {fmt(c.fastest_run, '.4g')} m/s, is not "
        f"faster than the open loop's {fmt(c.fastest_open, '.4g')} m/s by that")
      + "; unconstrained, with the default's landing force.\n")


def _engine_edges(w, bd) -> None:
    """The MuJoCo engine's band edges against the reference's curves, and each comparison
    that failed numerically as a failed item."""
    eng = [(r.model, x) for r in bd.rows for x in r.mujoco]
    if eng:
        w("The MuJoCo engine's band edges (by Newton on its own map from the reference's) against the "
          "reference's curves:\n")
        w("| leg | v0 (m/s) | abs(d phi0) flip (deg) | abs(d phi0) fold (deg) |")
        w("|---|---|---|---|")
        for m, (v, dflip, dfold) in eng:
            w(f"| {m} | {v:g} | {fmt(dflip, '.1e')} | {fmt(dfold, '.1e')} |")
        w("")
    for r in bd.rows:
        for v, why in r.engine_failures:
            w(f"**Failed item:** the {r.model} leg's engine comparison at {v:g} m/s: {why}.\n")


def _reflex(c) -> str:
    """Where the reflex acts on the orbits 3e credits: their stance against the delay."""
    if not c.credited:
        return ("No orbit of the branch faster than the open loop's limit is stable with the "
                "controller.\n")
    lo, hi = (1e3 * t for t in c.credited_stance)
    acts, never = c.reflex_speeds
    head = (f"Where the reflex acts: on the {len(c.credited)} orbits the controller holds "
            f"beyond the open loop's limit ({fmt(c.credited[0][0], '.4g')}-"
            f"{fmt(c.credited[-1][0], '.4g')} m/s) the stance lasts {lo:.1f}-{hi:.1f} ms, "
            f"against the feedback delay of {1e3 * c.delay:.2f} ms. ")
    if math.isnan(never):
        return head + "Every stance outlasts it: the reflex acts late in each.\n"
    tail = ("**On those from {} m/s, the fastest included, the stance is shorter than the "
            "delay: the reflex never acts**, the stimulation stays at the controller's STIM0 "
            "through the stance, and what holds them is the stride-to-stride choice of STIM0, "
            "not the muscle's force feedback").format(fmt(never, '.4g'))
    if not math.isnan(acts):
        tail += f"; on the slower ones (up to {fmt(acts, '.4g')} m/s) it acts late in stance"
    return head + tail + ".\n"


def _boundaries(w, bd, figs) -> None:
    if bd is None:
        return
    w("## Stability boundaries by continuation (beyond the paper)\n")
    w("The grid's edges are a grid step wide; here they are followed exactly "
      "(`bipedmj.analysis.curves`, `continuation`, `continuation2d`, `flips`). For a passive "
      "leg the fold (lambda = +1) and flip (lambda = -1) curves of its stable band are "
      "continued in (v0, phi0) by pseudo-arclength continuation of G = (P(delta) - delta, "
      "lambda - target) = 0 (lambda: the Richardson-extrapolated central difference of the "
      "map; points on the curve to |G| <= 1e-10), each from the band's edge at its widest "
      "grid row to the window's edge and to where the orbit's touchdown turns horizontal "
      "(delta -> 0); the stable area is the polygon between them (shoelace), beside the "
      "grid's count. Each flip is classified by its normal form (c = a^2 + b of x -> -x + a "
      "x^2 + b x^3; c < 0 subcritical) and checked by the period-2 cycle's amplitude and a "
      f"forward run past it. All of it took {bd.seconds:.0f} s.\n")
    w("| leg | stable area, curves (m/s x deg) | grid's stable cells (m/s x deg) | PERIODIC "
      "cells inside the region | cells inside whose start did not converge (> 1 grid step "
      "from a curve) | flip at 5 m/s (deg, class, c) | fold at 5 m/s (deg) | curve points "
      "| s |")
    w("|---|---|---|---|---|---|---|---|---|")
    for r in bd.rows:
        fl = "n/a" if r.flip is None else f"{r.flip[0]:.6f}, {r.flip[1]}, {r.flip[2]:.2f}"
        w(f"| {r.model} | {r.area:.4f} | {r.grid_area:.4g} | {r.stable_inside} of "
          f"{r.n_stable} | {r.misplaced} ({r.beyond_one_step}) | {fl} | {fmt(r.fold, '.6f')} | "
          f"{r.points[0]} + {r.points[1]} | {r.seconds:.1f} |")
    w("")
    w(f"Claim 2's ratio from the curves: **{fmt(bd.ratio, '.4g')}** (the grid's: above). The "
      "cells inside a region whose horizontal-touchdown start fell are starts outside the "
      "stable orbit's basin, not errors of the curves: a stable orbit exists there. Those "
      "more than one grid step from a curve (v0 m/s, phi0 deg: outcome):\n")
    for r in bd.rows:
        cells = "; ".join(f"{v:.4g}, {p:.4g}: {o}" for v, p, o, _ in r.far)
        w(f"- {r.model} ({len(r.far)}): {cells or 'none'}")
    w("")
    _engine_edges(w, bd)
    if bd.branches:
        w("The muscle's stable orbits lie on a branch (its map is 2-D: no region in (v0, phi0), "
          "a curve); continued in phi0, each set's stable part ends at a located "
          "bifurcation, the fastest of which sets its speed limit:\n")
        w("| set | stable band of phi0 (deg) | fastest stable orbit (m/s) | ended by | at phi0 "
          "(deg) | abs(lambda) there |")
        w("|---|---|---|---|---|---|")
        for e in bd.branches:
            w(f"| {e.label} | {e.band[0]:.4f}-{e.band[1]:.4f} | {e.fastest:.6f} | "
              f"{(e.flip_class + ' ') if e.flip_class else ''}{e.type} | {e.phi0:.6f} | "
              + ", ".join(f"{x:.6f}" for x in e.multipliers) + " |")
        w("")
    for key, title in (("fig5-boundaries", "Fig. 5 with the boundaries by continuation"),
                       ("bifurcation", "the bifurcation diagram")):
        if key in figs:
            w(f"![{title}]({figs[key]})\n")


def _mm(h: float) -> str:
    from ..analysis.robustness import at_limit

    return f">= {1e3 * h:.1f} (the scan's limit)" if at_limit(h) else f"{1e3 * h:.1f}"


def _cm(h: float) -> str:
    """A table cell in cm: '>= 50.0 (limit)' where the scan reached its limit (a bound)."""
    from ..analysis.robustness import at_limit

    return f">= {100 * h:.1f} (the scan's limit)" if at_limit(h) else f"{100 * h:.1f}"


def _robustness(w, r, figs, plan) -> None:
    from ..analysis.robustness import MAX_HEIGHT, height_text

    w("## Robustness (the paper's future work)\n")
    w("\"Apart from the stability of the periodic motion the robustness of the models "
      "against single perturbations (i.e. obstacles) should be investigated\" (paper, "
      "Sect. 4). From each leg's stable orbit the ground changes by h before the next "
      "touchdown: for good (a step) or for that one touchdown (an obstacle, or a hole for "
      f"h < 0); the gait survives if it keeps running for {plan.time:g} s. Largest |h| "
      "survived, scanned in 1 cm increments and bisected to 1 mm (`bipedmj robustness`); in "
      "the MuJoCo engine the terrain has the step and touchdown is the foot meeting it. "
      f"Scans stop at {100 * MAX_HEIGHT:g} cm.\n")
    w("| leg | gait (v0, phi0) | engine | kind | orbit v (m/s), delta (deg) | step down (cm) "
      "| step up (cm) |")
    w("|---|---|---|---|---|---|---|")
    for x in r.rows:
        g = r.gaits.get(x.model, Gait(math.nan, math.nan))
        w(f"| {x.model} | {g.v0:.4g} m/s, {g.phi0:.4g} deg | {x.engine} | {x.kind} | "
          f"{x.orbit_v:.4g}, {x.orbit_delta:.4g} | {_cm(x.step_down)} | {_cm(x.step_up)} |")
    w("")
    if r.engines_agree is not None:
        w("Both engines agree to the 1 mm resolution on every step and obstacle. "
           if r.engines_agree else "**The engines differ by more than 1 mm somewhere** "
           "(see the table). ")
    slip, seg, mus = (r.get(m, "reference", "step") for m in ("slip", "segmented", "muscle"))
    if slip and seg:
        w(f"Does the geometric non-linearity that enlarges the stable area also enlarge the "
          f"step a runner survives? At 5 m/s, 22 deg the two-segment leg survives a step down "
          f"of {height_text(seg.step_down)} and up of {height_text(seg.step_up)}, the "
          f"spring-mass leg {height_text(slip.step_down)} and {height_text(slip.step_up)}. A step "
          "up is bounded by the flight "
          "apex above touchdown height (the leg is held at phi0), so it follows the orbit's "
          "touchdown direction delta: the segmented leg's orbit lands steeper.")
    if mus:
        w(f"Does the muscle's ability to add energy help on a step up? Its orbit survives "
          f"{height_text(mus.step_up)} up and {height_text(mus.step_down)} down.")
    w("")
    if "robustness" in figs:
        w(f"![robustness over the grid]({figs['robustness']})\n")
    for m, g in r.grid.items():
        w(f"- {m}, coarse Fig. 5 grid: {g.n_stable} stable points; median step down "
          f"{100 * g.step_down:.1f} cm, step up {100 * g.step_up:.1f} cm, basin {fmt(g.basin)} deg")
    w("\n**Basins of attraction** at the same gaits: the touchdown states from which forward "
      "iteration reaches the orbit (on its energy level for the passive legs: directions "
      "delta; the muscle: speeds 0.5-1.5 v* x directions):\n")
    if "basins" in figs:
        w(f"![basins]({figs['basins']})\n")
    w("| leg | basin size | orbit max abs(lambda) |")
    w("|---|---|---|")
    for m, bs in r.basins.items():
        size = (f">= {bs.size:.3g} {bs.units} (reaches the scan's speed window)" if bs.bound
                else f"{bs.size:.3g} {bs.units}")
        w(f"| {m} | {size} | {bs.max_abs_multiplier:.3g} |")
    w("")


def _nu(w, n, figs) -> None:
    from .plan import NU_MATCH_COMPRESSION

    w("## Beyond the paper: the non-linear spring of eq. (4)\n")
    w("The paper writes the leg law f = (1 - rho)^nu (eq. 4) and studies nu = 1 only. Each "
      f"exponent here gets the stiffness that gives the linear leg's force at "
      f"{100 * NU_MATCH_COMPRESSION:g} % compression (k_nu = k c^(1 - nu)); nu < 1 is "
      "degressive (stiff at touchdown, softening), like the two-segment leg's geometry "
      "(Fig. 3), nu > 1 progressive. Coarse Fig. 5 grid and the band of stable leg angles at "
      "5 m/s:\n")
    if "nu" in figs:
        w(f"![nu]({figs['nu']})\n")
    w("| nu | k (N/m) | stable area (m/s x deg) | band at 5 m/s (deg) | MuJoCo: area | "
      "MuJoCo: band |")
    w("|---|---|---|---|---|---|")
    for r in n.rows:
        w(f"| {r.nu:g} | {r.stiffness:.4g} | {r.area:.3g} | {r.band:.3g} | {fmt(r.area_mujoco)} "
          f"| {fmt(r.band_mujoco)} |")
    w(f"| two-segment leg | | {n.segmented.area:.3g} | {n.segmented.band:.3g} | | |")
    w("")
    trend = ("a degressive spring" if n.best_area < 1 else "a progressive spring"
             if n.best_area > 1 else "the linear spring")
    w(f"The largest stable area belongs to nu = {n.best_area:g} ({trend}), the widest band at "
      f"5 m/s to nu = {n.best_band:g}; the two-segment leg's geometric degressivity gives "
      f"{n.segmented.area:.3g} m/s x deg and {n.segmented.band:.3g} deg on the same grids. "
      + ("The MuJoCo engine gives the same areas and bands. " if n.engines_agree else
         "The MuJoCo engine's areas or bands differ (see the table). "
         if n.engines_agree is False else "The MuJoCo engine runs this study in the full "
         "reproduction only. ") + "\n")


def _mass(w, ms, figs) -> None:
    w("## 4. Body mass has no particular impact\n")
    w(f"Coarse grid, masses {', '.join(f'{m:g}' for m in ms.masses)} kg, all other parameters "
      "fixed (so the dimensionless stiffness kappa changes with 1/m):\n")
    w("| model | stable area per mass | relative range | points whose classification changes "
      "vs 80 kg |")
    w("|---|---|---|---|")
    for r in ms.rows:
        w(f"| {r.model} | {', '.join(f'{x:.3g}' for x in r.areas)} | {fmt(r.relative_range)} | "
          f"{r.changed * 100:.1f} % |")
    w(f"\n![mass]({figs['mass']})\n")
    w(f"**{ms.verdict}** (criterion: the stable area varies by at most "
      f"{MASS_IMPACT_TOL * 100:g} % of its mean over the masses; models without stable points "
      "are not counted). Mass enters the conservative models only through kappa = k r0^2 / "
      "(m v0^2) (for the segmented leg with F_hat = c/s): a heavier runner on the same leg has "
      "a relatively softer leg. The relative range measures how much the size of the stable "
      "region changes, the share of changed points how much it moves. The paper does not say "
      "which parameters it held fixed while varying the mass; with the leg scaled with the "
      "mass (k/m, c/m constant) kappa and the results would not change at all.\n")


def _symmetry_cell(c) -> str:
    return f"{c.n}" + (f" ({fmt(c.max_residual, '.1e')})" if c.n else "")


def _symmetry(w, sy: SymmetryClaim) -> None:
    w("## 5. Symmetry between touchdown and lift-off is the sufficient condition for stable "
      "period-1 orbits\n")
    w("The paper states it without proof (Sect. 3): phi_LO = -phi_TD, rho(phi0) = rho(-phi0), "
      "rho'(phi0) = -rho'(-phi0), phi'(phi0) = phi'(-phi0). Fixed points of the multiplier "
      "maps (stable and unstable by their Floquet multipliers), each leg's distinct ones or, "
      f"with more than {SYMMETRY_SAMPLE}, those at one grid speed (thinned evenly to "
      f"{SYMMETRY_SAMPLE}); one stride from each (`bipedmj.analysis.symmetry.orbit_symmetry`) "
      "gives the four residuals (dimensionless), symmetric if the largest is within the "
      "tolerance. Counts, with the largest residual of each class in brackets:\n")
    w("| leg | fixed points measured | stable, symmetric | stable, asymmetric | unstable, "
      "symmetric | unstable, asymmetric | tolerance |")
    w("|---|---|---|---|---|---|---|")
    for r in sy.rows:
        phis = f"{r.phi0.lo:.3g}" + (f"-{r.phi0.hi:.3g}" if r.phi0.hi > r.phi0.lo else "")
        where = (f"at v0 = {r.speed:g} m/s" if r.speed is not None else "all") + (
            f", phi0 {phis} deg" if r.n else "")
        w(f"| {r.model} | {r.n} of {r.n_scan} ({where}) | {_symmetry_cell(r.stable_symmetric)} "
          f"| {_symmetry_cell(r.stable_asymmetric)} | {_symmetry_cell(r.unstable_symmetric)} | "
          f"{_symmetry_cell(r.unstable_asymmetric)} | {fmt(r.tol, '.0e')} |"
          + (f" ({r.unmeasured} never lifted off)" if r.unmeasured else ""))
    w("")
    counter = [r for r in sy.rows if r.unstable_symmetric.n]
    asym = [r for r in sy.rows if r.stable_asymmetric.n]
    if not sy.n_symmetric:
        text = "no measured fixed point is symmetric, so the data cannot test the claim. "
    elif counter:
        text = ("symmetric fixed points are unstable: " + ", ".join(
            f"{r.unstable_symmetric.n} of the {r.model}'s "
            f"{r.stable_symmetric.n + r.unstable_symmetric.n} symmetric ones (residuals up to "
            f"{fmt(r.unstable_symmetric.max_residual, '.1e')})" for r in counter)
            + ", so symmetry does not make an orbit stable. ")
    else:
        text = f"all {sy.n_symmetric} symmetric fixed points are stable. "
    if asym:
        text += ("Nor is it necessary: stable fixed points are asymmetric, " + ", ".join(
            f"{r.stable_asymmetric.n} of the {r.model}'s "
            f"{r.stable_symmetric.n + r.stable_asymmetric.n} (residuals up to "
            f"{fmt(r.stable_asymmetric.max_residual, '.1e')}, tolerance {fmt(r.tol, '.0e')})"
            for r in asym) + ". ")
    w(f"**{sy.verdict}** (criterion: no symmetric fixed point is unstable): {text}"
      "For a conservative, time-reversible stance (the SLIP, the passive segmented leg) "
      "periodicity alone makes the stance symmetric, stable or not.\n")


def _engines(w, f: Findings, figs) -> None:
    en, plan = f.engines, f.plan
    n = plan.n_engine
    w("## Fig. 5 in MuJoCo\n")
    w(f"The three Fig. 5 grids ({n} x {n}, the same time spans) computed by the MuJoCo engine "
      "(RK4, events re-taken at their root; README: MuJoCo engine) beside the reference "
      f"{'(the grids above)' if n == plan.n_main else 'on the same grid'}. Criterion: at "
      f"least {100 * ENGINE_AGREEMENT:g} % of the points of each model end with the same outcome.\n")
    w(f"![engines]({figs['engines']})\n")
    w("| model | points | same outcome | share | max abs(dv) at stable points (m/s) "
      "| max abs(d delta) (deg) | wall time reference / MuJoCo (s) |")
    w("|---|---|---|---|---|---|---|")
    walls = {x.model: x for x in en.wall}
    for r in en.rows:
        t = walls[r.model]
        w(f"| {r.model} | {r.points} | {r.same} | {100 * r.same / r.points:.2f} % | "
          f"{fmt(r.max_dv, '.1e')} | {fmt(r.max_ddelta, '.1e')} | {fmt(t.reference, '.1f')} / "
          f"{fmt(t.engine, '.1f')} |")
    w("")
    if en.disagreements:
        w("Points with different outcomes (reference -> MuJoCo, with the reasons):\n")
        for d in en.disagreements[:40]:
            w(f"- {d.model} at v0 = {d.v0:.4g} m/s, phi0 = {d.phi0:.4g} deg: "
              f"{d.reference.outcome} ({d.reference.reason}) -> {d.engine.outcome} "
              f"({d.engine.reason})")
        if len(en.disagreements) > 40:
            w(f"- ... and {len(en.disagreements) - 40} more (see the figure)")
        w("")
    else:
        w("No point ends with a different outcome.\n")
    w(f"**{en.verdict}**: {100 * en.share:.2f} % of the points end with "
      "the same outcome in both engines.\n")


def _closing(w, figs, log) -> None:
    w("## Figures\n")
    w(f"- [Fig. 3]({figs['fig3']}): leg force against compression, passive segmented leg and SLIP")
    w(f"- [Fig. 4]({figs['fig4']}): CE force-velocity relation with its asymptotes")
    w(f"- [Fig. 5]({figs['fig5']}), [multipliers]({figs['multipliers']}), "
      f"[sensitivity]({figs['sensitivity']}), [mass]({figs['mass']}), "
      f"[Fig. 5 in both engines]({figs['engines']})")
    extra = {"muscle-band": "the muscle's band of leg angles", "nu": "the spring exponent",
             "robustness": "steps over the grid", "basins": "basins of attraction",
             "tuning": "the search for the fastest stable orbit",
             "grf": "ground-reaction forces",
             "fig5-boundaries": "Fig. 5 with the boundaries by continuation",
             "bifurcation": "the bifurcation diagram"}
    w("- " + ", ".join(f"[{label}]({figs[k]})" for k, label in extra.items() if k in figs)
      + "\n")
    w("## Runs\n")
    w("| study | points or evaluations | wall time (s) | reused |")
    w("|---|---|---|---|")
    for r in log:
        where = r.name if " " in r.name else f"data/{r.name}.nc" \
            if not r.name.startswith("tune") else f"{r.name}/"
        w(f"| {where} | {r.points} | {r.wall:.2f} | {'yes' if r.reused else ''} |")
    w("")
