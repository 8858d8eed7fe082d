import math

import numpy as np
import pytest

from bipedmj.laws.legs import knee_angle, segmented_energy, segmented_force, spring_energy, spring_force
from bipedmj.legs.segmented import SegmentedParams


def test_spring_is_linear_and_unilateral():
    assert spring_force(0.9, 1.0, 2e4, 1.0) == pytest.approx(2e3, rel=1e-15)
    assert spring_force(1.0, 1.0, 2e4, 1.0) == 0.0
    assert spring_force(1.1, 1.0, 2e4, 1.0) == 0.0  # no tension
    # eq. (4): (1 - rho)^nu
    assert spring_force(0.9, 1.0, 2e4, 0.5) == pytest.approx(2e4 * 0.1**0.5, rel=1e-14)


@pytest.mark.parametrize("nu", [0.5, 1.0, 1.7])
def test_spring_force_is_minus_energy_gradient(nu):
    r0, k, h = 1.0, 2e4, 1e-6
    for r in (0.8, 0.9, 0.97):
        dE = (spring_energy(r + h, r0, k, nu) - spring_energy(r - h, r0, k, nu)) / (2 * h)
        # central difference error ~ h^2 E''' ~ 1e-12 relative: 1e-7 is generous
        assert -dE == pytest.approx(spring_force(r, r0, k, nu), rel=1e-7)


def test_knee_geometry_law_of_cosines():
    s = 0.5
    for psi in np.radians([30.0, 90.0, 150.0, 170.0]):
        r = 2 * s * math.sin(psi / 2)
        assert knee_angle(r, s) == pytest.approx(psi, abs=1e-12)


def test_segmented_force_is_virtual_work_of_the_knee_spring():
    # F = -dE/dr with E = c (psi0 - psi)^2 / 2: independent of eq. (6)'s closed form
    p = SegmentedParams()
    s, c, psi0 = p.segment_length, p.knee_stiffness, p.knee_rest_angle
    r0 = p.touchdown_length
    h = 1e-7
    for comp in (0.02, 0.05, 0.1, 0.2, 0.25):
        r = r0 * (1 - comp)
        dE = (segmented_energy(r + h, s, c, psi0) - segmented_energy(r - h, s, c, psi0)) / (2 * h)
        assert -dE == pytest.approx(segmented_force(r, s, c, psi0), rel=1e-6)
    assert segmented_force(r0, s, c, psi0) == 0.0
    assert segmented_force(r0 * 1.001, s, c, psi0) == 0.0


def test_fig3_force_compression_curve_is_degressive():
    # the paper's Fig. 3: in the operating range (here 5-25 % compression) the slope of the
    # force-compression curve decreases; near the straight knee it is steepest
    p = SegmentedParams()
    r0 = p.touchdown_length
    comp = np.linspace(0.05, 0.25, 41)
    f = np.array([segmented_force(r0 * (1 - x), p.segment_length, p.knee_stiffness,
                                  p.knee_rest_angle) for x in comp])
    slope = np.diff(f) / np.diff(comp)
    assert np.all(slope > 0), "force must grow with compression"
    assert np.all(np.diff(slope) < 0), "slope must fall: degressive"
    # and stiffer than linear at small compression: the chord from 0 lies below the curve
    lin = f[-1] * comp / comp[-1]
    assert np.all(f[1:-1] > lin[1:-1])
