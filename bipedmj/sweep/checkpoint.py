"""Per-chunk checkpoints of a sweep: a directory of finished chunks, keyed by the spec's hash.

Each finished chunk is saved at once as ``chunk-<first>-<last>.npz`` (written to a temporary
name that does not match that pattern, then renamed) in ``<out>.partial-<key>/``. A rerun
with the same spec loads the saved chunks and computes only the missing points.
"""

from __future__ import annotations

import glob
import json
import os
from collections.abc import Iterable

import numpy as np

from .spec import SweepSpec


class Checkpoint:
    """A directory of finished chunks of one sweep, keyed by the hash of its spec."""

    def __init__(self, out: str, spec: SweepSpec) -> None:
        self.spec = spec
        self.path = f"{out}.partial-{spec.key()}"

    def create(self) -> None:
        os.makedirs(self.path, exist_ok=True)
        meta = os.path.join(self.path, "spec.json")
        if not os.path.exists(meta):
            atomic_write_text(meta, json.dumps(self.spec.canonical(), indent=1))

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


def atomic_write_text(path: str, text: str) -> None:
    """Write a text file under a temporary name, then rename it into place."""
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "w") as fh:
        fh.write(text)
    os.replace(tmp, path)
