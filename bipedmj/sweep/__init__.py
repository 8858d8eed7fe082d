"""Parameter studies over (v0, phi0[, mass]): the paper's Fig. 5 grids, in parallel, resumable.

Every grid point is independent: the forward simulation from the touchdown state
(v0, delta0) for ``time`` seconds, classified by :class:`~bipedmj.section.Outcome` with its
:class:`~bipedmj.section.Reason`, and recorded as the paper does (``v_td``/``delta_td_deg``
are the steady touchdown state of a stable period-1 orbit, 0 where there is none).
Optionally every fixed point of the return map with its Floquet multipliers is recorded too.

* :mod:`.spec` -- the grid and everything that determines the results (its hash keys the
  checkpoint);
* :mod:`.point` -- one grid point, one chunk;
* :mod:`.checkpoint` -- finished chunks on disk;
* :mod:`.executors` -- serial, process pool, Dask;
* :mod:`.dataset` -- the xarray Dataset and its netCDF file;
* :mod:`.run` -- run or resume a sweep.

The grid is flattened in C order (v0, phi0_deg[, mass]); the points not yet done are cut into
chunks of consecutive indices. Points are computed by the same deterministic code wherever
they run, so the dataset is bit for bit the same for every executor.
"""

from .dataset import assemble, load
from .run import run_sweep
from .spec import SweepSpec, parse_range, spec_from_args

__all__ = ["SweepSpec", "assemble", "load", "parse_range", "run_sweep", "spec_from_args"]
