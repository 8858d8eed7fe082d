"""The MuJoCo engine: the three legs as MuJoCo models with the same return map.

* :mod:`.callback` -- the compiled control callback and its restoring context manager;
* :mod:`.map` -- model building, stepping, :class:`MujocoMap`.
"""

from .map import DEFAULT_TIMESTEP, LEG_BODY_MASS, MujocoMap, Trajectory, build_model

__all__ = ["DEFAULT_TIMESTEP", "LEG_BODY_MASS", "MujocoMap", "Trajectory", "build_model"]
