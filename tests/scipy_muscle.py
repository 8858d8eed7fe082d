"""An independent muscle stance for the tests: scipy's DOP853 in Cartesian coordinates about
the foot, the CE length (not the SE elongation) as state, the piecewise CE velocity with its
natural branches, and the delay by the method of steps (each delay interval integrated on
its own, reading the previous one's dense output). It shares only the pure force laws with
the reference (checked on their own in test_muscle.py)."""

from __future__ import annotations

import math

import numpy as np
from scipy.integrate import solve_ivp

from bipedmj import slots as S
from bipedmj.laws.legs import knee_angle
from bipedmj.laws.muscle import ce_velocity_of_state, mtc_length, se_force, stimulation
from bipedmj.legs import muscle as P


def _force(p, r, l_ce):
    """Normalised MTC force at leg length r and CE length l_ce."""
    l_mtc = mtc_length(knee_angle(r, p[P.P_S]), p[P.P_LREF], p[P.P_D], p[P.P_PSIREF])
    return se_force(l_mtc - l_ce, p[P.P_LSLACK], p[P.P_EPSREF])


def muscle_stance(params, v: float, delta: float, phi0: float, rtol: float = 1e-12):
    """(stance time s, lift-off velocity (vx, vy) m/s) of one stance from touchdown speed v
    at angle delta below the horizontal, leg angle phi0."""
    p = P.pack(params)
    m, g, tau = p[S.P_MASS], p[S.P_G], p[P.P_DELAY]
    past = []  # dense solutions of the finished delay intervals

    def f_delayed(t):
        """The force one delay ago, from the previous interval (None in the first: stim0)."""
        if not past:
            return None
        sol = past[-1]
        tq = min(max(t - tau, sol.t_min), sol.t_max)  # stages stay inside the interval
        s = sol(tq)
        return _force(p, math.hypot(s[0], s[1]), s[5])

    def rhs(t, s):
        x, z, vx, vz, act, l_ce = s
        r = math.hypot(x, z)
        F = P.axial_force(p, r, l_ce)
        l_mtc = mtc_length(knee_angle(r, p[P.P_S]), p[P.P_LREF], p[P.P_D], p[P.P_PSIREF])
        v_ce = ce_velocity_of_state(l_mtc, l_ce, act, (p[P.P_LSLACK], p[P.P_EPSREF]),
                                    (p[P.P_LOPT], p[P.P_FLW], p[P.P_FLC], p[P.P_VMAX],
                                     p[P.P_FVK], p[P.P_FVN], p[P.P_REG], p[P.P_AFLOOR]))
        fd = f_delayed(t)
        stim = p[P.P_STIM0] if fd is None else stimulation(fd, p[P.P_STIM0], p[P.P_GAIN])
        return [vx, vz, F / m * x / r, F / m * z / r - g, (stim - act) / p[P.P_TACT], v_ce]

    def liftoff(t, s):
        return P.liftoff_value(p, math.hypot(s[0], s[1]), s[5])
    liftoff.terminal, liftoff.direction = True, -1

    r0 = p[S.P_R0]
    s = np.array([-r0 * math.sin(phi0), r0 * math.cos(phi0), v * math.cos(delta),
                  -v * math.sin(delta), p[P.P_STIM0], p[P.P_LCE_TD] * p[P.P_LOPT]])
    t0 = 0.0
    while t0 < 2.0:
        sol = solve_ivp(rhs, (t0, t0 + tau), s, method="DOP853", rtol=rtol, atol=rtol * 1e-2,
                        events=liftoff, dense_output=True)
        assert sol.success, sol.message
        if sol.t_events[0].size:
            return sol.t_events[0][0], sol.y_events[0][0][2:4]
        past.append(sol.sol)
        t0, s = sol.t[-1], sol.y[:, -1]
    raise AssertionError("no lift-off within 2 s")
