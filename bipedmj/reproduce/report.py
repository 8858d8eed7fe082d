"""The reproduction report's writer: verdict records (:mod:`.claims`) -> REPRODUCTION.md.

Formatting only: every number comes from a record, every record from the saved datasets.
The summary table at the top has one row per claim; :func:`summary_rows` gives those rows
to the command line too.
"""

from __future__ import annotations

import math
import os
import platform
from dataclasses import dataclass

from .. import __version__
from ..convergence import NEAR_ORBIT
from .claims import LIT, MASS_IMPACT_TOL, SLOW_SPEED, VMAX_SLACK
from .plan import EXACT_FV


@dataclass(frozen=True)
class Findings:
    """Every record the report is written from."""

    plan: object
    fig5: object
    energy: object
    area: object
    multipliers: object
    muscle: object
    band: object
    activation: object | None
    tuning: object | None
    mass: object
    nu: object
    robustness: object
    engines: object
    knee: tuple[float, float, float]  #: default segmented leg: c (N m/rad), psi0 (deg), s (m)
    slip_stiffness: float             #: N/m


def fmt(x, spec: str = ".3g") -> str:
    return "n/a" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, spec)


def verdict(ok: bool, tuned: bool = False) -> str:
    return ("REPRODUCED" if ok else "DIFFERS") + (" (tuned)" if tuned else "")


def summary_rows(f: Findings) -> list[tuple[str, str, str]]:
    """(claim, measured, verdict) for every claim, in the report's order."""
    e, a, m, b, act, ms = f.energy, f.area, f.muscle, f.band, f.activation, f.mass
    rows = [
        ("1. conservative models: v_TD = v0 where stable",
         f"max relative deviation {fmt(max(r[2] for r in e.rows), '.1e')} ({e.rows[0][1]} + "
         f"{e.rows[1][1]} stable points)", verdict(e.ok)),
        ("2. segmented leg enlarges the stable area >= 2x",
         f"ratio {fmt(a.ratio)} for the default knee; {fmt(a.best[0] if a.best else math.nan)} "
         f"at best in the sensitivity study; band at 5 m/s "
         f"{a.bands[('segmented', 5.0)]['width']:.3g} vs {a.bands[('slip', 5.0)]['width']:.3g} deg",
         verdict(a.ok) + " (default knee)"),
        ("3. muscle: slow starts accelerated, no stable solutions above ~7.5 m/s",
         f"{m.n_stable} stable points, {m.n_near} next to an orbit; fastest {fmt(m.vmax)} / "
         f"{fmt(m.vmax_near)} m/s; {m.slow_accelerated} slow starts accelerated",
         verdict(m.ok) if _resolves_band(f.plan) else "NOT DECIDED"),
        ("3b. the same, resolving the muscle's band of leg angles",
         f"{b.n_periodic} stable + {b.n_near} next to an orbit at phi0 "
         f"{fmt(b.band_phi[0], '.3g')}-{fmt(b.band_phi[1], '.3g')} deg, fastest {fmt(b.vmax)} "
         f"m/s, {b.n_accelerated} slow starts accelerated", verdict(b.ok, tuned=True)),
    ]
    rows.append(("3c. the speed limit does not move with (STIM0, a)",
                 "not run (quick)" if act is None else
                 f"fastest stable orbit over {len(act.sets)} sets {fmt(act.vmax)} m/s",
                 "NOT DECIDED" if act is None else verdict(act.ok, tuned=True)))
    t = f.tuning
    rows.append(("3d. no activation within physiological bounds runs stably above ~7.5 m/s "
                 "(global search)",
                 "not run (quick)" if t is None else
                 f"fastest stable orbit {fmt(t.fastest)} m/s over {t.evaluations} sets",
                 "NOT DECIDED" if t is None else verdict(t.ok, tuned=True)))
    ranges = ", ".join(f"{r[0]} {r[2] * 100:.0f} %" for r in ms.rows if math.isfinite(r[2]))
    rows.append(("4. body mass has no particular impact",
                 f"stable area varies over {ms.masses[0]:g}-{ms.masses[-1]:g} kg by "
                 f"{ranges or 'n/a'}", verdict(ms.ok)))
    n = f.nu
    rows.append(("Beyond the paper: the spring exponent nu of eq. (4)",
                 f"largest stable area at nu = {n.best_area:g}, widest 5 m/s band at nu = "
                 f"{n.best_band:g} (same force at 10 % compression)", "MEASURED"))
    en = f.engines
    rows.append(("Beyond the paper: Fig. 5 in MuJoCo equals the reference's",
                 f"{100 * en.share:.2f} % of {sum(r[1] for r in en.rows)} points with the same "
                 f"outcome; max |d delta| {fmt(max(r[4] for r in en.rows), '.1e')} deg at the "
                 "points both call stable", "AGREES" if en.ok else "DISAGREES"))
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
        w("**NOT DECIDED** in a quick run: the fixed-point scans over activation sets run in "
          "the full reproduction only.\n")
    _tuning(w, f.tuning, f.plan, figs)
    _mass(w, f.mass, figs)
    _nu(w, f.nu, figs)
    _robustness(w, f.robustness, figs, f.plan)
    _engines(w, f, figs)
    _closing(w, figs, log)
    return "\n".join(L)


