"""Run the reproduction: every study of the plan, every figure, the claims, REPRODUCTION.md.

Datasets go to ``<out>/data/<study>.nc``. A dataset already there with the same sweep key (the
same physics, parameters and grid) is reused; an existing report is only replaced with
``force``. Nothing in the package's own tree is written unless ``out`` points there.
"""

from __future__ import annotations

import functools
import glob
import logging
import math
import os
import time as _time
from dataclasses import dataclass

from .. import legs
from ..engines import REFERENCE
from ..errors import InputError
from ..sweep.checkpoint import atomic_write_text
from ..sweep.dataset import load
from ..sweep.dataset import write as write_dataset
from ..sweep.lock import output_lock
from ..sweep.run import run_and_assemble
from . import claims as C
from .plan import (
    CONTROL_PHI_MAX,
    GEYER_PRESETS,
    MODELS_3,
    NU_VALUES,
    ORBIT_SPEEDS,
    act_values,
    engine_pairs,
    make_plan,
    studies,
)
from .report import Findings, Knee, StudyRun, SummaryRow, summary_rows, write

log = logging.getLogger(__name__)

REPORT = "REPRODUCTION.md"
#: the studies the muscle's gait is read from (:func:`muscle_gait`): its fixed-point scan
#: where the plan has one, else its band
GAIT_STUDIES = ("fp-muscle-band", "muscle-band")
#: resolution of the quick run's figures (the full run's: the house style's 200 dpi)
QUICK_DPI = 100


@dataclass(frozen=True)
class Reproduction:
    path: str                                    #: the report written
    verdicts: list[SummaryRow]                   #: (claim, measured, verdict)
    wall: float                                  #: s


def prepare_output(out: str, *, force: bool) -> str:
    """Create ``out`` (and ``out/data``); refuse an existing report unless ``force``."""
    report = os.path.join(out, REPORT)
    if os.path.exists(report) and not force:
        raise InputError(f"{report} exists; pass --force to replace it (its datasets are reused "
                         "where their sweep key matches)")
    try:
        os.makedirs(os.path.join(out, "data"), exist_ok=True)
    except OSError as e:
        raise InputError(f"cannot create the output directory {out}: {e.strerror}") from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise InputError(f"output directory {out} is not writable")
    return report


class _Runner:
    """Runs (or reuses) each study's sweep and keeps a log of what it did."""

    def __init__(self, out: str, *, workers, scheduler, progress: bool) -> None:
        self.data = os.path.join(out, "data")
        self.workers, self.scheduler, self.progress = workers, scheduler, progress
        self.log: list[StudyRun] = []
        self.paths: dict[str, str] = {}

    def __call__(self, name: str, spec):
        path = os.path.join(self.data, f"{name}.nc")
        ds = None
        if os.path.exists(path):
            try:
                ds = load(path)
            except InputError:
                ds = None
        reused = ds is not None and ds.attrs.get("sweep_key") == spec.key()
        t0 = _time.perf_counter()
        if not reused:  # the dataset as written (reading it back costs ~0.1 s a file)
            ds = run_and_assemble(spec, path, workers=self.workers, scheduler=self.scheduler,
                                  force=True, progress=self.progress,
                                  command=f"bipedmj reproduce ({name})", label=f"study {name}")
        else:
            log.info("reusing %s (same sweep key)", path)
        self.log.append(StudyRun(name, spec.size, _time.perf_counter() - t0, reused))
        self.paths[name] = path
        return ds

    def all(self, specs: dict, warming, side: dict | None = None) -> tuple[dict, dict]:
        """Every study of ``specs`` (by name), those whose kernels ``warming`` (a
        :class:`~.warm.Warming`, or None) has ready first, so the studies run beside the
        compiling rather than after it; ``side``: further jobs by name, each (the names of
        the studies it reads, its kernel pairs, fn(data)), run as soon as those studies are
        done and its kernels ready (before any further study). The datasets in
        the order of ``specs``, and the side jobs' results."""
        todo, data, side, done = dict(specs), {}, dict(side or {}), {}

        def ready(pairs) -> bool:
            return warming is None or all(warming.ready(*pair) for pair in pairs)

        while todo or side:
            job = next((n for n, (needs, pairs, _) in side.items()
                        if not set(needs) & set(todo) and ready(pairs)), None)
            if job is not None:
                done[job] = side.pop(job)[2](data)
                continue
            name = next((n for n, spec in todo.items() if ready(_pairs(spec))), None)
            if name is None:  # nothing to do but wait for the next one's kernels
                pairs = _pairs(next(iter(todo.values()))) if todo else next(iter(side.values()))[1]
                for pair in pairs:
                    warming.wait(*pair)
                continue
            data[name] = self(name, todo.pop(name))
        return {name: data[name] for name in specs}, done


