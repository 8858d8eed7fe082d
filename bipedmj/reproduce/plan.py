"""The reproduction's study plan: which sweeps are run, on which grids, for how long.

Every study is a named :class:`~bipedmj.sweep.SweepSpec`; its dataset is saved as
``<out>/data/<name>.nc``. To add a study, add it to :func:`studies` (and read it in
:mod:`.claims`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .. import legs
from ..analysis.fixed_points import GRID_2D, default_v_range
from ..engines import ENGINES, REFERENCE
from ..legs import preset_values
from ..params import TIME_SPAN, ModelParams
from ..sweep.spec import SweepSpec

MODELS_3 = ("slip", "segmented", "muscle")
#: Geyer et al. 2003's muscle with the activation sets found in re-implementations (presets)
GEYER_PRESETS = ("geyer2003", "geyer2003-stim0.03", "geyer2003-stim0.145")
#: the speed-limit study: (STIM0, a) of the default muscle scaled by these factors
ACT_FACTORS = tuple((f, g) for f in (0.75, 1.0, 1.25) for g in (0.75, 1.0, 1.25))
#: the non-linear spring of eq. (4), f = (1 - rho)^nu: the exponents studied
NU_VALUES = (0.5, 0.75, 1.0, 1.5, 2.0)
#: ... each with the stiffness that gives the linear leg's force at this compression
NU_MATCH_COMPRESSION = 0.1
#: the gaits of the robustness and basin studies: (v0 m/s, phi0 deg) per passive leg; the
#: muscle's is its most stable orbit on the band scan (3b)
ROBUST_GAITS = {"slip": (5.0, 22.0), "segmented": (5.0, 22.0)}
#: claim 3e: the default muscle's branch of orbits is continued in phi0 over 0 to this (deg)
CONTROL_PHI_MAX = 16.0
#: fixed-point search grid of the orbit scans: (rows per default window, directions), the
#: search's default (the rows only seed the traced curves: analysis.trace)
ORBIT_FP_GRID = GRID_2D
#: speed of the default muscle's orbit scans (m/s): the search covers 0.3-2.5 times this
ORBIT_V0 = 6.0
#: the speeds (m/s) the orbit scans search, and claim 3c's continued branches cover
ORBIT_SPEEDS = default_v_range(ORBIT_V0)
#: fv_regularization at which the CE works on the exact force-velocity inverse on every
#: stride seen (q stays below 0.99 of the asymptote): the regularisation check
EXACT_FV = 0.99


def lin(a: float, b: float, n: int) -> tuple[float, ...]:
    return tuple(float(x) for x in np.linspace(a, b, n))


@dataclass(frozen=True)
class Plan:
    """Grid sizes and time spans of one reproduction run."""

    quick: bool
    n_main: int                 #: v0 and phi0 points of the Fig. 5 grids
    time: float                 #: s, conservative models
    time_muscle: float          #: s
    n_fp: int                   #: grid of the multiplier maps (slip, segmented)
    n_fp_muscle: int            #: grid of the muscle's fixed-point search (0: skipped)
    n_coarse: int               #: grids of the sensitivity, mass and activation studies
    n_band: int                 #: phi0 points of the band-width scans
    stiffness: tuple[float, ...] = (400.0, 550.0, 705.0, 1000.0, 1400.0)  # N m/rad
    rest_angles: tuple[float, ...] = (170.0,)  # deg
    masses: tuple[float, ...] = (60.0, 80.0, 100.0)  # kg
    v_range: tuple[float, float] = (1.0, 12.0)       # m/s
    phi_range: tuple[float, float] = (0.0, 45.0)     # deg
    #: the default muscle's band: forward runs on the Fig. 5 speeds at these leg angles, and
    #: the leg angles of its fixed-point scan (deg: start, stop, count)
    orbit_phi: tuple[float, float, int] = (0.0, 20.0, 81)
    orbit_phi_fp: tuple[float, float, int] | None = (0.0, 20.0, 81)  # None: not scanned
    #: speed-limit study: factors on the default (STIM0, a), and its leg angles
    act_factors: tuple[tuple[float, float], ...] = ACT_FACTORS
    act_phi: tuple[float, float, int] = (0.0, 20.0, 41)
    #: the same sets' branches by continuation from the default's gait (without the scans:
    #: the quick run's claim 3c)
    act_continued: tuple[tuple[float, float], ...] = ()
    #: evaluations of the search for the fastest stable orbit (0: not run)
    tune_budget: int = 400
    #: the same search under physiological limits (touchdown force, GRF peak; body weights:
    #: ``tune --physiological``) and its evaluations (0: not run)
    tune_limits: tuple[float, float] = (0.5, 4.0)
    tune_limited_budget: int = 200
    #: claim 3e: the stride-to-stride controller over the Fig. 5 muscle grid (analysis.controlled)
    control: bool = True
    #: speeds (m/s) at which the MuJoCo engine's band edges are compared with the reference's
    #: boundary curves
    boundary_engine_speeds: tuple[float, ...] = (4.0, 5.0, 6.0, 8.0, 10.0)
    #: the boundary curves' largest arclength step (analysis.curves; the area's chords are
    #: good to ~1e-4 of it at 5e-3, ~1e-3 at 2e-2)
    curve_step: float = 5e-3
    #: the nu study in the MuJoCo engine too (beside the reference)
    nu_engine: bool = True
    #: engines of the robustness study (steps and obstacles at ROBUST_GAITS)
    robust_engines: tuple[str, ...] = ENGINES
    #: the muscle's 2-D basin (speeds x directions; None: not computed)
    muscle_basin: tuple[int, int] | None = (21, 46)
    #: the Fig. 5 grid run in the MuJoCo engine (v0 and phi0 points); equal to n_main it is
    #: compared with the reference's Fig. 5 itself, else with a reference sweep of its own
    n_engine: int = 61
    #: the engine every study runs in (the engine comparison runs both)
    engine: str = "reference"


def make_plan(quick: bool, engine: str = "reference") -> Plan:
    import dataclasses

    return dataclasses.replace(_plan(quick), engine=engine)


def _plan(quick: bool) -> Plan:
    if quick:
        return Plan(quick=True, n_main=23, time=TIME_SPAN, time_muscle=TIME_SPAN, n_fp=12,
                    n_fp_muscle=0, n_coarse=14, n_band=451, orbit_phi=(5.0, 15.0, 21),
                    orbit_phi_fp=None, act_factors=(), act_continued=ACT_FACTORS,
                    n_engine=8, tune_budget=0, tune_limited_budget=0, control=False,
                    boundary_engine_speeds=(), curve_step=2e-2,
                    nu_engine=False, robust_engines=("reference",), muscle_basin=None)
    return Plan(quick=False, n_main=61, time=TIME_SPAN, time_muscle=TIME_SPAN, n_fp=41, n_fp_muscle=5,
                n_coarse=31, n_band=901, rest_angles=(160.0, 170.0, 175.0),
                masses=(60.0, 70.0, 80.0, 90.0, 100.0))


def nu_values(nu: float) -> dict[str, float]:
    """SLIP parameters of exponent nu with the linear leg's force at NU_MATCH_COMPRESSION:
    k_nu r0 c^nu = k r0 c, so k_nu = k c^(1 - nu)."""
    k = legs.get("slip").params().stiffness
    return {"exponent": nu, "stiffness": k * NU_MATCH_COMPRESSION ** (1.0 - nu)}


def act_values(f: float, g: float) -> dict[str, float]:
    """The default muscle's (STIM0, a) scaled by (f, g)."""
    m = legs.get("muscle").params()
    return {"stim0": min(1.0, f * m.stim0), "feedback_gain": g * m.feedback_gain}


