"""What every figure shares: the house style, outcome colours, grid cells, data loading.

Figures are drawn with matplotlib's object API (``matplotlib.figure.Figure``) and saved by
its Agg canvas: no pyplot, so no backend is selected and nothing global changes on import.
"""

from __future__ import annotations

import glob
import os
from collections.abc import Sequence

import numpy as np

from .. import legs
from ..analysis.metrics import accelerated, near_orbit, outcome_names, periodic
from ..errors import InputError


def model_title(model: str) -> str:
    """A leg's figure label (its Leg.label); a dataset of a leg not registered here keeps
    its name."""
    try:
        return legs.get(model).label
    except InputError:
        return model


def model_order(names) -> list[str]:
    """``names`` in the registry's order (the paper's legs first), unknown ones last."""
    known = legs.names()
    return sorted(set(names), key=lambda m: (known.index(m) if m in known else len(known), m))
#: fill of grid points without a stable period-1 orbit, by outcome name
OUTCOME_STYLE = {
    "STUMBLED": ("#4d4d4d", "stumbled (mass hit the ground)"),
    "BACKDROPPED": ("#a6a6a6", "backdropped (stopped / moved back)"),
    "RUNNING": ("#e6c88c", "ran the full time, no period-1 orbit"),
    "NUMERICAL": ("#d62728", "numerical failure"),
}
#: matplotlib settings of every figure (applied in a context, never globally)
STYLE = {"font.size": 9, "axes.titlesize": 9, "axes.labelsize": 9, "legend.fontsize": 7.5,
         "figure.dpi": 100, "savefig.dpi": 200, "savefig.bbox": "tight"}


def new_figure(**kw):
    """A Figure with an Agg canvas (no pyplot)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(**kw)
    FigureCanvasAgg(fig)
    return fig


def data_files(paths: Sequence[str]) -> list[str]:
    """The files named, with a directory expanded to its ``*.nc`` files."""
    out: list[str] = []
    for p in paths:
        out.extend(sorted(glob.glob(os.path.join(p, "*.nc"))) if os.path.isdir(p) else [p])
    for p in out:
        if not os.path.isfile(p):
            raise InputError(f"no such data file: {p}")
    return out


def open_all(paths: Sequence[str]) -> list:
    from ..sweep.dataset import load

    return [load(p) for p in data_files(paths)]


def edges(x: np.ndarray) -> np.ndarray:
    """Cell edges around grid values (pcolormesh, shading='flat')."""
    x = np.asarray(x, dtype=float)
    if len(x) == 1:
        return np.array([x[0] - 0.5, x[0] + 0.5])
    mid = 0.5 * (x[1:] + x[:-1])
    return np.concatenate([[2 * x[0] - mid[0]], mid, [2 * x[-1] - mid[-1]]])


def outcome_layer(ax, ds) -> list:
    """Grey-coded outcomes of the points without a stable orbit; returns legend handles."""
    from matplotlib.colors import BoundaryNorm, ListedColormap
    from matplotlib.patches import Patch

    names = outcome_names(ds)
    order = list(OUTCOME_STYLE)
    codes = ds["outcome"].values.T  # (phi0, v0)
    cat = np.full(codes.shape, np.nan)
    present = []
    for j, name in enumerate(order):
        sel = np.isin(codes, [k for k, v in names.items() if v == name])
        if sel.any():
            cat[sel] = j
            present.append(name)
    cmap = ListedColormap([OUTCOME_STYLE[n][0] for n in order])
    ax.pcolormesh(edges(ds.v0.values), edges(ds.phi0_deg.values), np.ma.masked_invalid(cat),
                  cmap=cmap, norm=BoundaryNorm(np.arange(len(order) + 1) - 0.5, len(order)),
                  shading="flat", rasterized=True)
    return [Patch(facecolor=OUTCOME_STYLE[n][0], edgecolor="0.3", lw=0.4,
                  label=OUTCOME_STYLE[n][1]) for n in present]


def value_layer(ax, ds, var: str, cmap: str, vmin: float, vmax: float):
    """``var`` at the stable grid points (the paper's Fig. 5 values)."""
    z = np.where(periodic(ds).T, ds[var].values.T, np.nan)
    return ax.pcolormesh(edges(ds.v0.values), edges(ds.phi0_deg.values), np.ma.masked_invalid(z),
                         cmap=cmap, vmin=vmin, vmax=vmax, shading="flat", rasterized=True)


#: the last-touchdown variable of each Fig. 5 value
LAST = {"v_td": "v_last", "delta_td_deg": "delta_last_deg"}


def near_orbit_layer(ax, ds, var: str, cmap: str, vmin: float, vmax: float) -> list:
    """The last touchdown value of the runs that survived the time span next to a periodic
    orbit (paper Fig. 5(f)), in the colours of the stable values, each cell marked with a
    hollow circle; and a triangle on the stable cells whose slow start was accelerated.
    Returns legend handles."""
    from matplotlib.lines import Line2D

    handles = []
    near = near_orbit(ds)
    v0, phi = np.meshgrid(ds.v0.values, ds.phi0_deg.values, indexing="ij")
    if near.any():
        z = np.where(near.T, ds[LAST[var]].values.T, np.nan)
        ax.pcolormesh(edges(ds.v0.values), edges(ds.phi0_deg.values), np.ma.masked_invalid(z),
                      cmap=cmap, vmin=vmin, vmax=vmax, shading="flat", rasterized=True)
        ax.plot(v0[near], phi[near], "o", ms=2.2, mfc="none", mec="w", mew=0.5)
        handles.append(Line2D([], [], ls="", marker="o", ms=4, mfc="0.6", mec="k", mew=0.6,
                              label="next to a periodic orbit after the time span: its last "
                                    "touchdown"))
    acc = accelerated(ds)
    if acc.any():
        ax.plot(v0[acc], phi[acc], "^", ms=2.2, mfc="k", mec="w", mew=0.3)
        handles.append(Line2D([], [], ls="", marker="^", ms=4, mfc="k", mec="w",
                              label="stable: a slow start accelerated to its orbit"))
    return handles
