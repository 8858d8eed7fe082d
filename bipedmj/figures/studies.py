"""Figures of the reproduction's extra studies: knee-stiffness sensitivity and body mass."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from ..analysis.metrics import stable_area, stable_area_per_mass
from ..errors import InputError
from .common import MODEL_TITLES, new_figure, open_all

if TYPE_CHECKING:
    from matplotlib.figure import Figure


def sensitivity(out: str, data: Sequence[str]) -> Figure:
    """Stable-area ratio segmented/SLIP against knee stiffness (one SLIP sweep on the same grid)."""
    sets = open_all(data)
    slip = [s for s in sets if s.attrs["model"] == "slip"]
    seg = [s for s in sets if s.attrs["model"] == "segmented"]
    if not slip or not seg:
        raise InputError("the sensitivity figure needs one slip sweep and segmented sweeps "
                         "(--data)")
    a0 = stable_area(slip[0])
    rows = sorted((float(s.attrs["param_knee_stiffness"]),
                   float(s.attrs["param_knee_rest_angle_deg"]), stable_area(s)) for s in seg)
    fig = new_figure(figsize=(4.4, 3.0), layout="constrained")
    ax = fig.subplots()
    for psi in sorted({r[1] for r in rows}):
        xs = [r[0] for r in rows if r[1] == psi]
        ys = [r[2] / a0 if a0 > 0 else np.nan for r in rows if r[1] == psi]
        ax.plot(xs, ys, "o-", label=rf"$\psi_0$ = {psi:g}°")
    ax.axhline(2.0, color="k", ls="--", lw=0.8, label="paper: at least 2")
    ax.axhline(1.0, color="0.5", ls=":", lw=0.8)
    ax.set(xlabel="knee stiffness $c$ (N m/rad)", ylabel="stable area: segmented / spring-mass",
           title="Stable-area enlargement vs knee stiffness")
    ax.legend()
    ax.grid(alpha=0.3)
    fig.savefig(out)
    return fig


def mass(out: str, data: Sequence[str]) -> Figure:
    """Stable area against body mass, from sweeps with a mass dimension."""
    sets = [s for s in open_all(data) if "mass" in s.dims]
    if not sets:
        raise InputError("the mass figure needs sweeps with --mass (--data)")
    fig = new_figure(figsize=(4.4, 3.0), layout="constrained")
    ax = fig.subplots()
    for ds in sets:
        ax.plot(ds.mass.values, stable_area_per_mass(ds), "o-",
                label=MODEL_TITLES.get(ds.attrs["model"]))
    ax.set(xlabel="body mass m (kg)", ylabel=r"stable area (m/s $\times$ deg)",
           title="Stable area against body mass", ylim=(0, None))
    ax.legend()
    ax.grid(alpha=0.3)
    fig.savefig(out)
    return fig
