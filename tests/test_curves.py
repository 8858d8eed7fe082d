"""The boundary curves of the passive legs' stable regions (bipedmj.analysis.curves): fold
and flip curves continued in (v0, phi0), checked against the one-parameter continuation at
other speeds, the map's own multipliers, and the committed Fig. 5 grids."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest

from bipedmj import legs
from bipedmj.analysis.continuation import continue_fixed_points
from bipedmj.analysis.curves import (
    CurvePoint,
    band_curves,
    check_grid,
    curve_at_speed,
    stable_area,
    stable_polygon,
)
from bipedmj.analysis.fixed_points import FD_STEP, jacobian
from bipedmj.maps import make_map

WINDOW = ((1.0, 12.0), (0.0, math.radians(45.0)))
DATA = os.path.join(os.path.dirname(__file__), "..", "renders", "data")


@pytest.fixture(scope="module", params=["slip", "segmented"])
def curves(request):
    P = legs.get(request.param).params()
    return P, band_curves(P, 5.0, math.radians(22.0), math.radians(10.0), v_range=WINDOW[0],
                          phi_range=WINDOW[1])


def test_each_curve_point_is_a_fixed_point_with_its_multiplier(curves):
    """At every 20th point, on a map at a tighter tolerance (rtol 1e-12) than the curve's:
    P(delta) = delta to 1e-9 rad; the multiplier's Richardson extrapolation (the curve's) is
    +-1 to 1e-7, and the plain central difference differs from +-1 by its truncation error,
    O(h^2), as the two steps estimate it ((coarse - plain) / 3; up to 1.1e-3 where the
    map's third derivative is large, next to delta -> 0): within twice that, plus 1e-7."""
    P, cs = curves
    for kind, target in (("flip", -1.0), ("fold", 1.0)):
        for q in cs[kind].points[::20]:
            rmap = make_map(P, q.phi0, v_scale=q.v, rtol=1e-12)
            code, _, d1 = rmap(q.v, q.delta)
            assert code == 0 and abs(d1 - q.delta) <= 1e-9
            plain = jacobian(rmap, q.v, q.delta)[1, 1]
            coarse = jacobian(rmap, q.v, q.delta, 2 * FD_STEP)[1, 1]
            assert abs(plain - target) <= 2 * abs(coarse - plain) / 3 + 1e-7
            assert abs((4 * plain - coarse) / 3 - target) <= 1e-7


@pytest.mark.parametrize("v", [4.0, 6.5])
def test_the_curves_cross_a_speed_where_the_one_parameter_continuation_finds_the_edges(
        curves, v):
    """The band's flip and fold at v, located by continuation in phi0 at that speed alone,
    lie on the curves: the curve's point landed on v agrees in phi0 to 1e-8 rad (each is
    located to ~1e-10)."""
    P, cs = curves
    start = {k: min(c.points, key=lambda q: abs(q.v - v)) for k, c in cs.items()}
    mid = 0.5 * (start["flip"].phi0 + start["fold"].phi0)
    d_mid = 0.5 * (start["flip"].delta + start["fold"].delta)
    br = continue_fixed_points(P, v, start=(mid, d_mid), lo=math.radians(1.0),
                               hi=math.radians(44.0))
    for kind in ("flip", "fold"):
        q = curve_at_speed(P, kind, v, start[kind])
        b = min(br.of_type(kind), key=lambda b: abs(b.param_value - q.phi0))
        assert abs(b.param_value - q.phi0) <= 1e-8


def test_the_area_converges_with_the_curve_step(curves):
    """The polygon's area between the curves changes by less than 1e-3 of itself when the
    curves' largest step is halved (measured 4e-6 SLIP, 4e-5 segmented): the chords' error is
    below the quoted digits."""
    from bipedmj.analysis.curves import continue_curve

    P, cs = curves
    fine = stable_area(cs, WINDOW[0], tuple(math.degrees(x) for x in WINDOW[1]))
    coarse = {k: continue_curve(P, k, c.points[len(c.points) // 2].v,
                                c.points[len(c.points) // 2].phi0,
                                c.points[len(c.points) // 2].delta, v_range=WINDOW[0],
                                phi_range=WINDOW[1], max_step=1e-2) for k, c in cs.items()}
    area = stable_area(coarse, WINDOW[0], tuple(math.degrees(x) for x in WINDOW[1]))
    assert abs(area - fine) <= 1e-3 * fine


@pytest.mark.parametrize("engine", ["", "-mujoco"])
def test_every_stable_cell_of_the_committed_fig5_lies_inside_the_region(curves, engine):
    """Each PERIODIC cell of the committed Fig. 5 grids (reference and MuJoCo) lies inside the
    polygon of the curves; cells inside whose horizontal-touchdown start did not converge
    (outside the orbit's basin) are the only other misplaced ones."""
    from bipedmj.sweep.dataset import load

    P, cs = curves
    ds = load(os.path.join(DATA, f"fig5-{P.model}{engine}.nc"))
    poly = stable_polygon(cs["flip"], cs["fold"], WINDOW[0],
                          tuple(math.degrees(x) for x in WINDOW[1]))
    g = check_grid(ds, poly)
    assert g.stable_inside == int((ds["outcome"].values == 1).sum()) > 100
    assert all(m[2] != "PERIODIC" for m in g.misplaced)
    assert np.isfinite([m[3] for m in g.misplaced]).all()


def test_bifurcation_figure_marks_the_located_points(tmp_path):
    """figure bifurcation: the SLIP panel's flip and fold markers sit at the continuation's
    located leg angles (to the 1e-8 deg they are printed from) and multipliers -1 and +1."""
    from bipedmj.figures import make_figure

    fig = make_figure("bifurcation", [], str(tmp_path / "b.png"), keep=True)
    lam_ax = fig.axes[3]  # the SLIP's multiplier panel (row 2, column 1)
    marks = {round(float(line.get_ydata()[0])): float(line.get_xdata()[0])
             for line in lam_ax.lines if line.get_marker() in ("o", "^")}
    assert marks[-1] == pytest.approx(20.9231, abs=1e-4)
    assert marks[1] == pytest.approx(23.1865, abs=1e-4)
    assert (tmp_path / "b.png").stat().st_size > 10000


def test_the_mujoco_engines_edges_lie_on_the_reference_curves(curves):
    """At 6 m/s the MuJoCo engine's flip and fold (Newton on its own map from the
    reference's) lie within 1e-6 deg of the reference curves (measured <= 8.8e-8 deg: the
    engine's map agrees with the reference to ~1e-9)."""
    P, cs = curves
    for kind, c in cs.items():
        ref = curve_at_speed(P, kind, 6.0, min(c.points, key=lambda q: abs(q.v - 6.0)))
        eng = curve_at_speed(P, kind, 6.0, ref, engine="mujoco")
        assert math.degrees(abs(eng.phi0 - ref.phi0)) <= 1e-6


@pytest.mark.parametrize("model, seed", [("slip", 2), ("slip", 4), ("segmented", 2)])
def test_the_full_plans_engine_edges_land_from_perturbed_seeds(model, seed):
    # the full reproduction's boundary study (reproduce.run._curve_row with the full plan:
    # every engine speed 4-10 m/s) seeded from the committed Fig. 5 grid with each touchdown
    # direction moved by a relative 1e-10, the size of a fresh run's difference (2e-11 deg).
    # With the landing's tolerance at the map's noise floor the SLIP's seeds 2 and 4 failed
    # at 4 and 10 m/s; now every speed lands and the engine's edges agree with the
    # reference's to 1e-6 deg (measured 5e-10 to 9e-8 deg), and none is a failed item
    from bipedmj.reproduce.plan import make_plan
    from bipedmj.reproduce.run import _curve_row
    from bipedmj.sweep.dataset import load

    ds = load(os.path.join(DATA, f"fig5-{model}.nc"))
    rng = np.random.default_rng(seed)
    d = ds["delta_td_deg"].values
    ds["delta_td_deg"].values[:] = np.where(d > 0, d * (1 + 1e-10 * rng.standard_normal(d.shape)), d)
    plan = make_plan(False)
    row = _curve_row(model, ds, plan)
    assert row.engine_failures == ()
    spans = [v for v in plan.boundary_engine_speeds
             if v <= (10.0 if model == "slip" else 6.0)]  # the segmented curves: 4-6 m/s
    assert [v for v, _, _ in row.mujoco] == spans
    assert all(a < 1e-6 and b < 1e-6 for _, a, b in row.mujoco)


def test_a_landing_that_cannot_converge_is_a_numerical_failure_recorded_as_a_failed_item(
        monkeypatch):
    # a Newton landing from a start far off the curve (delta 60 deg from a flip near 7 deg)
    # is no bad input: NumericalFailure, not InputError (exit 2); inside the reproduction it
    # becomes a failed item of the boundary section and the study carries on
    import types

    from bipedmj.errors import NumericalFailure
    from bipedmj.reproduce import report
    from bipedmj.reproduce import run as R

    P = legs.get("slip").params()
    far = CurvePoint(5.0, math.radians(21.0), math.radians(60.0), math.nan)
    with pytest.raises(NumericalFailure, match="no flip point at 5 m/s"):
        curve_at_speed(P, "flip", 5.0, far)

    def fail(*a, **k):
        raise NumericalFailure("no flip point at 4 m/s next to the given one (test)")

    import bipedmj.analysis.curves as curves_mod

    monkeypatch.setattr(curves_mod, "curve_at_speed", fail)
    cs = {"flip": types.SimpleNamespace(points=(far,)), "fold": types.SimpleNamespace(points=(far,))}
    v, a, b, why = R._engine_edges(P, cs, 4.0)
    assert v == 4.0 and math.isnan(a) and math.isnan(b) and "no flip point at 4 m/s" in why
    lines = []
    row = types.SimpleNamespace(model="slip", mujoco=(), engine_failures=((4.0, why),))
    report._engine_edges(lines.append, types.SimpleNamespace(rows=[row]))
    assert lines == [f"**Failed item:** the slip leg's engine comparison at 4 m/s: {why}.\n"]
