"""The spring-mass leg (SLIP): a massless spring of rest length r0, F = k r0 (1 - r/r0)^nu
(the paper's eqs. 3-4; nu = 1 is the linear spring of eq. 3).

Everything about it is here: its parameters, packed vector, compiled force law and lift-off
event, its energy, its MJCF file and engine settings. It conserves energy, so its touchdown
map is 1-D.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .._inner import shared
from ..laws.legs import spring_energy, spring_force, spring_force_continued
from ..params import ModelParams, parameter, positive
from ..reference.layout import Y_RHO
from ..slots import P_LEG, P_R0
from .base import Leg, engine_leg, pack_common, reference_leg
from .memoryless import MEMORYLESS, compression_liftoff, no_report, no_states


@dataclass(frozen=True)
class SlipParams(ModelParams):
    """Spring-mass model (SLIP): f_leg = (1 - rho)^nu, eqs. (3)-(4)."""

    model: ClassVar[str] = "slip"

    leg_length: float = parameter(1.0, "m", "rest (= touchdown) leg length r0",
                                  "Seyfarth, Geyer, Blickhan & Lipfert 2002 (J Biomech 35:649)")
    stiffness: float = parameter(20000.0, "N/m", "leg stiffness k", "Seyfarth et al. 2002")
    exponent: float = parameter(1.0, "1", "exponent nu of f = (1 - rho)^nu, eq. (4); 1 is eq. (3)",
                                "paper eq. (3); nu != 1 is the paper's uninvestigated extension")

    def _validate(self) -> None:
        positive(self, "leg_length", "stiffness", "exponent")

    @property
    def touchdown_length(self) -> float:
        return self.leg_length

    def reference_force(self) -> float:
        return self.stiffness * self.leg_length


#: packed slots: stiffness k (N/m), exponent nu
P_K, P_NU = P_LEG, P_LEG + 1
N_PACKED = P_LEG + 2


def pack(params: SlipParams) -> np.ndarray:
    p = pack_common(params, N_PACKED)
    p[P_K] = params.stiffness
    p[P_NU] = params.exponent
    return p


@shared(cache=True, error_model="numpy")
def stance_force(p, r):
    """The leg force (N) at length r, continued smoothly into tension (the integrators
    locate lift-off exactly, and no state beyond it is accepted)."""
    return spring_force_continued(r, p[P_R0], p[P_K], p[P_NU])


@shared(cache=True, error_model="numpy")
def rhs(p, vs, md, t, y, dy, line):
    return stance_force(p, y[Y_RHO] * p[P_R0])


@shared(cache=True, error_model="numpy")
def liftoff(p, y):
    """Lift-off: the spring back at its rest length (unloaded)."""
    return 1.0 - y[Y_RHO]


def energy(params: SlipParams, r: float) -> float:
    """Elastic energy (J) stored at leg length r (m)."""
    return float(spring_energy(r, params.leg_length, params.stiffness, params.exponent))


def force(params, r: float, state: float = 0.0, rdot: float = 0.0) -> float:
    """The compressive leg force (N) at leg length r (m); 0 in extension."""
    return float(spring_force(r, params.leg_length, params.stiffness, params.exponent))


@shared(cache=True, error_model="numpy")
def rough(p):
    """(1 - rho)^nu is not smooth at rest length unless nu = 1 (its continuation into
    tension, sign(c) |c|^nu, has an infinite or jumping derivative there)."""
    return p[P_NU] != 1.0


REFERENCE = reference_leg("slip", n_states=4, touchdown=no_states, rhs=rhs, liftoff=liftoff,
                          report=no_report, memory=MEMORYLESS, rough=rough)


#: a SLIP leg with a non-integer exponent nu (eq. 4): f = (1 - rho)^nu is not smooth where
#: the leg reaches its rest length (a derivative of order ceil(nu) is infinite at touchdown
#: and at lift-off), and the engine's fixed RK4 steps lose their order there (one stride at
#: nu = 0.5 gained 2.6e-5 in v). Steps are graded towards both ends: at most GRADE x the
#: time to the nearer one (since touchdown; to the lift-off predicted from the leg's
#: lengthening rate), at least GRADE_MIN s (which lets the last step cross lift-off,
#: re-taken at its root)
GRADE = 0.05
GRADE_MIN = 1e-9


@shared(cache=True, error_model="numpy")
def engine_force(p, r, rdot, s):
    return spring_force_continued(r, p[P_R0], p[P_K], p[P_NU])


@shared(cache=True, error_model="numpy")
def place(p, r, phi):
    """The MJCF's joints: the leg angle and the slider's length."""
    return phi, r


@shared(cache=True, error_model="numpy")
def graded_step(p, r, rdot, t, s, theta):
    """Step bound of a leg whose force law is not smooth at rest length (GRADE)."""
    nu = p[P_NU]
    if nu == math.floor(nu):
        return 1e300
    tau = t  # time since touchdown (the stride's clock starts there)
    if rdot > 0.0:
        tau = min(tau, (p[P_R0] - r) / rdot)
    return max(GRADE * tau, GRADE_MIN)


ENGINE = engine_leg("slip", force=engine_force, place=place, liftoff=compression_liftoff,
                    step=graded_step)


def setup_spec(spec, params: SlipParams) -> None:
    """The MJCF file's geometry and spring from the parameters (a mujoco.MjSpec)."""
    r0 = params.leg_length
    spec.body("leg_upper").pos = [0.0, 0.0, r0]
    spec.joint("leg_length").ref = r0
    spec.joint("leg_length").springref = r0
    spec.joint("leg_length").stiffness = [params.stiffness, 0.0, 0.0]


#: its stable orbit at the defaults (the reference's fixed point; checked by the tests)
GAIT = (5.0, 22.0, 6.686809383138362)

LEG = Leg(
    name="slip", gait=GAIT, params=SlipParams, summary="spring-mass model (SLIP), eqs. (3)-(4)",
    pack=pack, reference=REFERENCE, engine=ENGINE, mjcf="slip/slip.xml",
    setup_spec=setup_spec,
    engine_settings={"stance_step": 1e-3, "flight_step": 0.05},
    conservative=True, energy=energy, force=force, reference_rtol=1e-10, label="spring-mass model",
    colour="C0", visual="visual_slip.xml", joints=("leg_angle", "leg_length"))
