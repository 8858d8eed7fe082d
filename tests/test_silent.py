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


def test_every_reader_sorts_or_refuses_a_dataset_by_its_coordinates(tmp_path):
    # two halves of a sweep concatenated in the wrong order (README: split a study along
    # v0), and the sweep transposed: the figure is the original's, byte for byte (before:
    # exit 0 with the cells misplaced, and a traceback for a non-square transpose)
    import hashlib
    import os

    import numpy as np
    import xarray as xr

    from bipedmj.figures import make_figure
    from bipedmj.sweep.dataset import load

    src = os.path.join(os.path.dirname(__file__), "..", "renders", "data", "fig5-slip.nc")
    ds = load(src)
    digests = []
    for name, variant in (("plain", ds),
                          ("concat", xr.concat([ds.isel(v0=slice(30, None)),
                                                ds.isel(v0=slice(0, 30))], dim="v0")),
                          ("transposed", ds.transpose("phi0_deg", "v0"))):
        variant.to_netcdf(tmp_path / f"{name}.nc")
        out = make_figure("fig5", [str(tmp_path / f"{name}.nc")], str(tmp_path / f"{name}.png"),
                          dpi=40)
        digests.append(hashlib.sha256(open(out, "rb").read()).hexdigest())
    assert len(set(digests)) == 1
    ds.isel(v0=slice(0, 20)).transpose("phi0_deg", "v0").to_netcdf(tmp_path / "narrow.nc")
    assert load(str(tmp_path / "narrow.nc"))["outcome"].dims == ("v0", "phi0_deg")
    # what cannot be read right is refused in one line naming the file (before: tracebacks,
    # and blank panels with exit 0 for an unknown outcome code)
    codes = ds["outcome"].values.copy()
    codes[0, 0] = 42
    v = ds["v0"].values.copy()
    v[3] = np.nan
    for name, variant, fragment in (
            ("nonjson", ds.assign_attrs(outcome_names="nope"), "not a JSON mapping"),
            ("code", ds.assign(outcome=(ds["outcome"].dims, codes)), "outcome code 42"),
            ("nov", ds.drop_vars("v_td"), "lacks v_td"),
            ("nancoord", ds.assign_coords(v0=v), "non-finite value"),
            ("repeat", xr.concat([ds, ds.isel(v0=slice(0, 2))], dim="v0"), "repeats a value")):
        path = tmp_path / f"{name}.nc"
        variant.to_netcdf(path)
        with pytest.raises(InputError, match=fragment):
            load(str(path))
    # the command line: exit 2, one line, no figure
    out = tmp_path / "code.png"
    r = subprocess.run([sys.executable, "-m", "bipedmj", "figure", "fig5", "--data",
                        str(tmp_path / "code.nc"), "--out", str(out)], capture_output=True,
                       text=True, timeout=300)
    assert r.returncode == 2 and "outcome code 42" in r.stderr and r.stderr.count("\n") == 1
    assert not out.exists()


def test_render_bounds_its_length_before_sampling(tmp_path):
    # --time 1e6 grew the memory by ~3.5 MB a simulated second with no bound and no word
    out = tmp_path / "x.mp4"
    for argv, fragment in ((["--time", "1e6"], "more than 36000"),
                           (["--strides", "5000"], "--strides must lie in 1..2000"),
                           (["--slowmo", "inf"], "--slowmo must be a finite number > 0")):
        r = subprocess.run([sys.executable, "-m", "bipedmj", "render", "slip", "--v0", "5",
                            "--phi0", "22", "--out", str(out), *argv], capture_output=True,
                           text=True, timeout=120)
        assert r.returncode == 2 and fragment in r.stderr and r.stderr.count("\n") == 1
        assert not out.exists()


@pytest.mark.parametrize("v0", ["1e-320", "1e308"])
def test_an_extreme_speed_is_an_outcome_without_numpy_warnings(v0, tmp_path):
    # NUMERICAL (NONFINITE), the first touchdown at t = 0, and no RuntimeWarning with
    # source lines on stderr (the compile notice of a fresh install is the one line allowed)
    r = subprocess.run([sys.executable, "-m", "bipedmj", "simulate", "slip", "--v0", v0,
                        "--phi0", "22"], capture_output=True, text=True, timeout=300,
                       cwd=tmp_path)
    assert r.returncode == 0 and "NUMERICAL (NONFINITE)" in r.stdout, r.stderr
    assert "Warning" not in r.stderr and "t = 0.0000 s" in r.stdout


