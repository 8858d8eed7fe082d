"""Figures of the paper (Fig. 3, 4, 5) and beyond, rendered from saved sweep files (Agg).

Fig. 3 and 4 are pure functions of the default parameters (the force laws themselves);
every other figure reads netCDF files written by :mod:`bipedmj.sweep` and needs nothing
else. Outcomes are colour-coded everywhere the same way (:data:`OUTCOME_STYLE`).
"""

from __future__ import annotations

import glob
import json
import math
import os
from collections.abc import Sequence

import matplotlib
import numpy as np

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.colors import BoundaryNorm, ListedColormap  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

MODEL_TITLES = {"slip": "spring-mass model", "segmented": "passive two-segment leg",
                "muscle": "two-segment leg with muscle"}
#: fill of grid points without a stable period-1 orbit, by outcome name
OUTCOME_STYLE = {
    "STUMBLED": ("#4d4d4d", "stumbled (mass hit the ground)"),
    "BACKDROPPED": ("#a6a6a6", "backdropped (stopped / moved back)"),
    "RUNNING": ("#e6c88c", "ran the full time, no period-1 orbit"),
    "NUMERICAL": ("#d62728", "numerical failure"),
}

plt.rcParams.update({"font.size": 9, "axes.titlesize": 9, "axes.labelsize": 9,
                     "legend.fontsize": 7.5, "figure.dpi": 100, "savefig.dpi": 200,
                     "savefig.bbox": "tight"})


def _open(path: str):
    import xarray as xr

    with xr.open_dataset(path) as ds:
        return ds.load()


def _expand(paths: Sequence[str]) -> list[str]:
    out: list[str] = []
    for p in paths:
        out.extend(sorted(glob.glob(os.path.join(p, "*.nc"))) if os.path.isdir(p) else [p])
    for p in out:
        if not os.path.isfile(p):
            raise ValueError(f"no such data file: {p}")
    return out


def _names(ds) -> dict[int, str]:
    return {int(k): v for k, v in json.loads(ds.attrs["outcome_names"]).items()}


def _periodic(ds) -> np.ndarray:
    code = next(k for k, v in _names(ds).items() if v == "PERIODIC")
    return ds["outcome"].values == code


def _edges(x: np.ndarray) -> np.ndarray:
    x = np.asarray(x, dtype=float)
    if len(x) == 1:
        return np.array([x[0] - 0.5, x[0] + 0.5])
    mid = 0.5 * (x[1:] + x[:-1])
    return np.concatenate([[2 * x[0] - mid[0]], mid, [2 * x[-1] - mid[-1]]])


def _outcome_layer(ax, ds) -> list[Patch]:
    """Grey-coded outcomes of the points without a stable orbit; returns legend handles."""
    names = _names(ds)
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
    ax.pcolormesh(_edges(ds.v0.values), _edges(ds.phi0_deg.values), np.ma.masked_invalid(cat),
                  cmap=cmap, norm=BoundaryNorm(np.arange(len(order) + 1) - 0.5, len(order)),
                  shading="flat", rasterized=True)
    return [Patch(facecolor=OUTCOME_STYLE[n][0], edgecolor="0.3", lw=0.4,
                  label=OUTCOME_STYLE[n][1]) for n in present]


def _value_layer(ax, ds, var: str, cmap: str, vmin: float, vmax: float):
    stable = _periodic(ds).T
    z = np.where(stable, ds[var].values.T, np.nan)
    return ax.pcolormesh(_edges(ds.v0.values), _edges(ds.phi0_deg.values), np.ma.masked_invalid(z),
                         cmap=cmap, vmin=vmin, vmax=vmax, shading="flat", rasterized=True)


