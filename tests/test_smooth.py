"""The return map is as smooth in the legs' parameters as their physics, in both engines.

A stride's result varies smoothly with a parameter wherever no event appears or vanishes
(a grazing onset: the CE touching a new branch of its force-velocity relation, the
stimulation reaching its clip, which make the map C1 there, not C2). In windows free of
such onsets the map is analytic, so a polynomial of degree 8 over 200 (reference) or 60
(MuJoCo) parameter values fits it to the integration's noise; a jump of the map at isolated
values (an event decided by a rounding: before the Illinois iteration ended on an exact
zero, the muscle's mode switch at touchdown cut a step at half its length, moving the
stride by up to 1e-5 rad at one value in three) shows as a residual thousands of times
larger. Measured residuals: <= 3e-11 (reference, rtol 1e-12 and its default), <= 4e-9
(MuJoCo, its 1 ms stance step); 2e-6 to 1.3e-5 with the jumps.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.polynomial import chebyshev as C

from bipedmj import legs
from bipedmj.maps import make_map

#: the stride-to-stride controller's fast orbit (v m/s, phi0 deg, delta deg): its stance
#: (22.8 ms) is shorter than the reflex delay, so the map is analytic in STIM0 around it
FAST = (11.925, 6.1355692, 1.28398)

#: (leg, parameter, window, touchdown state: None = the leg's gait); windows hold no
#: grazing onset (the muscle's default gait has one at STIM0 ~ 0.23466 and a ~ 2.156)
CASES = [
    ("muscle", "stim0", (0.2297, 0.2391), FAST),
    ("muscle", "stim0", (0.2340, 0.2346), None),
    ("muscle", "feedback_gain", (2.150, 2.155), None),
    ("muscle", "activation_time", (0.0110, 0.0112), None),
    ("slip", "stiffness", (19800.0, 20200.0), None),
    ("slip", "exponent", (0.99, 1.01), None),
    ("segmented", "knee_stiffness", (698.0, 712.0), None),
    ("damped", "damping", (792.0, 808.0), None),
]

#: max residual (m/s and rad) of the degree-8 fit: the reference's stride error at rtol
#: 1e-12 is ~1e-11 (v, delta), its default tolerances' ~1e-10 on these strides; the MuJoCo
#: engine's error moves when its step sequence does, at up to 4e-9 here, a fiftieth of its
#: one-stride error against the reference (2e-7 rad on the muscle's run)
TOL = {("reference", 1e-12): 1e-9, ("reference", None): 1e-9, ("mujoco", None): 3e-8}
#: the SLIP at nu != 1 at its default rtol 1e-10: strides err by up to 1.9e-8 m/s (200
#: exponents in 0.99-1.01 against rtol 1e-14; median 2e-9): next to nu = 1 the force
#: c^nu ~ c (1 + (nu - 1) ln c) is singular at rest length so weakly that the error estimate
#: barely sees it. Before a step across lift-off was re-taken to end there (ReferenceLeg's
#: rough), one exponent in 200 erred by 4.6e-7.
TOL_NU_DEFAULT = 5e-8


def _state(leg, at):
    v, phi_deg, d_deg = at or leg.gait
    return v, math.radians(phi_deg), math.radians(d_deg)


def _scan(model, name, window, at, engine, rtol, n):
    leg = legs.get(model)
    v, phi0, delta = _state(leg, at)
    grid = np.linspace(*window, n)
    out = []
    for x in grid:
        p = leg.params().with_values(**{name: float(x)})
        opts = {"rtol": rtol} if engine == "reference" else {}
        code, v1, d1 = make_map(p, phi0, engine=engine, v_scale=v, **opts)(v, delta)
        assert code == 0, (name, x, code)
        out.append((v1, d1))
    return grid, np.array(out)


def _residual(grid, values):
    x = (grid - grid.mean()) / (0.5 * (grid[-1] - grid[0]))
    return max(float(np.max(np.abs(values[:, j] - C.chebval(x, C.chebfit(x, values[:, j], 8)))))
               for j in range(2))


@pytest.mark.parametrize("engine, rtol, n", [("reference", 1e-12, 200), ("reference", None, 200),
                                             ("mujoco", None, 60)])
@pytest.mark.parametrize("model, name, window, at", CASES,
                         ids=[f"{c[0]}-{c[1]}-{'fast' if c[3] else 'gait'}" for c in CASES])
def test_the_map_is_smooth_in_the_parameters(model, name, window, at, engine, rtol, n):
    grid, values = _scan(model, name, window, at, engine, rtol, n)
    res = _residual(grid, values)
    tol = TOL_NU_DEFAULT if (name, engine, rtol) == ("exponent", "reference", None) else TOL[
        (engine, rtol)]
    assert res <= tol, f"{model} {name}: residual {res:.2e} of a smooth fit"


@pytest.mark.parametrize("engine", ["reference", "mujoco"])
def test_a_finite_difference_in_stim0_does_not_depend_on_its_step(engine):
    """d(v', delta')/dSTIM0 by central differences at relative steps 1e-3 to 1e-6 at the
    controller's fast orbit. Their truncation error at 1e-3 is ~1e-5 of the derivative (the
    map's third derivative over six, measured by the steps' spread), and the rounding error
    at 1e-6 the stride's noise (1e-11 reference, 1e-9 MuJoCo) over the 2.3e-7 step: the
    steps agree to 1e-4 of the derivative's size (measured: 2.5e-5). With the jumps they
    differed by up to 30 %."""
    leg = legs.get("muscle")
    v, phi0, delta = _state(leg, FAST)
    s0 = leg.params().stim0

    def at(s):
        opts = {"rtol": 1e-12} if engine == "reference" else {}
        p = leg.params().with_values(stim0=s)
        return np.array(make_map(p, phi0, engine=engine, v_scale=v, **opts)(v, delta)[1:])

    ds = np.array([(at(s0 * (1 + r)) - at(s0 * (1 - r))) / (2 * s0 * r)
                   for r in (1e-3, 1e-4, 1e-5, 1e-6)])
    scale = np.abs(ds).max(axis=0)
    assert np.all(np.ptp(ds, axis=0) <= 1e-4 * scale), ds
