"""Start-up cost of the command line: `bipedmj --version` and `--help` against
`python -c "import numpy"`, side by side (medians of repeated runs, printed, not a test).

Target: both at most 2.5x the numpy import.  Usage: python benchmarks/bench_cli.py [--repeat 15]
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import time


def _median(cmd: list[str], repeat: int) -> float:
    ts = []
    for _ in range(repeat):
        t = time.perf_counter()
        subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=False)
        ts.append(time.perf_counter() - t)
    return statistics.median(ts)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=15)
    a = ap.parse_args()
    py = sys.executable
    base = _median([py, "-c", "import numpy"], a.repeat)
    print(f"python -c 'import numpy'   {base * 1e3:7.1f} ms")
    for args in (["--version"], ["--help"], ["sweep", "--help"]):
        t = _median([py, "-m", "bipedmj", *args], a.repeat)
        print(f"bipedmj {' '.join(args):<18} {t * 1e3:7.1f} ms   {t / base:4.2f}x")


if __name__ == "__main__":
    main()