def _pairs(spec) -> tuple[tuple[str, str], ...]:
    """The (leg, engine) kernels a study uses: its engine's, and the reference's (its
    fixed points and perturbations)."""
    model = type(spec.params).model
    return tuple(dict.fromkeys(((model, spec.engine), (model, REFERENCE))))


def reproduce(out: str, *, quick: bool = False, workers: int | None = None,
              scheduler: str | None = None, force: bool = False, progress: bool = True,
              engine: str = "reference") -> Reproduction:
    """Run everything into ``out`` (every study in ``engine``); returns the report's path
    and the verdicts."""
    plan = make_plan(quick, engine)
    report = prepare_output(out, force=force)
    # one reproduction per folder: a second would rewrite the report the first is writing
    with output_lock(report):
        from .stage import recover

        what = recover(out)  # what a stopped run left half-moved or half-written
        if what is not None:
            log.info("%s the report and figures a stopped run left in %s/.staging", what, out)
        return _reproduce_locked(out, report, plan, workers, scheduler, progress)


def _reproduce_locked(out, report, plan, workers, scheduler, progress) -> Reproduction:
    if scheduler != "local":
        return _reproduce(out, report, plan, workers, scheduler, scheduler, progress)
    # one LocalCluster for all sweeps instead of one per sweep (each start costs seconds)
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                      processes=True, dashboard_address=None, silence_logs=50) as cluster:
        return _reproduce(out, report, plan, workers, cluster.scheduler_address, "local",
                          progress)


def _reproduce(out, report, plan, workers, scheduler, label, progress) -> Reproduction:
    t_start = _time.perf_counter()
    run = _Runner(out, workers=workers, scheduler=scheduler, progress=progress)
    specs = studies(plan)
    # a remote cluster's workers keep caches of their own
    warming = _prewarm(specs, workers) if label in (None, "local") else None
    # the boundary study reads the Fig. 5 grids and runs on the reference engine
    side = {"boundaries": ([f"fig5-{m}" for m in MODELS_3] + list(GAIT_STUDIES),
                           [(m, REFERENCE) for m in MODELS_3],
                           lambda data: _boundaries(plan, data, run, workers))}
    try:
        data, done = run.all(specs, warming, side)
        if warming is not None:  # every kernel on disk before the studies that follow
            warming.wait()
            run.log.insert(0, StudyRun("compiling the kernels (once per install, beside the "
                                       "studies)", len(warming.jobs), warming.seconds, False))
    finally:
        if warming is not None:
            warming.close()
    history = _tuning(out, plan, run, workers, scheduler, progress)
    limited = _tuning(out, plan, run, workers, scheduler, progress, limited=True)
    perturb = _perturbations(out, plan, data, run)
    control = _control(out, plan, data, run, workers, progress)
    boundaries = done["boundaries"]
    grf = _grf_study()
    from .stage import commit, staging

    stage = staging(out)  # the new figures and report, moved into place together
    figs = _figures(out, plan, run.paths, workers, into=stage)
    staged = list(figs.values())
    if history is not None:
        figs["tuning"] = os.path.relpath(os.path.join(out, "tune-vmax", "convergence.png"), out)
    findings = judge(plan, data, history, perturb, limited, control, boundaries, grf)
    wall = _time.perf_counter() - t_start
    atomic_write_text(os.path.join(stage, REPORT), write(findings, figs, run.log, wall,
                                                         workers=workers, scheduler=label))
    commit(out, staged + [REPORT])
    return Reproduction(report, summary_rows(findings), wall)


