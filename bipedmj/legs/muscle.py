"""The two-segment leg driven by one Hill-type muscle-tendon complex with delayed positive
force feedback (the paper's Sect. 2.3, eqs. 7-12; the muscle of Geyer, Seyfarth & Blickhan
2003).

Everything about it is here: its parameters and packed vector, its stance states
(activation, eq. 10, and the SE elongation sigma = (l_se - l_slack)/l_opt, from which the CE
length follows exactly and whose rate is force equilibrium, eq. 12), its delayed feedback
(eq. 11) read from a delay line of the integrator's own dense output, the CE's piecewise
force-velocity branches located as mode switches, its lift-off (the SE going slack, or the
knee locking straight), its MJCF file and engine settings. It does not conserve energy, so
its touchdown map is 2-D.

The elongation is the state because the MTC force is a function of it alone: in it the
stiff CE relaxation is a single slow-moving coordinate, and the DOP853 takes about half the
steps it needs in l_ce (measured on a running stride).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import ClassVar

import numba as nb
import numpy as np

from .._inner import inner, shared
from .._static import Static
from ..laws.delay import history_value, row_at
from ..laws.legs import knee_angle, knee_lever
from ..laws.muscle import (
    FLOORED,
    FV_CONCENTRIC,
    FV_ECCENTRIC,
    FV_LINEAR,
    ce_mode,
    ce_velocity_frozen,
    ce_velocity_of_state,
    force_length,
    fv_asymptote,
    isometric_ce_length,
    mtc_length,
    se_force,
    stimulation,
)
from ..params import ModelParams, angle_in, parameter, positive, require
from ..reference.dop853 import interp
from ..reference.history import dense_root, push_break
from ..reference.layout import W_COLS, W_ROWS, Y_ACT, Y_DRHO, Y_RHO, Y_SIG
from ..slots import P_LEG, P_R0
from .base import Leg, engine_leg, pack_common, reference_leg
from .memoryless import memory

#: Source of the muscle defaults found by the activation search (README, "Muscle defaults").
_TUNED = "bipedmj tune muscle --objective area (seed 0, 720 evaluations), rounded"


@dataclass(frozen=True)
class MuscleParams(ModelParams):
    """Two-segment leg driven by one muscle-tendon complex with delayed positive force feedback.

    The muscle of Geyer, Seyfarth & Blickhan 2003 (Proc R Soc B 270:2173) as read in public
    re-implementations (see README), at the paper's operating point: the CE rests at
    ``ce_touchdown_length`` (l_opt) at touchdown, where "primarily the nonlinearity of the
    force-strain-rate dependency has an effect" (paper, Sect. 2.3). The reference knee angle
    psi_ref is derived from the touchdown geometry, so it follows ``leg_length`` and
    ``segment_length``. Geyer et al.'s hopping sets are presets (:data:`PRESETS`).
    """

    model: ClassVar[str] = "muscle"

    segment_length: float = parameter(0.5, "m", "length s of thigh and of shank", "Geyer et al. 2003")
    leg_length: float = parameter(0.99, "m", "leg length at touchdown r0 (knee angle from geometry)",
                                  "Geyer et al. 2003")
    lever_arm: float = parameter(0.04, "m", "effective knee lever arm d of the MTC, eq. (7)",
                                 "Geyer et al. 2003")
    mtc_ref_length: float = parameter(0.5, "m", "MTC length l_ref at the reference knee angle",
                                      "Geyer et al. 2003")
    knee_ref_angle: float = parameter(math.nan, "rad",
                                      "reference knee angle psi_ref: l_mtc = l_ref - d (psi - psi_ref); "
                                      "nan (default): derived, the CE resting at ce_touchdown_length "
                                      "at touchdown",
                                      "derived (Geyer et al. 2003: 110 deg, preset geyer2003)",
                                      deg=True, derived=True)
    ce_touchdown_length: float = parameter(0.9286, "l_opt",
                                           "CE length at touchdown, at rest at stim0 (sets psi_ref "
                                           "unless knee_ref_angle is given)",
                                           _TUNED + "; paper Sect. 2.3: on the plateau of f_l")
    max_force: float = parameter(22000.0, "N", "maximum isometric force F_max", "Geyer et al. 2003")
    ce_opt_length: float = parameter(0.10, "m", "optimal CE length l_opt", "Geyer et al. 2003")
    se_slack_length: float = parameter(0.40, "m", "SE slack length l_slack", "Geyer et al. 2003")
    ce_max_velocity: float = parameter(1.2, "m/s", "maximum CE shortening velocity v_max (12 l_opt/s)",
                                       "Geyer et al. 2003")
    fv_curvature: float = parameter(5.0, "1", "force-velocity curvature K", "Geyer et al. 2003")
    fv_eccentric: float = parameter(1.5, "1", "eccentric force-enhancement N", "Geyer et al. 2003")
    se_ref_strain: float = parameter(0.04, "1", "SE strain at F_max: f_ee = (eps/eps_ref)^2",
                                     "Geyer et al. 2003")
    fl_width: float = parameter(0.4, "1", "width w of the force-length relation", "Geyer et al. 2003")
    fl_residual: float = parameter(0.05, "1", "f_l at l_ce = l_opt (1 +- w): c = ln(this)",
                                   "Geyer et al. 2003")
    activation_time: float = parameter(0.01109, "s", "activation time constant T, eq. (10)",
                                       _TUNED + " (Geyer et al. 2003: 0.01)")
    stim0: float = parameter(0.2344, "1", "pre-stimulation STIM0, eq. (11)",
                             _TUNED + " (Geyer et al. 2003: 0.01-0.145, presets)")
    feedback_gain: float = parameter(2.153, "1", "dimensionless reflex gain a = G F_max, eq. (11)",
                                     _TUNED + " (Geyer et al. 2003: 1.84-2.94)")
    delay: float = parameter(0.02923, "s", "reflex delay tau_delay, eq. (11)",
                             _TUNED + " (Geyer et al. 2003: 0.015)")
    fv_regularization: float = parameter(0.95, "1",
                                         "fraction of the eccentric asymptote above which the inverse "
                                         "force-velocity relation is continued linearly",
                                         "this package (documented regularisation)")
    activation_floor: float = parameter(1e-3, "1",
                                        "lower bound of act*f_l in the CE velocity inversion",
                                        "this package (documented regularisation)")

    def _validate(self) -> None:
        positive(self, "segment_length", "leg_length", "lever_arm", "mtc_ref_length",
                  "max_force", "ce_opt_length", "se_slack_length", "ce_max_velocity",
                  "fv_curvature", "se_ref_strain", "fl_width", "activation_time", "delay",
                  "activation_floor")
        require(self.leg_length < 2.0 * self.segment_length, "leg_length",
                 f"leg_length must be < 2*segment_length = {2 * self.segment_length:g} m "
                 f"(the segments can't reach it), got {self.leg_length:g} m")
        if math.isfinite(self.knee_ref_angle):
            angle_in(self, "knee_ref_angle", 0.0, math.pi)
        require(1.0 - self.fl_width < self.ce_touchdown_length < 1.0 + self.fl_width,
                 "ce_touchdown_length",
                 f"ce_touchdown_length must lie in (1 - fl_width, 1 + fl_width) = "
                 f"({1 - self.fl_width:g}, {1 + self.fl_width:g}) l_opt, got "
                 f"{self.ce_touchdown_length!r}")
        require(self.fv_eccentric > 1.0, "fv_eccentric",
                 f"fv_eccentric must be > 1, got {self.fv_eccentric!r}")
        require(0.0 < self.fl_residual < 1.0, "fl_residual",
                 f"fl_residual must lie in (0, 1), got {self.fl_residual!r}")
        require(0.0 <= self.stim0 <= 1.0, "stim0", f"stim0 must lie in [0, 1], got {self.stim0!r}")
        require(self.feedback_gain >= 0.0, "feedback_gain",
                 f"feedback_gain must be >= 0, got {self.feedback_gain!r}")
        require(0.0 < self.fv_regularization < 1.0, "fv_regularization",
                 f"fv_regularization must lie in (0, 1), got {self.fv_regularization!r}")
        require(self.activation_floor < 1.0, "activation_floor",
                 f"activation_floor must be < 1, got {self.activation_floor!r}")
        require(self.touchdown_mtc_length > self.se_slack_length, "mtc_ref_length",
                 f"MTC length at touchdown {self.touchdown_mtc_length:g} m must exceed "
                 f"se_slack_length {self.se_slack_length:g} m")

    @property
    def touchdown_length(self) -> float:
        return self.leg_length

    @property
    def touchdown_knee_angle(self) -> float:
        """Knee angle psi at touchdown (rad), from rho = 2 s sin(psi/2)."""
        return 2.0 * math.asin(self.leg_length / (2.0 * self.segment_length))

    @property
    def reference_knee_angle(self) -> float:
        """psi_ref (rad): ``knee_ref_angle`` if given, else derived from the touchdown rest
        state: with the CE at lambda = ce_touchdown_length (l_opt) and v_ce = 0 at act =
        stim0, the SE carries f = max(stim0 f_l(lambda), activation_floor) (eqs. 8, 12), so
        l_mtc(psi_td) = lambda l_opt + l_slack (1 + eps_ref sqrt(f)) fixes psi_ref."""
        if math.isfinite(self.knee_ref_angle):
            return self.knee_ref_angle
        lam = self.ce_touchdown_length
        f_l = math.exp(math.log(self.fl_residual) * abs((lam - 1.0) / self.fl_width) ** 3)
        f = max(self.stim0 * f_l, self.activation_floor)
        l_mtc = lam * self.ce_opt_length + self.se_slack_length * (
            1.0 + self.se_ref_strain * math.sqrt(f))
        return self.touchdown_knee_angle + (l_mtc - self.mtc_ref_length) / self.lever_arm

    def derived_values(self) -> dict[str, float]:
        return {} if math.isfinite(self.knee_ref_angle) else {
            "knee_ref_angle": self.reference_knee_angle}

    @property
    def touchdown_mtc_length(self) -> float:
        return self.mtc_ref_length - self.lever_arm * (self.touchdown_knee_angle
                                                       - self.reference_knee_angle)

    def reference_force(self) -> float:
        # F_max acting through the lever arm d on a segment of length s
        return self.max_force * self.lever_arm / self.segment_length


#: Geyer et al. 2003's geometry and activation dynamics (their hopping muscle)
_GEYER = {"knee_ref_angle": math.radians(110.0), "activation_time": 0.01, "delay": 0.015}
#: named parameter sets of the muscle: (description, values over the defaults)
PRESETS: dict[str, tuple[str, dict[str, float]]] = {
    "geyer2003": ("Geyer et al. 2003's hopping muscle: psi_ref 110 deg, (STIM0, G) = "
                  "(0.01, 2.64/F_max); the CE at 0.62 l_opt at touchdown",
                  {**_GEYER, "stim0": 0.01, "feedback_gain": 2.64}),
    "geyer2003-stim0.03": ("Geyer et al. 2003's geometry with the published set "
                           "(STIM0, G) = (0.03, 2.94/F_max)",
                           {**_GEYER, "stim0": 0.03, "feedback_gain": 2.94}),
    "geyer2003-stim0.145": ("Geyer et al. 2003's geometry with the published set "
                            "(STIM0, G) = (0.145, 1.84/F_max)",
                            {**_GEYER, "stim0": 0.145, "feedback_gain": 1.84}),
    # full precision: the orbit's multiplier 1 - 1.3e-3 moves it ~750x any change of the
    # map, so the 2-4 digits the README rounds to would shift it by ~0.1 m/s
    "vmax": ("the fastest stable orbit of `tune muscle --objective vmax` (seed 0, 400 "
             "evaluations; renders/tune-vmax/best.json): 11.535 m/s at phi0 9.25 deg",
             {"stim0": 0.36910393536947506, "feedback_gain": 0.9403743909477652,
              "activation_time": 0.008209994234031199, "delay": 0.0055191509319079245,
              "ce_touchdown_length": 1.0223533976528956}),
}


# packed slots
(P_S, P_D, P_LREF, P_PSIREF, P_FMAX, P_LOPT, P_LSLACK, P_VMAX, P_FVK, P_FVN, P_EPSREF, P_FLW,
 P_FLC, P_TACT, P_STIM0, P_GAIN, P_DELAY, P_REG, P_AFLOOR, P_LCE_TD,
 P_MAXSTEP) = range(P_LEG, P_LEG + 21)
N_PACKED = P_LEG + 21

#: knee angle (rad) at which the leg is straight and locks: contact ends there, just before
#: the lever s cos(psi/2) of eq. (6) vanishes and the leg force diverges
KNEE_LOCK_ANGLE = math.radians(179.0)
#: max step of the reference's stance (s) beyond the delay itself: none, since the delay
#: line stores every step's 7th-order dense output (tests/test_reference.py)
MUSCLE_MAX_STEP = math.inf


def pack(params: MuscleParams) -> np.ndarray:
    p = pack_common(params, N_PACKED)
    p[P_S] = params.segment_length
    p[P_D] = params.lever_arm
    p[P_LREF] = params.mtc_ref_length
    p[P_PSIREF] = params.reference_knee_angle
    p[P_FMAX] = params.max_force
    p[P_LOPT] = params.ce_opt_length
    p[P_LSLACK] = params.se_slack_length
    p[P_VMAX] = params.ce_max_velocity
    p[P_FVK] = params.fv_curvature
    p[P_FVN] = params.fv_eccentric
    p[P_EPSREF] = params.se_ref_strain
    p[P_FLW] = params.fl_width
    p[P_FLC] = math.log(params.fl_residual)
    p[P_TACT] = params.activation_time
    p[P_STIM0] = params.stim0
    p[P_GAIN] = params.feedback_gain
    p[P_DELAY] = params.delay
    p[P_REG] = params.fv_regularization
    p[P_AFLOOR] = params.activation_floor
    p[P_LCE_TD] = _touchdown_ce_length(params)
    p[P_MAXSTEP] = MUSCLE_MAX_STEP
    return p


@functools.lru_cache(maxsize=256)
def _touchdown_ce_length(params: MuscleParams) -> float:
    """The CE's touchdown length / l_opt (isometric_ce_length), kept per parameter set: a
    continuation in phi0 makes a map at every stride, and this root search was a third of
    making one (26 of 70 us)."""
    return isometric_ce_length(params) / params.ce_opt_length


# ---------------------------------------------------------------------------------------
# the leg's states: SE elongation and CE length

@inner(cache=True, error_model="numpy")
def ce_length(p, rho, sig):
    """CE length / l_opt at leg length rho (units of r0) and SE elongation sig."""
    l_mtc = mtc_length(knee_angle(rho * p[P_R0], p[P_S]), p[P_LREF], p[P_D], p[P_PSIREF])
    return (l_mtc - p[P_LSLACK]) / p[P_LOPT] - sig


@inner(cache=True, error_model="numpy")
def se_elongation(p, rho, lam):
    """SE elongation (l_se - l_slack)/l_opt at leg length rho and CE length lam * l_opt."""
    return ce_length(p, rho, lam)  # the map is its own inverse: sig + lam = const(rho)


@inner(cache=True, error_model="numpy")
def _se_force_of(p, sig):
    """Normalised MTC force at SE elongation sig (eq. 8): zero when slack."""
    if sig <= 0.0:
        return 0.0
    x = sig * p[P_LOPT] / (p[P_LSLACK] * p[P_EPSREF])
    return x * x


@inner(cache=True, error_model="numpy")
def touchdown(p, y):
    """At touchdown the CE rests at its touchdown length, activated at stim0."""
    y[Y_SIG] = se_elongation(p, 1.0, p[P_LCE_TD])
    y[Y_ACT] = p[P_STIM0]


@inner(cache=True, error_model="numpy")
def report(p, y):
    """(activation, CE length l_ce/l_opt) at a stance state."""
    return y[Y_ACT], ce_length(p, y[Y_RHO], y[Y_SIG])


# ---------------------------------------------------------------------------------------
# the delay line: each accepted step's start, length and the 7 coefficients of the dense
# output of its SE elongation

HC_H, HC_SIG = 0, 1
N_HC = 9
#: delay-line capacity (steps): the steps of the last delay are kept (older ones are
#: dropped when it fills); a delay spanning more steps than this fails the stance NUMERICAL
_HISTORY = 4096
#: pending breakpoints held at once (later ones are dropped: they only refine accuracy)
_N_BREAKS = 32
#: the line and the breakpoints live in the work array's rows past the stance's own
#: (W_ROWS), so the stance allocates nothing and compiles without reference counting
_BREAKS_AT = _HISTORY * (1 + N_HC)  # the breakpoints' offset in the memory's rows
_WORK_ROWS = -(-(_BREAKS_AT + _N_BREAKS) // W_COLS)


@inner(cache=True, error_model="numpy")
def _dense_value(row, off, x):
    """Value at the fraction x of a step from its stored dense output (dop853.interp)."""
    acc = 0.0
    for k in range(7):
        acc += row[off + 7 - k]
        acc *= x if k % 2 == 0 else 1.0 - x
    return acc + row[off]


@shared(cache=True, error_model="numpy")
def delayed_force(p, ht, hc, nh, tq):
    """The normalised MTC force at dimensionless time tq from the delay line: the DOP853
    dense output (7th order) of the SE elongation stored for every accepted step (times of
    the steps' starts ``ht``, rows ``hc``), so the delayed force is as accurate as the
    integration for any step up to the delay (read only in the past: tq <= t)."""
    lo = row_at(ht, nh, tq)
    row = hc[lo]
    x = min(max((tq - ht[lo]) / row[HC_H], 0.0), 1.0)
    return _se_force_of(p, _dense_value(row, HC_SIG, x))


@nb.njit(inline="always")  # a view: returned from no compiled function of its own
def _scratch(work):
    """The memory's part of the work array, flat."""
    return work[W_ROWS:].reshape(-1)


@inner(cache=True)
def _line(work):
    if work.shape[0] < W_ROWS + _WORK_ROWS:
        raise ValueError("the work array has no rows for the muscle's delay line: make it "
                         "with new_work(memory.work_rows)")
    flat = _scratch(work)
    # int64, not a literal 0: the stance's helpers compile once (legs/memoryless.py)
    return flat[:_HISTORY], flat[_HISTORY:_BREAKS_AT].reshape((_HISTORY, N_HC)), np.int64(0)


@inner(cache=True)
def _compact(ht, hc, nh, t_keep):
    """Drop the rows no later read can reach (a step starting at or after t reads back to
    t - delay = t_keep): the rows before the one holding t_keep move out, the rest to the
    front, unchanged. Returns the count."""
    lo = row_at(ht, nh, t_keep)
    for i in range(lo, nh):
        ht[i - lo] = ht[i]
        for k in range(N_HC):
            hc[i - lo, k] = hc[i, k]
    return nh - lo


@shared(cache=True)
def _append(line, t, h, y, F7, t_keep):
    """Store an accepted step (start t, length h, start state y, dense output F7) in the
    delay line, the rows before t_keep dropped if it is full (-1 in the count: full within
    one delay). A step cut at a mode switch keeps its full length h: its polynomial is read
    only up to the next step's start."""
    ht, hc, nh = line
    if nh == ht.shape[0]:
        nh = _compact(ht, hc, nh, t_keep)
        if nh == ht.shape[0]:
            return ht, hc, -1
    ht[nh] = t
    hc[nh, HC_H] = h
    hc[nh, HC_SIG] = y[Y_SIG]
    for k in range(7):
        hc[nh, HC_SIG + 1 + k] = F7[k, Y_SIG]
    return ht, hc, nh + 1


@inner(cache=True)
def _clock(p, tscale, work):
    """Delayed arguments must lie in the past, so the step is bounded by the delay; the
    feedback switches on at tau, its jump of act' echoes at 2 tau."""
    bp = _scratch(work)[_BREAKS_AT:_BREAKS_AT + _N_BREAKS]
    tau = p[P_DELAY] / tscale
    return (bp, min(p[P_MAXSTEP] / tscale, tau), tau, tau,
            push_break(bp, push_break(bp, np.int64(0), tau), 2.0 * tau))


@inner(error_model="numpy")
def _store(p, t, h, dn, brk, x_end, tau, line):
    """Keep the accepted part [0, x_end] of a step in the delay line, with the breakpoint
    it causes one delay later: the stimulation reaching its clip."""
    y, F7, n, tmp = dn
    bp, nbp = brk
    line = _append(line, t, h, y, F7, t - tau)
    if line[2] < 0:
        return line, -1
    x = _clip_echo(p, dn, x_end)
    if x <= 1.0:
        nbp = push_break(bp, nbp, t + x * h + tau)
    return line, nbp


# ---------------------------------------------------------------------------------------
# the stance right-hand side and lift-off

@inner(cache=True, error_model="numpy")
def rhs(p, vs, md, t, y, dy, line):
    """The leg force (N) and the rates of activation and SE elongation (kept in one
    function: a call costs 1.6x). ``md``: the frozen CE mode; ``line``: the delay line
    window, empty before the feedback's switch-on."""
    r0 = p[P_R0]
    r = y[Y_RHO] * r0
    s = p[P_S]
    act = y[Y_ACT]
    l_opt = p[P_LOPT]
    psi = knee_angle(r, s)
    lever = knee_lever(r, s)
    l_mtc = mtc_length(psi, p[P_LREF], p[P_D], p[P_PSIREF])
    l_ce = l_mtc - p[P_LSLACK] - y[Y_SIG] * l_opt
    f_mtc = _se_force_of(p, y[Y_SIG])
    F = p[P_D] * p[P_FMAX] * f_mtc / lever if lever > 0.0 else 0.0
    act_fl = act * force_length(l_ce, l_opt, p[P_FLW], p[P_FLC])
    v_ce = ce_velocity_frozen(md, f_mtc, act_fl, p[P_VMAX], p[P_FVK], p[P_FVN], p[P_REG],
                              p[P_AFLOOR])
    tscale = r0 / vs  # seconds per unit of dimensionless time
    # l_mtc' = -d psi' with psi' = r'/lever (eq. 6); per unit dimensionless time
    dl_mtc = -p[P_D] * y[Y_DRHO] * r0 / lever if lever > 0.0 else 0.0
    dy[Y_SIG] = (dl_mtc - v_ce * tscale) / l_opt
    # the caller shows the delay line (nh > 0) only in steps that start at or after the
    # feedback's switch-on t = delay, so a step ending there integrates stim0 throughout
    ht, hc, nh = line
    f_del = 0.0
    if nh > 0:
        f_del = delayed_force(p, ht, hc, nh, max(t - p[P_DELAY] / tscale, 0.0))
    stim = stimulation(f_del, p[P_STIM0], p[P_GAIN])
    dy[Y_ACT] = (stim - act) / (p[P_TACT] / tscale)
    return F


@shared(cache=True, error_model="numpy")
def liftoff_value(p, r, l_ce):
    """Lift-off event function at leg length r (m) and CE length l_ce (m): the SE strain
    (the MTC force vanishes when it goes slack), or the knee reaching its locked, straight
    angle KNEE_LOCK_ANGLE, whichever comes first."""
    psi = knee_angle(r, p[P_S])
    l_mtc = mtc_length(psi, p[P_LREF], p[P_D], p[P_PSIREF])
    eps = (l_mtc - l_ce - p[P_LSLACK]) / p[P_LSLACK]
    lock = KNEE_LOCK_ANGLE - psi
    return eps if eps < lock else lock


@inner(cache=True, error_model="numpy")
def liftoff(p, y):
    return liftoff_value(p, y[Y_RHO] * p[P_R0], ce_length(p, y[Y_RHO], y[Y_SIG]) * p[P_LOPT])


@inner(cache=True, error_model="numpy")
def _rate(p, vs, y, dy):
    """The rate of the normalised MTC force per unit dimensionless time at state y: its
    minimum can end the stance (the SE going slack) between the ends of a step."""
    if y[Y_SIG] <= 0.0:
        return 0.0
    c = p[P_LOPT] / (p[P_LSLACK] * p[P_EPSREF])
    x = y[Y_SIG] * c
    return 2.0 * x * c * dy[Y_SIG]


# ---------------------------------------------------------------------------------------
# the CE's force-velocity branches as modes (laws.muscle.ce_mode)

@inner(cache=True, error_model="numpy")
def _force_and_drive(p, y):
    """(f_se, act f_l) at stance state y."""
    lam = ce_length(p, y[Y_RHO], y[Y_SIG])
    return _se_force_of(p, y[Y_SIG]), y[Y_ACT] * force_length(lam * p[P_LOPT], p[P_LOPT],
                                                               p[P_FLW], p[P_FLC])


@inner(cache=True, error_model="numpy")
def _mode(p, y):
    """The CE mode the muscle is in at state y."""
    f, af = _force_and_drive(p, y)
    return ce_mode(f, af, p[P_FVK], p[P_FVN], p[P_REG], p[P_AFLOOR])


@inner(cache=True, error_model="numpy")
def branch_switch(md0, md1):
    """The f_v boundary a switch from mode md0 towards md1 crosses first (-1: none): 0 the
    kink at q = 1, 1 the start of the tangent continuation q = q_lin; and the branch beyond."""
    b0 = md0 - FLOORED if md0 >= FLOORED else md0
    b1 = md1 - FLOORED if md1 >= FLOORED else md1
    if b0 == b1:
        return -1, b0
    if b0 == FV_CONCENTRIC:
        return 0, FV_ECCENTRIC
    if b0 == FV_LINEAR:
        return 1, FV_ECCENTRIC
    return (0, FV_CONCENTRIC) if b1 == FV_CONCENTRIC else (1, FV_LINEAR)


@inner(cache=True, error_model="numpy")
def switch_value(p, y, kind):
    """Switching function of a boundary at state y, zero on it: 0 and 1 the f_v boundaries
    (:func:`branch_switch`), 2 the activation floor, 3 the force at which the fed-back
    stimulation reaches its clip at 1."""
    if kind == 3:
        f_clip = (1.0 - p[P_STIM0]) / p[P_GAIN]
        return y[Y_SIG] - math.sqrt(f_clip) * p[P_LSLACK] * p[P_EPSREF] / p[P_LOPT]
    f, af = _force_and_drive(p, y)
    if kind == 2:
        return af - p[P_AFLOOR]
    q = f / max(af, p[P_AFLOOR])
    if kind == 0:
        return q - 1.0
    return q - p[P_REG] * fv_asymptote(p[P_FVK], p[P_FVN])


@inner(cache=True, error_model="numpy")
def _switch_g(pk, y):
    return switch_value(pk[0], y, pk[1])


#: the CE switching functions as the event dense_root locates: value((p, kind), y)
_SWITCH = Static("muscle.switch", inline=True, value=_switch_g)


@inner(error_model="numpy")
def _crossing(p, dn, kind, xa, xb):
    """Fraction of the first sign change of switch_value(kind) in (xa, xb], or 2."""
    y, F7, n, tmp = dn
    interp(y, F7, xa, n, tmp)
    ga = switch_value(p, tmp, kind)
    interp(y, F7, xb, n, tmp)
    gb = switch_value(p, tmp, kind)
    if (ga > 0.0) == (gb > 0.0):
        return 2.0
    return dense_root(_SWITCH, (p, kind), dn, xa, ga, xb, gb)


@inner(error_model="numpy")
def _switch(p, md, dn, ynew):
    """The first CE mode switch inside an accepted step frozen in mode md: (fraction, mode
    beyond it), or (2, md). The mode is probed at the step's middle and end, so a boundary
    crossed and re-crossed within a half step is not seen (its effect is below the local
    error: the frozen formula is the analytic continuation of the true one)."""
    y, F7, n, tmp = dn
    interp(y, F7, 0.5, n, tmp)
    mid = _mode(p, tmp)
    xa, xb, target = 0.0, 0.5, mid
    if mid == md:
        target = _mode(p, ynew)
        if target == md:
            return 2.0, md
        xa, xb = 0.5, 1.0
    best, new = 2.0, md
    if (md >= FLOORED) != (target >= FLOORED):
        x = _crossing(p, dn, np.int64(2), xa, xb)  # int64: one compiled _crossing
        if x < best:
            best, new = x, md - FLOORED if md >= FLOORED else md + FLOORED
    kind, branch = branch_switch(md, target)
    if kind >= 0:
        x = _crossing(p, dn, kind, xa, xb)
        if x < best:
            best, new = x, branch + (FLOORED if md >= FLOORED else 0)
    return best, new


@inner(error_model="numpy")
def _clip_echo(p, dn, x_end):
    """Fraction in (0, x_end] where the MTC force crosses the level at which the fed-back
    stimulation reaches its clip at 1 (stim0 + a f = 1), or 2. The stimulation's kink
    follows one delay later: a breakpoint."""
    if p[P_GAIN] <= 0.0 or p[P_STIM0] >= 1.0:
        return 2.0
    return _crossing(p, dn, np.int64(3), 0.0, x_end)


@shared(cache=True, error_model="numpy")
def axial_force(p, r, l_ce):
    """Axial force (N) at leg length r and CE length l_ce (m): the SE force (eq. 8) through
    the lever arm d at the knee (eq. 7), as an axial force by eq. (6)."""
    s = p[P_S]
    lever = knee_lever(r, s)
    if lever <= 0.0:
        return 0.0
    l_mtc = mtc_length(knee_angle(r, s), p[P_LREF], p[P_D], p[P_PSIREF])
    return p[P_D] * p[P_FMAX] * se_force(l_mtc - l_ce, p[P_LSLACK], p[P_EPSREF]) / lever


@functools.lru_cache(maxsize=64)
def _packed(params: MuscleParams) -> np.ndarray:
    p = pack(params)
    p.flags.writeable = False
    return p


def force(params: MuscleParams, r: float, state: float = 0.0, rdot: float = 0.0) -> float:
    """The leg force (N) at leg length r (m) with the CE at ``state`` l_opt."""
    return float(axial_force(_packed(params), r, state * params.ce_opt_length))


MEMORY = memory("muscle", line=_line, clock=_clock, store=_store, rate=_rate, dense=True,
                mode=_mode, switch=_switch, allocates=False, work_rows=_WORK_ROWS)
REFERENCE = reference_leg("muscle", n_states=6, touchdown=touchdown, rhs=rhs, liftoff=liftoff,
                          report=report, memory=MEMORY)


# ---------------------------------------------------------------------------------------
# the MuJoCo engine: activation and l_ce/l_opt are the MJCF actuator's two activations
# (s[0], s[1]), integrated by MuJoCo's RK4; the delay line of the MTC force and its rate is
# the leg's own userdata (ext)

#: the leg's userdata: the delay line's length, the feedback flag (the current step lies
#: after the feedback's switch-on: steps before it see none), then HISTORY times, forces
#: and rates
E_NH, E_FEEDBACK, E_H = 0, 1, 2
HISTORY = 4096                #: delay-line entries (compacted to the last delay when full)
N_USERDATA = E_H + 3 * HISTORY
#: the CE's stiffness bound: h <= CE_RATE theta / |dv_ce/dl_ce| (RK4 is stable to
#: |h lambda| = 2.8; CE_RATE theta = 0.4 at the default theta)
CE_RATE = 50.0
#: the SE's bound: a stretching elastic element's elongation may grow by at most SE_STEP
#: theta of itself in a step (a nearly slack tendon's force changes fastest relative to
#: itself: right after touchdown, with the CE near the activation floor)
SE_STEP = 2.5


@inner(cache=True, error_model="numpy")
def engine_force(p, r, rdot, s):
    return axial_force(p, r, s[1] * p[P_LOPT])


@inner(cache=True, error_model="numpy")
def place(p, r, phi):
    """The MJCF's joints: the shank's angle and the knee angle of a leg of length r."""
    psi = knee_angle(r, p[P_S])
    return phi - 0.5 * (math.pi - psi), psi


@inner(cache=True, error_model="numpy")
def ce_velocity(p, r, lam, a):
    """CE velocity (m/s) of force equilibrium at leg length r, CE length lam l_opt and
    activation a (eq. 12)."""
    l_mtc = mtc_length(knee_angle(r, p[P_S]), p[P_LREF], p[P_D], p[P_PSIREF])
    return ce_velocity_of_state(l_mtc, lam * p[P_LOPT], a, (p[P_LSLACK], p[P_EPSREF]),
                                (p[P_LOPT], p[P_FLW], p[P_FLC], p[P_VMAX], p[P_FVK], p[P_FVN],
                                 p[P_REG], p[P_AFLOOR]))


@inner(cache=True, error_model="numpy")
def engine_liftoff(p, r, rdot, s):
    """Lift-off event (:func:`liftoff_value`) and its time derivative."""
    g = liftoff_value(p, r, s[1] * p[P_LOPT])
    lever = knee_lever(r, p[P_S])  # 0 past the straight knee (a step across the lock)
    psidot = rdot / lever if lever > 1e-12 else math.copysign(1e12, rdot)
    psi = knee_angle(r, p[P_S])
    l_mtc = mtc_length(psi, p[P_LREF], p[P_D], p[P_PSIREF])
    eps = (l_mtc - s[1] * p[P_LOPT] - p[P_LSLACK]) / p[P_LSLACK]
    if g == eps:
        return g, (-p[P_D] * psidot - ce_velocity(p, r, s[1], s[0])) / p[P_LSLACK]
    return g, -psidot


@inner(cache=True, error_model="numpy")
def force_rate(p, r, rdot, s):
    """Normalised MTC force f_se and its time derivative (1/s)."""
    l_mtc = mtc_length(knee_angle(r, p[P_S]), p[P_LREF], p[P_D], p[P_PSIREF])
    l_se = l_mtc - s[1] * p[P_LOPT]
    eps = (l_se - p[P_LSLACK]) / p[P_LSLACK]
    if eps <= 0.0:
        return 0.0, 0.0
    er = p[P_EPSREF]
    lever = knee_lever(r, p[P_S])
    psidot = rdot / lever if lever > 1e-12 else math.copysign(1e12, rdot)
    deps = (-p[P_D] * psidot - ce_velocity(p, r, s[1], s[0])) / p[P_LSLACK]
    return se_force(l_se, p[P_LSLACK], er), 2.0 * eps / (er * er) * deps


@inner(cache=True, error_model="numpy")
def history_append(ext, t, f, df, keep_from):
    """Store an accepted step in the delay line; when full, drop the entries before
    ``keep_from`` (older than the delay needs). False if nothing can be dropped."""
    H = HISTORY
    n = int(ext[E_NH])
    if n == H:
        k = 0
        while k < n - 1 and ext[E_H + k + 1] <= keep_from:
            k += 1
        if k == 0:
            return False
        for j in range(n - k):
            ext[E_H + j] = ext[E_H + k + j]
            ext[E_H + H + j] = ext[E_H + H + k + j]
            ext[E_H + 2 * H + j] = ext[E_H + 2 * H + k + j]
        n -= k
    ext[E_H + n] = t
    ext[E_H + H + n] = f
    ext[E_H + 2 * H + n] = df
    ext[E_NH] = n + 1
    return True


@shared(cache=True, error_model="numpy")
def engine_touchdown(p, r, rdot, s, ext):
    """The CE at its touchdown length, activated at stim0; the delay line's first entry."""
    s[0] = p[P_STIM0]
    s[1] = p[P_LCE_TD]
    f, df = force_rate(p, r, rdot, s)
    ext[E_NH] = 0.0
    history_append(ext, 0.0, f, df, 0.0)


@inner(cache=True, error_model="numpy")
def feedback(p, t, ext):
    """Does the step from t lie after the feedback's switch-on t = delay?"""
    ext[E_FEEDBACK] = 1.0 if t >= p[P_DELAY] * (1.0 - 1e-12) else 0.0


@inner(cache=True, error_model="numpy")
def after_step(p, t, h, r, rdot, s, ext):
    f, df = force_rate(p, r, rdot, s)
    return history_append(ext, t, f, df, t - p[P_DELAY] - 2.0 * h)


@inner(cache=True, error_model="numpy")
def _se_step(p, r, rdot, s, theta):
    """Step bound from the SE's relative elongation rate: h <= SE_STEP theta / (d ln x/dt)
    with x = l_se - l_slack while x grows (a smooth function of the state there)."""
    lever = knee_lever(r, p[P_S])
    psidot = rdot / lever if lever > 1e-12 else 0.0
    l_mtc = mtc_length(knee_angle(r, p[P_S]), p[P_LREF], p[P_D], p[P_PSIREF])
    x = l_mtc - s[1] * p[P_LOPT] - p[P_LSLACK]
    rate = -p[P_D] * psidot - ce_velocity(p, r, s[1], s[0])  # dx/dt
    if x <= 0.0 or rate <= 0.0:  # a slackening tendon is the lift-off event's business
        return 1e300
    return SE_STEP * theta * x / rate


@inner(cache=True, error_model="numpy")
def engine_step(p, r, rdot, t, s, theta):
    """With theta > 0: at most theta CE_RATE / |dv_ce/dl_ce| and the SE's bound."""
    h = 1e300
    if theta > 0.0:
        lam, a = s[1], s[0]
        dl = 1e-6
        rate = abs(ce_velocity(p, r, lam + dl, a) - ce_velocity(p, r, lam - dl, a)) / (
            2.0 * dl * p[P_LOPT])
        if rate > 0.0 and CE_RATE * theta / rate < h:
            h = CE_RATE * theta / rate
        h = min(h, _se_step(p, r, rdot, s, theta))
    return h


@inner(cache=True, error_model="numpy")
def land(p, t, h):
    """At most the delay (the delay line is read only in the past), landing on the
    feedback's switch-on t = delay."""
    delay = p[P_DELAY]
    if h > delay:
        h = delay
    if t < delay * (1.0 - 1e-12) and t + h > delay:
        h = delay - t
    return h


@inner(cache=True)
def finite(s):
    return math.isfinite(s[0]) and math.isfinite(s[1])


@inner(cache=True, error_model="numpy")
def act_dyn(p, r, t, s, sdot, ext):
    """Rates of activation (eq. 10, the delayed feedback of eq. 11 from the delay line, in
    steps after its switch-on) and l_ce/l_opt (eq. 12)."""
    l_opt = p[P_LOPT]
    v_ce = ce_velocity(p, r, s[1], s[0])
    nh = int(ext[E_NH])
    f_del = 0.0
    if ext[E_FEEDBACK] != 0.0 and nh > 0:
        tq = max(t - p[P_DELAY], 0.0)  # time since touchdown - delay
        H = HISTORY
        f_del = history_value(ext[E_H:E_H + H], ext[E_H + H:E_H + 2 * H],
                              ext[E_H + 2 * H:E_H + 3 * H], nh, tq)
    sdot[0] = (stimulation(f_del, p[P_STIM0], p[P_GAIN]) - s[0]) / p[P_TACT]
    sdot[1] = v_ce / l_opt


ENGINE = engine_leg("muscle", force=engine_force, place=place, liftoff=engine_liftoff,
                    n_act=2, n_userdata=N_USERDATA, step=engine_step, land=land,
                    touchdown=engine_touchdown, feedback=feedback, after_step=after_step,
                    finite=finite, act_dyn=act_dyn)


def setup_spec(spec, params: MuscleParams) -> None:
    """The MJCF file's geometry from the parameters (a mujoco.MjSpec)."""
    from .segmented import set_segments

    set_segments(spec, params.segment_length, params.touchdown_knee_angle)


#: the reference's default tolerance: chosen by accuracy, not speed alone: its one-stride
#: errors against a converged solution (<= 7e-10 rad in delta, 3e-11 relative in v on a
#: running stride, 2.5e-9 on the hop; benchmarks/bench_muscle.py) lie below the previous
#: muscle kernel's at 1e-10
RTOL = 1e-9

#: its stable orbit at the defaults (the reference's fixed point; checked by the tests)
GAIT = (6.045209087620316, 7.5, 5.244288986774579)

LEG = Leg(
    name="muscle", gait=GAIT, params=MuscleParams,
    summary="two-segment leg driven by a Hill-type muscle with delayed positive force "
            "feedback, eqs. (7)-(12)",
    pack=pack, reference=REFERENCE, engine=ENGINE, mjcf="muscle/muscle.xml",
    setup_spec=setup_spec,
    engine_settings={"stance_step": 1e-3, "flight_step": 0.05, "theta": 0.016},
    conservative=False, force=force, reference_rtol=RTOL, label="two-segment leg with muscle",
    colour="C2", visual="visual_muscle.xml", joints=("shank_angle", "knee"), actuator="mtc",
    engine_userdata=N_USERDATA, presets=PRESETS)
