"""The first run on a fresh install: `bipedmj simulate slip --v0 5 --phi0 22` with an empty
numba cache, for a baseline revision and the working tree side by side (turns taken in each
repeat; medians of wall and CPU time), and how many functions numba compiled for it (and the
most copies of one function: a helper called with a literal where it is elsewhere called
with an int64 compiles once for each).

Target: 10 s.  Usage: python benchmarks/bench_compile.py [--legacy REV] [--repeat 3]
"""

from __future__ import annotations

import argparse
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = subprocess.run(["git", "rev-parse", "--show-toplevel"], capture_output=True, text=True,
                      check=True).stdout.strip()
CMD = ["-m", "bipedmj", "simulate", "slip", "--v0", "5", "--phi0", "22"]
#: counts the compiled functions of the package after the command (run in the same process)
COUNT = """
import sys
from bipedmj.cli import main
sys.argv = ["bipedmj"] + sys.argv[1:]
try:
    main()
except SystemExit:
    pass
from numba.core.registry import CPUDispatcher
seen, n, most = set(), 0, 0
for name, mod in list(sys.modules.items()):
    if name.startswith("bipedmj"):
        for v in vars(mod).values():
            # a @shared function and the copy of it the kernels link (bipedmj._inner)
            for d in (v, getattr(v, "__dict__", {}).get("_linked")):
                if isinstance(d, CPUDispatcher) and id(d) not in seen:
                    seen.add(id(d))
                    n += len(d.overloads)
                    most = max(most, len(d.overloads))
print(n, most, file=sys.stderr)
"""


def _tree(rev: str | None) -> str:
    """A copy of the sources (``rev``, or the working tree's tracked files) in a new folder."""
    tmp = tempfile.mkdtemp(prefix="bipedmj-compile-")
    if rev is None:
        files = subprocess.run(["git", "-C", ROOT, "ls-files"], capture_output=True,
                               text=True, check=True).stdout
        tar = subprocess.run(["tar", "-C", ROOT, "-cT", "-"], input=files.encode(),
                             capture_output=True, check=True).stdout
    else:
        tar = subprocess.run(["git", "-C", ROOT, "archive", rev], capture_output=True,
                             check=True).stdout
    subprocess.run(["tar", "-x", "-C", tmp], input=tar, check=True)
    return tmp


def _empty_cache(tree: str) -> None:
    for dirpath, dirs, _ in os.walk(tree):
        for d in list(dirs):
            if d == "__pycache__":
                shutil.rmtree(os.path.join(dirpath, d))
                dirs.remove(d)


def _run(tree: str, args: list[str]) -> tuple[float, float, str]:
    """(wall s, CPU s, stderr) of one run with an empty cache."""
    _empty_cache(tree)
    env = dict(os.environ, PYTHONPATH=tree)
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    p = subprocess.run([sys.executable, *args], env=env, cwd=tree, capture_output=True,
                       text=True, check=True)
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, p.stderr


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--legacy", default="3a6ec02", help="baseline revision")
    ap.add_argument("--repeat", type=int, default=3)
    a = ap.parse_args()
    trees = {a.legacy: _tree(a.legacy), "working tree": _tree(None)}
    times: dict[str, list[tuple[float, float]]] = {k: [] for k in trees}
    try:
        for _ in range(a.repeat):
            for name, tree in trees.items():
                wall, cpu, _ = _run(tree, CMD)
                times[name].append((wall, cpu))
        print(f"load {os.getloadavg()[0]:.2f}; first `bipedmj {' '.join(CMD[2:])}`, "
              f"empty numba cache, medians of {a.repeat}")
        base = statistics.median(w for w, _ in times[a.legacy])
        for name, tree in trees.items():
            wall = statistics.median(w for w, _ in times[name])
            cpu = statistics.median(c for _, c in times[name])
            n, most = _run(tree, ["-c", COUNT, *CMD[2:]])[2].split()[-2:]
            print(f"{name:>14}: {wall:6.1f} s wall {cpu:6.1f} s CPU  {base / wall:4.2f}x   "
                  f"{n} compiled functions, at most {most} copies of one")
    finally:
        for tree in trees.values():
            shutil.rmtree(tree, ignore_errors=True)


if __name__ == "__main__":
    main()