def _tuning(out: str, plan, run: _Runner, workers, scheduler, progress, limited: bool = False):
    """The search for the fastest stable orbit (bipedmj tune muscle --objective vmax) in
    ``out/tune-vmax``, or ``limited`` under the plan's physiological limits in
    ``out/tune-vmax-physiological``, resumed from its log; its history, or None in a plan
    without it."""
    budget = plan.tune_limited_budget if limited else plan.tune_budget
    if not budget:
        return None
    from ..tune.objective import Limits
    from ..tune.search import tune

    name = "tune-vmax-physiological" if limited else "tune-vmax"
    t0 = _time.perf_counter()
    res = tune("vmax", budget=budget, out=os.path.join(out, name),
               workers=workers or os.cpu_count() or 1, scheduler=scheduler, progress=progress,
               force=True, limits=Limits(*plan.tune_limits) if limited else None)
    run.log.append(StudyRun(name, res.evaluations, _time.perf_counter() - t0, False))
    import xarray as xr

    return xr.load_dataset(res.files["history.nc"])


def _control(out: str, plan, data: dict, run: _Runner, workers, progress):
    """Claim 3e: the default muscle's branch of orbits (continued in phi0 from its gait) open
    and closed loop, the Fig. 5 muscle grid under the controller, and the largest steps
    survived at its gait with and without it; saved as ``out/data/control-muscle.nc``. None
    in a plan without it, or without a muscle gait."""
    if not plan.control:
        return None
    from ..analysis.control import design
    from ..analysis.controlled import controlled_branch, controlled_region, describe_cell
    from ..analysis.robustness import robustness, stable_orbit
    from ..sweep.pool import imap_unordered

    mg = muscle_gait(data)
    if mg is None:
        return None
    t0 = _time.perf_counter()
    params, (v0, phi) = legs.get("muscle").params(), mg
    orbit = stable_orbit(params, v0, math.radians(phi))
    branch, edges = controlled_branch(params, math.radians(phi), orbit.v, orbit.delta,
                                      lo=0.0, hi=math.radians(CONTROL_PHI_MAX),
                                      v_max=plan.v_range[1])
    grid = data["fig5-muscle"]
    # the sweeps' pool: a dead worker is seen at once and its run retried, never waited for
    pool = functools.partial(imap_unordered, workers=workers or os.cpu_count() or 1,
                             describe=describe_cell)
    ds = controlled_region(params, branch, grid.v0.values, grid.phi0_deg.values,
                           time=plan.time_muscle, imap=pool, progress=progress, edges=edges)
    c = design(params, math.radians(phi), orbit.v, orbit.delta, method="lqr")
    steps = {}
    for label, ctl in (("open", None), ("closed", c)):
        r = robustness(params, v0, math.radians(phi), kind="step", time=plan.time_muscle,
                       controller=ctl)
        steps[f"step_{label}_down"], steps[f"step_{label}_up"] = r.max_step_down, r.max_step_up
    ds.attrs.update(gait_v=orbit.v, gait_phi0_deg=phi, **steps)
    write_dataset(ds, os.path.join(out, "data", "control-muscle.nc"))
    run.log.append(StudyRun("control-muscle", int(ds["outcome"].size),
                            _time.perf_counter() - t0, False))
    return ds


#: the passive legs' band edges at this speed get their flip classified (m/s), and the
#: seed of the branch there (phi0, delta; deg)
BOUNDARY_SPEED, BOUNDARY_SEED = 5.0, (22.0, 10.0)
#: the fastest stable muscle set (preset) and its orbit's (v m/s, phi0 deg): its branch's end
VMAX_PRESET, VMAX_ORBIT = "vmax", (11.5, 9.25)


