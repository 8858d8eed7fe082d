"""The engines' names: the one list every module takes them from.

``maps.make_map`` is the one place that builds each engine's map; everything else (the
command line's choices, the reproduction's engine pairs, the figures comparing engines)
reads the names here. A module of its own so that the command line can list them without
importing an engine.
"""

from __future__ import annotations

#: the compiled reference ODE, and the MuJoCo engine
ENGINES = ("reference", "mujoco")
REFERENCE, MUJOCO = ENGINES
