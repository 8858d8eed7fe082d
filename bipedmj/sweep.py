"""Parameter studies over (v0, phi0[, mass]): the paper's Fig. 5 grids, in parallel, resumable.

Every grid point is independent: the forward simulation from the touchdown state
(v0, delta0) for ``time`` seconds, classified by :class:`~bipedmj.poincare.Outcome`, and
recorded as the paper does (``v_td``/``delta_td_deg`` are the steady touchdown state of a
stable period-1 orbit, 0 where there is none). Optionally every fixed point of the return
map with its Floquet multipliers is recorded as well.

Execution. The grid is flattened in C order (v0, phi0_deg[, mass]); the points not yet done
are cut into chunks of consecutive indices and evaluated serially, on a local process pool
or on a Dask cluster. Each finished chunk is saved at once as ``chunk-<first>-<last>.npz``
(written to a temporary name, then renamed) in a checkpoint directory next to the output,
``<out>.partial-<key>/``, where ``key`` hashes every argument that determines the results
(model, parameters, grids, delta0, time, engine, fixed points, package version and a
fingerprint of the physics modules' source). A rerun
with the same arguments loads the saved chunks and computes only the missing points, so no
point is lost or computed twice whatever the chunking or worker count of either run. The
finished dataset is written to a temporary name and atomically renamed to the output, then
the checkpoint directory is removed. Points are computed by the same deterministic code
wherever they run, so the dataset is bit for bit the same for every executor.

The file is plain netCDF-4 (h5netcdf engine, or netCDF4 where h5py is missing): opening
it needs only xarray.
"""

from __future__ import annotations

import glob
import hashlib
import json
import math
import os
import shlex
import sys
import time as _time
from collections.abc import Iterable, Sequence
from dataclasses import dataclass

import numpy as np

from . import __version__
from .params import MODELS, ModelParams, check_gait
from .poincare import CONVERGENCE_TOL, Outcome, fixed_points, simulate

OUTCOME_NAMES: dict[int, str] = {int(o): o.name for o in Outcome}
#: largest number of fixed points stored per grid point (the fp dimension is padded to the
#: largest number found, at most this)
MAX_FIXED_POINTS = 16


# ---------------------------------------------------------------------------------------
# Grids

def parse_range(text: str, name: str) -> np.ndarray:
    """``START:STOP:N`` -> N evenly spaced values from START to STOP inclusive.

    A single number means one point. Raises ValueError with a one-line message.
    """
    parts = text.split(":")
    try:
        if len(parts) == 1:
            start = stop = float(parts[0])
            n = 1
        elif len(parts) == 3:
            start, stop = float(parts[0]), float(parts[1])
            n_f = float(parts[2])
            if n_f != int(n_f):
                raise ValueError
            n = int(n_f)
        else:
            raise ValueError
    except ValueError:
        raise ValueError(f"--{name} expects START:STOP:N (N an integer) or a number, got {text!r}"
                         ) from None
    if not (math.isfinite(start) and math.isfinite(stop)):
        raise ValueError(f"--{name}: START and STOP must be finite, got {text!r}")
    if n < 1:
        raise ValueError(f"--{name}: N must be >= 1, got {n}")
    if start > stop:
        raise ValueError(f"--{name}: START must be <= STOP, got {start:g} > {stop:g}")
    if n == 1 and start != stop:
        raise ValueError(f"--{name}: N = 1 needs START == STOP, got {text!r}")
    return np.linspace(start, stop, n)


#: modules whose code determines a grid point's result: a change to any of them changes the
#: sweep key, so a checkpoint (or a reused dataset) never mixes two versions of the physics
_PHYSICS_MODULES = ("params.py", "legs.py", "muscle.py", "reference.py", "poincare.py",
                    "engine.py", "_engine_callback.py", "sweep.py")


