"""Run or resume a sweep: check the output, load the checkpoint, run the missing chunks, write.

A killed or interrupted sweep (Ctrl-C, SIGTERM, SIGKILL, a full disk, a worker that kept
dying) leaves its checkpoint directory ``<out>.partial-<key>/`` and no output; a rerun with
the same arguments computes only the missing points, and a rerun after the last chunk was
saved only writes the file. The finished dataset is written to a temporary name and
atomically renamed, then the checkpoint is removed. A run holds the lock ``<out>.lock`` for
its whole life: a second run on the same output is refused at once.
"""

from __future__ import annotations

import contextlib
import glob
import logging
import os
import sys
import tempfile
import time as _time

import numpy as np

from ..errors import InputError
from .checkpoint import Checkpoint, other_partials, remove_partial
from .dataset import assemble, write
from .executors import check_scheduler, chunks_of, default_chunk_size, executor, warm_up
from .lock import output_lock
from .pool import deferred_stops
from .spec import SweepSpec

log = logging.getLogger(__name__)

def output_exists_error(out: str) -> str:
    return f"{out} exists (a finished sweep); pass --force to overwrite it"


def check_output(out: str, *, force: bool) -> None:
    """Refuse an output that is empty, not a regular file (a directory, a device, a pipe),
    exists (without force) or can't be written."""
    if not out or not os.path.basename(out):
        raise InputError(f"--out must name a file, got {out!r}")
    if os.path.isdir(out):
        raise InputError(f"--out {out} is a directory; give a file name")
    if os.path.exists(out) and not os.path.isfile(out):
        raise InputError(f"--out {out} exists and is not a regular file; not replacing it")
    if os.path.exists(out) and not force:
        raise InputError(output_exists_error(out))
    parent = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(parent):
        from ..files import missing_folder

        raise InputError(f"output directory: {missing_folder(parent)}")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise InputError(f"output directory {parent} is not writable")


def run_sweep(spec: SweepSpec, out: str, *, workers: int | None = None,
              scheduler: str | None = None, force: bool = False, progress: bool = True,
              chunk_size: int | None = None, stop_after_chunks: int | None = None,
              command: str | None = None, label: str | None = None,
              clean_partials: bool = False) -> str | None:
    """Run (or resume) the sweep and write ``out``; returns ``out`` (None if stopped early,
    see ``stop_after_chunks``). Arguments as :func:`run_and_assemble`."""
    ds = run_and_assemble(spec, out, workers=workers, scheduler=scheduler, force=force,
                          progress=progress, chunk_size=chunk_size,
                          stop_after_chunks=stop_after_chunks, command=command, label=label,
                          clean_partials=clean_partials)
    return None if ds is None else out


def run_and_assemble(spec: SweepSpec, out: str, *, workers: int | None = None,
                     scheduler: str | None = None, force: bool = False, progress: bool = True,
                     chunk_size: int | None = None, stop_after_chunks: int | None = None,
                     command: str | None = None, label: str | None = None,
                     clean_partials: bool = False):
    """Run (or resume) the sweep and write ``out``; returns the dataset written (so a caller
    need not read it back), or None if stopped early.

    ``workers``: local processes (default: all cores; 1 runs in this process).
    ``scheduler``: a Dask scheduler address, or ``"local"`` for a LocalCluster.
    ``label``: the progress bar's title (default "<model> sweep").
    ``stop_after_chunks``: stop after saving that many chunks, leaving the checkpoint as a
    killed run would (returns None) -- for tests and for splitting work by hand.
    ``clean_partials``: delete the checkpoints of ``out`` left by sweeps of other specs.

    Raises InputError for unusable arguments and when another run holds ``out``'s lock;
    RunError when the run is stopped by its environment (a worker dying on every retry, a
    full disk), with every finished chunk kept for the rerun.
    """
    check_output(out, force=force)
    check_scheduler(scheduler)
    if workers is not None and workers < 1:
        raise InputError(f"--workers must be >= 1, got {workers}")
    if chunk_size is not None and chunk_size < 1:
        raise InputError(f"--chunk-size must be >= 1, got {chunk_size}")
    with output_lock(out):
        check_output(out, force=force)  # again: another run may have finished meanwhile
        _partials(out, spec, clean=clean_partials)
        return _run_locked(spec, out, workers=workers or os.cpu_count() or 1,
                           scheduler=scheduler, progress=progress, chunk_size=chunk_size,
                           stop_after_chunks=stop_after_chunks, command=command, label=label)


