"""Run or resume a sweep: check the output, load the checkpoint, run the missing chunks, write.

A killed or interrupted sweep (Ctrl-C, SIGTERM, SIGKILL) leaves its checkpoint directory
``<out>.partial-<key>/`` and no output; a rerun with the same arguments computes only the
missing points. The finished dataset is written to a temporary name and atomically renamed,
then the checkpoint is removed.
"""

from __future__ import annotations

import contextlib
import logging
import os
import sys
import tempfile
import time as _time

import numpy as np

from ..errors import InputError
from .checkpoint import Checkpoint
from .dataset import assemble, write
from .executors import check_scheduler, chunks_of, default_chunk_size, executor
from .spec import SweepSpec

log = logging.getLogger(__name__)

def output_exists_error(out: str) -> str:
    return f"{out} exists (a finished sweep); pass --force to overwrite it"


def check_output(out: str, *, force: bool) -> None:
    """Refuse an output that is a directory, exists (without force) or can't be written."""
    if os.path.isdir(out):
        raise InputError(f"--out {out} is a directory; give a file name")
    if os.path.exists(out) and not force:
        raise InputError(output_exists_error(out))
    parent = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(parent):
        raise InputError(f"output directory {parent} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise InputError(f"output directory {parent} is not writable")


def run_sweep(spec: SweepSpec, out: str, *, workers: int | None = None,
              scheduler: str | None = None, force: bool = False, progress: bool = True,
              chunk_size: int | None = None, stop_after_chunks: int | None = None,
              command: str | None = None, label: str | None = None) -> str | None:
    """Run (or resume) the sweep and write ``out``; returns ``out`` (None if stopped early,
    see ``stop_after_chunks``). Arguments as :func:`run_and_assemble`."""
    ds = run_and_assemble(spec, out, workers=workers, scheduler=scheduler, force=force,
                          progress=progress, chunk_size=chunk_size,
                          stop_after_chunks=stop_after_chunks, command=command, label=label)
    return None if ds is None else out


def run_and_assemble(spec: SweepSpec, out: str, *, workers: int | None = None,
                     scheduler: str | None = None, force: bool = False, progress: bool = True,
                     chunk_size: int | None = None, stop_after_chunks: int | None = None,
                     command: str | None = None, label: str | None = None):
    """Run (or resume) the sweep and write ``out``; returns the dataset written (so a caller
    need not read it back), or None if stopped early.

    ``workers``: local processes (default: all cores; 1 runs in this process).
    ``scheduler``: a Dask scheduler address, or ``"local"`` for a LocalCluster.
    ``label``: the progress bar's title (default "<model> sweep").
    ``stop_after_chunks``: stop after saving that many chunks, leaving the checkpoint as a
    killed run would (returns None) -- for tests and for splitting work by hand.
    """
    check_output(out, force=force)
    check_scheduler(scheduler)
    if workers is not None and workers < 1:
        raise InputError(f"--workers must be >= 1, got {workers}")
    workers = workers or os.cpu_count() or 1
    t_start = _time.perf_counter()
    ckpt = Checkpoint(out, spec)
    ckpt.create()
    chunks_done = ckpt.load()
    done = ckpt.done_mask(chunks_done)
    todo = np.flatnonzero(~done)
    if done.any():
        log.info("resuming %s: %d of %d points done (checkpoint %s)", out, int(done.sum()),
                 spec.size, ckpt.path)
    chunks = chunks_of(todo, chunk_size or default_chunk_size(len(todo), workers))
    if stop_after_chunks is not None:
        chunks = chunks[:stop_after_chunks]
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=spec.size, initial=int(done.sum()), unit="pt", dynamic_ncols=True,
                   desc=label or f"{spec.model} sweep", smoothing=0.1, file=sys.stderr)
    try:
        # closing(): an interrupt stops the executor at once (terminates its workers)
        with contextlib.closing(executor(spec, chunks, workers=workers,
                                         scheduler=scheduler)) as it:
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
    if not ckpt.done_mask(chunks_done).all():
        return None
    ds = assemble(spec, chunks_done, command=command, wall_time=_time.perf_counter() - t_start)
    write(ds, out)
    ckpt.remove()
    return ds


def sweep_dataset(spec: SweepSpec, *, workers: int | None = 1, scheduler: str | None = None,
                  progress: bool = False):
    """Run a sweep and return its xarray Dataset (no file kept; for scripts and notebooks)."""
    from .dataset import load

    with tempfile.TemporaryDirectory(prefix="bipedmj-sweep-") as tmp:
        out = os.path.join(tmp, "sweep.nc")
        run_sweep(spec, out, workers=workers, scheduler=scheduler, progress=progress,
                  command="bipedmj.sweep_dataset")
        return load(out)
