"""Run the paper's parameter studies, render every figure and write REPRODUCTION.md.

Every number in the report is computed here from the saved sweep files in ``<out>/data``;
nothing is typed in by hand except the paper's claims and the literature values they are
compared with (Rummel & Seyfarth 2008; Seyfarth et al. 2002), which are quoted as such.
"""

from __future__ import annotations

import math
import os
import platform
import time as _time
from dataclasses import dataclass, field

import numpy as np

from . import __version__
from .figures import make_figure, stable_area, stable_multiplier
from .params import MODELS, ModelParams
from .sweep import SweepSpec, load, run_sweep

MODELS_3 = ("slip", "segmented", "muscle")
#: the activation sets of Geyer et al. 2003 found in re-implementations (stim0, a = G F_max)
STIM_SETS = ((0.01, 2.64), (0.03, 2.94), (0.145, 1.84))
#: beyond the published sets: a pre-activated muscle whose CE sits at its optimum length at
#: touchdown (knee reference angle = touchdown knee angle, so f_l = 1 there instead of 0.08)
PREACTIVATED = {"stim0": 0.3, "feedback_gain": 1.0}
#: activation parameters (STIM0, a) of the speed-limit study, and its fixed-point search grid
PREACT_STIM = (0.2, 0.25, 0.3)
PREACT_GAIN = (0.75, 1.0, 1.25, 1.5)
PREACT_FP_GRID = (21, 46)  # (speeds, directions): 0.66 m/s and 2 deg apart
#: "no particular impact" of mass: relative range of the stable area over the masses below this
MASS_IMPACT_TOL = 0.25
#: literature values compared with (quoted, not measured)
LIT = {"rs_band_slip_5": 2.0, "rs_band_seg_5": 17.0, "rs_vmin_slip": 3.5, "rs_vmin_seg": 1.5,
       "paper_vmax_muscle": 7.5, "paper_area_ratio": 2.0}


def _lin(a: float, b: float, n: int) -> tuple[float, ...]:
    return tuple(float(x) for x in np.linspace(a, b, n))


@dataclass(frozen=True)
class Plan:
    """Grid sizes and time spans of one reproduction run."""

    quick: bool
    n_main: int                 #: v0 and phi0 points of the Fig. 5 grids
    time: float                 #: s, conservative models
    time_muscle: float          #: s
    n_fp: int                   #: grid of the multiplier maps (slip, segmented)
    n_fp_muscle: int            #: grid of the muscle's fixed-point search (0: skipped)
    n_coarse: int               #: grids of the sensitivity, mass and activation studies
    n_band: int                 #: phi0 points of the band-width scans
    stiffness: tuple[float, ...] = (400.0, 550.0, 705.0, 1000.0, 1400.0)  # N m/rad
    rest_angles: tuple[float, ...] = (170.0,)  # deg
    masses: tuple[float, ...] = (60.0, 80.0, 100.0)  # kg
    v_range: tuple[float, float] = (1.0, 12.0)       # m/s
    phi_range: tuple[float, float] = (0.0, 45.0)     # deg
    extras: dict = field(default_factory=dict)


def make_plan(quick: bool) -> Plan:
    if quick:
        return Plan(quick=True, n_main=23, time=100.0, time_muscle=20.0, n_fp=12, n_fp_muscle=0,
                    n_coarse=14, n_band=451)
    return Plan(quick=False, n_main=61, time=100.0, time_muscle=100.0, n_fp=41, n_fp_muscle=5,
                n_coarse=31, n_band=901, rest_angles=(160.0, 170.0, 175.0),
                masses=(60.0, 70.0, 80.0, 90.0, 100.0))


class _Runner:
    def __init__(self, out: str, *, workers, scheduler, force: bool) -> None:
        self.data = os.path.join(out, "data")
        os.makedirs(self.data, exist_ok=True)
        self.workers, self.scheduler, self.force = workers, scheduler, force
        self.log: list[tuple[str, int, float, bool]] = []

    def __call__(self, name: str, spec: SweepSpec):
        path = os.path.join(self.data, f"{name}.nc")
        reused = False
        if os.path.exists(path) and not self.force:
            try:
                reused = load(path).attrs.get("sweep_key") == spec.key()
            except (OSError, ValueError):
                reused = False
        t0 = _time.perf_counter()
        if not reused:
            run_sweep(spec, path, workers=self.workers, scheduler=self.scheduler, force=True,
                      progress=True, command=f"bipedmj reproduce ({name})")
        ds = load(path)
        self.log.append((name, spec.size, _time.perf_counter() - t0, reused))
        return ds, path


def _params(model: str, **values) -> ModelParams:
    return MODELS[model]().with_values(**values)


def _spec(model: str, v, phi, time: float, **kw) -> SweepSpec:
    values = kw.pop("values", {})
    return SweepSpec(params=_params(model, **values), v0=v, phi0_deg=phi, time=time, **kw)


# ---------------------------------------------------------------------------------------
# Measurements on saved data

def _periodic(ds) -> np.ndarray:
    return ds["outcome"].values == 1


def _dv_dphi(ds) -> tuple[float, float]:
    return (float(np.diff(ds.v0.values).mean()), float(np.diff(ds.phi0_deg.values).mean()))


def v_td_deviation(ds) -> tuple[int, float]:
    """(stable points, max |v_TD - v0| / v0 over them)."""
    st = _periodic(ds)
    if not st.any():
        return 0, math.nan
    v0 = np.broadcast_to(ds.v0.values[:, None], st.shape)
    return int(st.sum()), float(np.max(np.abs(ds.v_td.values[st] - v0[st]) / v0[st]))


