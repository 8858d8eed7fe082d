"""The muscle tuning search: scipy's differential evolution over :data:`.space.SPACE`.

Every evaluation is appended to ``OUT/evaluations.jsonl`` as it finishes. The search is
deterministic (a seeded population; the objective is a pure function of the candidate), so
a stopped run started again with the same settings replays the same candidates and takes
the logged ones from the log: it resumes where it stopped. The run writes

* ``best.json``  -- the best parameter set, its scores, and the default's for comparison;
* ``history.nc`` -- every evaluation (candidate, scores, generation) as an xarray Dataset;
* ``convergence.png`` -- the best objective so far against evaluations.
"""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field

import numpy as np

from ..errors import InputError
from ..legs.muscle import MuscleParams
from . import objective as O
from .space import NAMES, SPACE, bounds, params_of

#: population members per searched parameter (scipy's popsize)
POPSIZE = 8
#: weight of the surviving-point count added to the objective as a tie-breaker, so
#: candidates without a stable point still rank by how close they come to running
SURVIVAL_WEIGHT = 1e-3
LOG, RUN, BEST, HISTORY, CONVERGENCE = ("evaluations.jsonl", "run.json", "best.json",
                                        "history.nc", "convergence.png")


@dataclass
class TuneResult:
    objective: str
    best_x: np.ndarray
    best: O.Candidate
    default: O.Candidate
    evaluations: int
    out: str
    files: dict[str, str] = field(default_factory=dict)

    def best_params(self, base: MuscleParams | None = None) -> MuscleParams:
        return params_of(self.best_x, base or MuscleParams())


def energy(c: O.Candidate, objective: str) -> float:
    """What the search minimises: minus the objective (plus the survival tie-breaker); a
    candidate outside the limits scores its touchdown force above them (> 0), so the search
    moves towards the limits."""
    if not c.feasible:
        return 1.0 + c.touchdown_bw
    return -(c.score(objective) + SURVIVAL_WEIGHT * (c.n_periodic + c.n_near + c.n_running))


def _evaluate_vector(x, base: MuscleParams, limits: O.Limits | None = None
                     ) -> tuple[tuple[float, ...], dict]:
    params = params_of(x, base)
    cand = O.evaluate(params) if limits is None else O.evaluate(params, limits=limits)
    return tuple(float(v) for v in x), cand.as_dict()


class _Evaluator:
    """The map-like callable differential evolution calls with each generation: logged
    candidates come from the log, the others run on the executor and are logged."""

    def __init__(self, out, base, objective, imap, bar, limits=None):
        from functools import partial

        self.path = os.path.join(out, LOG)
        self.base, self.objective, self.imap, self.bar = base, objective, imap, bar
        self.fn = partial(_evaluate_vector, limits=limits) if limits else _evaluate_vector
        self.cache: dict[tuple[float, ...], O.Candidate] = {}
        self.order: list[tuple[float, ...]] = []
        self.generation = 0
        self.generations: list[int] = []
        if os.path.exists(self.path):
            with open(self.path) as f:
                for line in f:
                    if line.strip():
                        rec = json.loads(line)
                        self.cache[tuple(rec["x"])] = O.Candidate(**rec["candidate"])

    def __call__(self, func, population):
        keys = [tuple(float(v) for v in x) for x in population]
        todo = list(dict.fromkeys(k for k in keys if k not in self.cache))
        self.bar.update(len(keys) - len(todo))
        with open(self.path, "a") as log:
            for k, cand in self.imap(self.fn, todo, self.base):
                self.cache[k] = O.Candidate(**cand)
                log.write(json.dumps({"x": list(k), "candidate": cand}) + "\n")
                log.flush()
                self.bar.update(1)
        for k in keys:
            self.order.append(k)
            self.generations.append(self.generation)
        self.generation += 1
        return [energy(self.cache[k], self.objective) for k in keys]


def _local_imap(workers: int):
    """imap(fn, items, base) on forked processes that die with this one; a worker that dies
    is seen at once and its candidate retried (bipedmj.sweep.pool)."""
    from functools import partial

    from ..sweep.pool import imap_unordered

    if workers == 1:
        def serial(fn, items, base):
            for x in items:
                yield fn(x, base)
        return serial, None

    def imap(fn, items, base):
        yield from imap_unordered(partial(fn, base=base), list(items), workers=workers,
                                  describe=lambda x: f"the candidate {list(x)}")
    return imap, None


