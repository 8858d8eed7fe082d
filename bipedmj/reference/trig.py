"""The sine and cosine of the stance's leg angle, both at once, by the polynomials of
fdlibm's ``__kernel_sin`` / ``__kernel_cos`` (FreeBSD msun, k_sin.c and k_cos.c) on
|x| <= pi/4, libm's beyond.

Every stage of the stance evaluates both of the leg angle (eq. (1)-(2)); libm's ``sincos``
(one call for the pair: LLVM merges ``math.sin`` and ``math.cos`` of one argument) was 18 % of
a SLIP stride (``perf``), about 10 ns a pair; the two polynomials, inlined into the
right-hand side, cost about 5 ns and interleave with the rest of it. They are accurate to
within 0.76 ulp against libm's 0.51 ulp (``tests/test_trig.py`` measures both against an
80-bit reference); the results differ from libm's in the last bit for a few percent of
angles, which moves a stride at the rounding level (README: Benchmarks).
"""

from __future__ import annotations

import math

from .._inner import inner

# k_sin.c: sin(x) ~ x + S1 x^3 + ... + S6 x^13 on [-pi/4, pi/4], |error| < 2^-58.
_S1 = -1.66666666666666324348e-01
_S2 = 8.33333333332248946124e-03
_S3 = -1.98412698298579493134e-04
_S4 = 2.75573137070700676789e-06
_S5 = -2.50507602534068634195e-08
_S6 = 1.58969099521155010221e-10
# k_cos.c: cos(x) ~ 1 - x^2/2 + C1 x^4 + ... + C6 x^14 on [-pi/4, pi/4], |error| < 2^-58.
_C1 = 4.16666666666666019037e-02
_C2 = -1.38888888888741095749e-03
_C3 = 2.48015872894767294178e-05
_C4 = -2.75573143513906633035e-07
_C5 = 2.08757232129817482790e-09
_C6 = -1.13596475577881948265e-11
#: the polynomials' interval (the double nearest pi/4)
PI_4 = 0.7853981633974483


@inner(cache=True)
def sincos(x):
    """(sin x, cos x)."""
    if not abs(x) <= PI_4:  # also NaN
        return math.sin(x), math.cos(x)
    if abs(x) < 7.450580596923828e-09:  # 2^-27: x and 1 are the rounded values (and -0 stays)
        return x, 1.0
    z = x * x
    w = z * z
    r = _S2 + z * (_S3 + z * _S4) + z * w * (_S5 + z * _S6)
    s = x + z * x * (_S1 + z * r)
    rc = z * (_C1 + z * (_C2 + z * _C3)) + w * w * (_C4 + z * (_C5 + z * _C6))
    hz = 0.5 * z
    c = 1.0 - hz
    # k_cos.c's exact rounding of 1 - hz: its error ((1 - c) - hz) is added back
    c = c + (((1.0 - c) - hz) + z * rc)
    return s, c
