"""The stance's sine and cosine (bipedmj.reference.trig), measured against an 80-bit reference.

fdlibm documents its kernels as accurate to within 1 ulp on [-pi/4, pi/4]; that is the bound
asserted here (libm's own sin and cos are within about 0.5 ulp). A wrong coefficient would
show as an error of many ulps at the interval's ends, where the high-order terms matter.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
import pytest

from bipedmj.reference.trig import PI_4, sincos

pytestmark = pytest.mark.skipif(np.finfo(np.longdouble).nmant < 60,
                                reason="needs a long double with more bits than a double")


@nb.njit
def _both(xs, s, c):
    for i in range(xs.size):
        s[i], c[i] = sincos(xs[i])


def _sincos(xs):
    s, c = np.empty_like(xs), np.empty_like(xs)
    _both(xs, s, c)
    return s, c


def _ulps(got, xs, f):
    exact = f(xs.astype(np.longdouble))
    ulp = np.spacing(np.abs(exact.astype(np.float64))).astype(np.longdouble)
    return np.abs((got.astype(np.longdouble) - exact) / ulp)


def test_within_one_ulp_on_the_polynomials_interval():
    rng = np.random.default_rng(7)
    xs = np.concatenate([rng.uniform(-PI_4, PI_4, 400_000),
                         np.linspace(-PI_4, PI_4, 20_001),
                         np.nextafter(PI_4, 0.0) * np.array([1.0, -1.0]),
                         np.geomspace(1e-300, 1e-2, 2_000)])
    s, c = _sincos(xs)
    assert _ulps(s, xs, np.sin).max() < 1.0
    assert _ulps(c, xs, np.cos).max() < 1.0
    # and as close as libm in all but a few percent of the angles (the last bit)
    assert np.mean(s != np.sin(xs)) < 0.1 and np.mean(c != np.cos(xs)) < 0.1


def test_libm_beyond_the_interval_and_the_special_values():
    xs = np.array([math.nextafter(PI_4, 1.0), 1.0, -2.5, 40.0, 1e22])
    s, c = _sincos(xs)
    assert np.array_equal(s, np.sin(xs)) and np.array_equal(c, np.cos(xs))
    s, c = _sincos(np.array([0.0, -0.0, math.nan, math.inf]))
    assert math.copysign(1.0, s[1]) == -1.0 and s[0] == 0.0 and c[0] == c[1] == 1.0
    assert np.isnan(s[2:]).all() and np.isnan(c[2:]).all()