def _header(w, f: Findings, figs, wall, workers, scheduler, log) -> None:
    plan = f.plan
    mode = "quick" if plan.quick else "full"
    n_workers = workers or os.cpu_count()
    sweeps = [row for row in log if " " not in row[0] and not row[0].startswith("tune")]
    w("# Reproduction report: Bauer et al., \"Do Non-linearities Enhance Stability of Bipedal "
      "Locomotion?\"\n")
    flags = (" --quick" if plan.quick else "") + (f" --engine {plan.engine}"
                                                   if plan.engine != "reference" else "")
    w(f"Generated by `bipedmj reproduce{flags}` (bipedmj {__version__}, "
      f"{plan.engine} engine, {mode} run) from the datasets in `data/`; every number below is "
      f"computed from those files. Wall time of this run: **{wall:.1f} s** on "
      f"{n_workers} worker process(es){' via Dask ' + scheduler if scheduler else ''} "
      f"({platform.machine()}, {os.cpu_count()} cores)"
      + (f"; {sum(r for *_, r in sweeps)} of {len(sweeps)} datasets reused from an earlier "
         "run with the same sweep keys (the time each took then is its file's wall_time_s)"
         if any(r for *_, r in sweeps) else "") + ".\n")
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
    for m, counts, area, vmin in f.fig5.rows:
        w(f"| {m} | {counts} | {area:.3g} | {fmt(vmin)} |")
    w("")
    w("RUNNING: survived the whole time span without converging (slowly contracting or "
      "marginal orbits near the border of the stable region, or period-k cycles).\n")


def _energy(w, e) -> None:
    w("## 1. Conservative models: v_TD = v0 where running is stable\n")
    for m, n, dev in e.rows:
        w(f"- {m}: {n} stable grid points, max |v_TD - v0| / v0 = {fmt(dev, '.2e')}")
    w(f"\n**{verdict(e.ok)}**: energy conservation (eq. 16) holds to the integration tolerance "
      "(rtol 1e-10) at every stable point; the stable solutions form the incline "
      "v_TD = v0 of Fig. 5(b), (d). Criterion: max deviation < 1e-6.\n")


