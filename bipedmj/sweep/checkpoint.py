"""Per-chunk checkpoints of a sweep: a directory of finished chunks, keyed by the spec's hash.

Each finished chunk is saved at once as ``chunk-<first>-<last>.npz`` in
``<out>.partial-<key>/``: written to a temporary name that does not match that pattern,
flushed to the disk, then renamed. Every chunk carries a SHA-256 digest of the sweep key and
of every array's name, dtype, shape and bytes. A rerun with the same spec loads the chunks
that pass every check (readable, digest, the spec's variables, indices on the grid, no point
twice) and computes only the missing points; a chunk that fails one is reported by name,
discarded and recomputed, so the result is the one-go run's.
"""

from __future__ import annotations

import glob
import hashlib
import json
import logging
import os
import shutil
import stat
from collections.abc import Iterable

import numpy as np

from ..errors import InputError, RunError
from .point import chunk_variables
from .spec import SweepSpec

log = logging.getLogger(__name__)

#: the name of the digest stored beside a chunk's arrays
DIGEST = "__sha256__"
#: the beginnings of the names of the files a checkpoint directory holds
OWN_FILES = ("chunk-", "tmp-", "spec.json")


def chunk_digest(key: str, arrays: dict[str, np.ndarray]) -> str:
    """SHA-256 of the sweep key and every array (name, dtype, shape, bytes), in name order."""
    h = hashlib.sha256(key.encode())
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(b"\0" + name.encode() + b"\0" + a.dtype.str.encode()
                 + repr(a.shape).encode() + b"\0")
        h.update(a.tobytes())
    return h.hexdigest()


class Checkpoint:
    """A directory of finished chunks of one sweep, keyed by the hash of its spec."""

    def __init__(self, out: str, spec: SweepSpec) -> None:
        self.spec = spec
        self.key = spec.key()
        self.path = f"{out}.partial-{self.key}"

    def create(self) -> None:
        """Make the directory (or reuse it), dropping temporary files of a write cut short
        (no other run writes here: the caller holds the output's lock)."""
        try:
            os.makedirs(self.path, exist_ok=True)
            for tmp in glob.glob(os.path.join(glob.escape(self.path), "tmp-*")):
                os.remove(tmp)
            meta = os.path.join(self.path, "spec.json")
            if not os.path.exists(meta):
                atomic_write_text(meta, json.dumps(self.spec.canonical(), indent=1))
        except OSError as e:
            raise RunError(f"cannot create the checkpoint {self.path}: {e.strerror}") from None

    def files(self) -> list[str]:
        return sorted(glob.glob(os.path.join(glob.escape(self.path), "chunk-*.npz")))

    def load(self) -> list[dict[str, np.ndarray]]:
        """The chunks that pass every check, in file order; the others are discarded."""
        chunks: list[dict[str, np.ndarray]] = []
        done = np.zeros(self.spec.size, dtype=bool)
        for f in self.files():
            try:
                chunk = self._read(f, done)
            except _Rejected as why:
                log.warning("discarding checkpoint chunk %s (%s); its points are recomputed",
                            f, why)
                _discard(f)
                continue
            done[chunk["index"]] = True
            chunks.append(chunk)
        return chunks

    def _read(self, path: str, done: np.ndarray) -> dict[str, np.ndarray]:
        try:
            regular = stat.S_ISREG(os.lstat(path).st_mode)
        except OSError as e:
            raise _Rejected(f"unreadable: {e.strerror}") from None
        if not regular:  # a directory, a FIFO (which would block the read), a link
            raise _Rejected("not a regular file")
        try:
            with np.load(path, allow_pickle=False) as z:
                arrays = {k: z[k] for k in z.files}
        except Exception as e:  # noqa: BLE001 - truncated, not a zip, bad member: unusable
            raise _Rejected(f"unreadable: {type(e).__name__}") from None
        digest = arrays.pop(DIGEST, None)
        if digest is None:
            raise _Rejected("no checksum")
        if str(digest) != chunk_digest(self.key, arrays):
            raise _Rejected("checksum mismatch: its content or sweep key changed")
        expected = chunk_variables(self.spec)
        if set(arrays) != expected:
            diff = sorted(set(arrays) ^ expected)
            raise _Rejected(f"variables differ from the sweep's: {', '.join(diff)}")
        idx = arrays["index"]
        if idx.ndim != 1 or idx.dtype.kind not in "iu" or len(idx) == 0:
            raise _Rejected("bad index array")
        if idx.min() < 0 or idx.max() >= self.spec.size:
            raise _Rejected(f"index outside the grid of {self.spec.size} points")
        if len(np.unique(idx)) != len(idx) or done[idx].any():
            raise _Rejected("holds a grid point twice (or one another chunk holds)")
        if any(a.shape[:1] != idx.shape for a in arrays.values()):
            raise _Rejected("arrays of different lengths")
        return arrays

    def done_mask(self, chunks: Iterable[dict[str, np.ndarray]]) -> np.ndarray:
        done = np.zeros(self.spec.size, dtype=bool)
        for c in chunks:
            if done[c["index"]].any():
                raise RuntimeError(f"checkpoint {self.path} holds a point twice")
            done[c["index"]] = True
        return done

    def save(self, chunk: dict[str, np.ndarray]) -> str:
        """Write one finished chunk; RunError (the directory as it was) if the disk is full."""
        idx = chunk["index"]
        name = os.path.join(self.path, f"chunk-{int(idx[0]):09d}-{int(idx[-1]):09d}.npz")
        # the temporary name does not match chunk-*.npz: a write cut short is never loaded
        tmp = os.path.join(self.path, f"tmp-{os.getpid()}-{os.path.basename(name)}")
        try:
            with open(tmp, "wb") as fh:
                np.savez(fh, **chunk, **{DIGEST: np.array(chunk_digest(self.key, chunk))})
                fh.flush()
                os.fsync(fh.fileno())
            os.replace(tmp, name)
        except OSError as e:
            _remove_quietly(tmp)
            raise RunError(f"cannot save a checkpoint chunk in {self.path}: {e.strerror}; "
                           f"the chunks saved so far are kept: free space and run the same "
                           f"command again to resume") from None
        except BaseException:
            _remove_quietly(tmp)
            raise
        return name

    def remove(self) -> None:
        """Delete the checkpoint's own files (chunks, temporaries, spec.json) and the
        directory if that empties it; what can't be removed is a warning, not an error (the
        sweep's result is safe by then)."""
        try:
            names = os.listdir(self.path)
        except FileNotFoundError:
            return
        except OSError as e:
            log.warning("cannot clean up the checkpoint %s: %s", self.path, e.strerror)
            return
        for n in names:
            if n.startswith(OWN_FILES):
                try:
                    os.remove(os.path.join(self.path, n))
                except OSError as e:
                    log.warning("cannot remove %s: %s", os.path.join(self.path, n), e.strerror)
        try:
            os.rmdir(self.path)
        except OSError:
            if os.path.isdir(self.path):
                log.warning("kept %s: it holds files that are not the checkpoint's", self.path)


