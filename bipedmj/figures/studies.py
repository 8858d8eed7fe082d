"""Figures of the reproduction's extra studies: knee-stiffness sensitivity and body mass."""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

from ..analysis.metrics import stable_area, stable_area_per_mass
from ..errors import InputError
from .common import model_title, new_figure, open_all

if TYPE_CHECKING:
    from matplotlib.figure import Figure


def sensitivity(out: str, data: Sequence[str]) -> Figure:
    """Stable-area ratio against knee stiffness: the sweeps of a leg with a knee spring (the
    segmented leg), each over the one sweep of a leg without one (the SLIP) on the same grid."""
    sets = open_all(data)
    seg = [s for s in sets if "param_knee_stiffness" in s.attrs]
    slip = [s for s in sets if "param_knee_stiffness" not in s.attrs]
    if len(slip) != 1 or not seg:
        raise InputError("the sensitivity figure needs sweeps of a leg with a knee stiffness "
                         "(segmented) and one sweep of a leg without one (slip) (--data)")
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
    ratio = f"{model_title(seg[0].attrs['model'])} / {model_title(slip[0].attrs['model'])}"
    ax.set(xlabel="knee stiffness $c$ (N m/rad)", ylabel=f"stable area: {ratio}",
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
                label=model_title(ds.attrs["model"]))
    ax.set(xlabel="body mass m (kg)", ylabel=r"stable area (m/s $\times$ deg)",
           title="Stable area against body mass", ylim=(0, None))
    ax.legend()
    ax.grid(alpha=0.3)
    fig.savefig(out)
    return fig


def nu(out: str, data: Sequence[str]) -> Figure:
    """The non-linear spring f = (1 - rho)^nu (eq. 4): stable area and the band of stable leg
    angles at 5 m/s against nu, by engine; a segmented-leg sweep among the files is drawn as
    the reference line (on the same grids)."""
    from ..analysis.metrics import band

    sets = open_all(data)
    slips = [s for s in sets if "param_exponent" in s.attrs]  # legs with the eq. (4) exponent
    if not slips:
        raise InputError("the nu figure needs spring-mass sweeps with different exponents "
                         "(--data)")
    fig = new_figure(figsize=(7.0, 2.9), layout="constrained")
    a, b = fig.subplots(1, 2)
    for engine, marker in (("reference", "o-"), ("mujoco", "x--")):
        area = sorted((float(s.attrs["param_exponent"]), stable_area(s)) for s in slips
                      if s.attrs["engine"] == engine and s.sizes["v0"] > 1)
        width = sorted((float(s.attrs["param_exponent"]), band(s, 5.0)["width"]) for s in slips
                       if s.attrs["engine"] == engine and s.sizes["v0"] == 1)
        label = "reference" if engine == "reference" else "MuJoCo engine"
        if area:
            a.plot(*zip(*area), marker, label=label)
        if width:
            b.plot(*zip(*width), marker, label=label)
    for s in sets:  # the other legs among the files: reference lines on the same grids
        if "param_exponent" not in s.attrs:
            label = model_title(s.attrs["model"])
            if s.sizes["v0"] > 1:
                a.axhline(stable_area(s), color="C2", ls=":", label=label)
            elif 5.0 in s.v0.values:
                b.axhline(band(s, 5.0)["width"], color="C2", ls=":", label=label)
    a.set(xlabel=r"spring exponent $\nu$ in $f = (1-\rho)^\nu$",
          ylabel=r"stable area (m/s $\times$ deg)", title="(a) stable area", ylim=(0, None))
    b.set(xlabel=r"spring exponent $\nu$", ylabel=r"width of stable $\varphi_0$ (deg)",
          title="(b) band of stable leg angles at 5 m/s", ylim=(0, None))
    for ax in (a, b):
        ax.axvline(1.0, color="0.6", lw=0.8)
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:  # a panel without data has no legend
            ax.legend(fontsize=7)
    fig.suptitle(r"Degressive ($\nu < 1$) and progressive ($\nu > 1$) legs, same force at 10 % "
                 "compression", fontsize=9)
    fig.savefig(out)
    return fig


