"""The muscle tuning's convergence plot, from its history dataset (bipedmj.tune)."""

from __future__ import annotations

import numpy as np

from .common import new_figure

#: units of the tuning objectives (bipedmj.tune.OBJECTIVES)
UNITS = {"area": r"m/s $\times$ deg", "stable_area": r"m/s $\times$ deg", "vmax": "m/s",
         "basin": "m/s"}


def convergence(ds, out: str, *, default: float | None = None):
    """Each evaluation's objective and the best so far against evaluations, by generation."""
    import matplotlib

    from .common import STYLE

    with matplotlib.rc_context(STYLE):
        obj = ds["objective"].values
        fig = new_figure(figsize=(5.5, 3.0), layout="constrained")
        ax = fig.subplots()
        n = np.arange(1, len(obj) + 1)
        ax.scatter(n, obj, s=6, c=ds["generation"].values, cmap="viridis",
                   label="an evaluation (colour: generation)")
        ax.step(n, np.maximum.accumulate(obj), "k", where="post", lw=1.2, label="best so far")
        if default is not None:
            ax.axhline(default, color="C3", ls="--", lw=1, label=f"package default ({default:g})")
        name = ds.attrs["objective"]
        ax.set(xlabel="evaluations", ylabel=f"{name} ({UNITS.get(name, '1')})",
               title=f"muscle tuning by differential evolution: objective '{name}'")
        ax.legend(loc="lower right")
        ax.grid(alpha=0.3)
        fig.savefig(out)
    return fig
