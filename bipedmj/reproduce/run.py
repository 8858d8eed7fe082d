"""Run the reproduction: every study of the plan, every figure, the claims, REPRODUCTION.md.

Datasets go to ``<out>/data/<study>.nc``. A dataset already there with the same sweep key (the
same physics, parameters and grid) is reused; an existing report is only replaced with
``force``. Nothing in the package's own tree is written unless ``out`` points there.
"""

from __future__ import annotations

import logging
import math
import os
import time as _time
from dataclasses import dataclass

from ..errors import InputError
from ..params import MODELS
from ..sweep.checkpoint import atomic_write_text
from ..sweep.dataset import load
from ..sweep.run import run_sweep
from . import claims as C
from .plan import (
    ACT_V0,
    MODELS_3,
    PREACT_V0,
    STIM_SETS,
    engine_pairs,
    make_plan,
    preactivated_values,
    studies,
)
from .report import Findings, summary_rows, write

log = logging.getLogger(__name__)

REPORT = "REPRODUCTION.md"


@dataclass(frozen=True)
class Reproduction:
    path: str                                    #: the report written
    verdicts: list[tuple[str, str, str]]         #: (claim, measured, verdict)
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
        self.log: list[tuple[str, int, float, bool]] = []
        self.paths: dict[str, str] = {}

    def __call__(self, name: str, spec):
        path = os.path.join(self.data, f"{name}.nc")
        reused = False
        if os.path.exists(path):
            try:
                reused = load(path).attrs.get("sweep_key") == spec.key()
            except InputError:
                reused = False
        t0 = _time.perf_counter()
        if not reused:
            run_sweep(spec, path, workers=self.workers, scheduler=self.scheduler, force=True,
                      progress=self.progress, command=f"bipedmj reproduce ({name})",
                      label=f"study {name}")
        else:
            log.info("reusing %s (same sweep key)", path)
        self.log.append((name, spec.size, _time.perf_counter() - t0, reused))
        self.paths[name] = path
        return load(path)


def reproduce(out: str, *, quick: bool = False, workers: int | None = None,
              scheduler: str | None = None, force: bool = False, progress: bool = True,
              engine: str = "reference") -> Reproduction:
    """Run everything into ``out`` (every study in ``engine``); returns the report's path
    and the verdicts."""
    plan = make_plan(quick, engine)
    report = prepare_output(out, force=force)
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
    figs = _figures(out, plan, run.paths)
    findings = judge(plan, data)
    wall = _time.perf_counter() - t_start
    atomic_write_text(report, write(findings, figs, run.log, wall, workers=workers,
                                    scheduler=label))
    return Reproduction(report, summary_rows(findings), wall)


def _figures(out: str, plan, paths: dict[str, str]) -> dict[str, str]:
    from ..figures import make_figure

    groups = {"fig3": [], "fig4": [], "fig5": [paths[f"fig5-{m}"] for m in MODELS_3],
              "engines": [paths[n] for pair in engine_pairs(plan).values() for n in pair],
              "multipliers": [p for n, p in paths.items() if n in ("fp-slip", "fp-segmented",
                                                                    "fp-muscle")],
              "sensitivity": [p for n, p in paths.items() if n.startswith("sens-")],
              "mass": [paths[f"mass-{m}"] for m in MODELS_3]}
    figs = {}
    for name, files in groups.items():
        make_figure(name, files, os.path.join(out, f"{name}.png"))
        figs[name] = f"{name}.png"
    return figs


def judge(plan, data: dict) -> Findings:
    """Every claim's record from the datasets of the plan's studies (by name)."""
    main = {m: data[f"fig5-{m}"] for m in MODELS_3}
    fp = {m: data[f"fp-{m}"] for m in MODELS_3 if f"fp-{m}" in data}
    sens = [(float(ds.attrs["param_knee_stiffness"]), float(ds.attrs["param_knee_rest_angle_deg"]),
             ds) for n, ds in data.items() if n.startswith("sens-segmented-")]
    stim = [(s0, a, data[f"muscle-stim{s0:g}-a{a:g}"]) for s0, a in STIM_SETS]
    runs = [(s0, a, data[f"fp-muscle-preactivated-stim{s0:g}-a{a:g}"]) for s0, a in plan.act_sets]
    seg, muscle = MODELS["segmented"](), MODELS["muscle"]()
    return Findings(
        plan=plan, fig5=C.summarize_fig5(main), energy=C.judge_energy(main),
        area=C.judge_area(main, data["sens-slip"], sens,
                          {m: data[f"band-{m}"] for m in ("slip", "segmented")}),
        multipliers=C.summarize_multipliers(fp),
        muscle=C.judge_muscle(main["muscle"], main["slip"], stim, fp.get("muscle")),
        preactivated=C.judge_preactivated(data["muscle-preactivated"],
                                          data["fp-muscle-preactivated"], preactivated_values(),
                                          C.default_ce_state(muscle),
                                          (0.3 * PREACT_V0, 2.5 * PREACT_V0)),
        activation=C.judge_activation(runs, (0.3 * ACT_V0, 2.5 * ACT_V0)),
        mass=C.judge_mass({m: data[f"mass-{m}"] for m in MODELS_3}),
        engines=C.judge_engines({m: (data[r], data[e]) for m, (r, e) in
                                 engine_pairs(plan).items()}),
        knee=(seg.knee_stiffness, math.degrees(seg.knee_rest_angle), seg.segment_length),
        slip_stiffness=MODELS["slip"]().stiffness)
