"""The passive two-segment leg: thigh and shank of length s joined by a linear knee torsion
spring, F = c (psi0 - psi) / (s cos(psi/2)) (the paper's eqs. 5-6).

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
from ..laws.legs import knee_angle, segmented_energy, segmented_force, segmented_force_continued
from ..params import ModelParams, angle_in, parameter, positive
from ..reference.layout import Y_RHO
from ..slots import P_LEG, P_R0
from .base import Leg, engine_leg, pack_common, reference_leg
from .memoryless import MEMORYLESS, compression_liftoff, no_report, no_states


@dataclass(frozen=True)
class SegmentedParams(ModelParams):
    """Passive two-segment leg with a linear knee torsion spring, eqs. (5)-(6)."""

    model: ClassVar[str] = "segmented"

    segment_length: float = parameter(0.5, "m", "length s of thigh and of shank",
                                      "Geyer et al. 2003; Rummel & Seyfarth 2008")
    knee_rest_angle: float = parameter(math.radians(170.0), "rad",
                                       "torque-free knee angle psi0, also the touchdown knee angle",
                                       "vibly/nslip re-implementation of Rummel & Seyfarth 2008", deg=True)
    knee_stiffness: float = parameter(705.0, "N m/rad", "knee torsion-spring stiffness c",
                                      "vibly/nslip re-implementation of Rummel & Seyfarth 2008")

    def _validate(self) -> None:
        positive(self, "segment_length", "knee_stiffness")
        angle_in(self, "knee_rest_angle", 0.0, math.pi)

    @property
    def touchdown_length(self) -> float:
        return 2.0 * self.segment_length * math.sin(0.5 * self.knee_rest_angle)

    def reference_force(self) -> float:
        # torque per radian over the segment length: the force scale of eq. (6)
        return self.knee_stiffness / self.segment_length


#: packed slots: segment length s (m), knee stiffness c (N m/rad), rest angle psi0 (rad)
P_S, P_C, P_PSI0 = P_LEG, P_LEG + 1, P_LEG + 2
N_PACKED = P_LEG + 3


def pack(params: SegmentedParams) -> np.ndarray:
    p = pack_common(params, N_PACKED)
    p[P_S] = params.segment_length
    p[P_C] = params.knee_stiffness
    p[P_PSI0] = params.knee_rest_angle
    return p


@shared(cache=True, error_model="numpy")
def stance_force(p, r):
    """The leg force (N) at length r, eq. (6) continued smoothly past the rest angle."""
    return segmented_force_continued(r, p[P_S], p[P_C], p[P_PSI0])


@shared(cache=True, error_model="numpy")
def rhs(p, vs, md, t, y, dy, line):
    return stance_force(p, y[Y_RHO] * p[P_R0])


@shared(cache=True, error_model="numpy")
def liftoff(p, y):
    """Lift-off: the knee back at its rest angle, the leg at its touchdown length."""
    return 1.0 - y[Y_RHO]


def energy(params: SegmentedParams, r: float) -> float:
    """Energy (J) in the knee spring at leg length r (m)."""
    return float(segmented_energy(r, params.segment_length, params.knee_stiffness,
                                  params.knee_rest_angle))


def force(params, r: float, state: float = 0.0, rdot: float = 0.0) -> float:
    """The compressive leg force (N) at leg length r (m); 0 in extension."""
    return float(segmented_force(r, params.segment_length, params.knee_stiffness, params.knee_rest_angle))


REFERENCE = reference_leg("segmented", n_states=4, touchdown=no_states, rhs=rhs, liftoff=liftoff,
                          report=no_report, memory=MEMORYLESS)


@shared(cache=True, error_model="numpy")
def engine_force(p, r, rdot, s):
    return stance_force(p, r)


@shared(cache=True, error_model="numpy")
def place(p, r, phi):
    """The MJCF's joints: the shank's angle and the knee angle of a leg of length r."""
    psi = knee_angle(r, p[P_S])
    return phi - 0.5 * (math.pi - psi), psi


ENGINE = engine_leg("segmented", force=engine_force, place=place, liftoff=compression_liftoff)


def setup_spec(spec, params: SegmentedParams) -> None:
    """The MJCF file's geometry from the parameters (a mujoco.MjSpec): segments of length s,
    the knee spring at rest at the touchdown angle."""
    set_segments(spec, params.segment_length, params.knee_rest_angle)


def set_segments(spec, s: float, knee_angle: float) -> None:
    """Segments of length s (m) and the knee at rest at ``knee_angle`` (rad) in a
    two-segment MJCF (models/segmented/segmented.xml, models/muscle/muscle.xml)."""
    spec.body("thigh").pos = [0.0, 0.0, s]
    spec.site("hip").pos = [0.0, 0.0, s]
    for g in ("shank_geom", "thigh_geom"):
        spec.geom(g).fromto = [0.0, 0.0, 0.0, 0.0, 0.0, s]
    spec.joint("knee").springref = knee_angle


#: its stable orbit at the defaults (the reference's fixed point; checked by the tests)
GAIT = (5.0, 22.0, 16.818593458031433)

LEG = Leg(
    name="segmented", gait=GAIT, params=SegmentedParams,
    summary="passive two-segment leg with a knee torsion spring, eqs. (5)-(6)",
    pack=pack, reference=REFERENCE, engine=ENGINE, mjcf="segmented/segmented.xml",
    setup_spec=setup_spec,
    engine_settings={"stance_step": 2e-3, "flight_step": 0.05, "theta": 0.005},
    conservative=True, energy=energy, force=force, reference_rtol=1e-10, label="passive two-segment leg",
    colour="C1", visual="visual_segmented.xml", joints=("shank_angle", "knee"))
