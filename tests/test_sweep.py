"""Sweeps: equal to point-by-point simulation, resumable, executor-independent, validated."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
import xarray as xr

from bipedmj import Outcome, fixed_points, params_for, simulate
from bipedmj.cli import main
from bipedmj.convergence import CONVERGENCE_TOL
from bipedmj.section import OUTCOME_NAMES
from bipedmj.sweep import SweepSpec, load, parse_range, run_sweep
from bipedmj.sweep.checkpoint import Checkpoint

#: a grid crossing the SLIP's stable band (phi0 ~ 20-26 deg at 4-6 m/s) and phi0 = 0
SLIP_SPEC = dict(v0=(4.0, 5.0, 6.0), phi0_deg=(0.0, 20.0, 22.0, 24.0, 26.0), time=20.0)


def _spec(model="slip", **kw):
    args = dict(SLIP_SPEC)
    args.update(kw)
    return SweepSpec(params=params_for(model), **args)


def _results_equal(a: xr.Dataset, b: xr.Dataset) -> None:
    """Bit for bit: every variable identical (NaN == NaN), every attribute but the wall time."""
    assert set(a.data_vars) == set(b.data_vars)
    for k in a.data_vars:
        np.testing.assert_array_equal(a[k].values, b[k].values, err_msg=k)
    strip = lambda d: {k: v for k, v in d.items() if k not in ("wall_time_s", "command_line")}
    assert strip(a.attrs) == strip(b.attrs)


def test_parse_range():
    np.testing.assert_array_equal(parse_range("1:3:3", "v0"), [1.0, 2.0, 3.0])
    np.testing.assert_array_equal(parse_range("5", "v0"), [5.0])
    for bad in ("1:3:0", "3:1:3", "1:3", "a:b:c", "1:3:2.5", "1:2:1"):
        with pytest.raises(ValueError):
            parse_range(bad, "v0")


def test_sweep_equals_point_by_point_simulate(tmp_path):
    spec = _spec()
    out = str(tmp_path / "s.nc")
    run_sweep(spec, out, workers=1, progress=False)
    ds = xr.open_dataset(out)
    p = params_for("slip")
    n_periodic = 0
    for v0 in spec.v0:
        for phi in spec.phi0_deg:
            r = simulate(p, v0, math.radians(phi), time=spec.time)
            pt = ds.sel(v0=v0, phi0_deg=phi)
            code = int(pt.outcome)
            assert code == int(r.outcome)
            assert int(pt.reason) == int(r.reason)  # every outcome carries its reason
            assert int(pt.strides) == r.strides
            if r.outcome is Outcome.PERIODIC:
                n_periodic += 1
                # same code, same arguments: identical numbers, no tolerance needed
                assert float(pt.v_td) == r.steady[0]
                assert float(pt.delta_td_deg) == math.degrees(r.steady[1])
                # paper eq. (16): a conservative model keeps v_TD = v0. Forward iteration
                # stops when successive touchdowns agree to CONVERGENCE_TOL (1e-8, relative);
                # the energy error of the stance integration (rtol 1e-10 per stride) stays
                # below that, so 10x the convergence tolerance bounds the deviation.
                assert abs(float(pt.v_td) - v0) < 10 * CONVERGENCE_TOL * v0
            else:
                assert float(pt.v_td) == 0.0 and float(pt.delta_td_deg) == 0.0
    assert n_periodic >= 2, "grid must cross the stable band for the test to mean anything"


def test_oscillating_convergence_is_periodic_not_period_2(tmp_path):
    """SLIP at 5.5 m/s, 21.95 deg: the multiplier of the stable fixed point is negative
    (about -0.82), so the iterates alternate about it and touchdowns two strides apart agree
    before successive ones do; the sweep must record the stable period-1 orbit, not a
    period-2 cycle (it once did, which hid most of the stable band's lower edge)."""
    p = params_for("slip")
    phi = math.radians(21.95)
    fps = [fp for fp in fixed_points(p, 5.5, phi) if fp.stable]
    assert len(fps) == 1 and -1 < complex(fps[0].multipliers[0]).real < 0
    spec = _spec(v0=(5.5,), phi0_deg=(21.95,), time=100.0)
    out = str(tmp_path / "o.nc")
    run_sweep(spec, out, workers=1, progress=False)
    pt = xr.open_dataset(out).isel(v0=0, phi0_deg=0)
    assert int(pt.outcome) == int(Outcome.PERIODIC) and int(pt.period) == 1
    # the orbit found is the fixed point: delta to the convergence tolerance x a margin of 10
    # for the contraction still left (|lambda| ~ 0.82: remaining error <= step/(1-|lambda|))
    assert abs(math.radians(float(pt.delta_td_deg)) - fps[0].delta) < 10 * CONVERGENCE_TOL
    assert abs(float(pt.v_td) - 5.5) < 10 * CONVERGENCE_TOL * 5.5


def test_netcdf_opens_with_plain_xarray_and_documents_variables(tmp_path):
    spec = _spec(mass=(70.0, 90.0), v0=(5.0,), phi0_deg=(22.0, 30.0), time=5.0)
    out = str(tmp_path / "m.nc")
    run_sweep(spec, out, workers=1, progress=False, command="bipedmj sweep slip ...")
    ds = xr.open_dataset(out)  # no bipedmj import needed to read it
    assert ds["v_td"].dims == ("v0", "phi0_deg", "mass")
    for k in ("delta_td_deg", "v_td", "outcome", "strides"):
        assert k in ds and "units" in ds[k].attrs
    assert ds["v_td"].attrs["units"] == "m/s" and ds["delta_td_deg"].attrs["units"] == "deg"
    import json
    names = json.loads(ds.attrs["outcome_names"])
    assert names[str(int(Outcome.PERIODIC))] == "PERIODIC"
    assert {int(k) for k in names} == set(OUTCOME_NAMES)
    assert ds.attrs["model"] == "slip" and ds.attrs["engine"] == "reference"
    assert ds.attrs["param_stiffness"] == 20000.0
    assert ds.attrs["command_line"] == "bipedmj sweep slip ..."
    assert ds.attrs["bipedmj_version"]
    # the mass axis is really applied: every point equals a simulation at its own mass
    # (same code, same arguments: identical numbers), and the two masses differ
    for m in (70.0, 90.0):
        for phi in (22.0, 30.0):
            r = simulate(params_for("slip", mass=m), 5.0, math.radians(phi), time=5.0)
            pt = ds.sel(mass=m, phi0_deg=phi).isel(v0=0)
            assert int(pt.strides) == r.strides and float(pt.v_last) == r.touchdowns[-1, 1]
    assert ds.v_last.sel(mass=70.0, phi0_deg=22.0).item() != \
        ds.v_last.sel(mass=90.0, phi0_deg=22.0).item()


def test_fixed_points_recorded(tmp_path):
    spec = _spec(v0=(5.0,), phi0_deg=(22.0, 35.0), time=5.0, fixed_points=True)
    out = str(tmp_path / "fp.nc")
    run_sweep(spec, out, workers=1, progress=False)
    ds = load(out)
    fps = fixed_points(params_for("slip"), 5.0, math.radians(22.0))
    pt = ds.sel(v0=5.0, phi0_deg=22.0)
    assert int(pt.n_fp) == len(fps) >= 1
    for q, fp in enumerate(fps):
        assert float(pt.fp_delta_deg[q]) == fp.delta_deg
        assert int(pt.fp_stable[q]) == int(fp.stable)
        assert float(pt.fp_mult_abs[q]) == max(abs(complex(z)) for z in fp.multipliers)
    # padding beyond the points found
    assert np.isnan(pt.fp_v.values[len(fps):]).all()


def test_the_file_holds_the_dataset_exactly(tmp_path):
    """The netCDF-3 file (sweep.dataset.NETCDF_ENGINE) loses nothing the run computed: every
    variable of a fixed-point sweep, with its dtype, and every attribute, equal to the
    dataset in memory (integer attributes are stored as int32: equal values)."""
    from bipedmj.sweep.run import run_and_assemble

    spec = _spec(v0=(5.0,), phi0_deg=(0.0, 22.0, 35.0), time=5.0, fixed_points=True)
    out = str(tmp_path / "fp.nc")
    ds = run_and_assemble(spec, out, workers=1, progress=False)
    back = load(out)
    assert set(back.variables) == set(ds.variables)
    for k in ds.variables:
        assert back[k].dtype == ds[k].dtype, k
        np.testing.assert_array_equal(back[k].values, ds[k].values, err_msg=k)
        assert back[k].attrs.keys() == ds[k].attrs.keys(), k
    assert back.attrs.keys() == ds.attrs.keys()
    for k, v in ds.attrs.items():
        np.testing.assert_array_equal(back.attrs[k], v, err_msg=k)


def test_interrupted_sweep_resumes_to_the_same_dataset(tmp_path):
    spec = _spec()
    ref = str(tmp_path / "ref.nc")
    run_sweep(spec, ref, workers=1, progress=False, chunk_size=4)
    out = str(tmp_path / "resumed.nc")
    # "killed" after 2 of 4 chunks: a checkpoint, no output
    assert run_sweep(spec, out, workers=1, progress=False, chunk_size=4,
                     stop_after_chunks=2) is None
    assert not os.path.exists(out)
    ck = Checkpoint(out, spec)
    assert len(ck.files()) == 2
    assert ck.done_mask(ck.load()).sum() == 8
    # rerun with a different chunking (and a pool): only the 7 missing points are computed
    computed = []
    import bipedmj.sweep.executors as ex
    orig = ex.run_chunk

    def spy(s, idx):
        computed.extend(int(i) for i in idx)
        return orig(s, idx)

    ex.run_chunk = spy
    try:
        run_sweep(spec, out, workers=1, progress=False, chunk_size=3)
    finally:
        ex.run_chunk = orig
    assert sorted(computed) == list(range(8, 15))
    assert not os.path.exists(ck.path)
    _results_equal(xr.open_dataset(ref), xr.open_dataset(out))


def test_finished_output_not_overwritten_without_force(tmp_path):
    spec = _spec(v0=(5.0,), phi0_deg=(22.0,), time=1.0)
    out = str(tmp_path / "o.nc")
    run_sweep(spec, out, workers=1, progress=False)
    mtime = os.stat(out).st_mtime_ns
    with pytest.raises(ValueError, match="--force"):
        run_sweep(spec, out, workers=1, progress=False)
    assert os.stat(out).st_mtime_ns == mtime
    run_sweep(spec, out, workers=1, progress=False, force=True)
    assert xr.open_dataset(out)["outcome"].size == 1


def test_process_pool_equals_serial(tmp_path):
    spec = _spec(model="segmented", v0=(3.0, 5.0), phi0_deg=(10.0, 16.0, 22.0, 28.0), time=20.0)
    a, b = str(tmp_path / "a.nc"), str(tmp_path / "b.nc")
    run_sweep(spec, a, workers=1, progress=False)
    run_sweep(spec, b, workers=2, progress=False, chunk_size=2)
    _results_equal(xr.open_dataset(a), xr.open_dataset(b))


def test_an_injected_bug_fails_loudly_naming_the_grid_point(tmp_path, monkeypatch):
    """A bug is never turned into an outcome: an exception at one grid point stops the sweep
    with a GridPointError naming that point; the chunks finished before it stay in the
    checkpoint and no output file is written."""
    import bipedmj.sweep.point as point
    from bipedmj import GridPointError

    real = point.simulate

    def buggy(params, v0, phi0, **kw):
        if v0 == 5.0 and abs(math.degrees(phi0) - 24.0) < 1e-9:
            return 1 / 0
        return real(params, v0, phi0, **kw)

    monkeypatch.setattr(point, "simulate", buggy)
    spec = _spec()
    out = str(tmp_path / "b.nc")
    with pytest.raises(GridPointError, match=r"v0 = 5 m/s, phi0 = 24 deg.*ZeroDivisionError"):
        run_sweep(spec, out, workers=1, progress=False, chunk_size=4)
    assert not os.path.exists(out)
    # grid index of (5, 24) is 1 * 5 + 3 = 8: the chunks [0-3] and [4-7] were saved
    assert Checkpoint(out, spec).done_mask(Checkpoint(out, spec).load()).sum() == 8


@pytest.mark.parametrize("args", [
    ["--v0", "1:5:0", "--phi0", "10:20:3"],          # N < 1
    ["--v0", "5:1:3", "--phi0", "10:20:3"],          # START > STOP
    ["--v0", "1:5:3", "--phi0", "10:95:3"],          # phi0 >= 90 deg
    ["--v0", "1:5:3", "--phi0", "-5:20:3"],          # phi0 < 0
    ["--v0", "0:5:3", "--phi0", "10:20:3"],          # v0 <= 0
    ["--v0", "1:5:3", "--phi0", "10:20:3", "--mass", "0:80:2"],
    ["--v0", "1:5:3", "--phi0", "10:20:3", "--time", "0"],
    ["--v0", "1:5:3", "--phi0", "10:20:3", "--workers", "0"],
    ["--v0", "1:5:3", "--phi0", "10:20:3", "--set", "nope=1"],
    ["--v0", "1:5:3", "--phi0", "10:20:3", "--delta0", "-10"],   # upward: not a touchdown
    ["--v0", "1:5:3", "--phi0", "10:20:3", "--scheduler", "foo"],  # not an address
])
def test_bad_ranges_exit_2_and_write_nothing(tmp_path, capsys, args):
    out = tmp_path / "x.nc"
    code = main(["sweep", "slip", *args, "--out", str(out), "--no-progress"])
    assert code == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("bipedmj: error:") and "\n" not in err
    assert list(tmp_path.iterdir()) == []


def test_output_that_is_a_directory_is_refused(tmp_path, capsys):
    (tmp_path / "d").mkdir()
    code = main(["sweep", "slip", "--v0", "5:5:1", "--phi0", "20:24:3", "--out",
                 str(tmp_path / "d"), "--force", "--no-progress"])
    assert code == 2 and "directory" in capsys.readouterr().err
    assert [p.name for p in tmp_path.iterdir()] == ["d"] and not any((tmp_path / "d").iterdir())


def test_cli_sweep_writes_file(tmp_path, capsys):
    out = tmp_path / "c.nc"
    code = main(["sweep", "slip", "--v0", "5:5:1", "--phi0", "20:24:3", "--time", "5",
                 "--workers", "1", "--out", str(out), "--no-progress"])
    assert code == 0
    ds = xr.open_dataset(out)
    assert ds.attrs["command_line"].startswith("bipedmj")
    assert int((ds.outcome == int(Outcome.PERIODIC)).sum()) >= 1


def test_partial_chunk_write_is_ignored(tmp_path):
    """A chunk file cut short by a kill (left under its temporary name) is not loaded."""
    spec = _spec()
    out = str(tmp_path / "p.nc")
    run_sweep(spec, out, workers=1, progress=False, chunk_size=5, stop_after_chunks=1)
    ck = Checkpoint(out, spec)
    with open(os.path.join(ck.path, "tmp-999-chunk-000000005-000000009.npz"), "wb") as fh:
        fh.write(b"PK\x03\x04 truncated")
    assert ck.done_mask(ck.load()).sum() == 5
    run_sweep(spec, out, workers=1, progress=False)
    assert xr.open_dataset(out)["outcome"].min() >= 0


def test_local_cluster_and_scheduler_address_equal_process_pool(tmp_path):
    distributed = pytest.importorskip("dask.distributed")
    spec = _spec(v0=(5.0, 6.0), phi0_deg=(22.0, 26.0), time=10.0)
    a, b, c = (str(tmp_path / f"{x}.nc") for x in "abc")
    run_sweep(spec, a, workers=2, progress=False, chunk_size=1)
    run_sweep(spec, b, scheduler="local", workers=2, progress=False, chunk_size=2)
    _results_equal(xr.open_dataset(a), xr.open_dataset(b))
    # an existing cluster, reached by its tcp:// address
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        run_sweep(spec, c, scheduler=cluster.scheduler_address, progress=False, chunk_size=3)
    _results_equal(xr.open_dataset(a), xr.open_dataset(c))