def _params(model: str, **values) -> ModelParams:
    return legs.get(model).params().with_values(**values)


def _spec(model: str, v, phi, time: float, **kw) -> SweepSpec:
    values = kw.pop("values", {})
    return SweepSpec(params=_params(model, **values), v0=v, phi0_deg=phi, time=time, **kw)


def _engine_comparison(plan: Plan, t_of: dict) -> dict[str, SweepSpec]:
    """The Fig. 5 grid in the engine not used for the studies, and the other's on the same
    grid where the main Fig. 5 can't serve (a different grid or engine)."""
    Ve, Pe = lin(*plan.v_range, plan.n_engine), lin(*plan.phi_range, plan.n_engine)
    out = {}
    for m in MODELS_3:
        for name, engine in zip(engine_pairs(plan)[m], ENGINES):
            if name != f"fig5-{m}":
                out[name] = _spec(m, Ve, Pe, t_of[m], engine=engine)
    return out


def _shares_main_grid(plan: Plan, engine: str) -> bool:
    return plan.n_engine == plan.n_main and plan.engine == engine


def engine_pairs(plan: Plan) -> dict[str, tuple[str, str]]:
    """Per model: the names of the (reference, MuJoCo) sweeps on the engine grid."""
    ref = "fig5-{m}" if _shares_main_grid(plan, "reference") else "fig5-{m}-reference-engine-grid"
    eng = "fig5-{m}" if _shares_main_grid(plan, "mujoco") else "fig5-{m}-mujoco"
    return {m: (ref.format(m=m), eng.format(m=m)) for m in MODELS_3}