def robustness(out: str, data: Sequence[str]) -> Figure:
    """Over the (v0, phi0) grid, at every stable point: the largest step down and up
    survived and the basin size (sweeps run with --robustness --basins)."""
    from ..analysis.metrics import periodic
    from .common import edges

    sets = [s for s in open_all(data) if "max_step_down" in s]
    if not sets:
        raise InputError("the robustness figure needs sweeps run with --robustness (--data)")
    panels = [("max_step_down", "largest step down survived (cm)", 100.0, "Blues"),
              ("max_step_up", "largest step up survived (cm)", 100.0, "Oranges"),
              ("basin_deg", "basin on the energy level (deg)", 1.0, "Greens")]
    fig = new_figure(figsize=(9.0, 2.6 * len(sets) + 0.5), layout="constrained")
    axes = fig.subplots(len(sets), 3, squeeze=False)
    for i, ds in enumerate(sets):
        st = periodic(ds)
        for j, (var, label, scale, cmap) in enumerate(panels):
            ax = axes[i, j]
            if var not in ds:
                ax.set_axis_off()
                continue
            z = np.where(st, ds[var].values * scale, np.nan).T
            ex, ey = edges(ds.v0.values), edges(ds.phi0_deg.values)
            ax.pcolormesh(ex, ey, np.where(st.T, np.nan, 0.0), cmap="Greys", vmin=0, vmax=3,
                          shading="flat", rasterized=True)
            mesh = ax.pcolormesh(ex, ey, np.ma.masked_invalid(z), cmap=cmap, shading="flat",
                                 rasterized=True)
            fig.colorbar(mesh, ax=ax, shrink=0.9).set_label(label, fontsize=7)
            ax.set(xlim=(ex[0], ex[-1]), ylim=(ey[0], ey[-1]),
                   title=f"({'abcdef'[3 * i + j]}) {model_title(ds.attrs['model'])}")
            ax.set_xlabel(r"initial speed $v_0$ (m/s)")
            if j == 0:
                ax.set_ylabel(r"leg angle $\varphi_0$ (deg)")
    fig.suptitle("From the stable orbit each grid point's run reached (white: none)",
                 fontsize=9)
    fig.savefig(out)
    return fig


def basins(out: str, data: Sequence[str]) -> Figure:
    """Basins of attraction of the legs' orbits: directions on the energy level (passive
    legs), speeds x directions (the muscle)."""
    import xarray as xr

    sets = [xr.load_dataset(p) for p in data]
    if not sets:
        raise InputError("the basins figure needs basin files (--data)")
    fig = new_figure(figsize=(3.3 * len(sets) + 0.4, 3.0), layout="constrained")
    axes = fig.subplots(1, len(sets), squeeze=False)[0]
    for k, (ax, ds) in enumerate(zip(axes, sets)):
        att = ds["attracted"].values.astype(bool)
        title = (f"({'abc'[k]}) {model_title(ds.attrs['model'])}\n"
                 f"orbit at v0 {ds.attrs['v0']:.3g} m/s, phi0 {ds.attrs['phi0_deg']:.3g} deg: "
                 f"{ds.attrs['basin_size']:.3g} {ds.attrs['basin_units']}")
        if att.ndim == 1:
            d = ds.delta_deg.values
            ax.fill_between(d, 0, att.astype(float), step="mid", color="C2", alpha=0.6,
                            label="reaches the orbit")
            ax.axvline(ds.attrs["orbit_delta_deg"], color="k", lw=1, label="the orbit")
            ax.set(xlabel=r"initial direction $\delta_0$ (deg), $v = v^*$", yticks=[],
                   xlim=(d[0], d[-1]), ylim=(0, 1.1))
            ax.legend(fontsize=7, loc="upper right")
        else:
            from .common import edges

            ax.pcolormesh(edges(ds.delta_deg.values), edges(ds.v.values),
                          np.where(att, 1.0, np.nan), cmap="Greens", vmin=0, vmax=1.5,
                          shading="flat", rasterized=True)
            ax.plot(ds.attrs["orbit_delta_deg"], ds.attrs["orbit_v"], "k*", ms=8,
                    label="the orbit")
            ax.set(xlabel=r"initial direction $\delta_0$ (deg)",
                   ylabel=r"initial speed $v_0$ (m/s)")
            ax.legend(fontsize=7)
        ax.set_title(title, fontsize=8)
    fig.savefig(out)
    return fig