def _single_grid(ds):
    """A (v0, phi0) grid: the middle mass of a mass sweep."""
    if "mass" in ds.dims:
        ds = ds.isel(mass=ds.sizes["mass"] // 2)
    return ds


# ---------------------------------------------------------------------------------------
# Fig. 3, 4: force laws

def fig3(out: str, data: Sequence[str] = ()) -> None:
    """Leg force against compression of the passive segmented leg, with the SLIP line."""
    from .legs import segmented_force, spring_force
    from .params import SegmentedParams, SlipParams

    seg, slip = SegmentedParams(), SlipParams()
    r0s = seg.touchdown_length
    comp = np.linspace(0.0, 0.25, 401)
    f_seg = np.array([segmented_force(r0s * (1 - c), seg.segment_length, seg.knee_stiffness,
                                      seg.knee_rest_angle) for c in comp])
    f_slip = np.array([spring_force(slip.leg_length * (1 - c), slip.leg_length, slip.stiffness,
                                    slip.exponent) for c in comp])
    fig, (a, b) = plt.subplots(1, 2, figsize=(7.0, 2.9), constrained_layout=True)
    a.plot(100 * comp, np.abs(f_seg) / seg.reference_force(), "C0", label="two-segment leg, eq. (6)")
    a.plot(100 * comp, comp, "k--", lw=1, label=r"spring-mass, $f = 1-\rho$ (eq. 3)")
    a.set(xlabel=r"leg compression $1-\rho$ (%)",
          ylabel=r"$|f_{leg}|$ = $F/\hat F$ (dimensionless)",
          title=r"(a) dimensionless, $\hat F = c/s$ resp. $k r_0$", xlim=(0, 25))
    a.legend(loc="upper left")
    b.plot(100 * comp, f_seg / 1e3, "C0",
           label=(rf"two-segment: $c$ = {seg.knee_stiffness:g} N m/rad, "
                  rf"$\psi_0$ = {math.degrees(seg.knee_rest_angle):g}°, $s$ = {seg.segment_length:g} m"))
    b.plot(100 * comp, f_slip / 1e3, "k--", lw=1,
           label=rf"spring-mass: $k$ = {slip.stiffness / 1e3:g} kN/m, $r_0$ = {slip.leg_length:g} m")
    b.set(xlabel=r"leg compression $(r_0 - r)/r_0$ (%)", ylabel="leg force $F$ (kN)",
          title="(b) in newtons", xlim=(0, 25))
    b.legend(loc="upper left")
    for ax in (a, b):
        ax.grid(alpha=0.3)
    fig.savefig(out)
    plt.close(fig)


def fig4(out: str, data: Sequence[str] = ()) -> None:
    """CE force-velocity relation with its asymptotes 0 (fast shortening) and ~1.5."""
    from .muscle import force_velocity, fv_asymptote
    from .params import MuscleParams

    p = MuscleParams()
    vmax, K, N = p.ce_max_velocity, p.fv_curvature, p.fv_eccentric
    x = np.linspace(-1.0, 3.0, 1601)  # v / v_max, lengthening positive
    f = np.array([force_velocity(xi * vmax, vmax, K, N) for xi in x])
    asym = fv_asymptote(K, N)
    fig, ax = plt.subplots(figsize=(4.6, 3.0), constrained_layout=True)
    ax.plot(x, f, "C3", label=r"$f_v(\dot\ell_{ce})$")
    ax.axhline(0.0, color="k", lw=0.8, ls=":", label="asymptote 0 (shortening at $v_{max}$)")
    ax.axhline(asym, color="k", lw=0.8, ls="--",
               label=f"eccentric asymptote {asym:.3f} = N + (N-1)/(7.56 K)")
    ax.axhline(1.0, color="0.6", lw=0.6)
    ax.axvline(0.0, color="0.6", lw=0.6)
    ax.set(xlabel=r"CE velocity $\dot\ell_{ce}/v_{max}$ (lengthening > 0)",
           ylabel=r"force factor $f_v$ (F / F$_{max}$ at full activation)",
           title=f"CE force–velocity relation ($v_{{max}}$ = {vmax:g} m/s, K = {K:g}, N = {N:g})",
           ylim=(-0.1, 1.7), xlim=(x[0], x[-1]))
    ax.legend(loc="lower right")
    ax.grid(alpha=0.3)
    fig.savefig(out)
    plt.close(fig)


# ---------------------------------------------------------------------------------------
# Fig. 5 and maps from sweep data

def _by_model(paths: Sequence[str]) -> dict:
    found: dict = {}
    for p in _expand(paths):
        ds = _open(p)
        m = ds.attrs.get("model")
        if m in MODEL_TITLES and (m not in found or ("mass" in found[m].dims and "mass" not in ds.dims)):
            found[m] = ds
    return found


def fig5(out: str, data: Sequence[str]) -> None:
    """The paper's six panels: steady touchdown direction (left) and speed (right)."""
    sets = _by_model(data)
    if not sets:
        raise ValueError("fig5 needs sweep files (--data) of one or more of the slip, segmented, "
                         "muscle models (a row of panels per model found)")
    models = [m for m in MODEL_TITLES if m in sets]
    sets = {m: _single_grid(sets[m]) for m in models}
    stable_vals = lambda var: np.concatenate([sets[m][var].values[_periodic(sets[m])]
                                              for m in models] + [np.array([0.0])])
    d_all, v_all = stable_vals("delta_td_deg"), stable_vals("v_td")
    dlim = (0.0, max(1.0, float(np.nanmax(d_all))))
    vlim = (0.0, max(1.0, float(np.nanmax(v_all))))
    n = len(models)
    fig, axes = plt.subplots(n, 2, figsize=(7.2, 2.35 * n + 0.6), sharex=True, sharey=True,
                             constrained_layout=True, squeeze=False)
    handles: dict[str, Patch] = {}
    letters = "abcdef"
    for i, m in enumerate(models):
        ds = sets[m]
        for j, (var, cmap, lim, lab) in enumerate((
                ("delta_td_deg", "viridis", dlim, r"$\bar\delta_{TD}$"),
                ("v_td", "plasma", vlim, r"$\bar v_{TD}$"))):
            ax = axes[i, j]
            for h in _outcome_layer(ax, ds):
                handles[h.get_label()] = h
            mesh = _value_layer(ax, ds, var, cmap, *lim)
            n_st = int(_periodic(ds).sum())
            ax.set_title(f"({letters[2 * i + j]}) {MODEL_TITLES[m]}: {lab}  "
                         f"[{n_st}/{ds['outcome'].size} stable]")
            if j == 0:
                ax.set_ylabel(r"leg angle $\varphi_0$ (deg)")
            if i == n - 1:
                ax.set_xlabel(r"initial speed $v_0$ (m/s)")
            if i == 0:
                cb = fig.colorbar(mesh, ax=axes[:, j], location="top", shrink=0.8, aspect=30,
                                  pad=0.01)
                cb.set_label("steady touchdown direction below horizontal (deg)" if j == 0
                             else "steady touchdown speed (m/s)")
    fig.legend(handles=list(handles.values()), loc="outside lower center", ncol=3, frameon=False,
               title="no stable period-1 orbit (value set to 0 in the paper):")
    fig.savefig(out)
    plt.close(fig)


def stable_multiplier(ds) -> np.ndarray:
    """Per grid point: the smallest max|lambda| over its stable fixed points (NaN if none)."""
    st = ds["fp_stable"].values == 1
    mag = np.where(st, ds["fp_mult_abs"].values, np.nan)
    with np.errstate(all="ignore"):
        out = np.nanmin(np.where(np.isnan(mag), np.inf, mag), axis=-1)
    out[~np.isfinite(out)] = np.nan
    return out


def multipliers(out: str, data: Sequence[str]) -> None:
    """How stable: the largest Floquet multiplier magnitude of the stable fixed points."""
    sets = [_open(p) for p in _expand(data)]
    sets = [s for s in sets if int(s.attrs.get("fixed_points", 0)) and "fp_mult_abs" in s]
    if not sets:
        raise ValueError("the multiplier map needs sweeps run with --fixed-points (--data)")
    sets = [_single_grid(s) for s in sets]
    n = len(sets)
    fig, axes = plt.subplots(1, n, figsize=(3.5 * n + 0.6, 3.2), sharex=True, sharey=True,
                             constrained_layout=True, squeeze=False)
    mesh = None
    for ax, ds in zip(axes[0], sets):
        lam = stable_multiplier(ds).T
        nofp = np.isnan(lam)
        ax.pcolormesh(_edges(ds.v0.values), _edges(ds.phi0_deg.values),
                      np.ma.masked_array(np.ones_like(lam), ~nofp), cmap=ListedColormap(["#bfbfbf"]),
                      shading="flat", rasterized=True)
        mesh = ax.pcolormesh(_edges(ds.v0.values), _edges(ds.phi0_deg.values),
                             np.ma.masked_invalid(lam), cmap="magma_r", vmin=0.0, vmax=1.0,
                             shading="flat", rasterized=True)
        ok = np.isfinite(lam)
        best = f", min {np.nanmin(lam):.3f}" if ok.any() else ""
        ax.set_title(f"{MODEL_TITLES.get(ds.attrs['model'], ds.attrs['model'])}"
                     f" [{int(ok.sum())} pts{best}]")
        ax.set_xlabel(r"$v_0$ (m/s)")
    axes[0, 0].set_ylabel(r"$\varphi_0$ (deg)")
    cb = fig.colorbar(mesh, ax=axes[0, :], shrink=0.9)
    cb.set_label(r"max $|\lambda|$ of the stable fixed point (0: deadbeat, 1: neutral)")
    fig.legend(handles=[Patch(facecolor="#bfbfbf", label="no stable fixed point")],
               loc="outside lower center", frameon=False)
    fig.savefig(out)
    plt.close(fig)


def stable_area(ds) -> float:
    """Area of the stable region in the (v0, phi0) plane (m/s x deg): stable cells x cell area."""
    dv = float(np.diff(ds.v0.values).mean()) if ds.sizes["v0"] > 1 else 1.0
    dp = float(np.diff(ds.phi0_deg.values).mean()) if ds.sizes["phi0_deg"] > 1 else 1.0
    st = _periodic(ds)
    if "mass" in ds.dims:
        st = st[..., ds.sizes["mass"] // 2]
    return float(st.sum()) * dv * dp


def sensitivity(out: str, data: Sequence[str]) -> None:
    """Stable-area ratio segmented/SLIP against knee stiffness (one SLIP sweep on the same grid)."""
    sets = [_open(p) for p in _expand(data)]
    slip = [s for s in sets if s.attrs["model"] == "slip"]
    seg = [s for s in sets if s.attrs["model"] == "segmented"]
    if not slip or not seg:
        raise ValueError("the sensitivity figure needs one slip sweep and segmented sweeps (--data)")
    a0 = stable_area(slip[0])
    rows = sorted((float(s.attrs["param_knee_stiffness"]), float(s.attrs["param_knee_rest_angle_deg"]),
                   stable_area(s)) for s in seg)
    fig, ax = plt.subplots(figsize=(4.4, 3.0), constrained_layout=True)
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
    plt.close(fig)


def mass(out: str, data: Sequence[str]) -> None:
    """Stable area against body mass, from sweeps with a mass dimension."""
    sets = [s for s in (_open(p) for p in _expand(data)) if "mass" in s.dims]
    if not sets:
        raise ValueError("the mass figure needs sweeps with --mass (--data)")
    fig, ax = plt.subplots(figsize=(4.4, 3.0), constrained_layout=True)
    for ds in sets:
        dv = float(np.diff(ds.v0.values).mean()) if ds.sizes["v0"] > 1 else 1.0
        dp = float(np.diff(ds.phi0_deg.values).mean()) if ds.sizes["phi0_deg"] > 1 else 1.0
        st = _periodic(ds)
        area = st.sum(axis=(0, 1)) * dv * dp
        ax.plot(ds.mass.values, area, "o-", label=MODEL_TITLES.get(ds.attrs["model"]))
    ax.set(xlabel="body mass m (kg)", ylabel=r"stable area (m/s $\times$ deg)",
           title="Stable area against body mass", ylim=(0, None))
    ax.legend()
    ax.grid(alpha=0.3)
    fig.savefig(out)
    plt.close(fig)


FIGURES = {"fig3": fig3, "fig4": fig4, "fig5": fig5, "multipliers": multipliers,
           "sensitivity": sensitivity, "mass": mass}


def make_figure(name: str, data: Sequence[str], out: str) -> str:
    if name not in FIGURES:
        raise ValueError(f"unknown figure {name!r}; choose one of {', '.join(FIGURES)}")
    parent = os.path.dirname(os.path.abspath(out))
    if not os.path.isdir(parent):
        raise ValueError(f"output directory {parent} does not exist")
    FIGURES[name](out, list(data))
    return out
