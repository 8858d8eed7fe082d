"""Figures are rendered from saved sweep files and are not blank."""

from __future__ import annotations

import re

import numpy as np
import pytest

from bipedmj import params_for
from bipedmj.analysis.metrics import stable_area
from bipedmj.cli import main
from bipedmj.figures import make_figure
from bipedmj.sweep import SweepSpec, load, run_sweep

plt = pytest.importorskip("matplotlib.pyplot")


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


def _not_blank(path) -> float:
    img = plt.imread(path)[..., :3]
    # fraction of pixels that are not (near) white; an empty canvas has ~0
    frac = float((img.min(axis=-1) < 0.9).mean())
    assert img.shape[0] > 300 and img.shape[1] > 300
    assert frac > 0.02, f"{path} looks blank ({frac:.3%} ink)"
    return frac


@pytest.mark.parametrize("name,keys", [
    ("fig3", []), ("fig4", []), ("fig5", ["slip", "segmented", "muscle"]),
    ("multipliers", ["fp"]), ("sensitivity", ["slip", "segmented", "seg-stiff"]),
    ("mass", ["mass"]),
])
def test_figure_from_saved_data(tmp_path, data, name, keys):
    out = tmp_path / f"{name}.png"
    make_figure(name, [data[k] for k in keys], str(out))
    _not_blank(out)


def test_fig5_uses_the_data(tmp_path, data):
    """Two datasets of the same model (default and stiff knee: the same titles, different
    outcomes) must give two different images: the figure draws the file's data."""
    a, b = tmp_path / "a.png", tmp_path / "b.png"
    assert (load(data["segmented"]).outcome.values != load(data["seg-stiff"]).outcome.values).any()
    make_figure("fig5", [data["segmented"]], str(a))
    make_figure("fig5", [data["seg-stiff"]], str(b))
    assert not np.array_equal(plt.imread(a), plt.imread(b))


def test_cli_figure_and_errors(tmp_path, data, capsys):
    out = tmp_path / "f.png"
    assert main(["figure", "fig5", "--data", data["slip"], "--data", data["segmented"],
                 "--out", str(out)]) == 0
    _not_blank(out)
    assert main(["figure", "nope", "--out", str(tmp_path / "x.png")]) == 2
    assert main(["figure", "multipliers", "--data", data["slip"],
                 "--out", str(tmp_path / "y.png")]) == 2  # no fixed points in that file
    assert not (tmp_path / "x.png").exists() and not (tmp_path / "y.png").exists()


def test_stable_area_counts_cells(data):
    ds = load(data["slip"])
    n = int((ds.outcome == 1).sum())
    assert stable_area(ds) == pytest.approx(n * 2.0 * 6.0)  # cells of 2 m/s x 6 deg


@pytest.mark.slow
def test_quick_reproduction_writes_report(tmp_path):
    """The whole quick reproduction: every claim judged, every figure written (~20-60 s)."""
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
        _not_blank(tmp_path / f"{f}.png")
    assert len(list((tmp_path / "data").glob("*.nc"))) >= 10