def code_fingerprint() -> str:
    h = hashlib.sha256()
    here = os.path.dirname(os.path.abspath(__file__))
    models = os.path.join(here, "models")
    names = list(_PHYSICS_MODULES) + sorted(
        os.path.join("models", f) for f in os.listdir(models) if f.endswith(".xml"))
    for name in names:  # the MJCF decides MuJoCo results as much as the code does
        path = os.path.join(here, name)
        if os.path.exists(path):
            with open(path, "rb") as fh:
                h.update(name.encode() + b"\0" + fh.read())
    return h.hexdigest()[:16]


@dataclass(frozen=True)
class SweepSpec:
    """Everything that determines a sweep's results (not how or where it runs)."""

    params: ModelParams
    v0: tuple[float, ...]                 #: touchdown speeds (m/s)
    phi0_deg: tuple[float, ...]           #: leg angles to the vertical (deg)
    mass: tuple[float, ...] | None = None  #: body masses (kg); None: params.mass, no dimension
    delta0: float = 0.0                   #: initial touchdown direction below horizontal (rad)
    time: float = 100.0                   #: simulated time span per point (s)
    engine: str = "reference"
    fixed_points: bool = False            #: also record every fixed point and its multipliers
    #: resolution of the fixed-point search (n_v, n_delta); None: fixed_points' defaults
    fp_grid: tuple[int, int] | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "v0", tuple(float(x) for x in self.v0))
        object.__setattr__(self, "phi0_deg", tuple(float(x) for x in self.phi0_deg))
        if self.mass is not None:
            object.__setattr__(self, "mass", tuple(float(x) for x in self.mass))
        if not self.v0 or not self.phi0_deg or (self.mass is not None and not self.mass):
            raise ValueError("every grid axis needs at least one value")
        for v in self.v0:
            if not v > 0:
                raise ValueError(f"--v0: speeds must be > 0 m/s, got {v:g}")
        for p in self.phi0_deg:
            if not 0.0 <= p < 90.0:
                raise ValueError(f"--phi0: leg angles must lie in [0, 90) deg, got {p:g}")
        for m in self.mass or ():
            if not m > 0:
                raise ValueError(f"--mass: masses must be > 0 kg, got {m:g}")
            self.params.with_values(mass=m)  # validates
        check_gait(self.v0[0], math.radians(self.phi0_deg[0]), self.delta0)
        if not self.time > 0:
            raise ValueError(f"--time must be > 0 s, got {self.time!r}")
        if self.engine not in ("reference", "mujoco"):
            raise ValueError(f"unknown engine {self.engine!r}; choose reference or mujoco")

    @property
    def model(self) -> str:
        return self.params.model

    @property
    def shape(self) -> tuple[int, ...]:
        s = (len(self.v0), len(self.phi0_deg))
        return s + (len(self.mass),) if self.mass is not None else s

    @property
    def dims(self) -> tuple[str, ...]:
        return ("v0", "phi0_deg", "mass") if self.mass is not None else ("v0", "phi0_deg")

    @property
    def size(self) -> int:
        return int(np.prod(self.shape))

    def point(self, i: int) -> tuple[float, float, float]:
        """(v0 [m/s], phi0 [deg], mass [kg]) of flat index i."""
        idx = np.unravel_index(i, self.shape)
        m = self.mass[idx[2]] if self.mass is not None else self.params.mass
        return self.v0[idx[0]], self.phi0_deg[idx[1]], m

    def canonical(self) -> dict:
        return {
            "model": self.model, "params": self.params.as_dict(), "v0": list(self.v0),
            "phi0_deg": list(self.phi0_deg), "mass": None if self.mass is None else list(self.mass),
            "delta0": self.delta0, "time": self.time, "engine": self.engine,
            "fixed_points": self.fixed_points, "version": __version__, "code": code_fingerprint(),
            **({"fp_grid": list(self.fp_grid)} if self.fp_grid is not None else {}),
        }

    def key(self) -> str:
        text = json.dumps(self.canonical(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:16]


# ---------------------------------------------------------------------------------------
# One grid point, one chunk

#: per-point scalar variables: name -> (dtype, fill, units, description)
POINT_VARS: dict[str, tuple[str, float, str, str]] = {
    "delta_td_deg": ("f8", 0.0, "deg", "steady-state touchdown velocity direction below the "
                     "horizontal; 0 where there is no stable periodic solution (paper, Fig. 5)"),
    "v_td": ("f8", 0.0, "m/s", "steady-state touchdown speed; 0 where there is no stable "
             "periodic solution (paper, Fig. 5)"),
    "outcome": ("i1", -1, "1", "classified outcome of the simulation, see attrs outcome_names"),
    "strides": ("i4", 0, "1", "strides simulated"),
    "sim_time": ("f8", 0.0, "s", "simulated time until convergence, failure or the time span"),
    "period": ("i1", 0, "1", "1 for a period-1 orbit, k for a detected period-k cycle, else 0"),
    "v_last": ("f8", math.nan, "m/s", "touchdown speed at the last touchdown reached"),
    "delta_last_deg": ("f8", math.nan, "deg", "touchdown direction at the last touchdown reached"),
}
#: per-fixed-point variables (dims grid + fp [+ mult])
FP_VARS: dict[str, tuple[str, float, str, str]] = {
    "fp_v": ("f8", math.nan, "m/s", "touchdown speed of the fixed point"),
    "fp_delta_deg": ("f8", math.nan, "deg", "touchdown direction of the fixed point"),
    "fp_stable": ("i1", -1, "1", "1 stable (all |lambda| < 1), 0 unstable, -1 padding"),
    "fp_mult_abs": ("f8", math.nan, "1", "largest Floquet multiplier magnitude max |lambda|"),
    "fp_mult_re": ("f8", math.nan, "1", "real parts of the non-trivial Floquet multipliers"),
    "fp_mult_im": ("f8", math.nan, "1", "imaginary parts of the non-trivial Floquet multipliers"),
}
N_MULT = 2  # the muscle model's 2-D map has two multipliers, the conservative models one


def evaluate_point(params: ModelParams, v0: float, phi0_deg: float, *, delta0: float,
                   time: float, engine: str) -> dict[str, float]:
    """One grid point: simulate and classify; any failure is an outcome, never an exception."""
    out = {k: spec[1] for k, spec in POINT_VARS.items()}
    phi0 = math.radians(phi0_deg)
    try:
        res = simulate(params, v0, phi0, delta0=delta0, time=time, engine=engine)
    except (ValueError, ArithmeticError, FloatingPointError, RuntimeError):
        out["outcome"] = int(Outcome.NUMERICAL)
        return out
    code = int(res.outcome)
    td = res.touchdowns
    out.update(outcome=code, strides=res.strides, sim_time=res.time, period=res.period,
               v_last=float(td[-1, 1]), delta_last_deg=math.degrees(float(td[-1, 2])))
    if code == int(Outcome.PERIODIC):
        v, d = res.steady
        if math.isfinite(v) and math.isfinite(d):
            out["v_td"], out["delta_td_deg"] = v, math.degrees(d)
        else:  # pragma: no cover - a converged orbit is finite
            out["outcome"] = int(Outcome.NUMERICAL)
    return out


def evaluate_fixed_points(params: ModelParams, v0: float, phi0_deg: float, *, engine: str,
                          grid: tuple[int, int] | None = None) -> list:
    kw = {} if grid is None else {"n_v": grid[0], "n_delta": grid[1]}
    try:
        fps = fixed_points(params, v0, math.radians(phi0_deg), engine=engine, **kw)
    except (ValueError, ArithmeticError, FloatingPointError, RuntimeError, np.linalg.LinAlgError):
        return []
    return fps[:MAX_FIXED_POINTS]


def run_chunk(spec: SweepSpec, indices: Sequence[int]) -> dict[str, np.ndarray]:
    """Evaluate the flat grid indices; returns arrays keyed by variable (plus ``index``)."""
    idx = np.asarray(indices, dtype=np.int64)
    n = len(idx)
    out = {k: np.full(n, s[1], dtype=s[0]) for k, s in POINT_VARS.items()}
    fp_rows: list[list] = []
    for j, i in enumerate(idx):
        v0, phi0_deg, mass = spec.point(int(i))
        params = spec.params if spec.mass is None else spec.params.with_values(mass=mass)
        row = evaluate_point(params, v0, phi0_deg, delta0=spec.delta0, time=spec.time,
                             engine=spec.engine)
        for k, value in row.items():
            out[k][j] = value
        if spec.fixed_points:
            fp_rows.append(evaluate_fixed_points(params, v0, phi0_deg, engine=spec.engine,
                                                 grid=spec.fp_grid))
    out["index"] = idx
    if spec.fixed_points:
        nfp = max([len(r) for r in fp_rows] + [1])
        fp = {k: np.full((n, nfp) + ((N_MULT,) if k in ("fp_mult_re", "fp_mult_im") else ()),
                         s[1], dtype=s[0]) for k, s in FP_VARS.items()}
        for j, row in enumerate(fp_rows):
            for q, p in enumerate(row):
                fp["fp_v"][j, q] = p.v
                fp["fp_delta_deg"][j, q] = p.delta_deg
                fp["fp_stable"][j, q] = int(p.stable)
                mult = [complex(z) for z in p.multipliers][:N_MULT]
                fp["fp_mult_abs"][j, q] = max(abs(z) for z in mult) if mult else math.nan
                for r, z in enumerate(mult):
                    fp["fp_mult_re"][j, q, r] = z.real
                    fp["fp_mult_im"][j, q, r] = z.imag
        out.update(fp)
        out["n_fp"] = np.array([len(r) for r in fp_rows], dtype=np.int8)
    return out


def _warm_up(spec: SweepSpec) -> None:
    """Load the cached compiled kernels in this process (inherited by forked workers)."""
    if spec.engine == "reference":
        evaluate_point(spec.params, 5.0, 20.0, delta0=0.0, time=0.05, engine="reference")


def _pool_init(spec: SweepSpec) -> None:  # pragma: no cover - runs in worker processes
    _warm_up(spec)


# ---------------------------------------------------------------------------------------
# Checkpoints

class Checkpoint:
    """A directory of finished chunks of one sweep, keyed by the hash of its spec."""

    def __init__(self, out: str, spec: SweepSpec) -> None:
        self.spec = spec
        self.path = f"{out}.partial-{spec.key()}"

    def create(self) -> None:
        os.makedirs(self.path, exist_ok=True)
        meta = os.path.join(self.path, "spec.json")
        if not os.path.exists(meta):
            _atomic_write_text(meta, json.dumps(self.spec.canonical(), indent=1))

    def files(self) -> list[str]:
        return sorted(glob.glob(os.path.join(self.path, "chunk-*.npz")))

    def load(self) -> list[dict[str, np.ndarray]]:
        chunks = []
        for f in self.files():
            try:
                with np.load(f) as z:
                    chunks.append({k: z[k] for k in z.files})
            except (OSError, ValueError, EOFError):  # a damaged file: recompute its points
                os.remove(f)
        return chunks

    def done_mask(self, chunks: Iterable[dict[str, np.ndarray]]) -> np.ndarray:
        done = np.zeros(self.spec.size, dtype=bool)
        for c in chunks:
            if done[c["index"]].any():
                raise RuntimeError(f"checkpoint {self.path} holds a point twice")
            done[c["index"]] = True
        return done

    def save(self, chunk: dict[str, np.ndarray]) -> str:
        idx = chunk["index"]
        name = os.path.join(self.path, f"chunk-{int(idx[0]):09d}-{int(idx[-1]):09d}.npz")
        # the temporary name does not match chunk-*.npz: a write cut short is never loaded
        tmp = os.path.join(self.path, f"tmp-{os.getpid()}-{os.path.basename(name)}")
        np.savez(tmp, **chunk)
        os.replace(tmp, name)
        return name

    def remove(self) -> None:
        for f in glob.glob(os.path.join(self.path, "*")):
            os.remove(f)
        try:
            os.rmdir(self.path)
        except OSError:
            pass


def _atomic_write_text(path: str, text: str) -> None:
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "w") as fh:
        fh.write(text)
    os.replace(tmp, path)


