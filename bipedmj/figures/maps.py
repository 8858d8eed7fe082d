"""Maps over the (v0, phi0) plane from sweep files: the paper's Fig. 5 and the multipliers."""

from __future__ import annotations

import os
from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from ..analysis.metrics import accelerated, near_orbit, periodic, single_grid, stable_multiplier
from ..engines import ENGINES
from ..errors import InputError
from .common import (
    LAST,
    data_files,
    edges,
    model_order,
    model_title,
    near_orbit_layer,
    new_figure,
    open_all,
    outcome_layer,
    value_layer,
)

if TYPE_CHECKING:
    from matplotlib.figure import Figure


def one_per_model(paths: Sequence[str]) -> dict:
    """The sweep of each model among the files; two sweeps of one model are refused (name
    the file you mean instead of a folder)."""
    from ..sweep.dataset import load

    found: dict = {}
    names: dict = {}
    for p in data_files(paths):
        ds = load(p)
        m = ds.attrs.get("model")
        if m in found:
            raise InputError(f"two {m} sweeps among --data ({os.path.basename(names[m])}, "
                             f"{os.path.basename(p)}): pass the one to draw as a file")
        found[m], names[m] = ds, p
    return found


def _counts(ds) -> str:
    """The panel's census: stable points, survivors next to an orbit, accelerated starts."""
    n, st, near, acc = ds["outcome"].size, periodic(ds).sum(), near_orbit(ds).sum(), \
        accelerated(ds).sum()
    text = f"{st} of {n} points stable"
    if near:
        text += f", {near} next to an orbit"
    if acc:
        text += f", {acc} slow starts accelerated"
    return text


#: the boundary curves drawn with ``fig5 --boundaries``, by type: (line style, label)
CURVE_STYLE = {"flip": ("-", "flip curve (λ = −1)"), "fold": ("--", "fold curve (λ = +1)")}
#: markers of the muscle branch's located bifurcations
EDGE_MARKERS = {"fold": "o", "flip": "^", "neimark_sacker": "s"}


def _curves(ax, curves, handles) -> None:
    """A conservative leg's flip and fold curves (bipedmj.analysis.curves: two-parameter
    continuation over the panel's window)."""
    for kind, c in curves.items():
        ls, label = CURVE_STYLE[kind]
        handles[label] = ax.plot(c.v(), c.phi0_deg(), ls, color="k", lw=1.0, label=label,
                                 zorder=5)[0]


def _branch(ax, branch, handles) -> None:
    """A 2-D map's branch of orbits in (v, phi0) (continuation2d): stable part solid, the
    rest dotted, its bifurcations marked by type."""
    pts, bifs = branch
    v = np.array([p.v for p in pts])
    phi = np.degrees([p.phi0 for p in pts])
    st = np.array([p.stable for p in pts])
    label = "stable orbits of the branch (continued)"
    handles[label] = ax.plot(np.where(st, v, np.nan), np.where(st, phi, np.nan), "-", color="k",
                             lw=1.6, label=label, zorder=5)[0]
    ax.plot(np.where(~st, v, np.nan), np.where(~st, phi, np.nan), ":", color="k", lw=0.8,
            zorder=5)
    for b in bifs:
        lab = f"{b.type.replace('_', '-')} of the branch"
        handles[lab] = ax.plot(b.v, np.degrees(b.phi0), EDGE_MARKERS[b.type], ms=4, mfc="white",
                               mec="k", mew=0.8, ls="none", label=lab, zorder=6)[0]


def _boundary_layers(ds, model: str):
    """(curves, branch) of fig5 --boundaries: a conservative leg's flip and fold curves, or a
    2-D map's branch (None for the other)."""
    from .. import legs
    from ..analysis.curves import curves_from_sweep

    if legs.get(model).conservative:
        return curves_from_sweep(ds), None
    return None, _muscle_branch(ds)


