"""The parameters the muscle tuning searches, with physiological bounds and their reasons."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..legs.muscle import MuscleParams


@dataclass(frozen=True)
class Bound:
    name: str
    lo: float
    hi: float
    unit: str
    reason: str


#: the searched parameters (MuscleParams fields) and their bounds
SPACE: tuple[Bound, ...] = (
    Bound("stim0", 0.01, 0.6, "1",
          "pre-stimulation: from Geyer et al.'s hopping set (0.01) up to a muscle more than "
          "half activated before it is loaded"),
    Bound("feedback_gain", 0.0, 3.0, "1",
          "reflex gain a = G F_max: no feedback up to above Geyer et al.'s largest (2.94)"),
    Bound("activation_time", 0.005, 0.04, "s",
          "activation time constant T: 5-40 ms spans fast and slow human muscle (Geyer: 10 ms)"),
    Bound("delay", 0.005, 0.03, "s",
          "reflex delay: 5-30 ms spans monosynaptic stretch-reflex latencies of the leg "
          "(Geyer: 15 ms)"),
    Bound("ce_touchdown_length", 0.8, 1.2, "l_opt",
          "the CE's operating point at touchdown: on the plateau of f_l (f_l >= 0.83), the "
          "paper's \"primarily the force-strain-rate nonlinearity\""),
)
NAMES = tuple(b.name for b in SPACE)


def bounds() -> list[tuple[float, float]]:
    return [(b.lo, b.hi) for b in SPACE]


def params_of(x, base: MuscleParams) -> MuscleParams:
    """The candidate x (values in SPACE order) on top of ``base``; psi_ref derived."""
    values = {b.name: float(v) for b, v in zip(SPACE, x)}
    return base.with_values(knee_ref_angle=float("nan"), **values)


def vector_of(params: MuscleParams) -> np.ndarray:
    return np.array([getattr(params, b.name) for b in SPACE])


def check_inside(params: MuscleParams) -> None:
    for b in SPACE:
        v = getattr(params, b.name)
        if not b.lo <= v <= b.hi:
            raise InputError(f"{b.name} = {v:g} lies outside the search bounds "
                             f"[{b.lo:g}, {b.hi:g}] {b.unit}")
