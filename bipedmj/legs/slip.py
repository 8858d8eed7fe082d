"""The spring-mass leg (SLIP): a massless spring of rest length r0, F = k r0 (1 - r/r0)^nu
(the paper's eqs. 3-4; nu = 1 is the linear spring of eq. 3).

Everything about it is here: its parameters, packed vector, compiled force law and lift-off
event, its energy, its MJCF file and engine settings. It conserves energy, so its touchdown
map is 1-D.
"""

from __future__ import annotations

import numba as nb
import numpy as np

from ..laws.legs import spring_energy, spring_force, spring_force_continued
from ..params import SlipParams
from ..reference.layout import Y_RHO
from .base import Leg, pack_common, reference_leg
from ..slots import P_LEG, P_R0
from .memoryless import MEMORYLESS, no_report, no_states

#: packed slots: stiffness k (N/m), exponent nu
P_K, P_NU = P_LEG, P_LEG + 1
N_PACKED = P_LEG + 2


def pack(params: SlipParams) -> np.ndarray:
    p = pack_common(params, N_PACKED)
    p[P_K] = params.stiffness
    p[P_NU] = params.exponent
    return p


@nb.njit(cache=True, error_model="numpy")
def stance_force(p, r):
    """The leg force (N) at length r, continued smoothly into tension (the integrators
    locate lift-off exactly, and no state beyond it is accepted)."""
    return spring_force_continued(r, p[P_R0], p[P_K], p[P_NU])


@nb.njit(cache=True, error_model="numpy")
def rhs(p, vs, md, t, y, dy, line):
    return stance_force(p, y[Y_RHO] * p[P_R0])


@nb.njit(cache=True, error_model="numpy")
def liftoff(p, y):
    """Lift-off: the spring back at its rest length (unloaded)."""
    return 1.0 - y[Y_RHO]


def energy(params: SlipParams, r: float) -> float:
    """Elastic energy (J) stored at leg length r (m)."""
    return float(spring_energy(r, params.leg_length, params.stiffness, params.exponent))


def force(params, r: float, state: float = 0.0) -> float:
    """The compressive leg force (N) at leg length r (m); 0 in extension."""
    return float(spring_force(r, params.leg_length, params.stiffness, params.exponent))


REFERENCE = reference_leg("slip", n_states=4, touchdown=no_states, rhs=rhs, liftoff=liftoff,
                          report=no_report, memory=MEMORYLESS)


def setup_spec(spec, params: SlipParams) -> None:
    """The MJCF file's geometry and spring from the parameters (a mujoco.MjSpec)."""
    r0 = params.leg_length
    spec.body("leg_upper").pos = [0.0, 0.0, r0]
    spec.joint("leg_length").ref = r0
    spec.joint("leg_length").springref = r0
    spec.joint("leg_length").stiffness = [params.stiffness, 0.0, 0.0]


LEG = Leg(
    name="slip", params=SlipParams, summary="spring-mass model (SLIP), eqs. (3)-(4)",
    pack=pack, reference=REFERENCE, engine=None, mjcf="slip.xml", setup_spec=setup_spec,
    engine_settings={"stance_step": 1e-3, "flight_step": 0.05},
    conservative=True, energy=energy, force=force, reference_rtol=1e-10, label="spring-mass model",
    colour="C0", visual="visual_slip.xml", joints=("leg_angle", "leg_length"))