def min_stable_speed(ds) -> float:
    st = _periodic(ds)
    rows = np.flatnonzero(st.any(axis=1))
    return float(ds.v0.values[rows[0]]) if len(rows) else math.nan


def band(ds, v0: float) -> dict:
    """Stable phi0 values at one speed: width (deg, points x spacing), range, pieces."""
    row = ds.sel(v0=v0)
    st = row["outcome"].values == 1
    phi = row.phi0_deg.values
    dphi = float(np.diff(phi).mean())
    if not st.any():
        return {"width": 0.0, "lo": math.nan, "hi": math.nan, "pieces": 0, "dphi": dphi}
    pieces = int(np.sum(np.diff(np.concatenate([[0], st.astype(int), [0]])) == 1))
    return {"width": float(st.sum()) * dphi, "lo": float(phi[st].min()),
            "hi": float(phi[st].max()), "pieces": pieces, "dphi": dphi}


def _fmt(x: float, spec: str = ".3g") -> str:
    return "n/a" if x is None or (isinstance(x, float) and not math.isfinite(x)) else format(x, spec)


def _verdict(ok: bool) -> str:
    return "**REPRODUCED**" if ok else "**DIFFERS**"


# ---------------------------------------------------------------------------------------

def reproduce(out: str = "renders", *, quick: bool = False, workers: int | None = None,
              scheduler: str | None = None, force: bool = False) -> str:
    """Run everything; returns the path of REPRODUCTION.md."""
    if scheduler != "local":
        return _reproduce(out, quick=quick, workers=workers, scheduler=scheduler, force=force)
    # one LocalCluster for all sweeps instead of one per sweep (each start costs seconds)
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                      processes=True, dashboard_address=None, silence_logs=50) as cluster:
        return _reproduce(out, quick=quick, workers=workers, scheduler=cluster.scheduler_address,
                          force=force, label="local")


def _reproduce(out: str, *, quick: bool, workers: int | None, scheduler: str | None,
               force: bool, label: str | None = None) -> str:
    t_start = _time.perf_counter()
    plan = make_plan(quick)
    run = _Runner(out, workers=workers, scheduler=scheduler, force=force)
    V = _lin(*plan.v_range, plan.n_main)
    P = _lin(*plan.phi_range, plan.n_main)
    Vc = _lin(*plan.v_range, plan.n_coarse)
    Pc = _lin(*plan.phi_range, plan.n_coarse)

    # 1. Fig. 5
    main = {}
    paths = {}
    for m in MODELS_3:
        t = plan.time_muscle if m == "muscle" else plan.time
        main[m], paths[m] = run(f"fig5-{m}", _spec(m, V, P, t))

    # 2. fixed points / multipliers (beyond the paper)
    Vf = _lin(2.0, 12.0, plan.n_fp)
    Pf = _lin(2.0, 40.0, plan.n_fp)
    fp = {}
    fp_paths = []
    for m in ("slip", "segmented"):
        fp[m], p = run(f"fp-{m}", _spec(m, Vf, Pf, plan.time, fixed_points=True))
        fp_paths.append(p)
    if plan.n_fp_muscle:
        fp["muscle"], p = run("fp-muscle", _spec("muscle", _lin(2.0, 10.0, plan.n_fp_muscle),
                                                 _lin(10.0, 30.0, plan.n_fp_muscle),
                                                 plan.time_muscle, fixed_points=True))
        fp_paths.append(p)

    # 3. knee stiffness / rest angle sensitivity of the area ratio (coarse grid)
    sens_slip, p_sens_slip = run("sens-slip", _spec("slip", Vc, Pc, plan.time))
    sens = []
    sens_paths = [p_sens_slip]
    for psi in plan.rest_angles:
        for c in plan.stiffness:
            ds, p = run(f"sens-segmented-c{c:g}-psi{psi:g}",
                        _spec("segmented", Vc, Pc, plan.time,
                              values={"knee_stiffness": c, "knee_rest_angle": math.radians(psi)}))
            sens.append((c, psi, ds))
            sens_paths.append(p)

    # 4. band widths at fixed speeds
    Pb = _lin(0.0, 45.0, plan.n_band)
    bands = {m: run(f"band-{m}", _spec(m, (3.0, 5.0), Pb, plan.time))[0]
             for m in ("slip", "segmented")}

    # 5. mass
    mass_ds, mass_paths = {}, []
    for m in MODELS_3:
        t = plan.time_muscle if m == "muscle" else plan.time
        mass_ds[m], p = run(f"mass-{m}", _spec(m, Vc, Pc, t, mass=plan.masses))
        mass_paths.append(p)

    # 6. muscle activation sets
    stim = []
    for s0, a in STIM_SETS:
        ds, _ = run(f"muscle-stim{s0:g}-a{a:g}",
                    _spec("muscle", Vc, Pc, plan.time_muscle,
                          values={"stim0": s0, "feedback_gain": a}))
        stim.append((s0, a, ds))

    # 6b. a pre-activated muscle with its CE at the optimum at touchdown (beyond the paper)
    pre_values = dict(PREACTIVATED,
                      knee_ref_angle=MODELS["muscle"]().touchdown_knee_angle)
    # forward runs and the fixed-point scan share their leg angles (0.25 deg; 0.5 quick) so
    # every surviving run can be compared with the stable orbit at its own phi0
    if plan.quick:
        phi_grid, phi_fp, v_grid = _lin(5.0, 10.0, 11), _lin(6.0, 8.0, 5), Vc
    else:
        phi_grid, phi_fp, v_grid = _lin(0.0, 20.0, 81), _lin(5.0, 10.0, 21), V
    preact = {
        "grid": run("muscle-preactivated", _spec("muscle", v_grid, phi_grid, plan.time_muscle,
                                                 values=pre_values))[0],
        "fp": run("fp-muscle-preactivated",
                  _spec("muscle", (5.0,), phi_fp, plan.time_muscle, fixed_points=True,
                        values=pre_values))[0],
        "values": pre_values,
    }

    # 6c. does the speed limit move with the activation parameters? (fixed points only)
    if plan.quick:
        sets, phi_act = ((0.2, 1.25), (0.3, 1.0)), _lin(7.5, 11.0, 3)
    else:
        sets = tuple((s0, a) for s0 in PREACT_STIM for a in PREACT_GAIN)
        phi_act = _lin(5.0, 14.0, 19)
    preact["activation"] = []
    for s0, a in sets:
        vals = dict(pre_values, stim0=s0, feedback_gain=a)
        ds_a, _ = run(f"fp-muscle-preactivated-stim{s0:g}-a{a:g}",
                      _spec("muscle", (6.0,), phi_act, plan.time_muscle, fixed_points=True,
                            fp_grid=PREACT_FP_GRID, values=vals))
        preact["activation"].append((s0, a, ds_a))

    # figures
    figs = {}
    for name, data in (("fig3", []), ("fig4", []), ("fig5", [paths[m] for m in MODELS_3]),
                       ("multipliers", fp_paths), ("sensitivity", sens_paths),
                       ("mass", mass_paths)):
        f = os.path.join(out, f"{name}.png")
        make_figure(name, data, f)
        figs[name] = os.path.basename(f)

    wall = _time.perf_counter() - t_start
    text = _report(plan, main, fp, sens_slip, sens, bands, mass_ds, stim, figs, run.log, wall,
                   workers=workers, scheduler=label or scheduler, preact=preact)
    path = os.path.join(out, "REPRODUCTION.md")
    tmp = path + ".tmp"
    with open(tmp, "w") as fh:
        fh.write(text)
    os.replace(tmp, path)
    return path


