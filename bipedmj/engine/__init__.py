"""The MuJoCo engine: the three legs as MuJoCo models with the same return map.

* :mod:`.ffi` -- libmujoco from compiled code (function pointers, struct offsets);
* :mod:`.layout` -- the userdata block and the kernel's arrays;
* :mod:`.callback` -- the process-global mjcb_control and mjcb_act_dyn, calling the leg's own;
* :mod:`.model` -- the packaged MJCF files compiled as the paper's model;
* :mod:`.kernel` -- the compiled stride: RK4, events re-taken at their root;
* :mod:`.kernels` -- the stride and callbacks specialised on one leg's engine record;
* :mod:`.map` -- :class:`MujocoMap`, the ReturnMap of this engine.
"""

from .map import DEFAULT_SETTINGS, MujocoMap, Settings
from .model import Box, build_model

__all__ = ["DEFAULT_SETTINGS", "Box", "MujocoMap", "Settings", "build_model"]