# ---------------------------------------------------------------------------------------
# Executors

def _chunks(todo: np.ndarray, size: int) -> list[np.ndarray]:
    return [todo[i:i + size] for i in range(0, len(todo), size)]


def default_chunk_size(spec: SweepSpec, n_todo: int, workers: int) -> int:
    """Large enough to amortise the per-task overhead (~1 ms), small enough to balance
    the load and to checkpoint often: ~8 chunks per worker, 4..256 points each."""
    per = math.ceil(n_todo / max(1, 8 * workers))
    return int(min(256, max(4, per)))


def _iter_serial(spec, chunks):
    _warm_up(spec)
    for c in chunks:
        yield run_chunk(spec, c)


def _iter_pool(spec, chunks, workers):
    import concurrent.futures as cf
    import multiprocessing as mp

    _warm_up(spec)  # forked workers inherit the loaded kernels
    ctx = mp.get_context("fork" if sys.platform.startswith("linux") else "spawn")
    with cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx, initializer=_pool_init,
                                initargs=(spec,)) as ex:
        futures = [ex.submit(run_chunk, spec, c) for c in chunks]
        try:
            for f in cf.as_completed(futures):
                yield f.result()
        finally:
            for f in futures:
                f.cancel()


def _iter_dask(spec, chunks, scheduler, workers):
    from dask.distributed import Client, LocalCluster, as_completed

    cluster = None
    if scheduler == "local":
        cluster = LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                               processes=True, dashboard_address=None, silence_logs=50)
        client = Client(cluster)
    else:
        try:
            client = Client(scheduler, timeout=CONNECT_TIMEOUT)
        except (OSError, TimeoutError) as e:
            raise ValueError(f"cannot reach the Dask scheduler at {scheduler} "
                             f"within {CONNECT_TIMEOUT} s ({type(e).__name__})") from None
    try:
        futures = [client.submit(run_chunk, spec, c, pure=False) for c in chunks]
        try:
            for f in as_completed(futures):
                yield f.result()
        finally:
            client.cancel(futures)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