class _Rejected(Exception):
    """A checkpoint chunk that fails a check (the message says which)."""


def _discard(path: str) -> None:
    """Remove a rejected chunk entry of any kind; RunError if it can't be (it would be
    rejected, and its points recomputed and their save refused, on every rerun)."""
    try:
        if os.path.isdir(path) and not os.path.islink(path):
            shutil.rmtree(path)
        else:
            os.remove(path)
    except OSError as e:
        raise RunError(f"cannot remove the rejected checkpoint chunk {path}: {e.strerror}; "
                       f"remove it by hand and run the same command again") from None


def _remove_quietly(path: str) -> None:
    try:
        os.remove(path)
    except OSError:
        pass


def other_partials(out: str, key: str) -> list[str]:
    """Checkpoint directories of ``out`` left by sweeps of other specs."""
    return sorted(p for p in glob.glob(f"{glob.escape(out)}.partial-*")
                  if os.path.isdir(p) and not p.endswith(f".partial-{key}"))


def remove_partial(path: str) -> None:
    """Delete a checkpoint directory of this package (its chunks, spec.json, temporaries).
    A symbolic link named like one is refused: deleting never follows a link out of the
    output's folder (it could point at a user's own files)."""
    if os.path.islink(path):
        raise InputError(f"{path} is a symbolic link, not a checkpoint directory of this "
                       f"package; not followed, nothing removed")
    names = os.listdir(path)
    foreign = [n for n in names if not n.startswith(OWN_FILES)]
    if foreign:
        raise RunError(f"{path} holds files that are not checkpoints ({foreign[0]}); "
                       f"not removed")
    for n in names:
        os.remove(os.path.join(path, n))
    os.rmdir(path)


def atomic_write_text(path: str, text: str) -> None:
    """Write a text file under a temporary name, then rename it into place."""
    tmp = f"{path}.tmp{os.getpid()}"
    try:
        with open(tmp, "w") as fh:
            fh.write(text)
        os.replace(tmp, path)
    except BaseException:
        _remove_quietly(tmp)
        raise
