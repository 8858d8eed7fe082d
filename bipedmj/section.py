"""The touchdown Poincare section: what every engine's return map takes and gives back.

Section: the instant the foot touches the ground (the mass at height r0 cos(phi0), descending).
The state there is the touchdown velocity: speed ``v`` (m/s) and direction ``delta`` (rad,
below the horizontal). An engine provides the return map P(v, delta) -> one :class:`Stride`
through the :class:`ReturnMap` protocol; forward iteration, fixed points and multipliers
(:mod:`bipedmj.analysis`) are ordinary numerics on top of it, the same for every engine.

Every stride and every simulation ends in a classified :class:`Outcome` with a
:class:`Reason`; the integer codes below are the single definition that the compiled kernels
use as well (numba reads them as constants).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from .params import ModelParams

# Outcome codes (compiled kernels return these integers; Outcome below names them)
OK, PERIODIC, RUNNING, STUMBLED, BACKDROPPED, NUMERICAL = range(6)

# Reason codes: why a stride or a run ended the way it did
(R_NONE, R_GROUND, R_COLLAPSE, R_NO_APEX, R_ZERO_STRIDE, R_MOVED_BACK, R_BACKWARD_TOUCHDOWN,
 R_BACKWARD_LIFTOFF, R_STEP_UNDERFLOW, R_STEP_LIMIT, R_STRIDE_CAP, R_CONVERGED, R_CYCLE,
 R_TIME_SPAN, R_STRIDE_COUNT, R_NONFINITE) = range(16)


class Outcome(enum.IntEnum):
    """Classified result of a stride or a simulation (never an exception)."""

    OK = OK                    #: a regular stride (single-stride results only)
    PERIODIC = PERIODIC        #: converged to a period-1 orbit within the tolerance
    RUNNING = RUNNING          #: survived the time span without converging (or period-k)
    STUMBLED = STUMBLED        #: the mass reached the ground or the leg can't be placed
    BACKDROPPED = BACKDROPPED  #: the mass stopped or moved backwards
    NUMERICAL = NUMERICAL      #: the integrator gave up (step-size underflow, step limit)


class Reason(enum.IntEnum):
    """Why a stride or a simulation ended as it did (recorded with every outcome)."""

    NONE = R_NONE                              #: a regular stride
    GROUND = R_GROUND                          #: STUMBLED: the mass reached the ground in stance
    COLLAPSE = R_COLLAPSE                      #: STUMBLED: stance longer than MAX_STANCE_TIME
    NO_APEX = R_NO_APEX                        #: STUMBLED: flight stays below touchdown height
    ZERO_STRIDE = R_ZERO_STRIDE                #: STUMBLED: a contact that never loads the leg
    MOVED_BACK = R_MOVED_BACK                  #: BACKDROPPED: the leg rotated backwards in stance
    BACKWARD_TOUCHDOWN = R_BACKWARD_TOUCHDOWN  #: BACKDROPPED: touchdown velocity points back
    BACKWARD_LIFTOFF = R_BACKWARD_LIFTOFF      #: BACKDROPPED: lift-off velocity points back
    STEP_UNDERFLOW = R_STEP_UNDERFLOW          #: NUMERICAL: the step size fell below 1e-14 t
    STEP_LIMIT = R_STEP_LIMIT                  #: NUMERICAL: too many integrator steps in stance
    STRIDE_CAP = R_STRIDE_CAP                  #: NUMERICAL: strides too short for the stride cap
    CONVERGED = R_CONVERGED                    #: PERIODIC: successive touchdowns agree
    CYCLE = R_CYCLE                            #: RUNNING: a period-k cycle was detected
    TIME_SPAN = R_TIME_SPAN                    #: RUNNING: the time span was reached
    STRIDE_COUNT = R_STRIDE_COUNT              #: RUNNING: the requested strides were run
    NONFINITE = R_NONFINITE                    #: NUMERICAL: the state became non-finite


#: outcome name by code, the table every dataset stores in its attributes
OUTCOME_NAMES: dict[int, str] = {int(o): o.name for o in Outcome}
REASON_NAMES: dict[int, str] = {int(r): r.name for r in Reason}

def touchdown_velocity(v: float, delta: float) -> tuple[float, float]:
    """(horizontal, vertical) velocity of the touchdown state (v, delta), vertical up; NaN
    for a non-finite delta (math.cos would raise), which the strides classify NONFINITE."""
    if not math.isfinite(delta):
        return math.nan, math.nan
    return v * math.cos(delta), -v * math.sin(delta)


#: stance longer than this (s) is a collapse: the leg holds the mass and never lifts off
MAX_STANCE_TIME = 5.0


@dataclass(frozen=True)
class LiftoffState:
    """Dimensionless polar state at lift-off (units r0, r0/v_s) about the foot."""

    rho: float
    phi: float
    drho: float
    dphi: float


@dataclass(frozen=True)
class Stride:
    """One touchdown-to-touchdown stride."""

    outcome: Outcome
    v: float                 #: next touchdown speed (m/s), nan on failure
    delta: float             #: next touchdown direction below horizontal (rad), nan on failure
    t_stance: float          #: stance duration (s)
    t_flight: float          #: flight duration (s)
    liftoff: LiftoffState | None
    touchdown_drho: float    #: rho' at the touchdown this stride started from
    touchdown_dphi: float    #: phi' at that touchdown
    peak_force: float        #: largest leg force in stance (N)
    min_leg_length: float    #: shortest leg in stance (m)
    apex_height: float       #: flight apex height of the mass above the ground (m)
    reason: Reason = Reason.NONE  #: why a failed stride failed
    #: height (m) of the ground the stride's closing touchdown stands on, above the ground it
    #: started from: the terrain as the engine met it (a step's top, a face's foot); nan if
    #: it never touched down
    ground: float = 0.0


class ReturnMap(Protocol):
    """What an engine provides: P(v, delta) at a fixed leg angle.

    ``step`` returns the whole :class:`Stride`; calling the map is the fast path of root
    searches, ``(outcome code, v', delta')`` with NaNs on failure. An engine with a compiled
    forward iteration may also offer ``iterate(v0, delta0, *, time, strides, tol,
    max_period) -> SimulationResult`` (see bipedmj.analysis.iterate).
    """

    params: ModelParams
    phi0: float
    engine: str

    def step(self, v: float, delta: float) -> Stride: ...

    def __call__(self, v: float, delta: float) -> tuple[int, float, float]: ...


@dataclass(frozen=True)
class SimulationResult:
    """Forward iteration of a return map from one touchdown state."""

    model: str
    engine: str
    outcome: Outcome
    strides: int
    time: float                           #: simulated time (s)
    touchdowns: np.ndarray = field(repr=False)  #: rows (t [s], v [m/s], delta [rad])
    period: int                           #: 1 for PERIODIC, k for a detected period-k cycle, else 0
    reason: Reason = Reason.NONE          #: why the run ended (a failure's cause, CONVERGED, ...)
    #: one row per attempted stride, the failing one included: (t_touchdown [s], t_liftoff
    #: [s], nan if none, stance time [s], flight time [s], nan if none, outcome code)
    events: np.ndarray | None = field(default=None, repr=False)

    @property
    def steady(self) -> tuple[float, float] | None:
        """(v, delta) of the converged period-1 orbit, None otherwise."""
        if self.outcome is not Outcome.PERIODIC:
            return None
        return float(self.touchdowns[-1, 1]), float(self.touchdowns[-1, 2])