def _dask_imap(scheduler: str, workers: int | None):
    from dask.distributed import Client, LocalCluster, as_completed

    if scheduler == "local":
        cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                               processes=True, dashboard_address=None, silence_logs=50)
        client = Client(cluster)
    else:
        from ..sweep.executors import connect_client

        client = connect_client(scheduler)

    def imap(fn, items, base):
        futures = client.map(fn, list(items), base=base, pure=False)
        for f in as_completed(futures):
            yield f.result()
    return imap, client


def limited_bounds(base: MuscleParams, limits: O.Limits | None) -> list[tuple[float, float]]:
    """The search bounds; with a touchdown-force limit, STIM0's upper bound lowered to where
    the touchdown force reaches it with the CE at its optimal length (the force is STIM0
    times the fully activated one, and largest at l_opt): the search is not spent on sets
    the limit refuses."""
    out = bounds()
    if limits is None or limits.touchdown_bw is None:
        return out
    k = NAMES.index("stim0")
    full = O.touchdown_force_bw(params_of([1.0 if n == "stim0" else
                                           (1.0 if n == "ce_touchdown_length" else
                                            getattr(base, n)) for n in NAMES], base))
    lo, hi = out[k]
    top = limits.touchdown_bw / full
    if not top > lo:  # an empty range: every set the search could try breaks the limit
        raise InputError(
            f"--max-touchdown-bw {limits.touchdown_bw:g}: no STIM0 in the search's range "
            f"[{lo:g}, {hi:g}] lands below it (STIM0 = {lo:g} lands with "
            f"{lo * full:.3g} BW at the CE's optimal length); raise the limit")
    out[k] = (lo, min(hi, top))
    return out


def _run_config(objective, seed, base, limits=None) -> dict:
    """What fixes the sequence of candidates (the budget only says how far to follow it)."""
    lim = limits.as_dict() if limits is not None else {}
    return {"objective": objective, "scores_version": O.SCORES_VERSION, "seed": seed,
            "popsize": POPSIZE,
            "space": [[b.name, b.lo, b.hi] for b in SPACE], "grid_v0": list(O.GRID_V0),
            "grid_phi0_deg": list(O.GRID_PHI0), "base": base.cli_dict(),
            **({"limits": lim} if lim else {})}


def _prepare(out, config, force):
    os.makedirs(out, exist_ok=True)
    path = os.path.join(out, RUN)
    if os.path.exists(path):
        with open(path) as f:
            old = json.load(f)
        if old != json.loads(json.dumps(config)):
            if not force:
                raise InputError(f"{out} holds a search with other settings ({path}); "
                                 f"use another --out, or --force to start afresh")
            for name in (LOG, BEST, HISTORY, CONVERGENCE):
                if os.path.exists(os.path.join(out, name)):
                    os.remove(os.path.join(out, name))
    with open(path, "w") as f:
        json.dump(config, f, indent=1)


def tune(objective: str = "area", *, budget: int = 200, seed: int = 0, out: str = "tune",
         workers: int = 1, scheduler: str | None = None, base: MuscleParams | None = None,
         progress: bool = True, force: bool = False, limits: O.Limits | None = None
         ) -> TuneResult:
    """Search the activation parameters and the CE's touchdown operating point for the
    largest ``objective`` (:data:`.objective.OBJECTIVES`) within ``budget`` evaluations,
    within the physiological ``limits`` if given (:class:`.objective.Limits`)."""

    if objective not in O.OBJECTIVES:
        raise InputError(f"unknown objective {objective!r}; choose one of "
                         f"{', '.join(O.OBJECTIVES)}")
    per_generation = POPSIZE * len(SPACE)
    if budget < per_generation:
        raise InputError(f"--budget must be >= {per_generation} (one generation), got {budget}")
    base = base or MuscleParams()
    # every input checked before anything is written (nothing half-written on disk)
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) \
            or not 0 <= seed < 2 ** 32:
        raise InputError(f"--seed must be a whole number in [0, 2^32), got {seed!r}")
    limited_bounds(base, limits)  # an empty STIM0 range under the touchdown limit
    try:
        os.makedirs(out, exist_ok=True)
    except OSError as e:
        raise InputError(f"cannot create --out {out}: {e.strerror}") from None
    from ..sweep.lock import output_lock

    # one search per folder: a second would interleave its evaluations with this one's log
    with output_lock(os.path.join(out, "search")):
        return _tune_locked(objective, budget, seed, out, (workers, scheduler), base, progress,
                            force, (per_generation, limits))