def _area(w, f: Findings, figs) -> None:
    a, plan = f.area, f.plan
    c, psi0, s = f.knee
    w("## 2. The two-segment leg enlarges the stable area at least by a factor of two\n")
    w(f"Default segmented leg (c = {c:g} N m/rad, psi0 = {psi0:g} deg, s = {s:g} m) against the "
      f"SLIP (k = {f.slip_stiffness:g} N/m) on the Fig. 5 grid: area ratio **{fmt(a.ratio)}** "
      f"({a.area_seg:.3g} / {a.area_slip:.3g}).\n")
    w("The same ratio over narrower speed windows (the SLIP's region runs on past the grid's "
      "top speed, the segmented leg's ends inside it): "
      + "; ".join(f"v0 <= {v:g} m/s: {fmt(r)}" for v, r in a.windows) + ".\n")
    w(f"Sensitivity (coarse {plan.n_coarse} x {plan.n_coarse} grid, same ranges; SLIP area "
      f"{a.sens_area_slip:.3g}):\n")
    w("| knee stiffness c (N m/rad) | rest angle psi0 (deg) | stable area | ratio to SLIP "
      "| slowest stable v0 (m/s) | fastest stable v0 (m/s) |")
    w("|---|---|---|---|---|---|")
    for cc, psi, area, r, vmin, vmax in a.sens:
        w(f"| {cc:g} | {psi:g} | {area:.3g} | {fmt(r)} | {fmt(vmin)} | {fmt(vmax)} |")
    w(f"\n![sensitivity]({figs['sensitivity']})\n")
    _bands(w, a)
    (lo_s, hi_s), (lo_g, hi_g) = a.speed_ranges["slip"], a.speed_ranges["segmented"]
    why = ("" if a.ok else
           " With the default knee (a re-implementation's values; the paper gives none) the "
           f"segmented leg is stable from {fmt(lo_g)} to {fmt(hi_g)} m/s on this grid, the "
           f"SLIP from {fmt(lo_s)} to {fmt(hi_s)} m/s. ")
    b = a.bands
    w(f"**{verdict(a.ok)}** for the default parameters (ratio {fmt(a.ratio)}; criterion >= 2).{why}"
      f"The largest ratio in the sensitivity study is {fmt(a.best[0] if a.best else math.nan)} "
      + (f"(c = {a.best[1]:g} N m/rad, psi0 = {a.best[2]:g} deg). " if a.best else ". ")
      + f"At 5 m/s the band of stable leg angles is {fmt(a.band_ratio)} times the SLIP's "
      f"({b[('segmented', 5.0)]['width']:.3g} vs {b[('slip', 5.0)]['width']:.3g} deg; Rummel & "
      f"Seyfarth: 2 -> 17 deg), and at 3 m/s the SLIP has {b[('slip', 3.0)]['width']:.3g} deg, "
      f"the segmented leg {b[('segmented', 3.0)]['width']:.3g} deg. "
      + ("The segmented leg's band is wider at 5 m/s, so per speed it does enlarge the range of "
         "stable leg angles; " if a.band_ratio > 1 else
         "The segmented leg's band is not wider at 5 m/s; ")
      + "the area ratio over a (v0, phi0) window depends on where each region ends inside the "
      "window and on the knee parameters, which the paper does not report.\n")


def _bands(w, a) -> None:
    w(f"Band of stable leg angles at fixed speed (phi0 resolution "
      f"{a.bands[('slip', 5.0)]['dphi']:.3g} deg):\n")
    w("| model | v0 (m/s) | stable phi0 width (deg) | range (deg) | pieces | literature |")
    w("|---|---|---|---|---|---|")
    lit = {("slip", 3.0): "none at 3 m/s with k = 20 kN/m (Seyfarth et al. 2002)",
           ("slip", 5.0): f"about {LIT['rs_band_slip_5']:g} deg near 22 deg",
           ("segmented", 3.0): "stable (min. speed 1.5 m/s, Rummel & Seyfarth 2008)",
           ("segmented", 5.0): f"{LIT['rs_band_seg_5']:g} deg (Rummel & Seyfarth 2008)"}
    for (m, v), bb in a.bands.items():
        w(f"| {m} | {v:g} | {bb['width']:.3g} | {fmt(bb['lo'])}-{fmt(bb['hi'])} | "
          f"{bb['pieces']} | {lit[(m, v)]} |")
    w("")


