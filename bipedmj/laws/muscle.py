"""Hill-type muscle-tendon complex (MTC) of the muscle-driven leg, eqs. (7)-(12).

Pure compiled functions in SI units, shared by the reference integrator and the MuJoCo
callback. The MTC is a contractile element (CE) in series with an elastic element (SE);
its force acts on the knee through a constant lever arm d (eq. 7).

* SE: f_se = (eps/eps_ref)^2 for eps = (l_se - l_slack)/l_slack > 0, else 0 (eq. 8, the
  strain normalised by its value eps_ref at F_max).
* CE: f_ce = act * f_l(l_ce) * f_v(v_ce) (eq. 9) with f_l = exp(c |(l_ce - l_opt)/(w l_opt)|^3)
  and the force-velocity relation of the paper's Fig. 4 (lengthening velocity positive):
  concentric f_v = (v_max + v)/(v_max - K v) (-> 0 at v = -v_max), eccentric
  f_v = N + (N - 1)(v - v_max)/(7.56 K v + v_max) (-> N + (N - 1)/(7.56 K) ~ 1.513).
* Equilibrium f_ce = f_se (eq. 12) is solved for the CE velocity by inverting f_v.

Regularisation of that inverse (where it does not exist):

1. ``act * f_l`` is bounded below by ``activation_floor`` so the quotient
   q = f_se / (act f_l) stays finite for a silent muscle;
2. the exact inverse diverges as q approaches the eccentric asymptote f_inf. Above
   q_lin = ``fv_regularization`` * f_inf it is continued by its tangent at q_lin (C1,
   strictly increasing, defined for every q >= 0). Below q_lin the equilibrium is exact.

Activation (eq. 10) is a first-order low-pass T act' = stim - act; the stimulation (eq. 11)
stim = stim0 + a f_mtc(t - tau_delay) is clipped to [0, 1].
"""

from __future__ import annotations

import math

from .._inner import shared

#: 7.56 in the eccentric branch of Geyer et al.'s force-velocity relation
ECC_SHAPE = 7.56


@shared(cache=True, error_model="numpy")
def mtc_length(psi: float, l_ref: float, d: float, psi_ref: float) -> float:
    """MTC length (m) at knee angle psi: l_mtc = l_ref - d (psi - psi_ref). A knee extensor."""
    return l_ref - d * (psi - psi_ref)


@shared(cache=True, error_model="numpy")
def se_force(l_se: float, l_slack: float, eps_ref: float) -> float:
    """Normalised SE force f_se = (eps/eps_ref)^2 for a stretched SE, zero when slack (eq. 8)."""
    eps = (l_se - l_slack) / l_slack
    if eps <= 0.0:
        return 0.0
    x = eps / eps_ref
    return x * x


@shared(cache=True, error_model="numpy")
def force_length(l_ce: float, l_opt: float, w: float, c: float) -> float:
    """CE force-length relation f_l = exp(c |(l_ce - l_opt)/(w l_opt)|^3), maximal 1 at l_opt."""
    x = abs((l_ce - l_opt) / (w * l_opt))
    return math.exp(c * x * x * x)


@shared(cache=True, error_model="numpy")
def force_velocity(v: float, vmax: float, K: float, N: float) -> float:
    """CE force-velocity relation f_v(v), v > 0 lengthening (paper's Fig. 4)."""
    if v <= 0.0:
        if v <= -vmax:
            return 0.0
        return (vmax + v) / (vmax - K * v)
    return N + (N - 1.0) * (v - vmax) / (ECC_SHAPE * K * v + vmax)


@shared(cache=True, error_model="numpy")
def fv_asymptote(K: float, N: float) -> float:
    """lim f_v for v -> +inf: N + (N - 1)/(7.56 K)."""
    return N + (N - 1.0) / (ECC_SHAPE * K)


@shared(cache=True, error_model="numpy")
def _fv_inverse_exact(q: float, vmax: float, K: float, N: float) -> float:
    if q <= 1.0:
        return vmax * (q - 1.0) / (1.0 + K * q)
    return vmax * (q - 1.0) / ((N - 1.0) + ECC_SHAPE * K * (N - q))


#: branches of the CE velocity (the inverse of f_v): concentric (q <= 1), eccentric exact
#: (1 < q <= q_lin), the tangent continuation (q > q_lin); FLOORED is added when act f_l is
#: held at the activation floor. A mode is one branch (+ FLOORED): see :func:`ce_mode`.
FV_CONCENTRIC, FV_ECCENTRIC, FV_LINEAR, FLOORED = 0, 1, 2, 3


@shared(cache=True, error_model="numpy")
def fv_branch(q: float, K: float, N: float, reg: float) -> int:
    """The branch of the CE velocity at force ratio q (module doc)."""
    if q <= 1.0:
        return FV_CONCENTRIC
    if q <= reg * fv_asymptote(K, N):
        return FV_ECCENTRIC
    return FV_LINEAR