def _tune_locked(objective, budget, seed, out, executor, base, progress, force,
                 setup) -> TuneResult:
    from scipy.optimize import differential_evolution
    from tqdm.auto import tqdm

    workers, scheduler = executor
    per_generation, limits = setup
    _prepare(out, _run_config(objective, seed, base, limits), force)
    generations = budget // per_generation
    imap, closer = (_dask_imap(scheduler, workers) if scheduler else _local_imap(workers))
    bar = tqdm(total=generations * per_generation, desc=f"tune muscle ({objective})",
               unit="eval", disable=not progress, leave=False)
    try:
        ev = _Evaluator(out, base, objective, imap, bar, limits)
        differential_evolution(lambda x: 0.0, limited_bounds(base, limits), seed=seed,
                               popsize=POPSIZE,
                                     maxiter=generations - 1, polish=False, tol=0.0, atol=-1.0,
                                     updating="deferred", workers=ev, init="latinhypercube")
        default = O.evaluate(base) if limits is None else O.evaluate(base, limits=limits)
    finally:
        bar.close()
        if closer is not None:
            (closer.terminate if hasattr(closer, "terminate") else closer.close)()
    key = min(ev.order, key=lambda k: energy(ev.cache[k], objective))  # = res.x
    result = TuneResult(objective, np.asarray(key), ev.cache[key], default, len(ev.order), out)
    result.files = _write_outputs(result, ev, base)
    return result


def _write_outputs(result: TuneResult, ev: _Evaluator, base: MuscleParams) -> dict[str, str]:
    from ..figures.tune import convergence
    from ..sweep.dataset import write as write_dataset

    files = {name: os.path.join(result.out, name) for name in (BEST, HISTORY, CONVERGENCE)}
    ds = history_dataset(ev, result.objective)
    write_dataset(ds, files[HISTORY])  # atomic; a full disk is a RunError
    best = result.best_params(base)
    doc = {"objective": result.objective, "description": O.OBJECTIVES[result.objective],
           "value": result.best.score(result.objective),
           "default_value": result.default.score(result.objective),
           "params": {n: getattr(best, n) for n in NAMES},
           "knee_ref_angle_deg": math.degrees(best.reference_knee_angle),
           "best": result.best.as_dict(), "default": result.default.as_dict(),
           "evaluations": result.evaluations, "distinct": len(ev.cache)}
    with open(files[BEST] + ".part", "w") as f:
        json.dump(doc, f, indent=2)
    os.replace(files[BEST] + ".part", files[BEST])
    convergence(ds, files[CONVERGENCE], default=result.default.score(result.objective))
    return files


def history_dataset(ev: _Evaluator, objective: str):
    """Every evaluation in order: the candidate, its scores, its generation."""
    import xarray as xr

    x = np.array(ev.order)
    cands = [ev.cache[k] for k in ev.order]
    data = {b.name: ("evaluation", x[:, i], {"units": b.unit, "search_bounds": [b.lo, b.hi],
                                              "long_name": b.reason})
            for i, b in enumerate(SPACE)}
    for k in O.Candidate.__dataclass_fields__:
        data[k] = ("evaluation", np.array([getattr(c, k) for c in cands]))
    data["generation"] = ("evaluation", np.array(ev.generations))
    data["objective"] = ("evaluation", np.array([c.score(objective) for c in cands]),
                         {"long_name": O.OBJECTIVES[objective]})
    return xr.Dataset(data, coords={"evaluation": np.arange(len(cands))},
                      attrs={"title": "bipedmj muscle tuning: differential evolution history",
                             "objective": objective, "grid_v0": list(O.GRID_V0),
                             "grid_phi0_deg": list(O.GRID_PHI0)})
