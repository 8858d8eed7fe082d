"""Inputs that used to be misread without a word, each refused at the public boundary in
one line naming the value (the API's InputError; the CLI's exit 2 and nothing written)."""

from __future__ import annotations

import math
import subprocess
import sys

import pytest

from bipedmj import SweepSpec, params_for
from bipedmj.errors import InputError
from bipedmj.maps import make_map

SLIP = params_for("slip")


@pytest.mark.parametrize("axis, value, fragment", [
    ("v0", "45", "must be a sequence of numbers, got '45'"),  # was the grid (4.0, 5.0)
    ("v0", (5.0, "6"), "must hold numbers, got '6'"),
    ("v0", (True, 2.0), "must hold numbers, got True"),
    ("v0", (5.0, 4.0), "must increase, got [5.0, 4.0]"),      # was accepted unsorted
    ("phi0_deg", "22", "must be a sequence of numbers"),
])
def test_a_sweep_axis_is_numbers_in_increasing_order(axis, value, fragment):
    kw = {"v0": (5.0,), "phi0_deg": (22.0,), axis: value}
    with pytest.raises(InputError, match=fragment.replace("[", r"\[").replace("(", r"\(")):
        SweepSpec(params=SLIP, **kw)


@pytest.mark.parametrize("engine", ["reference", "mujoco"])
@pytest.mark.parametrize("v, delta, fragment", [
    (5.0, -0.3, "delta must lie in"),   # an upward touchdown: was an OK stride
    (True, 0.1, "v must be"),           # a bool: was 1 m/s
    (5.0, 3.3, "delta must lie in"),    # upward and backwards (descending backwards is
    #                                     BACKDROPPED, a non-finite value NUMERICAL: outcomes)
    (-1.0, 0.1, "v must be > 0"),
    ("5", 0.1, "v must be a number"),
])
def test_a_stride_from_off_the_section_is_refused(engine, v, delta, fragment):
    rmap = make_map(SLIP, math.radians(22.0), engine=engine, v_scale=5.0)
    with pytest.raises(InputError, match=fragment):
        rmap.step(v, delta)
    assert rmap.step(5.0, 0.1).v > 0  # a start on the section still runs


@pytest.mark.parametrize("argv, fragment", [
    (["--max-touchdown-bw", "1e-300"], "no STIM0 in the search's range"),
    (["--seed=-1"], "--seed must be a whole number"),
])
def test_tune_refuses_an_empty_search_before_writing_anything(tmp_path, argv, fragment):
    # before: 40 evaluations and a "best" set that breaks the limit; a numpy traceback for
    # the seed, with OUT/run.json left behind
    out = tmp_path / "t"
    r = subprocess.run([sys.executable, "-m", "bipedmj", "tune", "muscle", "--budget", "40",
                        "--out", str(out), "--no-progress", *argv], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 2 and fragment in r.stderr and r.stderr.count("\n") == 1, r.stderr
    assert not out.exists()