# ---------------------------------------------------------------------------------------
# Driver

def netcdf_engine() -> str:
    """The netCDF writer: h5netcdf when its h5py backend is installed, else netCDF4, else
    scipy (netCDF-3). All write files that plain ``xarray.open_dataset`` reads."""
    import importlib.util

    if importlib.util.find_spec("h5py") is not None:
        return "h5netcdf"
    if importlib.util.find_spec("netCDF4") is not None:
        return "netcdf4"
    return "scipy"


def output_exists_error(out: str) -> str:
    return f"{out} exists (a finished sweep); pass --force to overwrite it"


#: address schemes of a Dask scheduler
_SCHEMES = ("tcp://", "tls://", "inproc://", "ucx://", "ws://", "wss://")
#: seconds to wait for a Dask scheduler before giving up
CONNECT_TIMEOUT = 10


def check_scheduler(scheduler: str | None) -> None:
    if scheduler is None or scheduler == "local" or scheduler.startswith(_SCHEMES):
        return
    raise ValueError(f"--scheduler must be 'local' or an address like tcp://HOST:PORT, "
                     f"got {scheduler!r}")


def run_sweep(spec: SweepSpec, out: str, *, workers: int | None = None,
              scheduler: str | None = None, force: bool = False, progress: bool = True,
              chunk_size: int | None = None, stop_after_chunks: int | None = None,
              command: str | None = None) -> str | None:
    """Run (or resume) the sweep and write ``out``; returns ``out``.

    ``workers``: local processes (default: all cores; 1 runs in this process).
    ``scheduler``: a Dask scheduler address, or ``"local"`` for a LocalCluster.
    ``stop_after_chunks``: stop after saving that many chunks, leaving the checkpoint as a
    killed run would (returns None) -- for tests and for splitting work by hand.
    """
    if os.path.isdir(out):
        raise ValueError(f"--out {out} is a directory; give a file name")
    if os.path.exists(out) and not force:
        raise ValueError(output_exists_error(out))
    check_scheduler(scheduler)
    parent = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(parent):
        raise ValueError(f"output directory {parent} does not exist")
    if workers is not None and workers < 1:
        raise ValueError(f"--workers must be >= 1, got {workers}")
    workers = workers or os.cpu_count() or 1
    t_start = _time.perf_counter()
    ckpt = Checkpoint(out, spec)
    ckpt.create()
    chunks_done = ckpt.load()
    done = ckpt.done_mask(chunks_done)
    todo = np.flatnonzero(~done)
    size = chunk_size or default_chunk_size(spec, len(todo), workers)
    chunks = _chunks(todo, size)
    if stop_after_chunks is not None:
        chunks = chunks[:stop_after_chunks]
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=spec.size, initial=int(done.sum()), unit="pt", dynamic_ncols=True,
                   desc=f"{spec.model} sweep", smoothing=0.1, file=sys.stderr)
    try:
        if not chunks:
            it: Iterable = ()
        elif scheduler is not None:
            it = _iter_dask(spec, chunks, scheduler, workers if scheduler == "local" else None)
        elif workers == 1 or len(chunks) == 1:
            it = _iter_serial(spec, chunks)
        else:
            it = _iter_pool(spec, chunks, min(workers, len(chunks)))
        for result in it:
            ckpt.save(result)
            chunks_done.append(result)
            if bar is not None:
                bar.update(len(result["index"]))
    except BaseException:
        if not chunks_done:  # nothing saved: leave no checkpoint behind
            ckpt.remove()
        raise
    finally:
        if bar is not None:
            bar.close()
    done = ckpt.done_mask(chunks_done)
    if not done.all():
        return None
    ds = assemble(spec, chunks_done, command=command,
                  wall_time=_time.perf_counter() - t_start)
    tmp = f"{out}.tmp{os.getpid()}"
    engine = netcdf_engine()
    encoding = ({k: {"zlib": True, "complevel": 4} for k in ds.data_vars}
                if engine in ("h5netcdf", "netcdf4") else None)
    ds.to_netcdf(tmp, engine=engine, encoding=encoding)
    os.replace(tmp, out)
    ckpt.remove()
    return out