def _curve_row(m: str, ds, plan):
    """One passive leg's boundary curves over its Fig. 5 grid, the grid's check, the band at
    BOUNDARY_SPEED with its flip's class, and the MuJoCo engine's edges at the plan's speeds."""
    from ..analysis.continuation import continue_fixed_points
    from ..analysis.curves import check_grid, curves_from_sweep, polygon_area, stable_polygon
    from ..analysis.flips import classify_flip, unstable_side
    from ..analysis.metrics import periodic, stable_area

    t0 = _time.perf_counter()
    params = legs.get(m).params()
    cs = curves_from_sweep(ds, params, max_step=plan.curve_step)
    window = ((float(ds.v0.min()), float(ds.v0.max())),
              (float(ds.phi0_deg.min()), float(ds.phi0_deg.max())))
    poly = stable_polygon(cs["flip"], cs["fold"], *window)
    g = check_grid(ds, poly)
    br = continue_fixed_points(params, BOUNDARY_SPEED,
                               start=tuple(math.radians(x) for x in BOUNDARY_SEED),
                               lo=math.radians(1.0), hi=math.radians(44.0))
    stable = [p for p in br.points if p.stable]
    flips = [b for b in br.of_type("flip") if stable and b.param_value <= stable[0].param + 1e-9]
    folds = [b for b in br.of_type("fold") if stable and b.param_value >= stable[-1].param - 1e-9]
    flip = None
    if flips:
        b = max(flips, key=lambda b: b.param_value)
        fc = classify_flip(params, b.v, b.delta, b.param_value, unstable_side=unstable_side(
            [p.param for p in br.points], [p.stable for p in br.points], b.param_value))
        flip = (b.param_deg, fc.kind + ("" if fc.confirmed else " (not confirmed)"),
                fc.coefficient)
    mujoco = [_engine_edges(params, cs, v) for v in plan.boundary_engine_speeds
              if all(c.v().min() <= v <= c.v().max() for c in cs.values())]
    failed = tuple((v, why) for v, _, _, why in mujoco if why)
    mujoco = [(v, a, b) for v, a, b, why in mujoco if not why]
    return C.CurveRow(m, polygon_area(poly), stable_area(ds),
                      (len(cs["flip"].points), len(cs["fold"].points)), g.stable_inside,
                      int(periodic(ds).sum()), len(g.misplaced), len(g.beyond()), flip,
                      max(b.param_deg for b in folds) if folds else math.nan, tuple(mujoco),
                      _time.perf_counter() - t0, tuple(g.beyond()), failed)


def _engine_edges(params, cs, v: float) -> tuple[float, float, float, str]:
    """(v, |d phi0| of the flip and the fold in degrees, "") of the MuJoCo engine's band
    edges at v against the reference's (each by Newton on its own map, the engine's from
    the reference's point); a landing that does not converge is (v, nan, nan, why), a
    failed item of the report, not the end of the study."""
    from ..analysis.curves import curve_at_speed
    from ..errors import NumericalFailure

    try:
        ref = {k: curve_at_speed(params, k, v, min(c.points, key=lambda q: abs(q.v - v)))
               for k, c in cs.items()}
        diffs = [abs(curve_at_speed(params, k, v, ref[k], engine="mujoco").phi0 - ref[k].phi0)
                 for k in ("flip", "fold")]
    except NumericalFailure as e:
        return v, math.nan, math.nan, str(e)
    return v, math.degrees(diffs[0]), math.degrees(diffs[1]), ""


def _prewarm(specs: dict, workers):
    """A fresh install's kernels, compiling on all workers beside the studies (:mod:`.warm`),
    in the order the studies first use them; None on a warm install."""
    from .warm import prewarm

    order = dict.fromkeys(pair for spec in specs.values() for pair in _pairs(spec))
    return prewarm(list(order), workers or os.cpu_count() or 1)


