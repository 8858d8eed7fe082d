"""The quick reproduction from a fresh install, side by side with a baseline revision: each
revision cloned from this repository and installed into a new virtual environment as the
README's main command does (`pip install .`), then `bipedmj reproduce --quick` from an empty
numba cache (the installed package's cache deleted before each run), the revisions in turn
in every repeat. Prints each run's wall and CPU time and the machine's load, then the
medians and their ratio; not a test. Read the ratio with the baseline's own time: the two
revisions use the cores differently, so a slower hour moves the ratio too (README,
Benchmarks).

Target: 60 s (126 s before the legs became modules, revision 53bc8f8's kind of code).
Usage: python benchmarks/bench_quick.py [--legacy 53bc8f8] [--repeat 2]
"""

from __future__ import annotations

import argparse
import os
import pathlib
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = subprocess.run(["git", "rev-parse", "--show-toplevel"], capture_output=True, text=True,
                      check=True).stdout.strip()
#: the last revision before the legs became modules
LEGACY = "53bc8f8"


def _install(rev: str, into: pathlib.Path) -> pathlib.Path:
    """A clone of ``rev`` in ``into``, installed into a new environment there; its folder."""
    tree = into / rev
    subprocess.run(["git", "clone", "-q", ROOT, str(tree)], check=True)
    subprocess.run(["git", "-C", str(tree), "checkout", "-q", rev], check=True)
    subprocess.run([sys.executable, "-m", "venv", str(tree / ".venv")], check=True)
    t = time.perf_counter()
    # pip's output (index warnings included) only where the install fails
    done = subprocess.run([str(tree / ".venv" / "bin" / "pip"), "install", "-q", "."],
                          cwd=tree, capture_output=True, text=True)
    if done.returncode:
        sys.exit(f"{rev}: pip install failed ({done.returncode}):\n{done.stdout}{done.stderr}")
    print(f"{rev}: pip install {time.perf_counter() - t:.1f} s", flush=True)
    return tree


def _quick(tree: pathlib.Path) -> tuple[float, float]:
    """(wall s, CPU s) of one quick reproduction from an empty numba cache."""
    for f in (tree / ".venv").rglob("*.nb[ic]"):
        if "bipedmj" in f.parts:  # the installed package's numba cache
            f.unlink()
    shutil.rmtree(tree / "out", ignore_errors=True)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    subprocess.run([str(tree / ".venv" / "bin" / "bipedmj"), "reproduce", "--quick", "--out",
                    "out/quick"], cwd=tree, check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--legacy", default=LEGACY, help=f"baseline revision ({LEGACY})")
    ap.add_argument("--repeat", type=int, default=2)
    a = ap.parse_args()
    head = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"],
                          capture_output=True, text=True, check=True).stdout.strip()
    tmp = pathlib.Path(tempfile.mkdtemp(prefix="bipedmj-quick-"))
    try:
        trees = {rev: _install(rev, tmp) for rev in (a.legacy, head)}
        times: dict[str, list[tuple[float, float]]] = {rev: [] for rev in trees}
        for i in range(a.repeat):
            for rev, tree in trees.items():
                load = os.getloadavg()[0]
                wall, cpu = _quick(tree)
                times[rev].append((wall, cpu))
                print(f"round {i + 1} {rev:>8}: {wall:6.1f} s wall {cpu:6.1f} s CPU "
                      f"(load {load:.2f})", flush=True)
        base = statistics.median(w for w, _ in times[a.legacy])
        print(f"medians of {a.repeat}, {os.cpu_count()} cores:")
        for rev in trees:
            wall = statistics.median(w for w, _ in times[rev])
            cpu = statistics.median(c for _, c in times[rev])
            print(f"{rev:>8}: {wall:6.1f} s wall {cpu:6.1f} s CPU  {base / wall:4.2f}x")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
