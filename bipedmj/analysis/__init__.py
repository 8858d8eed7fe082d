"""Numerics on top of any engine's return map.

* :mod:`.iterate` -- forward simulation (simulate, simulate_map);
* :mod:`.fixed_points` -- fixed points and Floquet multipliers;
* :mod:`.metrics` -- measures of saved sweeps (stable area, bands, multipliers).
"""