def _partials(out: str, spec, *, clean: bool) -> None:
    """Mention (or, with ``clean``, delete) the checkpoints of other specs of ``out``; one of
    the same study from another code or dependency version is not resumed, and says so."""
    for path in other_partials(out, spec.key()):
        if clean:
            remove_partial(path)
            log.info("removed %s (the checkpoint of a sweep with other settings)", path)
            continue
        n = len(glob.glob(os.path.join(path, "chunk-*.npz")))
        why = _differs(path, spec.canonical())
        if why and set(why) <= {"version", "code", "deps", "leg"}:
            log.warning("%s holds %d chunk(s) of this study from another %s (%s): not "
                        "resumed, so that no result mixes two versions; computing afresh "
                        "(--clean-partials deletes it)", path, n,
                        " and ".join(_VERSION_WORDS[k] for k in why), _diff_text(path, why))
        else:
            log.info("%s holds %d chunk(s) of a sweep with other settings (not this one's); "
                     "--clean-partials deletes it", path, n)


_VERSION_WORDS = {"version": "package version", "code": "code version (the package's "
                  "sources)", "deps": "dependency version", "leg": "version of the leg's code"}


def _differs(path: str, canonical: dict) -> list[str]:
    """The top-level entries in which the checkpoint's spec.json differs from ``canonical``
    ([] if it cannot be read)."""
    import json

    try:
        with open(os.path.join(path, "spec.json")) as fh:
            old = json.load(fh)
    except (OSError, ValueError):
        return []
    if not isinstance(old, dict):
        return []
    return sorted(k for k in set(old) | set(canonical) if old.get(k) != canonical.get(k))


def _diff_text(path: str, keys: list[str]) -> str:
    import json

    from .spec import dependency_versions

    if "deps" not in keys:
        return "the sources differ"
    with open(os.path.join(path, "spec.json")) as fh:
        old = json.load(fh).get("deps") or {}
    now = dependency_versions()
    return ", ".join(f"{k} {old.get(k, '?')} then, {now[k]} now" for k in now
                     if old.get(k) != now[k]) or "the sources differ"


def _remove_stale_temporaries(out: str) -> None:
    """Delete ``<out>.tmp<pid>`` files of a final write cut short (SIGKILL, a power loss):
    only the holder of the output's lock writes them, and that is this run."""
    for tmp in glob.glob(f"{glob.escape(out)}.tmp*"):
        if tmp[len(out) + 4:].isdigit():
            log.info("removing %s (a write cut short)", tmp)
            with contextlib.suppress(OSError):
                os.remove(tmp)


def _run_locked(spec: SweepSpec, out: str, *, workers: int, scheduler: str | None,
                progress: bool, chunk_size: int | None, stop_after_chunks: int | None,
                command: str | None, label: str | None):
    t_start = _time.perf_counter()
    _remove_stale_temporaries(out)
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

        if chunks:  # load (or compile, once per install) the kernels before the bar's clock
            warm_up(spec)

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
    write(ds, out, then=_and_remove(ckpt))
    return ds


@contextlib.contextmanager
def _and_remove(ckpt: Checkpoint):
    """The output's rename and the checkpoint's removal as one step, Ctrl-C and SIGTERM
    held: a stop between them would leave both, and the rerun refuse the output. (SIGKILL
    can't be held: then a rerun with --force rewrites the file from the complete
    checkpoint.)"""
    with deferred_stops():
        yield
        ckpt.remove()


def sweep_dataset(spec: SweepSpec, *, workers: int | None = 1, scheduler: str | None = None,
                  progress: bool = False):
    """Run a sweep and return its xarray Dataset (no file kept; for scripts and notebooks)."""
    from .dataset import load

    with tempfile.TemporaryDirectory(prefix="bipedmj-sweep-") as tmp:
        out = os.path.join(tmp, "sweep.nc")
        run_sweep(spec, out, workers=workers, scheduler=scheduler, progress=progress,
                  command="bipedmj.sweep_dataset")
        return load(out)
