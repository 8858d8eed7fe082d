"""Figures are drawn from the data they are given: each test reads the drawn arrays back
from the matplotlib Figure and compares them with the datasets or with an independent
computation of the physics, and checks the file written."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

from bipedmj import params_for
from bipedmj.analysis.metrics import periodic, stable_area, stable_multiplier
from bipedmj.cli import main
from bipedmj.figures import make_figure
from bipedmj.sweep import SweepSpec, load, run_sweep


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    """Tiny sweeps of all three models (and the variants the extra figures need)."""
    d = tmp_path_factory.mktemp("data")
    grid = dict(v0=(3.0, 5.0, 7.0), phi0_deg=(10.0, 16.0, 22.0, 28.0), time=5.0)
    paths = {}
    for name, model, kw in (
            ("slip", "slip", {}), ("segmented", "segmented", {}), ("muscle", "muscle", {}),
            ("seg-stiff", "segmented", {"values": {"knee_stiffness": 1000.0}}),
            ("fp", "slip", {"fixed_points": True}),
            ("mass", "slip", {"mass": (70.0, 90.0)})):
        values = kw.pop("values", {})
        spec = SweepSpec(params=params_for(model, **values), **grid, **kw)
        paths[name] = str(d / f"{name}.nc")
        run_sweep(spec, paths[name], workers=1, progress=False)
    return paths


def _meshes(ax):
    from matplotlib.collections import QuadMesh

    return [c for c in ax.collections if isinstance(c, QuadMesh)]


def _png(path) -> None:
    with open(path, "rb") as fh:
        head = fh.read(24)
    assert head[:8] == b"\x89PNG\r\n\x1a\n"
    w, h = int.from_bytes(head[16:20], "big"), int.from_bytes(head[20:24], "big")
    assert w > 300 and h > 300


def test_fig5_draws_the_steady_states_and_the_outcomes(tmp_path, data):
    out = tmp_path / "fig5.png"
    fig = make_figure("fig5", [data["slip"], data["segmented"], data["muscle"]], str(out),
                      keep=True)
    _png(out)
    axes = [a for a in fig.axes if a.get_title()]
    assert len(axes) == 6
    for row, model in enumerate(("slip", "segmented", "muscle")):
        ds = load(data[model])
        st = periodic(ds).T  # the mesh is (phi0, v0)
        for col, var in enumerate(("delta_td_deg", "v_td")):
            ax = axes[2 * row + col]
            cats, values = _meshes(ax)[:2]  # (a third: the survivors next to an orbit)
            drawn = values.get_array().reshape(st.shape)
            assert np.array_equal(np.ma.getmaskarray(drawn), ~st)  # drawn exactly where stable
            np.testing.assert_array_equal(drawn[st], ds[var].values.T[st])
            # every other point is drawn in its outcome's colour class
            assert np.array_equal(~np.ma.getmaskarray(cats.get_array().reshape(st.shape)), ~st)
            assert f"{int(st.sum())} of {st.size} points stable" in ax.get_title()


def test_fig3_is_the_virtual_work_of_the_knee_spring(tmp_path):
    # independent of eq. (6): F = -dE/dr for the knee spring energy E = c (psi0 - psi)^2 / 2
    # and the law of cosines; a central difference (h = 1e-7 m) is accurate to ~1e-8 relative
    from bipedmj.legs.segmented import SegmentedParams

    fig = make_figure("fig3", [], str(tmp_path / "f3.png"), keep=True)
    b = fig.axes[1]
    comp, f_kn = b.lines[0].get_data()
    p = SegmentedParams()
    s, c, psi0, r0 = p.segment_length, p.knee_stiffness, p.knee_rest_angle, p.touchdown_length

    def energy(r):
        return 0.5 * c * (psi0 - math.acos(1 - r * r / (2 * s * s))) ** 2

    for i in (40, 160, 400):
        r, h = r0 * (1 - comp[i] / 100), 1e-7
        force = -(energy(r + h) - energy(r - h)) / (2 * h)
        assert f_kn[i] * 1e3 == pytest.approx(force, rel=1e-6)
    # and the SLIP line is k (r0 - r)
    comp_s, f_s = b.lines[1].get_data()
    np.testing.assert_allclose(f_s * 1e3, 20000.0 * comp_s / 100, rtol=1e-12)


def test_grf_figure_draws_each_legs_stance_with_its_touchdown_jump(tmp_path):
    """One panel per paper leg: its vertical GRF starts at the touchdown jump (0 for the
    passive legs, the muscle's resting force) and peaks at the value the analysis gives;
    the human reference line at 3 BW is drawn in each."""
    import math as _m

    from bipedmj import legs as _legs
    from bipedmj.analysis.grf import stance_grf

    fig = make_figure("grf", [], str(tmp_path / "g.png"), keep=True)
    axes = fig.axes
    assert len(axes) == 3
    for ax, name in zip(axes, ("slip", "segmented", "muscle")):
        leg = _legs.get(name)
        v, phi0, delta = leg.gait
        g = stance_grf(leg.params(), v, _m.radians(delta), _m.radians(phi0))
        vertical = ax.lines[0].get_ydata()
        assert vertical[0] == pytest.approx(g.touchdown_bw) and max(vertical) == g.peak_bw
        assert any(list(ln.get_ydata()) == [3.0, 3.0] for ln in ax.lines)


def test_fig4_has_the_papers_limits(tmp_path):
    # Fig. 4: no force at v = -v_max, 1 at v = 0, asymptote N + (N - 1)/(7.56 K) ~ 1.513
    fig = make_figure("fig4", [], str(tmp_path / "f4.png"), keep=True)
    ax = fig.axes[0]
    x, f = ax.lines[0].get_data()
    assert f[np.argmin(np.abs(x + 1.0))] == pytest.approx(0.0, abs=1e-12)
    assert f[np.argmin(np.abs(x))] == pytest.approx(1.0, abs=1e-12)
    assert ax.lines[2].get_ydata()[0] == pytest.approx(1.5 + 0.5 / (7.56 * 5.0), rel=1e-12)
    assert f.max() < ax.lines[2].get_ydata()[0] and np.all(np.diff(f) > 0)


def test_multiplier_map_draws_the_stable_multipliers(tmp_path, data):
    fig = make_figure("multipliers", [data["fp"]], str(tmp_path / "m.png"), keep=True)
    lam = stable_multiplier(load(data["fp"])).T
    drawn = _meshes(fig.axes[0])[1].get_array().reshape(lam.shape)
    assert np.isfinite(lam).sum() >= 2
    np.testing.assert_array_equal(np.ma.filled(drawn, np.nan), lam)


def test_sensitivity_and_mass_plot_the_stable_areas(tmp_path, data):
    fig = make_figure("sensitivity", [data["slip"], data["segmented"], data["seg-stiff"]],
                      str(tmp_path / "s.png"), keep=True)
    xs, ys = fig.axes[0].lines[0].get_data()
    a0 = stable_area(load(data["slip"]))
    expect = [stable_area(load(data[k])) / a0 for k in ("segmented", "seg-stiff")]
    np.testing.assert_array_equal(xs, [705.0, 1000.0])
    np.testing.assert_allclose(ys, expect, rtol=1e-12)
    fig = make_figure("mass", [data["mass"]], str(tmp_path / "mass.png"), keep=True)
    ds = load(data["mass"])
    xs, ys = fig.axes[0].lines[0].get_data()
    counts = periodic(ds).sum(axis=(0, 1))
    np.testing.assert_allclose(ys, counts * 2.0 * 6.0)  # cells of 2 m/s x 6 deg
    np.testing.assert_array_equal(xs, [70.0, 90.0])


def test_cli_figure_and_errors(tmp_path, data, capsys):
    out = tmp_path / "f.png"
    assert main(["figure", "fig5", "--data", data["slip"], "--data", data["segmented"],
                 "--out", str(out)]) == 0
    _png(out)
    assert main(["figure", "nope", "--out", str(tmp_path / "x.png")]) == 2
    assert main(["figure", "multipliers", "--data", data["slip"],
                 "--out", str(tmp_path / "y.png")]) == 2  # no fixed points in that file
    assert not (tmp_path / "x.png").exists() and not (tmp_path / "y.png").exists()


def test_stable_area_counts_cells(data):
    ds = load(data["slip"])
    n = int(periodic(ds).sum())
    assert n >= 2
    assert stable_area(ds) == pytest.approx(n * 2.0 * 6.0)  # cells of 2 m/s x 6 deg


@pytest.mark.slow
def test_quick_reproduction_writes_report(tmp_path):
    """The whole quick reproduction: every claim judged, every figure written (~40 s)."""
    from bipedmj.reproduce import reproduce

    path = reproduce(str(tmp_path), quick=True, workers=2).path
    text = open(path).read()
    for claim in ("## 1.", "## 2.", "## 3.", "## 4.", "## Summary"):
        assert claim in text
    # the report's numbers obey the physics: energy conservation of the passive legs to the
    # integration tolerance, Seyfarth's ~2 deg SLIP band at 5 m/s, and the segmented leg
    # running slower than the SLIP can
    devs = [float(x) for x in re.findall(r"max \|v_TD - v0\| / v0 = ([0-9.e+-]+)", text)]
    assert len(devs) == 2 and max(devs) < 1e-6
    width = float(re.search(r"\| slip \| 5 \| ([0-9.]+) \|", text).group(1))
    assert 1.5 <= width <= 3.0
    vmin = dict(re.findall(r"\| (slip|segmented) \| PERIODIC [^|]*\| [0-9.]+ \| ([0-9.]+) \|",
                           text))
    assert float(vmin["segmented"]) < float(vmin["slip"])
    for f in ("fig3", "fig4", "fig5", "multipliers", "sensitivity", "mass"):
        _png(tmp_path / f"{f}.png")
    assert len(list((tmp_path / "data").glob("*.nc"))) >= 10


def test_engines_figure_marks_the_disagreements(tmp_path, data):
    """The two-engine Fig. 5: a disagreement is drawn at its grid point, labelled by the pair
    of outcomes. Here the 'MuJoCo' dataset is the reference one with one outcome changed."""
    import json

    ref = load(data["slip"])
    eng = ref.copy(deep=True)
    eng.attrs["engine"] = "mujoco"
    names = {v: int(k) for k, v in json.loads(ref.attrs["outcome_names"]).items()}
    i, j = np.argwhere(periodic(ref))[0]
    eng["outcome"][i, j] = names["STUMBLED"]
    eng.to_netcdf(tmp_path / "eng.nc")
    fig = make_figure("engines", [data["slip"], str(tmp_path / "eng.nc")],
                      str(tmp_path / "e.png"), keep=True)
    ax = fig.axes[0]
    (line,) = ax.lines
    assert line.get_label() == "PERIODIC -> STUMBLED (1)"
    assert line.get_xdata()[0] == float(ref.v0[i]) and line.get_ydata()[0] == float(ref.phi0_deg[j])
    assert f"{ref['outcome'].size - 1}/{ref['outcome'].size}" in ax.get_title()


@pytest.mark.slow
def test_quick_reproduction_in_the_engine_has_the_reference_verdicts(tmp_path):
    """Every study of the quick reproduction run in the MuJoCo engine (~6 min on 2 cores)
    reaches the verdicts of the reference run."""
    from bipedmj.reproduce import reproduce

    ref = reproduce(str(tmp_path / "ref"), quick=True, workers=2)
    eng = reproduce(str(tmp_path / "mj"), quick=True, workers=2, engine="mujoco")
    assert [v for _, _, v in eng.verdicts] == [v for _, _, v in ref.verdicts]
    assert "mujoco engine" in open(eng.path).read()


def test_fig5_marks_the_survivors_next_to_an_orbit_and_the_accelerated_starts(tmp_path, data):
    # the paper's Fig. 5(f) "shows solutions next to periodic orbits after simulation of
    # 100 s": a run that survives without converging is drawn with its last touchdown value
    # if it lies within NEAR_ORBIT of a fixed point, and not otherwise; a stable point whose
    # orbit is faster than its start (an accelerated slow start) gets a triangle
    from bipedmj.analysis.metrics import outcome_names
    from bipedmj.convergence import NEAR_ORBIT

    ds = load(data["muscle"]).load()
    code = {v: k for k, v in outcome_names(ds).items()}
    out_codes = ds["outcome"].values.copy()
    out_codes[:] = code["STUMBLED"]
    out_codes[0, 0] = out_codes[1, 1] = out_codes[2, 2] = code["RUNNING"]
    out_codes[2, 3] = code["PERIODIC"]
    step = np.full(out_codes.shape, np.nan)
    step[0, 0], step[1, 1], step[2, 2] = 0.1 * NEAR_ORBIT, 0.9 * NEAR_ORBIT, 2 * NEAR_ORBIT
    v_last = np.full(out_codes.shape, np.nan)
    v_last[0, 0], v_last[1, 1], v_last[2, 2] = 4.5, 5.5, 6.5
    v_td = np.zeros(out_codes.shape)
    v_td[2, 3] = 1.2 * ds.v0.values[2]  # faster than its start: accelerated
    ds["outcome"].values[:] = out_codes
    ds["orbit_distance"] = (ds["outcome"].dims, step)
    ds["v_last"].values[:] = v_last
    ds["v_td"].values[:] = v_td
    path = tmp_path / "muscle.nc"
    ds.to_netcdf(path)
    fig = make_figure("fig5", [str(path)], str(tmp_path / "f.png"), keep=True)
    ax = [a for a in fig.axes if a.get_title()][1]  # (b): v_td
    near = _meshes(ax)[2].get_array().reshape(out_codes.T.shape)
    drawn = ~np.ma.getmaskarray(near)
    assert drawn.sum() == 2 and drawn[0, 0] and drawn[1, 1]  # (phi0, v0) order
    assert near[0, 0] == 4.5 and near[1, 1] == 5.5
    assert "2 next to an orbit" in ax.get_title() and "1 slow starts accelerated" in ax.get_title()
    triangles = [ln for ln in ax.lines if ln.get_marker() == "^"]
    assert len(triangles) == 1 and triangles[0].get_xdata()[0] == ds.v0.values[2]


# ---------------------------------------------------------------------------------------
# every documented figure from the command line

from pathlib import Path  # noqa: E402

README = Path(__file__).resolve().parents[1] / "README.md"


def _synopsis_figures() -> list[str]:
    """The figure names of the README's command-line synopsis, ``bipedmj figure A|B|...``."""
    (line,) = [ln for ln in README.read_text().splitlines()
               if re.match(r"bipedmj figure\s", ln)]
    return line.split()[2].split("|")


@pytest.fixture(scope="module")
def cli_data(data, tmp_path_factory):
    """--data of each figure: the module's tiny sweeps; a robustness sweep made from the SLIP
    sweep with known step heights; a real (coarse, 5 s) SLIP basin."""
    import math as m

    from bipedmj.analysis.basins import basin_dataset
    from bipedmj.analysis.robustness import stable_orbit

    d = tmp_path_factory.mktemp("cli-data")
    ds = load(data["slip"]).load()
    shape = ds["outcome"].shape
    ds["max_step_down"] = (ds["outcome"].dims, np.arange(ds["outcome"].size).reshape(shape)
                           * 0.01)
    ds["max_step_up"] = (ds["outcome"].dims, np.full(shape, 0.02))
    ds.to_netcdf(d / "robust.nc")
    eng = load(data["slip"]).load()
    eng.attrs["engine"] = "mujoco"
    eng.to_netcdf(d / "eng.nc")
    p, phi = params_for("slip"), m.radians(22.0)
    basin_dataset(p, 5.0, phi, stable_orbit(p, 5.0, phi), time=5.0,
                  n_delta=7).to_netcdf(d / "basin.nc")
    return {"fig3": [], "fig4": [], "grf": [], "bifurcation": [],
            "fig5": [data["slip"], data["segmented"], data["muscle"]],
            "multipliers": [data["fp"]],
            "sensitivity": [data["slip"], data["segmented"], data["seg-stiff"]],
            "mass": [data["mass"]],
            "engines": [data["slip"], str(d / "eng.nc")],
            "nu": [data["slip"], data["segmented"]],
            "robustness": [str(d / "robust.nc")],
            "basins": [str(d / "basin.nc")]}


def test_the_readme_synopsis_lists_every_figure():
    from bipedmj.cli.figure import NAMES
    from bipedmj.figures import FIGURES

    names = _synopsis_figures()
    assert len(names) == len(set(names)) >= 10
    assert set(names) == set(NAMES) == set(FIGURES)


@pytest.mark.skipif(not README.exists(), reason="README not shipped")
@pytest.mark.parametrize("name", _synopsis_figures() if README.exists() else [])
def test_every_documented_figure_renders_from_the_command_line(tmp_path, capsys, cli_data,
                                                              name):
    out = tmp_path / f"{name}.png"
    args = ["figure", name, "--out", str(out)]
    for f in cli_data[name]:
        args += ["--data", f]
    assert main(args) == 0, capsys.readouterr().err
    assert capsys.readouterr().out.strip() == str(out)
    _png(out)
    assert [p.name for p in tmp_path.iterdir()] == [out.name]  # no temporary left behind


def test_robustness_and_basin_figures_draw_their_data(tmp_path, cli_data):
    # the robustness panels show each stable point's step heights in cm and nothing
    # elsewhere; the basin panel shows the attracted directions of the file
    import xarray as xr

    fig = make_figure("robustness", cli_data["robustness"], str(tmp_path / "r.png"), keep=True)
    ds = load(cli_data["robustness"][0])
    st = periodic(ds).T
    assert st.any() and not st.all()
    for ax, var in zip(fig.axes[:2], ("max_step_down", "max_step_up")):
        drawn = _meshes(ax)[1].get_array().reshape(st.shape)
        assert np.array_equal(~np.ma.getmaskarray(drawn), st)
        np.testing.assert_allclose(drawn[st], 100.0 * ds[var].values.T[st], rtol=1e-12)
    fig = make_figure("basins", cli_data["basins"], str(tmp_path / "b.png"), keep=True)
    b = xr.load_dataset(cli_data["basins"][0])
    (fill,) = fig.axes[0].collections
    assert b["attracted"].values.any()  # the orbit's own neighbourhood at least
    assert f"{b.attrs['basin_size']:.3g} deg" in fig.axes[0].get_title()
    assert fill.get_paths()  # the attracted directions are filled


@pytest.mark.parametrize("out, needle", [("f.xyz", "'.xyz'"), ("f.PGF", "'.PGF'"),
                                         ("DIR", "is a directory"),
                                         ("missing/f.png", "does not exist")])
def test_a_bad_figure_output_is_refused_before_drawing(tmp_path, capsys, monkeypatch, out,
                                                       needle):
    import bipedmj.figures as F

    def boom(*a, **k):
        raise AssertionError("drawing started despite a bad output")

    monkeypatch.setitem(F.FIGURES, "fig3", boom)
    (tmp_path / "DIR").mkdir()
    target = str(tmp_path / out)
    assert main(["figure", "fig3", "--out", target]) == 2
    captured = capsys.readouterr()
    lines = captured.err.strip().splitlines()
    assert captured.out == "" and len(lines) == 1 and needle in lines[0], captured.err
    assert lines[0].startswith("bipedmj: error:") and "Traceback" not in captured.err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["DIR"]


def test_an_output_without_extension_is_written_as_png_and_named(tmp_path, capsys):
    assert main(["figure", "fig4", "--out", str(tmp_path / "f")]) == 0
    assert capsys.readouterr().out.strip() == str(tmp_path / "f.png")
    assert [p.name for p in tmp_path.iterdir()] == ["f.png"]
    _png(tmp_path / "f.png")
    assert main(["figure", "fig4", "--out", str(tmp_path / "g.pdf")]) == 0
    assert (tmp_path / "g.pdf").read_bytes()[:5] == b"%PDF-"


def test_a_figure_that_fails_while_drawing_leaves_no_file(tmp_path, monkeypatch):
    import bipedmj.figures as F

    def half(out, data):
        with open(out, "wb") as fh:
            fh.write(b"\x89PNG half")
        raise RuntimeError("failed while saving")

    monkeypatch.setitem(F.FIGURES, "fig3", half)
    with pytest.raises(RuntimeError, match="failed while saving"):
        make_figure("fig3", [], str(tmp_path / "f.png"))
    assert list(tmp_path.iterdir()) == []