def _boundaries(plan, data: dict, run: _Runner, workers) -> dict:
    """Stability boundaries by continuation (issue: exact edges): the passive legs' flip and
    fold curves over their Fig. 5 grids, the default muscle's branch from its gait and the
    fastest set's (preset vmax), each to the bifurcation that ends it; and the activation
    sets' branches of ``plan.act_continued`` (claim 3c without its scans)."""
    from ..sweep.pool import call_all
    from .branches import activation_calls, branch_call

    t0 = _time.perf_counter()
    curves = [(_curve_row, (m, data[f"fig5-{m}"], plan), {}, f"the {m} boundary curves")
              for m in MODELS_3 if legs.get(m).conservative]
    mg = muscle_gait(data) or legs.get("muscle").gait[:2]  # else the leg's own stable gait
    # the muscle's branches over the speeds its scans search (past 15 m/s they ran on to
    # 130-220 m/s, a third to a half of their strides)
    branches = [branch_call("default", legs.get("muscle").params(), *mg, speeds=ORBIT_SPEEDS),
                branch_call(f"preset {VMAX_PRESET}", legs.params_for("muscle", VMAX_PRESET),
                            *VMAX_ORBIT, speeds=ORBIT_SPEEDS)]
    calls = curves + branches + activation_calls(plan.act_continued, mg)
    # every curve and branch on a worker of its own (a dead one is retried, then named)
    done = call_all(calls, workers=workers or os.cpu_count() or 1)
    rows, ends = done[:len(curves)], done[len(curves):]
    sets = [act_values(f, g) for f, g in plan.act_continued]
    activation = [(x["stim0"], x["feedback_gain"], e) for x, e in zip(sets, ends[2:], strict=True)]
    wall = _time.perf_counter() - t0
    run.log.append(StudyRun("stability boundaries (continuation)", len(calls),
                            wall, False))
    return {"rows": rows, "branches": [b for b in ends[:2] if b is not None],
            "activation": activation, "seconds": wall}


def _grf_study() -> list:
    """Each paper leg's GRF over one stance of its stable gait (Leg.gait), with the
    impulse's balance against the momentum change."""
    import numpy as np

    from ..analysis.grf import stance_grf

    rows = []
    for m in MODELS_3:
        leg = legs.get(m)
        v, phi0, delta = leg.gait
        p = leg.params()
        g = stance_grf(p, v, math.radians(delta), math.radians(phi0))
        jx, jz = g.impulse()
        err = np.hypot(jx - p.mass * (g.v_lo[0] - g.v_td[0]),
                       jz - g.weight * g.stance_time - p.mass * (g.v_lo[1] - g.v_td[1]))
        rows.append(C.GrfRow(m, v, phi0, g.touchdown_bw, g.peak_bw, g.t_peak, g.stance_time,
                             float(err / (p.mass * v))))
    return rows


def muscle_gait(data: dict) -> tuple[float, float] | None:
    """(v m/s, phi0 deg) of the default muscle's most stable orbit: from the band's
    fixed-point scan, else from a stable point of its forward runs; None if it has none."""
    from ..analysis.metrics import periodic

    fpd = data.get(GAIT_STUDIES[0])
    if fpd is not None:
        orbits = C.stable_orbits(fpd)
        if orbits:
            best = min(orbits, key=lambda o: o.max_abs_multiplier)
            return best.v, best.phi0
    ds = data[GAIT_STUDIES[1]]
    st = periodic(ds)
    if st.any():
        i, j = (int(k[0]) for k in (st.nonzero()))
        return float(ds.v_td.values[i, j]), float(ds.phi0_deg.values[j])
    return None