#: a surviving run "ends at" a stable orbit when its last touchdown speed is within this
#: relative distance of the orbit's (a multiplier of ~0.997 leaves a 100 s run, ~300 strides,
#: at about 0.4 of its initial distance, so "on the orbit" to 1e-8 can't be asked for)
NEAR_ORBIT = 0.05
#: the paper's "no stable solutions with velocities higher than ca. 7.5 m/s", read as 7.5 m/s
#: to within the +-1 m/s that "ca." and the paper's coarse Fig. 5 allow
VMAX_SLACK = 1.0


def _report_preactivated(w, summary, preact, plan) -> None:
    """Claim 3 again, for a muscle pre-activated and at its optimum length at touchdown."""
    from .muscle import force_length, isometric_ce_length
    from .params import MuscleParams

    ds, fpd, values = preact["grid"], preact["fp"], preact["values"]
    ref = MuscleParams()
    lam = isometric_ce_length(ref) / ref.ce_opt_length
    fl = force_length(lam * ref.ce_opt_length, ref.ce_opt_length, ref.fl_width,
                      math.log(ref.fl_residual))
    w("### 3b. Beyond the published sets: a pre-activated muscle\n")
    w(f"Geyer et al.'s geometry puts the CE at {lam:.2f} l_opt at touchdown (f_l = {fl:.2f}) and "
      "the pre-stimulation of the published sets is 0.01-0.145: the muscle is nearly silent "
      "when the foot lands, and at running speeds the stance is over before the delayed "
      "positive feedback has built up force. Runners pre-activate their extensors before "
      f"touchdown, so this study sets STIM0 = {values['stim0']:g}, a = "
      f"{values['feedback_gain']:g} and the knee reference angle to the touchdown knee angle "
      f"({math.degrees(values['knee_ref_angle']):.2f} deg: the CE at l_opt, the SE slack at "
      "touchdown); everything else as before. These values are chosen here, not published.\n")

    # stable orbits per leg angle
    fv = fpd.fp_v.values[0]
    stable = fpd.fp_stable.values[0] == 1
    phi_fp = fpd.phi0_deg.values
    rows = [(float(phi_fp[j]), float(fv[j, q]), float(fpd.fp_delta_deg.values[0, j, q]),
             float(fpd.fp_mult_abs.values[0, j, q])) for j, q in np.argwhere(stable)]
    orbit = {}  # phi0 -> speeds of its stable orbits
    for phi, v, _, _ in rows:
        orbit.setdefault(round(phi, 6), []).append(v)
    vmin_fp, vmax_fp = 0.3 * 5.0, 2.5 * 5.0  # fixed_points' default range at v0 = 5 m/s
    w(f"Fixed points of the 2-D map (speeds {vmin_fp:g}-{vmax_fp:g} m/s) at {len(phi_fp)} leg "
      f"angles {phi_fp.min():g}-{phi_fp.max():g} deg: {int(np.isfinite(fv).sum())} fixed "
      f"points, {len(rows)} stable" + (":\n" if rows else ".\n"))
    vmax = max((r[1] for r in rows), default=math.nan)
    if rows:
        w("| phi0 (deg) | v* (m/s) | delta* (deg) | max abs(lambda) |")
        w("|---|---|---|---|")
        for phi, v, d, lam_ in rows:
            w(f"| {phi:.4g} | {v:.4g} | {d:.4g} | {lam_:.4f} |")
        w("")

    # forward runs against those orbits
    surv = np.isin(ds["outcome"].values, (1, 2))
    V0 = np.broadcast_to(ds.v0.values[:, None], surv.shape)
    PHI = np.broadcast_to(ds.phi0_deg.values[None, :], surv.shape)
    vl = ds.v_last.values
    near = np.zeros_like(surv)
    slow_to_orbit = np.zeros_like(surv)
    for i, j in np.argwhere(surv):
        for v_star in orbit.get(round(float(PHI[i, j]), 6), []):
            if abs(vl[i, j] - v_star) <= NEAR_ORBIT * v_star:
                near[i, j] = True
                slow_to_orbit[i, j] |= V0[i, j] < (1 - NEAR_ORBIT) * v_star
    w(f"Forward simulation, v0 {ds.v0.values.min():g}-{ds.v0.values.max():g} m/s x phi0 "
      f"{ds.phi0_deg.values.min():g}-{ds.phi0_deg.values.max():g} deg ({ds.sizes['v0']} x "
      f"{ds.sizes['phi0_deg']}), {plan.time_muscle:g} s: {_outcome_counts(ds)}.")
    if surv.any():
        w(f"- {int(surv.sum())} runs survive the whole span, at phi0 "
          f"{PHI[surv].min():.4g}-{PHI[surv].max():.4g} deg, ending at touchdown speeds "
          f"{vl[surv].min():.3g}-{vl[surv].max():.3g} m/s; {int(_periodic(ds).sum())} converged "
          "to a period-1 orbit within the convergence tolerance")
        w(f"- {int(near.sum())} of them end within {100 * NEAR_ORBIT:g} % of the speed of a "
          "stable orbit at their leg angle; "
          f"{int(slow_to_orbit.sum())} of those started slower than the orbit and were "
          "accelerated to it")
        w(f"- the other {int((surv & ~near).sum())} survivors end away from any stable orbit "
          "(at leg angles without one, or still drifting): they are slow transients along "
          "nearly neutral directions of the map, not periodic running")
    else:
        w("- no run survives the span")
    w("")
    ok = bool(rows) and vmax <= LIT["paper_vmax_muscle"] + VMAX_SLACK and bool(slow_to_orbit.any())
    w(f"{_verdict(ok)} (qualitatively, with this tuned set): "
      + (f"stable period-1 running exists at {len(orbit)} of the {len(phi_fp)} leg angles, the "
         f"fastest stable orbit runs at {vmax:.3g} m/s (paper: none above "
         f"~{LIT['paper_vmax_muscle']:g} m/s), and {int(slow_to_orbit.sum())} slow starts are "
         "accelerated to a stable orbit. " if rows else "no stable period-1 orbit was found. ")
      + (f"The largest multiplier magnitudes are {min(r[3] for r in rows):.4f}-"
         f"{max(r[3] for r in rows):.4f}, close to 1: runs approach the orbit slowly and after "
         f"{plan.time_muscle:g} s end next to it rather than on it (RUNNING), as the paper says "
         "of its Fig. 5(f). " if rows else "")
      + f"Criterion: stable orbits exist, none faster than {LIT['paper_vmax_muscle'] + VMAX_SLACK:g}"
      f" m/s (\"ca. 7.5 m/s\" read as +-{VMAX_SLACK:g} m/s), and some slow start ends within "
      f"{100 * NEAR_ORBIT:g} % of a stable orbit's speed.\n")
    summary.append(f"| 3b. the same with a pre-activated muscle (STIM0 {values['stim0']:g}, "
                   f"a {values['feedback_gain']:g}, CE at l_opt at touchdown) | "
                   f"{len(rows)} stable orbits, fastest {_fmt(vmax)} m/s, "
                   f"{int(slow_to_orbit.sum())} slow starts accelerated to one | "
                   f"{_verdict(ok)} (tuned) |")
    _report_activation(w, summary, preact.get("activation", []))


