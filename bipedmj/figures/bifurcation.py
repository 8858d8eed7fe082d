"""The bifurcation diagram: each paper leg's branch of fixed points against the leg angle
phi0, continued (bipedmj.analysis.continuation, continuation2d), with its folds and flips."""

from __future__ import annotations

import math

import numpy as np
from matplotlib.figure import Figure

from .common import new_figure

#: the conservative legs' energy level (m/s) and the branches' start (phi0, delta; deg)
SPEED = 5.0
START = (22.0, 10.0)
MARKERS = {"fold": "o", "flip": "^", "branch-point": "s", "neimark_sacker": "D"}


def _split(x, y, stable):
    """y where stable / where not (nan elsewhere), so each draws as its own line."""
    st = np.asarray(stable)
    return np.where(st, y, np.nan), np.where(~st, y, np.nan)


def _panel(axes, x, ys, stable, bifs, colour, ylabels):
    for ax, y, lab in zip(axes, ys, ylabels):
        s, u = _split(x, y, stable)
        ax.plot(x, s, "-", color=colour, lw=1.5)
        ax.plot(x, u, "--", color=colour, lw=0.9)
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
    for b in bifs:
        kind, at, vals = b
        for ax, val in zip(axes, vals):
            ax.plot(at, val, MARKERS[kind], mfc="white", mec="k", ms=5, zorder=5)
            ax.annotate(f"{kind} {at:.4f}°", (at, val), textcoords="offset points",
                        xytext=(4, 4), fontsize=6)


def bifurcation(out: str, data=()) -> Figure:
    """delta* and the Floquet multipliers against phi0: the SLIP and the segmented leg at
    5 m/s (1-D maps), the default muscle from its gait (2-D: its speed v* too); stable
    solid, unstable dashed, bifurcations marked."""
    from .. import legs
    from ..analysis.continuation import continue_fixed_points
    from ..analysis.continuation2d import continue_2d
    from .common import model_title

    fig = new_figure(figsize=(10.0, 5.6), layout="constrained")
    axes = fig.subplots(2, 3, sharex="col")
    lo, hi = math.radians(5.0), math.radians(35.0)
    for k, name in enumerate(("slip", "segmented")):
        leg = legs.get(name)
        br = continue_fixed_points(leg.params(), SPEED, start=tuple(map(math.radians, START)),
                                   lo=lo, hi=hi)
        x = np.degrees([p.param for p in br.points])
        d = np.degrees([p.delta for p in br.points])
        lam = np.array([p.multiplier for p in br.points])
        bifs = [(b.type, b.param_deg, (math.degrees(b.delta), b.multiplier))
                for b in br.bifurcations]
        _panel(axes[:, k], x, (d, lam), [p.stable for p in br.points], bifs, leg.colour,
               ("δ* (deg)", "multiplier λ"))
        axes[1, k].axhspan(-1, 1, color="0.9", zorder=0)
        axes[1, k].set_ylim(-3, 3)
        axes[0, k].set_title(f"{model_title(name)}, v = {SPEED:g} m/s", fontsize=9)
    leg = legs.get("muscle")
    v, phi0, delta = leg.gait
    pts, bifs2 = continue_2d(leg.params(), math.radians(phi0), v, math.radians(delta),
                             lo=math.radians(4.0), hi=math.radians(16.0))
    pts = [p for p in pts if p.v <= 12.0]
    x = np.degrees([p.phi0 for p in pts])
    vs = np.array([p.v for p in pts])
    rad = np.array([max(abs(z) for z in p.multipliers) for p in pts])
    bifs = [(b.type, math.degrees(b.phi0), (b.v, max(abs(z) for z in b.multipliers)))
            for b in bifs2 if b.v <= 12.0]
    _panel(axes[:, 2], x, (vs, rad), [p.stable for p in pts], bifs, leg.colour,
           ("v* (m/s)", "largest |λ|"))
    axes[1, 2].axhline(1.0, color="k", lw=0.6)
    axes[1, 2].set_ylim(0.6, 2.1)
    axes[0, 2].set_title(f"{model_title('muscle')} (2-D map)", fontsize=9)
    for ax in axes[1]:
        ax.set_xlabel(r"leg angle $\varphi_0$ (deg)")
    fig.suptitle("fixed points continued in φ0: stable solid, unstable dashed; "
                 "○ fold (λ = +1), △ flip (λ = −1)", fontsize=9)
    fig.savefig(out)
    return fig
