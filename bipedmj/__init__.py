"""bipedmj: planar point-mass running models and the stability of their periodic gaits.

Three legs (the spring-mass model, a passive two-segment leg, and a two-segment leg driven by
a Hill-type muscle with delayed positive force feedback) in two independent implementations:
a compiled reference ODE of the paper's equations and a MuJoCo engine.
"""

__version__ = "0.1.0"

from .params import MODELS, MuscleParams, SegmentedParams, SlipParams, params_for  # noqa: E402
from .poincare import (  # noqa: E402
                       FixedPoint,
                       Outcome,
                       ReferenceMap,
                       SimulationResult,
                       Stride,
                       fixed_points,
                       make_map,
                       simulate,
)

__all__ = [
    "MODELS", "SlipParams", "SegmentedParams", "MuscleParams", "params_for",
    "Outcome", "Stride", "FixedPoint", "SimulationResult", "ReferenceMap",
    "make_map", "simulate", "fixed_points", "__version__",
]
