"""The three legs behind one packed parameter vector, as both compiled engines see them.

:func:`pack_params` turns a parameter dataclass into a model code and a float64 vector whose
layout (``P_*``) is defined here and nowhere else. On top of it, two functions of the leg
state that the reference and the MuJoCo engine share, so they cannot drift apart:

* :func:`axial_force` -- the compressive leg force (N) at leg length r (and CE length);
* :func:`liftoff_event` -- the lift-off event function: positive while the leg is loaded,
  zero when its force vanishes. To change the lift-off rule, change it here.
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np

from ..params import ModelParams, MuscleParams, SegmentedParams, SlipParams
from .legs import (
    knee_angle,
    knee_lever,
    segmented_force,
    segmented_force_continued,
    spring_force,
    spring_force_continued,
)
from .muscle import mtc_length, se_force

# Model codes
SLIP, SEGMENTED, MUSCLE = 0, 1, 2

P_R0, P_MASS, P_G = 0, 1, 2
# slip
P_K, P_NU = 3, 4
# segmented (and the geometry of the muscle leg)
P_S, P_C, P_PSI0 = 3, 4, 5
# muscle
(P_D, P_LREF, P_PSIREF, P_FMAX, P_LOPT, P_LSLACK, P_VMAX, P_FVK, P_FVN, P_EPSREF, P_FLW,
 P_FLC, P_TACT, P_STIM0, P_GAIN, P_DELAY, P_REG, P_AFLOOR, P_LCE_TD, P_MAXSTEP) = range(4, 24)
#: height (m) of the ground at the next touchdown above the ground of the last one: 0 on level
#: ground; the robustness study sets it for the stride that meets a step or an obstacle
P_GROUND = 24
N_PARAMS = 25

#: knee angle (rad) at which the muscle leg is straight and locks: contact ends there, just
#: before the lever s cos(psi/2) of eq. (6) vanishes and the leg force diverges
KNEE_LOCK_ANGLE = math.radians(179.0)
#: max step of the reference's muscle stance (s) beyond the delay itself: none, since the
#: delay line stores every step's 7th-order dense output (tests/test_reference.py)
MUSCLE_MAX_STEP = math.inf

MODEL_CODES = {"slip": SLIP, "segmented": SEGMENTED, "muscle": MUSCLE}


def pack_params(params: ModelParams) -> tuple[int, np.ndarray]:
    """The model code and packed float64 parameter vector the kernels read."""
    p = np.zeros(N_PARAMS)
    p[P_R0] = params.touchdown_length
    p[P_MASS] = params.mass
    p[P_G] = params.gravity
    if isinstance(params, SlipParams):
        p[P_K] = params.stiffness
        p[P_NU] = params.exponent
        return SLIP, p
    if isinstance(params, SegmentedParams):
        p[P_S] = params.segment_length
        p[P_C] = params.knee_stiffness
        p[P_PSI0] = params.knee_rest_angle
        return SEGMENTED, p
    if isinstance(params, MuscleParams):
        _pack_muscle(params, p)
        return MUSCLE, p
    raise TypeError(f"unsupported parameter set {type(params).__name__}")


def _pack_muscle(params: MuscleParams, p: np.ndarray) -> None:
    from .muscle import isometric_ce_length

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
    p[P_LCE_TD] = isometric_ce_length(params) / params.ce_opt_length
    p[P_MAXSTEP] = MUSCLE_MAX_STEP


@nb.njit(cache=True, error_model="numpy")
def muscle_leg_force(p, r, l_ce):
    """Axial force (N) of the muscle leg at leg length r and CE length l_ce (m): the SE force
    (eq. 8) through the lever arm d at the knee (eq. 7), as an axial force by eq. (6)."""
    s = p[P_S]
    lever = knee_lever(r, s)
    if lever <= 0.0:
        return 0.0
    l_mtc = mtc_length(knee_angle(r, s), p[P_LREF], p[P_D], p[P_PSIREF])
    return p[P_D] * p[P_FMAX] * se_force(l_mtc - l_ce, p[P_LSLACK], p[P_EPSREF]) / lever


@nb.njit(cache=True, error_model="numpy")
def axial_force(model, p, r, l_ce):
    """Compressive leg force (N) at leg length r (m) [and CE length l_ce (m)]; 0 in extension."""
    if model == SLIP:
        return spring_force(r, p[P_R0], p[P_K], p[P_NU])
    if model == SEGMENTED:
        return segmented_force(r, p[P_S], p[P_C], p[P_PSI0])
    return muscle_leg_force(p, r, l_ce)


@nb.njit(cache=True, error_model="numpy")
def stance_force(model, p, r, l_ce):
    """The leg force (N) an integrator applies in stance: :func:`axial_force` with the
    passive laws continued smoothly past rest length (a smooth right-hand side for steps
    that straddle lift-off, which is located exactly by :func:`liftoff_event`)."""
    if model == SLIP:
        return spring_force_continued(r, p[P_R0], p[P_K], p[P_NU])
    if model == SEGMENTED:
        return segmented_force_continued(r, p[P_S], p[P_C], p[P_PSI0])
    return muscle_leg_force(p, r, l_ce)


@nb.njit(cache=True, error_model="numpy")
def liftoff_event(model, p, r, l_ce):
    """Lift-off event function of leg length r (m) [and CE length l_ce (m)], shared by both
    engines: positive while the leg is loaded, zero when its force vanishes.

    Passive legs: the compression 1 - r/r0 (unloaded at rest length). Muscle leg: the SE
    strain (the MTC force vanishes when it goes slack), or the knee reaching its locked,
    straight angle KNEE_LOCK_ANGLE, whichever comes first.
    """
    if model != MUSCLE:
        return 1.0 - r / p[P_R0]
    psi = knee_angle(r, p[P_S])
    l_mtc = mtc_length(psi, p[P_LREF], p[P_D], p[P_PSIREF])
    eps = (l_mtc - l_ce - p[P_LSLACK]) / p[P_LSLACK]
    lock = KNEE_LOCK_ANGLE - psi
    return eps if eps < lock else lock