def studies(plan: Plan) -> dict[str, SweepSpec]:
    """Every sweep of the reproduction by dataset name, in the order they run."""
    V, P = lin(*plan.v_range, plan.n_main), lin(*plan.phi_range, plan.n_main)
    Vc, Pc = lin(*plan.v_range, plan.n_coarse), lin(*plan.phi_range, plan.n_coarse)
    # a leg with a 2-D map (the muscle) runs its own span (its strides cost ~10x)
    t_of = {m: plan.time_muscle if legs.get(m).map_dim == 2 else plan.time for m in MODELS_3}
    out: dict[str, SweepSpec] = {}
    for m in MODELS_3:                                          # 1. Fig. 5
        out[f"fig5-{m}"] = _spec(m, V, P, t_of[m])
    out.update(_engine_comparison(plan, t_of))                  # 1b. Fig. 5 in both engines
    Vf, Pf = lin(2.0, 12.0, plan.n_fp), lin(2.0, 40.0, plan.n_fp)
    for m in ("slip", "segmented"):                             # 2. multipliers
        out[f"fp-{m}"] = _spec(m, Vf, Pf, plan.time, fixed_points=True)
    if plan.n_fp_muscle:
        out["fp-muscle"] = _spec("muscle", lin(2.0, 10.0, plan.n_fp_muscle),
                                 lin(10.0, 30.0, plan.n_fp_muscle), plan.time_muscle,
                                 fixed_points=True)
    out["sens-slip"] = _spec("slip", Vc, Pc, plan.time)         # 3. knee sensitivity
    for psi in plan.rest_angles:
        for c in plan.stiffness:
            out[f"sens-segmented-c{c:g}-psi{psi:g}"] = _spec(
                "segmented", Vc, Pc, plan.time,
                values={"knee_stiffness": c, "knee_rest_angle": math.radians(psi)})
    Pb = lin(0.0, 45.0, plan.n_band)
    for m in ("slip", "segmented"):                             # 4. band widths
        out[f"band-{m}"] = _spec(m, (3.0, 5.0), Pb, plan.time)
    for nu in NU_VALUES:                                        # 4b. the spring's exponent
        for engine in ENGINES if plan.nu_engine else (REFERENCE,):
            tag = "" if engine == REFERENCE else f"-{engine}"
            out[f"nu-slip-{nu:g}{tag}"] = _spec("slip", Vc, Pc, plan.time, engine=engine,
                                                values=nu_values(nu))
            out[f"nu-band-slip-{nu:g}{tag}"] = _spec("slip", (5.0,), Pb, plan.time,
                                                     engine=engine, values=nu_values(nu))
    for m in ("slip", "segmented"):                             # 4c. robustness, basins
        out[f"robust-{m}"] = _spec(m, Vc, Pc, plan.time, robustness=True, basins=True)
    for m in MODELS_3:                                          # 5. mass
        out[f"mass-{m}"] = _spec(m, Vc, Pc, t_of[m], mass=plan.masses)
    for name in GEYER_PRESETS:                                  # 6. Geyer et al.'s sets
        out[f"muscle-{name}"] = _spec("muscle", Vc, Pc, plan.time_muscle,
                                      values=preset_values("muscle", name))
    out["muscle-band"] = _spec("muscle", Vc if plan.quick else V,  # 6b. the default's band
                               lin(*plan.orbit_phi), plan.time_muscle)
    if not plan.quick:  # the band with the exact force-velocity inverse beside it
        out["muscle-band-exact-fv"] = _spec("muscle", V, lin(*plan.orbit_phi),
                                            plan.time_muscle,
                                            values={"fv_regularization": EXACT_FV})
    if plan.orbit_phi_fp is not None:
        out["fp-muscle-band"] = _spec("muscle", (ORBIT_V0,), lin(*plan.orbit_phi_fp),
                                      plan.time_muscle, fixed_points=True, fp_grid=ORBIT_FP_GRID)
    for f, g in plan.act_factors:                               # 6c. speed limit vs activation
        out[f"fp-muscle-act{f:g}x{g:g}"] = _spec(
            "muscle", (ORBIT_V0,), lin(*plan.act_phi), plan.time_muscle, fixed_points=True,
            fp_grid=ORBIT_FP_GRID, values=act_values(f, g))
    if plan.engine != "reference":  # every study in the chosen engine
        import dataclasses

        fixed = set(_engine_comparison(plan, t_of)) | {k for k in out if k.startswith("nu-")}
        out = {k: v if k in fixed else dataclasses.replace(v, engine=plan.engine)
               for k, v in out.items()}
    return out