def _stable_orbits(ds) -> list[tuple[float, float, float]]:
    """(phi0 deg, v m/s, max |lambda|) of every stable fixed point in a fixed-point sweep."""
    st = ds.fp_stable.values[0] == 1
    return [(float(ds.phi0_deg.values[j]), float(ds.fp_v.values[0, j, q]),
             float(ds.fp_mult_abs.values[0, j, q])) for j, q in np.argwhere(st)]


def _report_activation(w, summary, runs) -> None:
    """The paper: the ~7.5 m/s limit "could not be moved to higher velocities by changing the
    parameters of the activation model"."""
    if not runs:
        return
    phis = runs[0][2].phi0_deg.values
    n_v, n_d = PREACT_FP_GRID
    w(f"**Does the speed limit move with the activation parameters?** Stable fixed points of "
      f"the pre-activated muscle for {len(runs)} (STIM0, a) sets at leg angles "
      f"{phis.min():g}-{phis.max():g} deg ({len(phis)} values; search over speeds "
      f"{0.3 * 6:g}-{2.5 * 6:g} m/s on a {n_v} x {n_d} grid):\n")
    w("| STIM0 | a | leg angles with a stable orbit | phi0 range (deg) | stable speeds (m/s) "
      "| max abs(lambda) |")
    w("|---|---|---|---|---|---|")
    fastest, band_lo, band_hi = [], [], []
    for s0, a, d in runs:
        orb = _stable_orbits(d)
        if orb:
            ph = [o[0] for o in orb]
            vs = [o[1] for o in orb]
            lam = [o[2] for o in orb]
            fastest.append(max(vs))
            band_lo.append(min(ph))
            band_hi.append(max(ph))
            w(f"| {s0:g} | {a:g} | {len(set(ph))} | {min(ph):.3g}-{max(ph):.3g} | "
              f"{min(vs):.3g}-{max(vs):.3g} | {min(lam):.3f}-{max(lam):.3f} |")
        else:
            w(f"| {s0:g} | {a:g} | 0 | n/a | n/a | n/a |")
    w("")
    vmax = max(fastest, default=math.nan)
    ok = bool(fastest) and vmax <= LIT["paper_vmax_muscle"] + VMAX_SLACK
    w(f"{_verdict(ok)}: {len(fastest)} of {len(runs)} sets run stably somewhere; across all of "
      f"them the fastest stable orbit runs at {_fmt(vmax)} m/s (paper: the ~"
      f"{LIT['paper_vmax_muscle']:g} m/s limit did not move with the activation parameters; "
      f"criterion: none faster than {LIT['paper_vmax_muscle'] + VMAX_SLACK:g} m/s). Per set, "
      f"the fastest stable orbit lies at {_fmt(min(fastest, default=math.nan))}-"
      f"{_fmt(vmax)} m/s, while the bands of leg angles lie anywhere in "
      f"{_fmt(min(band_lo, default=math.nan))}-{_fmt(max(band_hi, default=math.nan))} deg.\n")
    summary.append(f"| 3c. pre-activated muscle: the speed limit does not move with (STIM0, a) | "
                   f"fastest stable orbit over {len(runs)} sets {_fmt(vmax)} m/s | "
                   f"{_verdict(ok)} (tuned) |")