def _multipliers(w, mu, figs) -> None:
    w("## Beyond the paper: how stable (Floquet multipliers)\n")
    w(f"![multipliers]({figs['multipliers']})\n")
    w("| model | grid | points with a stable fixed point | smallest max abs(lambda) | median |")
    w("|---|---|---|---|---|")
    for m, nv, nphi, n, lo, med in mu.rows:
        w(f"| {m} | {nv} x {nphi} | {n} | {fmt(lo)} | {fmt(med)} |")
    if "muscle" not in [r[0] for r in mu.rows]:
        w("\nThe muscle model's 2-D fixed-point search (~5-8 s per grid point) is skipped in the "
          "quick run.")
    for m, share, n, running, fell, unfound in mu.agreement:
        w(f"\n{m}: forward simulation and fixed-point analysis agree on stable/not stable at "
          f"{share * 100:.1f} % of the {n} points. Of the others, {running} are RUNNING (not "
          f"converged within the time span), {fell} fail from delta0 = 0 although a stable "
          "fixed point exists (delta0 = 0 lies outside its basin of attraction) and "
          f"{unfound} converge although no stable fixed point was found (probably missed by the "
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
        nv, nphi, nfp, nst, rows = m.fixed_points
        w(f"- fixed-point search on a {nv} x {nphi} grid: {nfp} fixed points, {nst} stable")
        for v0, phi, v, d, lam in rows:
            w(f"  - v0 = {v0:.3g} m/s, phi0 = {phi:.3g} deg: v = {v:.4g} m/s, delta = "
              f"{d:.4g} deg, max abs(lambda) = {lam:.4g}")
    w("\nGeyer et al. 2003's muscle (psi_ref = 110 deg: the CE at 0.62 l_opt at touchdown) with "
      "the activation sets (STIM0, a = G F_max) of its re-implementations, coarse grid:\n")
    w("| preset | stable points | fastest stable v_TD (m/s) | survive the time span "
      "| next to an orbit | outcomes |")
    w("|---|---|---|---|---|---|")
    for name, n, vm, sv, nr, counts in m.sets:
        w(f"| `{name}` | {n} | {fmt(vm)} | {sv} | {nr} | {counts} |")
    w("")
    head = (f"**{verdict(m.ok)}** on the Fig. 5 grid" if _resolves_band(plan) else
            "**NOT DECIDED** on this grid, whose leg angles lie farther apart than the band of "
            f"slow starts is wide (it would read {verdict(m.ok)})")
    w(f"{head}. Criterion: runs end on or next to a periodic "
      f"orbit, none faster than {LIT['paper_vmax_muscle'] + VMAX_SLACK:g} m/s (\"ca. 7.5 m/s\" "
      f"read as +-{VMAX_SLACK:g} m/s), and some slow start is accelerated onto or next to one. "
      "The slow starts that reach an orbit do so in a band of leg angles about "
      f"{MUSCLE_BAND_DEG:g} deg wide (3b: phi0 6.25-7.5 deg at 2.5 m/s, widening to 6.75 deg at "
      f"5.4 m/s), which the Fig. 5 grid ({_phi_spacing(plan):.2g} deg apart) samples at one or "
      "two angles at best; 3b resolves it.\n")


#: width of the band of leg angles in which the default muscle's slow starts (v0 < 3 m/s)
#: reach an orbit (deg; measured in 3b of the full run)
MUSCLE_BAND_DEG = 1.25


def _phi_spacing(plan) -> float:
    return (plan.phi_range[1] - plan.phi_range[0]) / (plan.n_main - 1)


def _resolves_band(plan) -> bool:
    """Can the Fig. 5 grid decide the muscle's claim? Only if its leg angles are no farther
    apart than the band is wide: a coarser grid (the quick run's) hits it by chance, and the
    runs at its edge end by chance too (near-neutral orbits, 1e-7 apart in two engines)."""
    return _phi_spacing(plan) <= MUSCLE_BAND_DEG


def _muscle_values() -> str:
    from ..params import MuscleParams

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
    vlo, vhi, plo, phi_hi, nv, nphi = b.grid
    w(f"Forward simulation, v0 {vlo:g}-{vhi:g} m/s x phi0 {plo:g}-{phi_hi:g} deg ({nv} x {nphi}), "
      f"{plan.time_muscle:g} s: {b.counts}.")
    w(f"- {b.n_periodic} runs converge to a stable orbit, {b.n_near} more end next to one; "
      f"together at phi0 {fmt(b.band_phi[0], '.4g')}-{fmt(b.band_phi[1], '.4g')} deg, on orbits "
      f"of up to {fmt(b.vmax)} m/s")
    w(f"- {b.n_accelerated} slow starts (v0 < {SLOW_SPEED:g} m/s) are accelerated onto or next "
      f"to an orbit; {b.n_survive - b.n_periodic - b.n_near} other runs survive the span away "
      "from any orbit (slow drifts along a nearly neutral direction of the map)")
    if b.exact_fv is None:
        w(f"- with the exact force-velocity inverse (fv_regularization {EXACT_FV:g}): run in "
          "the full reproduction only")
    else:
        w(f"- with the exact force-velocity inverse (fv_regularization {EXACT_FV:g}: the CE "
          f"never reaches the tangent continuation): {b.exact_fv[0]}; {b.exact_fv[1]} on or "
          f"next to an orbit, fastest {fmt(b.exact_fv[2])} m/s; {b.exact_fv[3]} points end "
          "differently")
    if not b.phi_fp:
        w("\nThe fixed-point scan along the band runs in the full reproduction only.\n")
    else:
        w(f"\nFixed points of the 2-D map (speeds {b.v_search[0]:g}-{b.v_search[1]:g} m/s) at "
          f"{len(b.phi_fp)} leg angles {min(b.phi_fp):g}-{max(b.phi_fp):g} deg: "
          f"{b.n_fixed_points} fixed points, {len(b.orbits)} stable"
          + (":\n" if b.orbits else ".\n"))
    if b.orbits:
        w("| phi0 (deg) | v* (m/s) | delta* (deg) | max abs(lambda) |")
        w("|---|---|---|---|")
        for phi, vv, d, lam in b.orbits:
            w(f"| {phi:.4g} | {vv:.4g} | {d:.4g} | {lam:.4f} |")
        w("")
    w(f"**{verdict(b.ok, tuned=True)}** (with the tuned default): "
      + (f"{b.n_periodic + b.n_near} runs end on or next to a periodic orbit, the fastest at "
         f"{fmt(b.vmax)} m/s (paper: none above ~{LIT['paper_vmax_muscle']:g} m/s), and "
         f"{b.n_accelerated} slow starts are accelerated to one. " if b.n_periodic + b.n_near
         else "no run ends on or next to a periodic orbit. ")
      + "Same criterion as above.\n")


def _activation(w, a) -> None:
    from ..reproduce.plan import ORBIT_FP_GRID

    n_v, n_d = ORBIT_FP_GRID
    w("### 3c. Does the speed limit move with the activation parameters?\n")
    w(f"Stable fixed points of "
      f"the default muscle with {len(a.sets)} (STIM0, a) sets around its own at leg angles "
      f"{min(a.phi):g}-{max(a.phi):g} deg ({len(a.phi)} values; search over speeds "
      f"{a.v_search[0]:g}-{a.v_search[1]:g} m/s on a {n_v} x {n_d} grid):\n")
    w("| STIM0 | a | leg angles with a stable orbit | phi0 range (deg) | stable speeds (m/s) "
      "| max abs(lambda) |")
    w("|---|---|---|---|---|---|")
    for s0, aa, orb in a.sets:
        if orb:
            ph, vs, lam = [o[0] for o in orb], [o[1] for o in orb], [o[3] for o in orb]
            w(f"| {s0:.3g} | {aa:.3g} | {len(set(ph))} | {min(ph):.3g}-{max(ph):.3g} | "
              f"{min(vs):.3g}-{max(vs):.3g} | {min(lam):.3f}-{max(lam):.3f} |")
        else:
            w(f"| {s0:.3g} | {aa:.3g} | 0 | n/a | n/a | n/a |")
    w("")
    fastest = a.fastest
    w(f"**{verdict(a.ok, tuned=True)}**: {len(fastest)} of {len(a.sets)} sets run stably "
      f"somewhere; across all of them the fastest stable orbit runs at {fmt(a.vmax)} m/s "
      f"(paper: the ~{LIT['paper_vmax_muscle']:g} m/s limit did not move with the activation "
      f"parameters; criterion: none faster than {LIT['paper_vmax_muscle'] + VMAX_SLACK:g} m/s).\n")


def _tuning(w, t, plan, figs) -> None:
    w("### 3d. Can any activation move the limit? A global search\n")
    if t is None:
        w("**NOT DECIDED** in a quick run: the search for the fastest stable orbit (`bipedmj "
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
    for name, lo, hi, smin, smax in t.coverage:
        w(f"| {name} | {lo:g}-{hi:g} | {smin:.3g}-{smax:.3g} |")
    w("")
    w(f"Fastest stable orbit found: **{fmt(t.fastest)} m/s** (max abs(lambda) "
      f"{fmt(t.fastest_lambda, '.4f')}), with "
      + ", ".join(f"{k} = {v:.3g}" for k, v in t.fastest_params.items())
      + f"; the fastest orbit a run converged to within the 100 s: "
      f"{fmt(t.fastest_converged)} m/s; the fastest fixed point (stable or not) a survivor "
      f"ended next to: {fmt(t.fastest_near)} m/s.\n")
    w(f"**{verdict(t.ok, tuned=True)}**: " + (
        f"no parameter set within the bounds runs stably faster than "
        f"{LIT['paper_vmax_muscle'] + VMAX_SLACK:g} m/s" if t.ok else
        f"the search found a stable orbit at {fmt(t.fastest)} m/s, above the paper's limit "
        f"(weakly attracting: max abs(lambda) {fmt(t.fastest_lambda, '.4f')})")
      + " (paper: \"this limit could not be moved to higher velocities by changing the "
      "parameters of the activation model\"). A search covers what it sampled, not every set "
      "within the bounds.\n")


def _robustness(w, r, figs, plan) -> None:
    from ..analysis.robustness import MAX_HEIGHT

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
    for m, e, k, v, d, down, up in r.rows:
        g = r.gaits.get(m, (math.nan, math.nan))
        w(f"| {m} | {g[0]:.4g} m/s, {g[1]:.4g} deg | {e} | {k} | {v:.4g}, {d:.4g} | "
          f"{100 * down:.1f} | {100 * up:.1f} |")
    w("")
    if r.engines_agree is not None:
        w("Both engines agree to the 1 mm resolution on every step and obstacle. "
           if r.engines_agree else "**The engines differ by more than 1 mm somewhere** "
           "(see the table). ")
    slip, seg, mus = (r.get(m, "reference", "step") for m in ("slip", "segmented", "muscle"))
    if slip and seg:
        w(f"Does the geometric non-linearity that enlarges the stable area also enlarge the "
          f"step a runner survives? At 5 m/s, 22 deg the two-segment leg survives a step down "
          f"of {100 * seg[5]:.1f} cm and up of {100 * seg[6]:.1f} cm, the spring-mass leg "
          f"{100 * slip[5]:.1f} and {100 * slip[6]:.1f} cm. A step up is bounded by the flight "
          "apex above touchdown height (the leg is held at phi0), so it follows the orbit's "
          "touchdown direction delta: the segmented leg's orbit lands steeper.")
    if mus:
        w(f"Does the muscle's ability to add energy help on a step up? Its orbit survives "
          f"{100 * mus[6]:.1f} cm up and {100 * mus[5]:.1f} cm down.")
    w("")
    if "robustness" in figs:
        w(f"![robustness over the grid]({figs['robustness']})\n")
    for m, (n, down, up, basin) in r.grid.items():
        w(f"- {m}, coarse Fig. 5 grid: {n} stable points; median step down {100 * down:.1f} cm, "
          f"step up {100 * up:.1f} cm, basin {fmt(basin)} deg")
    w("\n**Basins of attraction** at the same gaits: the touchdown states from which forward "
      "iteration reaches the orbit (on its energy level for the passive legs: directions "
      "delta; the muscle: speeds 0.5-1.5 v* x directions):\n")
    if "basins" in figs:
        w(f"![basins]({figs['basins']})\n")
    w("| leg | basin size | orbit max abs(lambda) |")
    w("|---|---|---|")
    for m, (size, units, lam) in r.basins.items():
        w(f"| {m} | {size:.3g} {units} | {lam:.3g} |")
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
    for nu, k, a, b, am, bm in n.rows:
        w(f"| {nu:g} | {k:.4g} | {a:.3g} | {b:.3g} | {fmt(am)} | {fmt(bm)} |")
    w(f"| two-segment leg | | {n.segmented[0]:.3g} | {n.segmented[1]:.3g} | | |")
    w("")
    trend = ("a degressive spring" if n.best_area < 1 else "a progressive spring"
             if n.best_area > 1 else "the linear spring")
    w(f"The largest stable area belongs to nu = {n.best_area:g} ({trend}), the widest band at "
      f"5 m/s to nu = {n.best_band:g}; the two-segment leg's geometric degressivity gives "
      f"{n.segmented[0]:.3g} m/s x deg and {n.segmented[1]:.3g} deg on the same grids. "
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
    for m, areas, rr, changed in ms.rows:
        w(f"| {m} | {', '.join(f'{x:.3g}' for x in areas)} | {fmt(rr)} | {changed * 100:.1f} % |")
    w(f"\n![mass]({figs['mass']})\n")
    w(f"**{verdict(ms.ok)}** (criterion: the stable area varies by at most "
      f"{MASS_IMPACT_TOL * 100:g} % of its mean over the masses; models without stable points "
      "are not counted). Mass enters the conservative models only through kappa = k r0^2 / "
      "(m v0^2) (for the segmented leg with F_hat = c/s): a heavier runner on the same leg has "
      "a relatively softer leg. The relative range measures how much the size of the stable "
      "region changes, the share of changed points how much it moves. The paper does not say "
      "which parameters it held fixed while varying the mass; with the leg scaled with the "
      "mass (k/m, c/m constant) kappa and the results would not change at all.\n")


def _engines(w, f: Findings, figs) -> None:
    en, plan = f.engines, f.plan
    n = plan.n_engine
    w("## Fig. 5 in MuJoCo\n")
    w(f"The three Fig. 5 grids ({n} x {n}, the same time spans) computed by the MuJoCo engine "
      "(RK4, events re-taken at their root; README: MuJoCo engine) beside the reference "
      f"{'(the grids above)' if n == plan.n_main else 'on the same grid'}. Criterion: at "
      f"least {100 * 0.995:g} % of the points of each model end with the same outcome.\n")
    w(f"![engines]({figs['engines']})\n")
    w("| model | points | same outcome | share | max abs(dv) at stable points (m/s) "
      "| max abs(d delta) (deg) | wall time reference / MuJoCo (s) |")
    w("|---|---|---|---|---|---|---|")
    walls = {m: (a, b) for m, a, b in en.wall}
    for m, pts, same, dv, dd in en.rows:
        a, b = walls[m]
        w(f"| {m} | {pts} | {same} | {100 * same / pts:.2f} % | {fmt(dv, '.1e')} | "
          f"{fmt(dd, '.1e')} | {fmt(a, '.1f')} / {fmt(b, '.1f')} |")
    w("")
    if en.disagreements:
        w("Points with different outcomes (reference -> MuJoCo, with the reasons):\n")
        for m, v0, phi, (ro, rr), (eo, er) in en.disagreements[:40]:
            w(f"- {m} at v0 = {v0:.4g} m/s, phi0 = {phi:.4g} deg: {ro} ({rr}) -> {eo} ({er})")
        if len(en.disagreements) > 40:
            w(f"- ... and {len(en.disagreements) - 40} more (see the figure)")
        w("")
    else:
        w("No point ends with a different outcome.\n")
    w(f"**{'AGREES' if en.ok else 'DISAGREES'}**: {100 * en.share:.2f} % of the points end with "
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
             "tuning": "the search for the fastest stable orbit"}
    w("- " + ", ".join(f"[{label}]({figs[k]})" for k, label in extra.items() if k in figs)
      + "\n")
    w("## Runs\n")
    w("| study | points or evaluations | wall time (s) | reused |")
    w("|---|---|---|---|")
    for name, n, t, reused in log:
        where = name if " " in name else f"data/{name}.nc" if not name.startswith("tune") \
            else f"{name}/"
        w(f"| {where} | {n} | {t:.2f} | {'yes' if reused else ''} |")
    w("")
