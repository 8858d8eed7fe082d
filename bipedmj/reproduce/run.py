"""Run the reproduction: every study of the plan, every figure, the claims, REPRODUCTION.md.

Datasets go to ``<out>/data/<study>.nc``. A dataset already there with the same sweep key (the
same physics, parameters and grid) is reused; an existing report is only replaced with
``force``. Nothing in the package's own tree is written unless ``out`` points there.
"""

from __future__ import annotations

import glob
import logging
import math
import os
import time as _time
from dataclasses import dataclass

from .. import legs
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
    ORBIT_V0,
    act_values,
    engine_pairs,
    make_plan,
    studies,
)
from .report import Findings, Knee, StudyRun, SummaryRow, summary_rows, write

log = logging.getLogger(__name__)

REPORT = "REPRODUCTION.md"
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


def reproduce(out: str, *, quick: bool = False, workers: int | None = None,
              scheduler: str | None = None, force: bool = False, progress: bool = True,
              engine: str = "reference") -> Reproduction:
    """Run everything into ``out`` (every study in ``engine``); returns the report's path
    and the verdicts."""
    plan = make_plan(quick, engine)
    report = prepare_output(out, force=force)
    # one reproduction per folder: a second would rewrite the report the first is writing
    with output_lock(report):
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
    data = {name: run(name, spec) for name, spec in studies(plan).items()}
    history = _tuning(out, plan, run, workers, scheduler, progress)
    limited = _tuning(out, plan, run, workers, scheduler, progress, limited=True)
    perturb = _perturbations(out, plan, data, run)
    control = _control(out, plan, data, run, workers, progress)
    figs = _figures(out, plan, run.paths, workers)
    if history is not None:
        figs["tuning"] = os.path.relpath(os.path.join(out, "tune-vmax", "convergence.png"), out)
    findings = judge(plan, data, history, perturb, limited, control)
    wall = _time.perf_counter() - t_start
    atomic_write_text(report, write(findings, figs, run.log, wall, workers=workers,
                                    scheduler=label))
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
    from ..analysis.controlled import controlled_branch, controlled_region
    from ..analysis.robustness import robustness, stable_orbit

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
    ds = controlled_region(params, branch, grid.v0.values, grid.phi0_deg.values,
                           time=plan.time_muscle, workers=workers or os.cpu_count() or 1,
                           progress=progress, edges=edges)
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


def muscle_gait(data: dict) -> tuple[float, float] | None:
    """(v m/s, phi0 deg) of the default muscle's most stable orbit: from the band's
    fixed-point scan, else from a stable point of its forward runs; None if it has none."""
    from ..analysis.metrics import periodic

    fpd = data.get("fp-muscle-band")
    if fpd is not None:
        orbits = C.stable_orbits(fpd)
        if orbits:
            best = min(orbits, key=lambda o: o.max_abs_multiplier)
            return best.v, best.phi0
    ds = data["muscle-band"]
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


def _figures(out: str, plan, paths: dict[str, str], workers: int | None = None
             ) -> dict[str, str]:
    """Draw every figure, on ``workers`` local processes (each figure is independent)."""
    groups = {"fig3": [], "fig4": [], "fig5": [paths[f"fig5-{m}"] for m in MODELS_3],
              "engines": [paths[n] for pair in engine_pairs(plan).values() for n in pair],
              "multipliers": [p for n, p in paths.items() if n in ("fp-slip", "fp-segmented",
                                                                    "fp-muscle")],
              "sensitivity": [p for n, p in paths.items() if n.startswith("sens-")],
              "mass": [paths[f"mass-{m}"] for m in MODELS_3]}
    groups["muscle-band"] = [paths["muscle-band"]]  # Fig. 5 of the muscle's band, finely
    groups["robustness"] = [paths["robust-slip"], paths["robust-segmented"]]
    groups["basins"] = [p for m in MODELS_3
                        for p in glob.glob(os.path.join(out, "data", f"basin-{m}.nc"))]
    groups["nu"] = ([p for n, p in paths.items() if n.startswith("nu-")]
                    + [paths["sens-segmented-c705-psi170"], paths["band-segmented"]])
    jobs = [("fig5" if name == "muscle-band" else name, files, os.path.join(out, f"{name}.png"))
            for name, files in groups.items()]
    _draw(jobs, QUICK_DPI if plan.quick else None, min(len(jobs), workers or os.cpu_count() or 1))
    return {name: f"{name}.png" for name in groups}


def _draw(jobs, dpi, workers: int) -> None:
    """make_figure for each (name, files, out), in this process or on forked workers (as the
    sweeps' pool: they die with this process and stop with it)."""
    from ..figures import make_figure

    if workers <= 1:
        for name, files, path in jobs:
            make_figure(name, files, path, dpi=dpi)
        return
    import multiprocessing as mp
    import sys
    from concurrent.futures import ProcessPoolExecutor

    from ..sweep.executors import die_with_parent

    ctx = mp.get_context("fork" if sys.platform.startswith("linux") else "spawn")
    with ProcessPoolExecutor(workers, mp_context=ctx, initializer=die_with_parent,
                             initargs=(os.getpid(),)) as pool:
        futures = [pool.submit(make_figure, name, files, path, dpi=dpi)
                   for name, files, path in jobs]
        try:
            for f in futures:
                f.result()  # a figure's error is raised here, naming its file
        except BaseException:
            for f in futures:
                f.cancel()
            raise


def judge(plan, data: dict, history=None, perturb=None, limited=None, control=None
          ) -> Findings:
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
    seg, muscle = legs.get("segmented").params(), legs.get("muscle").params()
    return Findings(
        plan=plan, fig5=C.summarize_fig5(main), energy=C.judge_energy(main),
        area=C.judge_area(main, data["sens-slip"], sens,
                          {m: data[f"band-{m}"] for m in ("slip", "segmented")}),
        multipliers=C.summarize_multipliers(fp),
        muscle=C.judge_muscle(main["muscle"], main["slip"], presets, fp.get("muscle")),
        band=C.judge_band(data["muscle-band"], data.get("muscle-band-exact-fv"),
                          data.get("fp-muscle-band"), C.default_ce_state(muscle),
                          (0.3 * ORBIT_V0, 2.5 * ORBIT_V0)),
        activation=C.judge_activation(runs, (0.3 * ORBIT_V0, 2.5 * ORBIT_V0)),
        tuning=C.judge_tuning(history),
        limited_tuning=C.judge_limited_tuning(limited, plan.tune_limits),
        control=C.judge_control(control, main["muscle"], plan.tune_limits),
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