def assemble(spec: SweepSpec, chunks: list[dict[str, np.ndarray]], *, command: str | None = None,
             wall_time: float | None = None):
    """The xarray Dataset of a complete sweep from its chunks (in any order)."""
    import xarray as xr

    n = spec.size
    flat: dict[str, np.ndarray] = {k: np.full(n, s[1], dtype=s[0]) for k, s in POINT_VARS.items()}
    nfp = 1
    if spec.fixed_points:
        nfp = max([c["fp_v"].shape[1] for c in chunks] + [1])
        for k, s in FP_VARS.items():
            extra = (N_MULT,) if k in ("fp_mult_re", "fp_mult_im") else ()
            flat[k] = np.full((n, nfp) + extra, s[1], dtype=s[0])
        flat["n_fp"] = np.zeros(n, dtype=np.int8)
    for c in chunks:
        idx = c["index"]
        for k in flat:
            a = c[k]
            if a.ndim >= 2:
                flat[k][idx, :a.shape[1]] = a
            else:
                flat[k][idx] = a
    dims = spec.dims
    coords = {"v0": ("v0", np.array(spec.v0), {"units": "m/s", "long_name": "initial touchdown speed"}),
              "phi0_deg": ("phi0_deg", np.array(spec.phi0_deg),
                           {"units": "deg", "long_name": "leg angle to the vertical at touchdown"})}
    if spec.mass is not None:
        coords["mass"] = ("mass", np.array(spec.mass), {"units": "kg", "long_name": "body mass"})
    data_vars = {}
    for k, (_, _, units, doc) in POINT_VARS.items():
        data_vars[k] = (dims, flat[k].reshape(spec.shape), {"units": units, "description": doc})
    if spec.fixed_points:
        for k, (_, _, units, doc) in FP_VARS.items():
            a = flat[k]
            d = dims + ("fp",) + (("mult",) if a.ndim == 3 else ())
            data_vars[k] = (d, a.reshape(spec.shape + a.shape[1:]), {"units": units,
                                                                      "description": doc})
        data_vars["n_fp"] = (dims, flat["n_fp"].reshape(spec.shape),
                             {"units": "1", "description": "number of fixed points found"})
    ds = xr.Dataset(data_vars, coords=coords)
    ds["outcome"].attrs.update(
        flag_values=np.array(sorted(OUTCOME_NAMES), dtype=np.int8),
        flag_meanings=" ".join(OUTCOME_NAMES[k] for k in sorted(OUTCOME_NAMES)))
    ds.attrs.update({
        "title": f"bipedmj parameter study: {spec.model} model (paper Fig. 5)",
        "model": spec.model,
        "engine": spec.engine,
        "params_json": json.dumps(spec.params.cli_dict(), sort_keys=True),
        **{f"param_{k}": float(v) for k, v in spec.params.cli_dict().items()},
        "delta0_deg": math.degrees(spec.delta0),
        "time_span_s": spec.time,
        "fixed_points": int(spec.fixed_points),
        "mass_swept": int(spec.mass is not None),
        "outcome_names": json.dumps({str(k): v for k, v in OUTCOME_NAMES.items()}),
        "stable_definition": "outcome == PERIODIC: forward iteration converged to a period-1 "
                             f"orbit (max(|dv|/v, |d delta|) <= {CONVERGENCE_TOL:g} between "
                             "strides)",
        "bipedmj_version": __version__,
        "sweep_key": spec.key(),
        "command_line": command if command is not None else shlex.join(sys.argv),
        "created_by": "bipedmj.sweep",
    })
    if wall_time is not None:
        # not part of the results: with command_line, the only attributes that differ between
        # runs of the same sweep
        ds.attrs["wall_time_s"] = float(wall_time)
    return ds


def spec_from_args(model: str, params: ModelParams, *, v0: str, phi0: str, mass: str | None,
                   delta0_deg: float, time: float, engine: str, fixed_points: bool) -> SweepSpec:
    """Build and validate a spec from command-line range strings (ValueError on bad input)."""
    if model not in MODELS:
        raise ValueError(f"unknown model {model!r}")
    v = parse_range(v0, "v0")
    p = parse_range(phi0, "phi0")
    m = parse_range(mass, "mass") if mass is not None else None
    if not 0.0 <= delta0_deg <= 90.0:  # as params.check_gait: a descending touchdown
        raise ValueError(f"--delta0 must lie in [0, 90] deg, got {delta0_deg:g}")
    return SweepSpec(params=params, v0=tuple(v), phi0_deg=tuple(p),
                     mass=None if m is None else tuple(m), delta0=math.radians(delta0_deg),
                     time=time, engine=engine, fixed_points=fixed_points)


def load(path: str):
    """Open a saved sweep (plain xarray; loaded into memory, file closed)."""
    import xarray as xr

    with xr.open_dataset(path) as ds:
        return ds.load()


def stable_mask(ds) -> np.ndarray:
    return ds["outcome"] == int(Outcome.PERIODIC)
