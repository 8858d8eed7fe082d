"""Where a muscle set's stable orbits end, by continuation (bipedmj.reproduce.branches),
checked against the independent fixed-point scans of the committed full reproduction
(renders/data/fp-muscle-act*.nc: fixed points found from a 24 x 61 grid of touchdown states
at 41 leg angles 0.5 deg apart, each refined by Newton's method, no continuation).

The set STIM0 x0.75, a x0.75 is the hard case: its branch from the default's gait runs
unstable for 6 deg of leg angle before it turns stable at a flip (13.42 deg), and its fastest
stable orbit lies inside the stable part, at a maximum of the speed, not at a bifurcation.
The set STIM0 x1.25, a x1 ends at a fold."""

from __future__ import annotations

import math
import os

import numpy as np
import pytest
import xarray as xr

from bipedmj import legs
from bipedmj.analysis.fixed_points import nearest_fixed_point
from bipedmj.reproduce import claims as C
from bipedmj.reproduce.branches import ACT_WINDOW, branch_end
from bipedmj.reproduce.plan import act_values

DATA = os.path.join(os.path.dirname(__file__), "..", "renders", "data")
#: the default's gait the branches start from (v m/s, phi0 deg)
GAIT = (6.045, 7.5)


def scan(f: float, g: float) -> list[C.Orbit]:
    return C.stable_orbits(xr.load_dataset(os.path.join(DATA, f"fp-muscle-act{f:g}x{g:g}.nc")))


@pytest.mark.parametrize("f, g", [(0.75, 0.75), (1.25, 1.0)])
def test_the_branch_holds_every_stable_orbit_the_scan_found(f, g):
    params = legs.get("muscle").params().with_values(**act_values(f, g))
    end = branch_end("set", params, *GAIT, window=ACT_WINDOW, classify=False)
    orbits = scan(f, g)
    assert end is not None and orbits
    # every scanned stable orbit lies in the branch's stable band and is not faster than
    # its fastest stable orbit (1e-9 m/s: both are fixed points converged to ~1e-11)
    assert all(end.band[0] <= o.phi0 <= end.band[1] for o in orbits)
    assert max(o.v for o in orbits) <= end.fastest + 1e-9
    if end.type == "speed maximum":
        # the scan samples 0.5 deg apart: its fastest orbit is within a quarter step of
        # the maximum at the scan's own steepest slope (the bound the sampling allows)
        phi = np.array([o.phi0 for o in orbits])
        v = np.array([o.v for o in orbits])
        slope = np.max(np.abs(np.diff(v) / np.diff(phi)))
        assert end.fastest - v.max() <= 0.25 * slope
        # and it is a maximum: the fixed points 0.01 deg either side are stable and slower
        for side in (-1.0, 1.0):
            fp = nearest_fixed_point(params, math.radians(end.phi0 + 0.01 * side),
                                     end.fastest, math.radians(9.0))
            assert fp is not None and fp.stable and fp.v < end.fastest
        assert max(end.multipliers) < 1.0
    else:  # ended by a bifurcation: a multiplier on the unit circle there (to 1e-6)
        assert abs(max(end.multipliers) - 1.0) < 1e-6


def _end(fastest: float) -> C.BranchEnd:
    return C.BranchEnd("set", fastest, "flip", 6.0, (1.0, 0.9), "", (6.0, 12.0))


@pytest.mark.parametrize("fastest, ok", [((6.3, None, 6.9), True), ((6.3, None, 8.6), False),
                                         ((None, None), False)])
def test_claim_3c_by_continuation_reads_the_fastest_branch_end(fastest, ok):
    continued = [(0.2, 2.0, None if v is None else _end(v)) for v in fastest]
    claim = C.judge_activation([], (1.8, 15.0), continued)
    assert claim.source == "continuation" and len(claim.sets) == len(fastest)
    assert claim.ok is ok and claim.verdict == C.reading(ok)
    vs = [v for v in fastest if v is not None]
    assert claim.vmax == max(vs) if vs else math.isnan(claim.vmax)