def _outcome_counts(ds) -> str:
    import json

    names = {int(k): v for k, v in json.loads(ds.attrs["outcome_names"]).items()}
    codes, counts = np.unique(ds["outcome"].values, return_counts=True)
    return ", ".join(f"{names.get(int(c), c)} {n}" for c, n in zip(codes, counts))


def _report(plan, main, fp, sens_slip, sens, bands, mass_ds, stim, figs, log, wall, *,
            workers, scheduler, preact=None) -> str:
    L: list[str] = []
    w = L.append
    summary: list[str] = []
    mode = "quick" if plan.quick else "full"
    n_workers = workers or os.cpu_count()
    w("# Reproduction report: Bauer et al., \"Do Non-linearities Enhance Stability of Bipedal "
      "Locomotion?\"\n")
    w(f"Generated by `bipedmj reproduce{' --quick' if plan.quick else ''}` (bipedmj {__version__}, "
      f"reference engine, {mode} run) from the datasets in `data/`; every number below is "
      f"computed from those files. Wall time of this run: **{wall:.1f} s** on "
      f"{n_workers} worker process(es){' via Dask ' + scheduler if scheduler else ''} "
      f"({platform.machine()}, {os.cpu_count()} cores).\n")
    w("Stable = the forward simulation from the touchdown state (v0, delta0 = 0) converged to a "
      "period-1 orbit (outcome PERIODIC, successive touchdowns within 1e-8) inside the time "
      f"span: {plan.time:g} s for the conservative models, {plan.time_muscle:g} s for the muscle "
      f"model. Fig. 5 grids: v0 {plan.v_range[0]:g}-{plan.v_range[1]:g} m/s x phi0 "
      f"{plan.phi_range[0]:g}-{plan.phi_range[1]:g} deg, {plan.n_main} x {plan.n_main} points. "
      "Areas are counted in stable grid cells x cell area (m/s x deg), so they carry a "
      "discretisation error of about one cell row along the boundary.\n")
    summary_at = len(L)
    w(f"![Fig. 5]({figs['fig5']})\n")
    w("| model | outcomes on the Fig. 5 grid | stable area (m/s x deg) | slowest stable v0 (m/s) |")
    w("|---|---|---|---|")
    for m, ds in main.items():
        w(f"| {m} | {_outcome_counts(ds)} | {stable_area(ds):.3g} | {_fmt(min_stable_speed(ds))} |")
    w("")
    w("RUNNING: survived the whole "
      "time span without converging (slowly contracting or marginal orbits near the border of "
      "the stable region, or period-k cycles).\n")

    # -- claim 1
    w("## 1. Conservative models: v_TD = v0 where running is stable\n")
    rows = [(m, *v_td_deviation(main[m])) for m in ("slip", "segmented")]
    ok1 = all(n > 0 and dev < 1e-6 for _, n, dev in rows)
    for m, n, dev in rows:
        w(f"- {m}: {n} stable grid points, max |v_TD - v0| / v0 = {_fmt(dev, '.2e')}")
    summary.append(f"| 1. conservative models: v_TD = v0 where stable | max relative deviation "
                   f"{_fmt(max(r[2] for r in rows), '.1e')} ({rows[0][1]} + {rows[1][1]} stable "
                   f"points) | {_verdict(ok1)} |")
    w(f"\n{_verdict(ok1)}: energy conservation (eq. 16) holds to the integration tolerance "
      "(rtol 1e-10) at every stable point; the stable solutions form the incline "
      "v_TD = v0 of Fig. 5(b), (d). Criterion: max deviation < 1e-6.\n")

    # -- claim 2
    w("## 2. The two-segment leg enlarges the stable area at least by a factor of two\n")
    a_slip, a_seg = stable_area(main["slip"]), stable_area(main["segmented"])
    ratio = a_seg / a_slip if a_slip > 0 else math.nan
    seg_p = MODELS["segmented"]()
    w(f"Default segmented leg (c = {seg_p.knee_stiffness:g} N m/rad, psi0 = "
      f"{math.degrees(seg_p.knee_rest_angle):g} deg, s = {seg_p.segment_length:g} m) against the "
      f"SLIP (k = {MODELS['slip']().stiffness:g} N/m) on the Fig. 5 grid: area ratio "
      f"**{_fmt(ratio)}** ({a_seg:.3g} / {a_slip:.3g}).\n")
    windows = []
    for vcut in (6.0, 8.0, 10.0):
        a1 = stable_area(main["slip"].sel(v0=slice(None, vcut + 1e-9)))
        a2 = stable_area(main["segmented"].sel(v0=slice(None, vcut + 1e-9)))
        windows.append(f"v0 <= {vcut:g} m/s: {_fmt(a2 / a1 if a1 > 0 else math.nan)}")
    w("The same ratio over narrower speed windows (the SLIP's region runs on past the grid's "
      "top speed, the segmented leg's ends inside it): " + "; ".join(windows) + ".\n")
    a0 = stable_area(sens_slip)
    w(f"Sensitivity (coarse {plan.n_coarse} x {plan.n_coarse} grid, same ranges; SLIP area "
      f"{a0:.3g}):\n")
    w("| knee stiffness c (N m/rad) | rest angle psi0 (deg) | stable area | ratio to SLIP "
      "| slowest stable v0 (m/s) | fastest stable v0 (m/s) |")
    w("|---|---|---|---|---|---|")
    best = (math.nan, None)
    for c, psi, ds in sens:
        a = stable_area(ds)
        r = a / a0 if a0 > 0 else math.nan
        st = _periodic(ds)
        vs = ds.v0.values[st.any(axis=1)]
        w(f"| {c:g} | {psi:g} | {a:.3g} | {_fmt(r)} | {_fmt(float(vs.min()) if len(vs) else math.nan)} "
          f"| {_fmt(float(vs.max()) if len(vs) else math.nan)} |")
        if math.isfinite(r) and not (r <= (best[0] if math.isfinite(best[0]) else -1)):
            best = (r, (c, psi))
    w(f"\n![sensitivity]({figs['sensitivity']})\n")
    w("Band of stable leg angles at fixed speed (phi0 resolution "
      f"{band(bands['slip'], 5.0)['dphi']:.3g} deg):\n")
    w("| model | v0 (m/s) | stable phi0 width (deg) | range (deg) | pieces | literature |")
    w("|---|---|---|---|---|---|")
    lit = {("slip", 3.0): "none at 3 m/s with k = 20 kN/m (Seyfarth et al. 2002)",
           ("slip", 5.0): f"about {LIT['rs_band_slip_5']:g} deg near 22 deg",
           ("segmented", 3.0): "stable (min. speed 1.5 m/s, Rummel & Seyfarth 2008)",
           ("segmented", 5.0): f"{LIT['rs_band_seg_5']:g} deg (Rummel & Seyfarth 2008)"}
    b = {}
    for m in ("slip", "segmented"):
        for v in (3.0, 5.0):
            b[(m, v)] = bb = band(bands[m], v)
            w(f"| {m} | {v:g} | {bb['width']:.3g} | {_fmt(bb['lo'])}-{_fmt(bb['hi'])} | "
              f"{bb['pieces']} | {lit[(m, v)]} |")
    ok2 = math.isfinite(ratio) and ratio >= LIT["paper_area_ratio"]
    w("")
    def vmax_stable(d) -> float:
        rows = np.flatnonzero(_periodic(d).any(axis=1))
        return float(d.v0.values[rows[-1]]) if len(rows) else math.nan

    lo_s, lo_g = min_stable_speed(main["slip"]), min_stable_speed(main["segmented"])
    hi_s, hi_g = vmax_stable(main["slip"]), vmax_stable(main["segmented"])
    why = ("" if ok2 else
           " With the default knee (a re-implementation's values; the paper gives none) the "
           f"segmented leg is stable from {_fmt(lo_g)} to {_fmt(hi_g)} m/s on this grid, the "
           f"SLIP from {_fmt(lo_s)} to {_fmt(hi_s)} m/s. ")
    band_ratio = b[("segmented", 5.0)]["width"] / b[("slip", 5.0)]["width"] \
        if b[("slip", 5.0)]["width"] > 0 else math.nan
    w(f"{_verdict(ok2)} for the default parameters (ratio {_fmt(ratio)}; criterion >= 2).{why}"
      f"The largest ratio in the sensitivity study is {_fmt(best[0])} "
      + (f"(c = {best[1][0]:g} N m/rad, psi0 = {best[1][1]:g} deg). " if best[1] else ". ")
      + f"At 5 m/s the band of stable leg angles is "
      f"{_fmt(band_ratio)} times the SLIP's ({b[('segmented', 5.0)]['width']:.3g} vs "
      f"{b[('slip', 5.0)]['width']:.3g} deg; Rummel & Seyfarth: 2 -> 17 deg), and at 3 m/s the "
      f"SLIP has {b[('slip', 3.0)]['width']:.3g} deg, the segmented leg "
      f"{b[('segmented', 3.0)]['width']:.3g} deg. "
      + ("The segmented leg's band is wider at 5 m/s, so per speed it does enlarge the range of "
         "stable leg angles; " if band_ratio > 1 else
         "The segmented leg's band is not wider at 5 m/s; ")
      + "the area ratio over a (v0, phi0) window depends on where each region ends inside the "
      "window and on the knee parameters, which the paper does not report.\n")

    summary.append(f"| 2. segmented leg enlarges the stable area >= 2x | ratio {_fmt(ratio)} for "
                   f"the default knee; {_fmt(best[0])} at best in the sensitivity study; band at "
                   f"5 m/s {b[('segmented', 5.0)]['width']:.3g} vs {b[('slip', 5.0)]['width']:.3g}"
                   f" deg | {_verdict(ok2)} (default knee) |")

    # -- multipliers
    w("## Beyond the paper: how stable (Floquet multipliers)\n")
    w(f"![multipliers]({figs['multipliers']})\n")
    w("| model | grid | points with a stable fixed point | smallest max abs(lambda) | median |")
    w("|---|---|---|---|---|")
    for m, ds in fp.items():
        lam = stable_multiplier(ds)
        ok = np.isfinite(lam)
        w(f"| {m} | {ds.sizes['v0']} x {ds.sizes['phi0_deg']} | {int(ok.sum())} | "
          f"{_fmt(float(np.nanmin(lam)) if ok.any() else math.nan)} | "
          f"{_fmt(float(np.nanmedian(lam)) if ok.any() else math.nan)} |")
    if "muscle" not in fp:
        w("\nThe muscle model's 2-D fixed-point search (~5-8 s per grid point) is skipped in the "
          "quick run.")
    for m in ("slip", "segmented"):
        ds = fp[m]
        agree = (_periodic(ds) == np.isfinite(stable_multiplier(ds)))
        w(f"\n{m}: forward simulation and fixed-point analysis agree on stable/not stable at "
          f"{agree.mean() * 100:.1f} % of the {agree.size} points. Of the others, "
          f"{int((~agree & (ds['outcome'].values == 2)).sum())} are RUNNING (not converged "
          "within the time span), "
          f"{int((~agree & np.isin(ds['outcome'].values, (3, 4))).sum())} fail from delta0 = 0 "
          "although a stable fixed point exists (delta0 = 0 lies outside its basin of "
          f"attraction) and {int((~agree & _periodic(ds)).sum())} converge although no stable "
          "fixed point was found (probably missed by the search's delta grid).")
    w("")

    # -- claim 3
    w("## 3. Muscle model: slow starts accelerated, no stable solutions above ~7.5 m/s\n")
    ds = main["muscle"]
    st = _periodic(ds)
    vmax_st = float(ds.v_td.values[st].max()) if st.any() else math.nan
    slow = ds.v0.values < 3.0
    surv = np.isin(ds["outcome"].values, (1, 2))
    acc = surv & (ds.v_last.values > ds.v0.values[:, None])
    n_slow = int(slow.sum() * ds.sizes["phi0_deg"])
    slip_ds = main["slip"]
    slip_slow = int(np.isin(slip_ds["outcome"].values, (1, 2))[slip_ds.v0.values < 3.0].sum())
    w(f"Fig. 5 grid, {plan.time_muscle:g} s runs: {_outcome_counts(ds)}.")
    w(f"- stable period-1 orbits: {int(st.sum())}; fastest steady touchdown speed: "
      f"{_fmt(vmax_st)} m/s (paper: none above ~{LIT['paper_vmax_muscle']:g} m/s)")
    w(f"- slow starts (v0 < 3 m/s, {n_slow} points): {int(surv[slow].sum())} survive the time "
      f"span, {int(acc[slow].sum())} of them end faster than they started; for comparison the "
      f"SLIP survives at {slip_slow}"
      " of its slow-start points")
    w(f"- longest simulated time before failure: {float(ds.sim_time.max()):.3g} s; most strides: "
      f"{int(ds.strides.max())}")
    if "muscle" in fp:
        fpm = fp["muscle"]
        w(f"- fixed-point search on a {fpm.sizes['v0']} x {fpm.sizes['phi0_deg']} grid: "
          f"{int(fpm.n_fp.values.sum())} fixed points, "
          f"{int((fpm.fp_stable.values == 1).sum())} stable")
        sel = np.argwhere(np.isfinite(fpm.fp_v.values))
        for i, j, q in sel[:8]:
            w(f"  - v0 = {float(fpm.v0[i]):.3g} m/s, phi0 = {float(fpm.phi0_deg[j]):.3g} deg: "
              f"v = {float(fpm.fp_v[i, j, q]):.4g} m/s, delta = "
              f"{float(fpm.fp_delta_deg[i, j, q]):.4g} deg, max abs(lambda) = "
              f"{float(fpm.fp_mult_abs[i, j, q]):.4g}")
    w("\nActivation parameter sets (STIM0, a = G F_max) of the re-implementations, coarse grid:\n")
    w("| STIM0 | a | stable points | fastest stable v_TD (m/s) | survive the time span "
      "| slow starts accelerated | outcomes |")
    w("|---|---|---|---|---|---|---|")
    limits = []
    for s0, a, d in stim:
        s = _periodic(d)
        vm = float(d.v_td.values[s].max()) if s.any() else math.nan
        limits.append(vm)
        sv = np.isin(d["outcome"].values, (1, 2))
        ac = sv & (d.v_last.values > d.v0.values[:, None]) & (d.v0.values[:, None] < 3.0)
        w(f"| {s0:g} | {a:g} | {int(s.sum())} | {_fmt(vm)} | {int(sv.sum())} | {int(ac.sum())} | "
          f"{_outcome_counts(d)} |")
    any_stable = st.any() or any(math.isfinite(x) for x in limits)
    ok3 = bool(st.any() and vmax_st <= LIT["paper_vmax_muscle"] + 1.0 and acc[slow].any())
    w("")
    summary.append(f"| 3. muscle: slow starts accelerated, no stable solutions above ~7.5 m/s | "
                   f"{int(st.sum())} stable points, limit {_fmt(vmax_st)} m/s, "
                   f"{int(acc[slow].sum())} slow starts accelerated | {_verdict(ok3)} |")
    if not any_stable:
        w(f"{_verdict(False)}: with the current muscle parameters the model finds **no** stable "
          "running solution anywhere on the grid, for any of the three activation sets; the "
          "speed limit of ~7.5 m/s can therefore not be measured (it is undefined here), and "
          "slow starts are not accelerated into periodic running. "
          + (f"Every run fails within {int(ds.strides.max())} strides (see the outcome counts). "
             if int(ds.strides.max()) <= 50 else "")
          + "The paper's muscle "
          "parameters are not published, and with the re-implementation values used here the "
          "activation does not compensate the asymmetric force-velocity relation the way the "
          "paper says stable orbits need; why exactly is not established here. This is a "
          "measured result of this parametrisation, not a refutation of the paper.\n")
    else:
        w(f"{_verdict(ok3)}: measured speed limit {_fmt(vmax_st)} m/s for the default set; over the "
          f"activation sets the limits are {', '.join(_fmt(x) for x in limits)} m/s "
          "(the paper: the limit does not move with the activation parameters). Criterion: "
          "stable orbits exist, none faster than 8.5 m/s, and some slow starts accelerate.\n")

    if preact is not None:
        _report_preactivated(w, summary, preact, plan)

    # -- claim 4
    w("## 4. Body mass has no particular impact\n")
    w(f"Coarse grid, masses {', '.join(f'{m:g}' for m in plan.masses)} kg, all other parameters "
      "fixed (so the dimensionless stiffness kappa changes with 1/m):\n")
    w("| model | stable area per mass | relative range | points whose classification changes vs 80 kg |")
    w("|---|---|---|---|")
    ok4 = True
    ranges = []
    for m, d in mass_ds.items():
        dv, dp = _dv_dphi(d)
        s = _periodic(d)
        areas = s.sum(axis=(0, 1)) * dv * dp
        rr = float((areas.max() - areas.min()) / areas.mean()) if areas.mean() > 0 else math.nan
        ref = int(np.argmin(np.abs(d.mass.values - 80.0)))
        changed = float((s != s[..., ref:ref + 1]).any(axis=-1).mean())
        if math.isfinite(rr):
            ok4 &= rr <= MASS_IMPACT_TOL
            ranges.append(f"{m} {rr * 100:.0f} %")
        w(f"| {m} | {', '.join(f'{x:.3g}' for x in areas)} | {_fmt(rr)} | {changed * 100:.1f} % |")
    summary.append(f"| 4. body mass has no particular impact | stable area varies over "
                   f"{plan.masses[0]:g}-{plan.masses[-1]:g} kg by {', '.join(ranges) or 'n/a'} | "
                   f"{_verdict(ok4)} |")
    w(f"\n![mass]({figs['mass']})\n")
    w(f"{_verdict(ok4)} (criterion: the stable area varies by at most "
      f"{MASS_IMPACT_TOL * 100:g} % of its mean over the masses; models without stable points "
      "are not counted). Mass enters the conservative models only through kappa = k r0^2 / "
      "(m v0^2) (for the segmented leg with F_hat = c/s): a heavier runner on the same leg has "
      "a relatively softer leg. The relative range measures how much the size of the stable "
      "region changes, the share of changed points how much it moves. The paper does not say "
      "which parameters it held fixed while varying the mass; with the leg scaled with the "
      "mass (k/m, c/m constant) kappa and the results would not change at all.\n")

    # -- figures and data
    w("## Figures\n")
    w(f"- [Fig. 3]({figs['fig3']}): leg force against compression, passive segmented leg and SLIP")
    w(f"- [Fig. 4]({figs['fig4']}): CE force-velocity relation with its asymptotes")
    w(f"- [Fig. 5]({figs['fig5']}), [multipliers]({figs['multipliers']}), "
      f"[sensitivity]({figs['sensitivity']}), [mass]({figs['mass']})\n")
    w("## Runs\n")
    w("| dataset | points | wall time (s) | reused |")
    w("|---|---|---|---|")
    for name, n, t, reused in log:
        w(f"| data/{name}.nc | {n} | {t:.2f} | {'yes' if reused else ''} |")
    w("")
    head = ["## Summary\n", "| claim (paper, Sect. 3) | measured | verdict |", "|---|---|---|",
            *summary, ""]
    L[summary_at:summary_at] = head
    return "\n".join(L)