@shared(cache=True, error_model="numpy")
def ce_velocity_on(branch: int, q: float, vmax: float, K: float, N: float,
                   reg: float) -> float:
    """CE velocity (m/s) at force ratio q by the formula of one branch, continued
    analytically past its own interval: an integrator freezes the branch over a step and
    finds the switch as an event, so its right-hand side stays smooth."""
    if branch == FV_CONCENTRIC:
        return vmax * (q - 1.0) / (1.0 + K * q)
    if branch == FV_ECCENTRIC:
        return vmax * (q - 1.0) / ((N - 1.0) + ECC_SHAPE * K * (N - q))
    q_lin = reg * fv_asymptote(K, N)
    d = (N - 1.0) + ECC_SHAPE * K * (N - q_lin)
    slope = vmax * (N - 1.0) * (1.0 + ECC_SHAPE * K) / (d * d)
    return _fv_inverse_exact(q_lin, vmax, K, N) + slope * (q - q_lin)


@shared(cache=True, error_model="numpy")
def ce_velocity(q: float, vmax: float, K: float, N: float, reg: float) -> float:
    """CE velocity (m/s) at which f_v = q (q = f_se / (act f_l) >= 0), regularised (module doc)."""
    if q <= 0.0:
        return -vmax
    return ce_velocity_on(fv_branch(q, K, N, reg), q, vmax, K, N, reg)


@shared(cache=True, error_model="numpy")
def ce_velocity_of_state(l_mtc: float, l_ce: float, act: float, se: tuple, ce: tuple) -> float:
    """CE velocity from force equilibrium f_ce = f_se (eq. 12) at the given MTC state: MTC
    length l_mtc, CE length l_ce (m), activation act; the SE's constants ``se = (l_slack,
    eps_ref)`` and the CE's ``ce = (l_opt, w, c, vmax, K, N, reg, act_floor)``."""
    l_slack, eps_ref = se
    l_opt, w, c, vmax, K, N, reg, act_floor = ce
    f_se = se_force(l_mtc - l_ce, l_slack, eps_ref)
    denom = act * force_length(l_ce, l_opt, w, c)
    if denom < act_floor:
        denom = act_floor
    return ce_velocity(f_se / denom, vmax, K, N, reg)


@shared(cache=True, error_model="numpy")
def ce_mode(f_se: float, act_fl: float, K: float, N: float, reg: float,
            act_floor: float) -> int:
    """The mode (branch + FLOORED) of the CE velocity at SE force f_se and act f_l."""
    if act_fl < act_floor:
        return FLOORED + fv_branch(f_se / act_floor, K, N, reg)
    return fv_branch(f_se / act_fl, K, N, reg)


@shared(cache=True, error_model="numpy")
def ce_velocity_frozen(mode: int, f_se: float, act_fl: float, vmax: float, K: float,
                       N: float, reg: float, act_floor: float) -> float:
    """CE velocity (m/s) in a frozen mode (:func:`ce_mode`): equal to the natural one
    (:func:`ce_velocity_of_state`) wherever ``mode`` is the natural mode, smooth across."""
    if mode >= FLOORED:
        return ce_velocity_on(mode - FLOORED, f_se / act_floor, vmax, K, N, reg)
    return ce_velocity_on(mode, f_se / act_fl, vmax, K, N, reg)


@shared(cache=True, error_model="numpy")
def stimulation(f_delayed: float, stim0: float, gain: float) -> float:
    """Positive force feedback, eq. (11): stim = stim0 + a f_mtc(t - delay), clipped to [0, 1]."""
    s = stim0 + gain * f_delayed
    if s < 0.0:
        return 0.0
    if s > 1.0:
        return 1.0
    return s


def isometric_ce_length(p, act: float | None = None) -> float:
    """CE length (m) of the muscle held at its touchdown length with v_ce = 0 at activation act.

    This is the state the muscle relaxes to in flight with the leg held at its touchdown
    configuration and stim = stim0 (default act), and hence the muscle state at touchdown:
    the rest state of the CE dynamics as integrated, f_se = max(act f_l, activation_floor)
    (q = 1 in :func:`ce_velocity`), so the CE starts stance at rest.
    """
    from scipy.optimize import brentq

    act = p.stim0 if act is None else act
    l_mtc = p.touchdown_mtc_length
    c = math.log(p.fl_residual)
    floor = p.activation_floor

    def residual(l_ce: float) -> float:
        return (se_force(l_mtc - l_ce, p.se_slack_length, p.se_ref_strain)
                - max(act * force_length(l_ce, p.ce_opt_length, p.fl_width, c), floor))

    hi = l_mtc - p.se_slack_length  # SE slack: residual < 0
    lo = hi - p.se_slack_length * p.se_ref_strain * 1.0001  # SE at F_max: residual >= 1 - act
    return brentq(residual, lo, hi, xtol=1e-15, rtol=1e-15)