def _muscle_branch(ds):
    """The branch through the stable orbit a survivor of the sweep ends next to (nearest
    the grid's middle), continued in phi0 over the window's leg angles; None if none."""
    from .. import legs
    from ..analysis.continuation2d import continue_2d
    from ..analysis.metrics import near_orbit

    near = near_orbit(ds) & (ds["orbit_stable"].values == 1) if "orbit_stable" in ds else None
    if near is None or not near.any():
        return None
    idx = np.argwhere(near)
    i, j = idx[len(idx) // 2]
    params = legs.saved_params(ds.attrs)
    phis = ds["phi0_deg"].values
    return continue_2d(params, np.radians(float(phis[j])), float(ds["orbit_v"].values[i, j]),
                       np.radians(float(ds["orbit_delta_deg"].values[i, j])),
                       lo=np.radians(float(phis.min())), hi=np.radians(float(phis.max())))


def fig5(out: str, data: Sequence[str], boundaries: bool = False) -> Figure:
    """The paper's six panels: steady touchdown direction (left) and speed (right); with
    ``boundaries``, the stability boundaries by continuation: a conservative leg's flip and
    fold curves in (v0, phi0), a 2-D map's branch of orbits with its bifurcations."""
    from matplotlib.patches import Patch


    sets = one_per_model(data)
    models = model_order(sets)
    if not models:
        raise InputError("fig5 needs sweep files (--data) of one or more of the slip, "
                         "segmented, muscle models (a row of panels per model found)")
    sets = {m: single_grid(sets[m]) for m in models}

    def stable_values(var):
        return np.concatenate([sets[m][var].values[periodic(sets[m])] for m in models]
                              + [sets[m][LAST[var]].values[near_orbit(sets[m])] for m in models]
                              + [np.array([0.0])])

    dlim = (0.0, max(1.0, float(np.nanmax(stable_values("delta_td_deg")))))
    vlim = (0.0, max(1.0, float(np.nanmax(stable_values("v_td")))))
    n = len(models)
    fig = new_figure(figsize=(7.2, 2.35 * n + 0.6), layout="constrained")
    axes = fig.subplots(n, 2, sharex=True, sharey=True, squeeze=False)
    handles: dict[str, Patch] = {}
    panels = (("delta_td_deg", "viridis", dlim, r"$\bar\delta_{TD}$",
               "steady touchdown direction below horizontal (deg)"),
              ("v_td", "plasma", vlim, r"$\bar v_{TD}$", "steady touchdown speed (m/s)"))
    for i, m in enumerate(models):
        ds = sets[m]
        curves, branch = _boundary_layers(ds, m) if boundaries else (None, None)
        for j, (var, cmap, lim, lab, cbar) in enumerate(panels):
            ax = axes[i, j]
            for h in outcome_layer(ax, ds):
                handles[h.get_label()] = h
            mesh = value_layer(ax, ds, var, cmap, *lim)
            for h in near_orbit_layer(ax, ds, var, cmap, *lim):
                handles[h.get_label()] = h
            if curves is not None:
                _curves(ax, curves, handles)
            if branch is not None:
                _branch(ax, branch, handles)
                ax.set_xlim(float(ds["v0"].min()), float(ds["v0"].max()))  # the branch runs on
            ax.set_title(f"({'abcdef'[2 * i + j]}) {model_title(m)}: {lab}\n"
                         f"{_counts(ds)}", fontsize=8)
            if j == 0:
                ax.set_ylabel(r"leg angle $\varphi_0$ (deg)")
            if i == n - 1:
                ax.set_xlabel(r"initial speed $v_0$ (m/s)")
            if i == 0:
                fig.colorbar(mesh, ax=axes[:, j], location="top", shrink=0.8, aspect=30,
                             pad=0.01).set_label(cbar)
    fig.legend(handles=list(handles.values()), loc="outside lower center", ncol=2, frameon=False,
               title="grey: no stable period-1 orbit (value set to 0 in the paper); markers:")
    fig.savefig(out)
    return fig


def multipliers(out: str, data: Sequence[str]) -> Figure:
    """How stable: the largest Floquet multiplier magnitude of the stable fixed points."""
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    sets = [s for s in open_all(data) if int(s.attrs.get("fixed_points", 0)) and "fp_mult_abs" in s]
    if not sets:
        raise InputError("the multiplier map needs sweeps run with --fixed-points (--data)")
    sets = [single_grid(s) for s in sets]
    n = len(sets)
    fig = new_figure(figsize=(3.5 * n + 0.6, 3.4), layout="constrained")
    axes = fig.subplots(1, n, squeeze=False)  # each panel spans its own grid: no empty band
    mesh = None
    for k, (ax, ds) in enumerate(zip(axes[0], sets)):
        lam = stable_multiplier(ds).T
        nofp = np.isnan(lam)
        ex, ey = edges(ds.v0.values), edges(ds.phi0_deg.values)
        ax.pcolormesh(ex, ey, np.ma.masked_array(np.ones_like(lam), ~nofp),
                      cmap=ListedColormap(["#bfbfbf"]), shading="flat", rasterized=True)
        mesh = ax.pcolormesh(ex, ey, np.ma.masked_invalid(lam), cmap="magma_r", vmin=0.0,
                             vmax=1.0, shading="flat", rasterized=True)
        ax.set(xlim=(ex[0], ex[-1]), ylim=(ey[0], ey[-1]))
        ok = np.isfinite(lam)
        if ok.any():
            census = (f"{int(ok.sum())} of {lam.size} grid points stable;\nmost stable: "
                      rf"max$|\lambda|$ = {np.nanmin(lam):.3f}")
        else:
            census = f"no stable fixed point at\nany of the {lam.size} grid points"
        ax.set_title(f"({'abc'[k]}) {model_title(ds.attrs['model'])}"
                     f"\n{census}", fontsize=8)
        ax.set_xlabel(r"initial speed $v_0$ (m/s)")
    axes[0, 0].set_ylabel(r"leg angle $\varphi_0$ (deg)")
    cb = fig.colorbar(mesh, ax=axes[0, :], shrink=0.9)
    cb.set_label(r"max $|\lambda|$ of the stable fixed point (0: deadbeat, 1: neutral)")
    fig.legend(handles=[Patch(facecolor="#bfbfbf", label="no stable fixed point")],
               loc="outside lower center", frameon=False)
    fig.savefig(out)
    return fig


def engines(out: str, data: Sequence[str]) -> Figure:
    """Fig. 5 by both engines: where the MuJoCo engine's outcome differs from the reference's
    (marked by the pair of outcomes), and how far the steady touchdown directions of the
    points both call stable lie apart."""
    from matplotlib.colors import LogNorm

    from ..analysis.metrics import outcome_names

    sets = open_all(data)
    pairs: dict = {}
    for ds in sets:
        pairs.setdefault(ds.attrs["model"], {})[ds.attrs["engine"]] = single_grid(ds)
    models = [m for m in model_order(pairs) if set(ENGINES) <= set(pairs[m])]
    if not models:
        raise InputError("the engines figure needs a reference and a mujoco sweep of one model "
                         "on the same grid (--data)")
    fig = new_figure(figsize=(3.4 * len(models) + 0.8, 3.3), layout="constrained")
    axes = fig.subplots(1, len(models), sharey=True, squeeze=False)[0]
    mesh = None
    for ax, m in zip(axes, models):
        ref, eng = pairs[m]["reference"], pairs[m]["mujoco"]
        both = (periodic(ref) & periodic(eng)).T
        dd = np.abs(ref.delta_td_deg.values - eng.delta_td_deg.values).T
        mesh = ax.pcolormesh(edges(ref.v0.values), edges(ref.phi0_deg.values),
                             np.ma.masked_array(np.maximum(dd, 1e-12), ~both), cmap="viridis",
                             norm=LogNorm(1e-10, 1e-4), shading="flat", rasterized=True)
        names = outcome_names(ref)
        diff = np.argwhere(ref["outcome"].values != eng["outcome"].values)
        kinds: dict = {}
        for i, j in diff:
            key = f"{names[int(ref.outcome[i, j])]} -> {names[int(eng.outcome[i, j])]}"
            kinds.setdefault(key, []).append((float(ref.v0[i]), float(ref.phi0_deg[j])))
        for k, (key, pts) in enumerate(sorted(kinds.items())):
            xs, ys = zip(*pts)
            ax.plot(xs, ys, "x", color=f"C{k + 3}", ms=5, mew=1.2,
                    label=f"{key} ({len(pts)})")
        if kinds:
            ax.legend(loc="upper right", fontsize=6.5, title="reference -> MuJoCo",
                      title_fontsize=6.5)
        n = ref["outcome"].size
        ax.set_title(f"{model_title(m)}\n{n - len(diff)}/{n} points with the same outcome")
        ax.set_xlabel(r"initial speed $v_0$ (m/s)")
    axes[0].set_ylabel(r"leg angle $\varphi_0$ (deg)")
    fig.colorbar(mesh, ax=list(axes), shrink=0.9).set_label(
        r"$|\bar\delta_{TD}$ MuJoCo $-$ reference$|$ (deg), points both call stable")
    fig.savefig(out)
    return fig
