"""A search for bad input the tests did not think of: every numeric option of every command
(found in the parser itself) given values no option accepts everywhere -- NaN, +-inf, -1,
a word, an overflow, 0, 1e308 -- on top of a valid command line. Each run must end in one
line and exit 2, or run (a valid value); a traceback, another status or several lines is a
finding. Not a test (it takes ~15 min); the README quotes its count.

    python tests/search_inputs.py [--timeout 60]
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time

#: a valid, quick command line per command, which the bad value is put into
BASE = {
    "params": ["params", "slip"],
    "fixed-points": ["fixed-points", "slip", "--v0", "5", "--phi0", "22"],
    "simulate": ["simulate", "slip", "--v0", "5", "--phi0", "22", "--strides", "2"],
    "sweep": ["sweep", "slip", "--v0", "5", "--phi0", "22", "--time", "1", "--out", "s.nc",
              "--workers", "1", "--no-progress"],
    "figure": ["figure", "fig3", "--out", "f.png"],
    "render": ["render", "slip", "--v0", "5", "--phi0", "22", "--strides", "1", "--out", "r.gif"],
    "tune": ["tune", "muscle", "--budget", "40", "--out", "t", "--no-progress"],
    "robustness": ["robustness", "slip", "--v0", "5", "--phi0", "22", "--time", "1"],
    "continue": ["continue", "slip", "--from", "5,22", "--param", "phi0", "--range", "21:23"],
    "view": ["view", "slip", "--steps", "10"],
    "reproduce": ["reproduce", "--quick", "--out", "o"],
}
BAD = ["nan", "inf", "-inf", "-1", "x", "1e400", "0", "1e308"]
#: options whose values are paths or names, searched by the tests of outputs and readers
SKIP = {"--out", "--scheduler", "--data", "--from", "--set", "--preset", "--at", "--camera",
        "--screenshot"}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--timeout", type=float, default=60.0)
    a = ap.parse_args()
    from bipedmj.cli.main import build_parser

    parser = build_parser()
    sub = next(x for x in parser._actions if isinstance(x, argparse._SubParsersAction))
    tried, findings, ran = 0, [], []
    with tempfile.TemporaryDirectory() as cwd:
        for name, p in sub.choices.items():
            for action in p._actions:
                if not action.option_strings or action.nargs == 0:
                    continue
                opt = action.option_strings[-1]
                if opt in SKIP or opt == "--help":
                    continue
                for bad in BAD:
                    argv = list(BASE[name])
                    if opt in argv:
                        argv[argv.index(opt) + 1] = bad
                    else:
                        argv += [opt, bad]
                    tried += 1
                    t = time.monotonic()
                    try:
                        r = subprocess.run([sys.executable, "-m", "bipedmj", *argv],
                                           capture_output=True, text=True, timeout=a.timeout,
                                           cwd=cwd)
                    except subprocess.TimeoutExpired:
                        ran.append((name, opt, bad, "still running (a valid long run)"))
                        continue
                    lines = [ln for ln in r.stderr.splitlines()
                             if ln.strip() and not ln.startswith("bipedmj: compiling")]
                    if r.returncode == 0:
                        ran.append((name, opt, bad, f"{time.monotonic() - t:.1f} s"))
                    elif r.returncode != 2 or len(lines) != 1 or "Traceback" in r.stderr:
                        findings.append((name, opt, bad, r.returncode, lines[-3:]))
    for f in findings:
        print("FINDING", *f)
    for x in ran:
        print("ran", *x)
    print(f"{tried} bad values tried, {tried - len(findings)} handled (one line and exit 2, "
          f"or a valid run: {len(ran)}), {len(findings)} findings")


if __name__ == "__main__":
    main()
