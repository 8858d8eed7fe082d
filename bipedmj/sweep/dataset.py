"""A finished sweep as an xarray Dataset: assembly from chunks, the netCDF file, loading.

The file is netCDF-3 (64-bit offset, written by xarray's scipy engine): opening it needs
only xarray and scipy, and writing or reading it takes a twentieth of the time netCDF-4
through h5netcdf took (:data:`NETCDF_ENGINE`). Dims ``v0``, ``phi0_deg`` (and ``mass``);
the outcome and reason codes are named in the attributes (``outcome_names``,
``reason_names``).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
import shlex
import sys

import numpy as np

from .. import __version__
from ..convergence import CONVERGENCE_TOL
from ..errors import InputError, RunError
from ..section import OUTCOME_NAMES, REASON_NAMES
from .point import (
    EXTRA_VARS,
    FP_SEARCH_VARS,
    FP_VARS,
    MULT_VARS,
    N_MULT,
    POINT_VARS,
    point_variables,
)
from .spec import SweepSpec

#: the writer: netCDF-3 through scipy. A study's file written with h5netcdf (netCDF-4,
#: compressed) took 0.18-0.48 s, a twentieth of that with scipy (0.008-0.019 s; reading:
#: 0.088 against 0.0046 s); a quick reproduction writes and reads about forty, which was a
#: tenth of its CPU time. The variables (int8, int32, float64) and attributes round-trip
#: exactly, integer attributes as int32; the files are at most ~0.4 MB uncompressed.
NETCDF_ENGINE = "scipy"


def _flat(spec: SweepSpec, chunks: list[dict[str, np.ndarray]]) -> dict[str, np.ndarray]:
    """Every variable over the flattened grid, filled from the chunks (in any order)."""
    n = spec.size
    table = point_variables(spec)
    flat = {k: np.full(n, s[1], dtype=s[0]) for k, s in table.items()}
    if spec.fixed_points:
        nfp = max([c["fp_v"].shape[1] for c in chunks] + [1])
        for k, s in FP_VARS.items():
            extra = (N_MULT,) if k in MULT_VARS else ()
            flat[k] = np.full((n, nfp) + extra, s[1], dtype=s[0])
        for k, s in FP_SEARCH_VARS.items():
            flat[k] = np.full(n, s[1], dtype=s[0])
        table.update(FP_VARS, **FP_SEARCH_VARS)
    for c in chunks:
        idx = c["index"]
        for k in flat:
            a = c[k]
            if a.ndim >= 2:
                flat[k][idx, :a.shape[1]] = a
            else:
                flat[k][idx] = a
    return flat


def assemble(spec: SweepSpec, chunks: list[dict[str, np.ndarray]], *, command: str | None = None,
             wall_time: float | None = None):
    """The xarray Dataset of a complete sweep from its chunks (in any order)."""
    import xarray as xr

    flat = _flat(spec, chunks)
    dims = spec.dims
    coords = {"v0": ("v0", np.array(spec.v0), {"units": "m/s",
                                               "long_name": "initial touchdown speed"}),
              "phi0_deg": ("phi0_deg", np.array(spec.phi0_deg),
                           {"units": "deg", "long_name": "leg angle to the vertical at touchdown"})}
    if spec.mass is not None:
        coords["mass"] = ("mass", np.array(spec.mass), {"units": "kg", "long_name": "body mass"})
    table = {**POINT_VARS, **EXTRA_VARS, **FP_VARS, **FP_SEARCH_VARS}
    data_vars = {}
    for k, a in flat.items():
        _, _, units, doc = table[k]
        extra = ("fp",) + (("mult",) if a.ndim == 3 else ()) if k in FP_VARS else ()
        data_vars[k] = (dims + extra, a.reshape(spec.shape + a.shape[1:]),
                        {"units": units, "description": doc})
    ds = xr.Dataset(data_vars, coords=coords)
    for var, names in (("outcome", OUTCOME_NAMES), ("reason", REASON_NAMES)):
        ds[var].attrs.update(flag_values=np.array(sorted(names), dtype=np.int8),
                             flag_meanings=" ".join(names[k] for k in sorted(names)))
    ds.attrs.update(_attributes(spec, command))
    if wall_time is not None:
        # not part of the results: with command_line, the only attributes that differ between
        # runs of the same sweep
        ds.attrs["wall_time_s"] = float(wall_time)
    return ds


def _attributes(spec: SweepSpec, command: str | None) -> dict:
    cli = spec.params.cli_dict()
    return {
        "title": f"bipedmj parameter study: {spec.model} model (paper Fig. 5)",
        "model": spec.model,
        "engine": spec.engine,
        "params_json": json.dumps(cli, sort_keys=True),
        **{f"param_{k}": float(v) for k, v in cli.items()},
        "delta0_deg": math.degrees(spec.delta0),
        "time_span_s": spec.time,
        "fixed_points": int(spec.fixed_points),
        "mass_swept": int(spec.mass is not None),
        "outcome_names": json.dumps({str(k): v for k, v in OUTCOME_NAMES.items()}),
        "reason_names": json.dumps({str(k): v for k, v in REASON_NAMES.items()}),
        "stable_definition": "outcome == PERIODIC: forward iteration converged to a period-1 "
                             f"orbit (max(|dv|/v, |d delta|) <= {CONVERGENCE_TOL:g} between "
                             "strides)",
        "bipedmj_version": __version__,
        "sweep_key": spec.key(),
        "command_line": command if command is not None else shlex.join(sys.argv),
        "created_by": "bipedmj.sweep",
    }


def write(ds, out: str, *, then=None) -> str:
    """Write the dataset under a temporary name, flush it to the disk, then rename it to
    ``out`` (atomic). The file is serialised in memory first, so the only writes to the disk
    are plain ones, and a full disk is a RunError that leaves no temporary file.

    ``then``: a context manager the rename runs in, with whatever must go with it (the
    sweep removes its checkpoint there, with Ctrl-C held); the writing before it can be
    interrupted, leaving nothing.
    """
    tmp = f"{out}.tmp{os.getpid()}"
    try:
        data = memoryview(ds.to_netcdf(engine=NETCDF_ENGINE))
        with open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        with then if then is not None else contextlib.nullcontext():
            os.replace(tmp, out)
    except OSError as e:
        raise RunError(f"cannot write {out}: {e.strerror or e}; every grid point is computed "
                       f"and kept in its checkpoint: free space and run the same command "
                       f"again to write it") from None
    finally:
        if os.path.exists(tmp):
            os.remove(tmp)
    return out


def load(path: str):
    """Open a saved sweep (plain xarray; loaded into memory, file closed).

    Raises InputError naming the file if it is missing or not a sweep file.
    """
    import xarray as xr

    if not os.path.isfile(path):
        raise InputError(f"no such data file: {path}")
    try:
        with xr.open_dataset(path) as ds:
            ds = ds.load()
    except Exception:  # noqa: BLE001 - any reader failure means: not a netCDF sweep
        raise InputError(f"cannot read {path}: not a netCDF sweep file") from None
    return checked(ds, path)


#: the grid's coordinates, in the order every reader indexes them
GRID_DIMS = ("v0", "phi0_deg", "mass")
#: the variables every sweep holds
SWEEP_VARS = ("outcome", "v_td", "delta_td_deg")


def checked(ds, path: str = "the dataset"):
    """A sweep as every reader may rely on it, or InputError naming the file and the fault:
    its variables and attributes present, its outcome names a JSON mapping holding every
    outcome code, its grid coordinates finite and without repeats, sorted ascending and in
    the order (v0, phi0_deg[, mass], others) whatever a concatenation or transpose left
    (a figure drew such a dataset's cells in the wrong places, and exited 0)."""
    import json

    import numpy as np

    missing = [k for k in SWEEP_VARS if k not in ds] + \
        [k for k in ("model", "outcome_names") if k not in ds.attrs]
    if missing:
        raise InputError(f"{path} is not a bipedmj sweep (it lacks {', '.join(missing)})")
    try:
        names = {int(k): str(v) for k, v in json.loads(ds.attrs["outcome_names"]).items()}
    except (TypeError, ValueError, AttributeError):
        raise InputError(f"{path}: its outcome_names attribute is not a JSON mapping of "
                         f"codes to names") from None
    codes = set(np.unique(ds["outcome"].values).tolist())
    unknown = sorted(c for c in codes if c not in names and c != -1)
    if unknown:
        raise InputError(f"{path}: outcome code {unknown[0]} has no name in outcome_names")
    dims = [d for d in GRID_DIMS if d in ds.dims]
    if dims[:2] != ["v0", "phi0_deg"]:
        raise InputError(f"{path}: a sweep's grid has the dimensions v0 and phi0_deg, this "
                         f"one {list(ds.dims)}")
    for d in dims:
        if d not in ds.coords:
            raise InputError(f"{path}: the {d} axis has no coordinate values")
        c = ds[d].values.astype(float)
        if not np.isfinite(c).all():
            raise InputError(f"{path}: the {d} coordinate holds a non-finite value")
        if np.unique(c).size != c.size:
            raise InputError(f"{path}: the {d} coordinate repeats a value (two sweeps "
                             f"concatenated over one grid?)")
    if any((np.diff(ds[d].values) < 0).any() for d in dims):
        ds = ds.sortby(dims)
    return ds.transpose(*dims, ...)