def _perturbations(out: str, plan, data: dict, run: _Runner) -> dict:
    """Steps, obstacles and basins at each leg's gait (the paper's future work): the records
    by (model, engine, kind), the basins by model; saved to ``out/data``."""
    import json

    from ..analysis.basins import basin_dataset
    from ..analysis.robustness import KINDS, robustness, stable_orbit
    from .plan import ROBUST_GAITS

    t0 = _time.perf_counter()
    gaits = dict(ROBUST_GAITS)
    mg = muscle_gait(data)
    if mg is not None:
        gaits["muscle"] = mg
    records, basins = {}, {}
    for m, (v0, phi) in gaits.items():
        params = legs.get(m).params()
        for engine in plan.robust_engines:
            for kind in KINDS:
                records[(m, engine, kind)] = robustness(params, v0, math.radians(phi),
                                                        kind=kind, engine=engine,
                                                        time=plan.time)
        two_d = legs.get(m).map_dim == 2  # a basin over (v, delta), not delta alone
        if not two_d or plan.muscle_basin is not None:
            nv, nd = plan.muscle_basin or (21, 46)
            orbit = stable_orbit(params, v0, math.radians(phi))
            basins[m] = basin_dataset(params, v0, math.radians(phi), orbit, time=plan.time,
                                      n_v=nv, n_delta=nd if two_d else None)
            write_dataset(basins[m], os.path.join(out, "data", f"basin-{m}.nc"))
    doc = [{"model": m, "engine": e, "kind": k, "v0": r.v0, "phi0_deg": math.degrees(r.phi0),
            "orbit_v": r.orbit.v, "orbit_delta_deg": r.orbit.delta_deg,
            "max_step_down_m": r.max_step_down, "max_step_up_m": r.max_step_up}
           for (m, e, k), r in records.items()]
    atomic_write_text(os.path.join(out, "data", "robustness.json"), json.dumps(doc, indent=1))
    run.log.append(StudyRun("robustness, basins", len(records), _time.perf_counter() - t0,
                            False))
    return {"records": records, "basins": basins, "gaits": gaits}


def _figures(out: str, plan, paths: dict[str, str], workers: int | None = None,
             into: str | None = None) -> dict[str, str]:
    """Draw every figure, on ``workers`` local processes (each figure is independent), into
    the folder ``into`` (default ``out``); their file names, by figure."""
    groups = {"fig3": [], "fig4": [], "fig5": [paths[f"fig5-{m}"] for m in MODELS_3],
              "engines": [paths[n] for pair in engine_pairs(plan).values() for n in pair],
              "multipliers": [p for n, p in paths.items() if n in ("fp-slip", "fp-segmented",
                                                                    "fp-muscle")],
              "sensitivity": [p for n, p in paths.items() if n.startswith("sens-")],
              "mass": [paths[f"mass-{m}"] for m in MODELS_3]}
    groups["muscle-band"] = [paths["muscle-band"]]  # Fig. 5 of the muscle's band, finely
    groups["grf"] = []  # the legs' ground-reaction forces, from their gaits
    groups["robustness"] = [paths["robust-slip"], paths["robust-segmented"]]
    groups["basins"] = [p for m in MODELS_3
                        for p in glob.glob(os.path.join(out, "data", f"basin-{m}.nc"))]
    groups["nu"] = ([p for n, p in paths.items() if n.startswith("nu-")]
                    + [paths["sens-segmented-c705-psi170"], paths["band-segmented"]])
    into = into or out
    jobs = [("fig5" if name == "muscle-band" else name, files, os.path.join(into, f"{name}.png"),
             {}) for name, files in groups.items()]
    if not plan.quick:  # the boundaries by continuation (~40 s of continuation)
        jobs += [("fig5", groups["fig5"], os.path.join(into, "fig5-boundaries.png"),
                  {"boundaries": True}),
                 ("bifurcation", [], os.path.join(into, "bifurcation.png"), {})]
    _draw(jobs, QUICK_DPI if plan.quick else None, min(len(jobs), workers or os.cpu_count() or 1))
    return {os.path.splitext(os.path.basename(j[2]))[0]: os.path.basename(j[2]) for j in jobs}


def _draw(jobs, dpi, workers: int) -> None:
    """make_figure for each (name, files, out), in this process or on forked workers (as the
    sweeps' pool: they die with this process and stop with it)."""
    from ..figures import make_figure

    if workers <= 1:
        for name, files, path, options in jobs:
            make_figure(name, files, path, dpi=dpi, options=options or None)
        return
    import multiprocessing as mp
    import sys
    from concurrent.futures import ProcessPoolExecutor

    from ..sweep.pool import die_with_parent

    ctx = mp.get_context("fork" if sys.platform.startswith("linux") else "spawn")
    with ProcessPoolExecutor(workers, mp_context=ctx, initializer=die_with_parent,
                             initargs=(os.getpid(),)) as pool:
        futures = [pool.submit(make_figure, name, files, path, dpi=dpi,
                               options=options or None)
                   for name, files, path, options in jobs]
        try:
            for f in futures:
                f.result()  # a figure's error is raised here, naming its file
        except BaseException:
            for f in futures:
                f.cancel()
            raise