def test_a_broken_plug_in_breaks_only_the_commands_that_ask_for_it(monkeypatch, capsys):
    # a plug-in declared by an entry point whose module fails to import: asking for it is a
    # one-line error naming it; listing the legs leaves it out with a warning; a command
    # about another leg says what it would have said (before: `fixed-points slip --v-range
    # 1:2` named the broken plug-in instead of --v-range's rule)
    from importlib.metadata import EntryPoint

    from bipedmj import legs
    from bipedmj.cli import main

    broken = EntryPoint("broken", "bipedmj_no_such_module:LEG", legs.ENTRY_POINT_GROUP)
    monkeypatch.setattr(legs, "_entry_points", lambda: {"broken": broken})
    with pytest.raises(InputError, match="leg 'broken': its entry point"):
        legs.get("broken")
    assert "broken" not in [leg.name for leg in legs.legs()]
    code = main(["fixed-points", "slip", "--v0", "5", "--phi0", "22", "--v-range", "1:2"])
    err = capsys.readouterr().err
    assert code == 2 and "--v-range applies to legs with a 2-D map only" in err
    assert "muscle" in err
    code = main(["simulate", "broken", "--v0", "5", "--phi0", "22"])
    assert code == 2 and "failed to load" in capsys.readouterr().err


def test_a_basin_that_reaches_its_speed_window_is_flagged_as_a_bound(monkeypatch):
    # the muscle's basin is scanned over 0.5-1.5 v*: attracted starts on the window's first
    # or last speed mean the basin goes on beyond it, so its size is a lower bound (flagged
    # in the dataset, printed with ">=" in the report); one inside the window is measured
    import types

    import bipedmj.analysis.basins as B

    orbit = types.SimpleNamespace(v=6.0, delta=0.09, delta_deg=5.2, multipliers=(0.9, 0.5))
    P = params_for("muscle")
    for inside, bound in ((lambda v, d: True, 1), (lambda v, d: 5.0 < v < 7.0, 0)):
        monkeypatch.setattr(B, "attracted", lambda p, phi, o, v, d, inside=inside, **k:
                            inside(v, d))
        ds = B.basin_dataset(P, 6.0, 0.13, orbit, n_v=5, n_delta=4)
        assert ds.attrs["basin_size_is_bound"] == bound


def test_a_tuned_parameter_at_its_search_bound_is_said_to_be_one():
    # a best set whose feedback gain sits at the search's upper bound 3.0 is the search's
    # limit, not an optimum inside it (the same rule as a scan's limit)
    import dataclasses

    from bipedmj.cli.tune import _at_bound

    base = params_for("muscle")
    assert _at_bound(base, base, None) == []  # the default set lies inside every range
    edge = dataclasses.replace(base, feedback_gain=3.0, stim0=0.01)
    assert _at_bound(edge, base, None) == ["stim0", "feedback_gain"]


@pytest.mark.parametrize("engine", ["reference", "mujoco"])
def test_a_map_pickles_and_copies_into_a_map_of_its_own(engine):
    # pickling raised "Can't pickle local object", deepcopy "a Static is immutable", and
    # copy.copy shared the buffer (two threads on a "copy" overwrote each other's strides):
    # each now gives a new map of the same definition, with the same strides
    import copy
    import pickle

    m = make_map(SLIP, math.radians(22.0), engine=engine, v_scale=5.0)
    want = m(5.0, 0.1)
    for c in (pickle.loads(pickle.dumps(m)), copy.copy(m), copy.deepcopy(m)):
        assert c is not m and type(c) is type(m) and c(5.0, 0.1) == want


def test_messages_show_numbers_as_typed_and_say_a_file_is_in_the_way(tmp_path):
    import numpy as np

    from bipedmj.params import check_gait

    with pytest.raises(InputError, match=r"got inf$"):  # not "np.float64(inf)"
        check_gait(np.float64("inf"), 0.3)
    (tmp_path / "afile").write_text("")
    r = subprocess.run([sys.executable, "-m", "bipedmj", "figure", "fig3", "--out",
                        str(tmp_path / "afile" / "x.png")], capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 2 and "is a file, not a folder" in r.stderr  # not "does not exist"
