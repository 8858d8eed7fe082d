"""The packed parameter vector's shared slots: every leg's vector starts with these, its
own parameters follow from ``P_LEG`` on (each leg module names its own slots)."""

from __future__ import annotations

#: touchdown leg length r0 (m), body mass (kg), gravity (m/s^2), and the height (m) of the
#: ground at the next touchdown above the ground of the last one: 0 on level ground; the
#: robustness study sets it for the stride that meets a step or an obstacle
P_R0, P_MASS, P_G, P_GROUND = 0, 1, 2, 3
#: a leg's first own slot
P_LEG = 4
#: the longest packed vector a leg may have (the engine's userdata reserves this much)
MAX_PARAMS = 64