def judge(plan, data: dict, history=None, perturb=None, limited=None, control=None,
          boundaries=None, grf=None) -> Findings:
    """Every claim's record from the datasets of the plan's studies (by name), the history
    of the search for the fastest stable orbit (None: not run), the perturbation studies
    (:func:`_perturbations`), the constrained search's history and the controller's study
    (:func:`_control`; None: not run)."""
    main = {m: data[f"fig5-{m}"] for m in MODELS_3}
    fp = {m: data[f"fp-{m}"] for m in MODELS_3 if f"fp-{m}" in data}
    sens = [(float(ds.attrs["param_knee_stiffness"]), float(ds.attrs["param_knee_rest_angle_deg"]),
             ds) for n, ds in data.items() if n.startswith("sens-segmented-")]
    presets = [(name, data[f"muscle-{name}"]) for name in GEYER_PRESETS]
    runs = [(act_values(f, g)["stim0"], act_values(f, g)["feedback_gain"],
             data[f"fp-muscle-act{f:g}x{g:g}"]) for f, g in plan.act_factors]
    from ..figures.laws import HUMAN_PEAK_BW, HUMAN_SPEED

    seg, muscle = legs.get("segmented").params(), legs.get("muscle").params()
    bd = C.judge_boundaries(boundaries)
    ends = {e.label: e for e in bd.branches} if bd is not None else {}
    return Findings(
        plan=plan, fig5=C.summarize_fig5(main), energy=C.judge_energy(main),
        area=C.judge_area(main, data["sens-slip"], sens,
                          {m: data[f"band-{m}"] for m in ("slip", "segmented")}),
        multipliers=C.summarize_multipliers(fp),
        muscle=C.judge_muscle(main["muscle"], main["slip"], presets, fp.get("muscle"),
                              band=data["muscle-band"],
                              limit=ends["default"].fastest if "default" in ends else None),
        band=C.judge_band(data["muscle-band"], data.get("muscle-band-exact-fv"),
                          data.get("fp-muscle-band"), C.default_ce_state(muscle),
                          ORBIT_SPEEDS),
        activation=C.judge_activation(runs, ORBIT_SPEEDS,
                                      (boundaries or {}).get("activation")),
        tuning=C.judge_tuning(history, ends.get(f"preset {VMAX_PRESET}")),
        limited_tuning=C.judge_limited_tuning(limited, plan.tune_limits),
        control=C.judge_control(control, main["muscle"], plan.tune_limits),
        boundaries=bd,
        grf=C.judge_grf(grf, (HUMAN_PEAK_BW, HUMAN_SPEED)),
        mass=C.judge_mass({m: data[f"mass-{m}"] for m in MODELS_3}),
        symmetry=C.judge_symmetry({m: (legs.get(m).params(), ds) for m, ds in fp.items()}),
        nu=C.judge_nu({nu: (data[f"nu-slip-{nu:g}"], data.get(f"nu-slip-{nu:g}-mujoco"))
                       for nu in NU_VALUES},
                      {nu: (data[f"nu-band-slip-{nu:g}"],
                            data.get(f"nu-band-slip-{nu:g}-mujoco")) for nu in NU_VALUES},
                      data["sens-segmented-c705-psi170"], data["band-segmented"]),
        robustness=C.judge_robustness(perturb or {}, {m: data[f"robust-{m}"]
                                                      for m in ("slip", "segmented")}),
        engines=C.judge_engines({m: (data[r], data[e]) for m, (r, e) in
                                 engine_pairs(plan).items()}),
        knee=Knee(seg.knee_stiffness, math.degrees(seg.knee_rest_angle), seg.segment_length),
        slip_stiffness=legs.get("slip").params().stiffness)
