"""The reproduction's study plan: which sweeps are run, on which grids, for how long.

Every study is a named :class:`~bipedmj.sweep.SweepSpec`; its dataset is saved as
``<out>/data/<name>.nc``. To add a study, add it to :func:`studies` (and read it in
:mod:`.claims`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..params import MODELS, ModelParams
from ..sweep.spec import SweepSpec

MODELS_3 = ("slip", "segmented", "muscle")
#: the activation sets of Geyer et al. 2003 found in re-implementations (stim0, a = G F_max)
STIM_SETS = ((0.01, 2.64), (0.03, 2.94), (0.145, 1.84))
#: beyond the published sets: a pre-activated muscle whose CE sits at its optimum length at
#: touchdown (knee reference angle = touchdown knee angle, so f_l = 1 there instead of 0.08)
PREACTIVATED = {"stim0": 0.3, "feedback_gain": 1.0}
#: activation parameters (STIM0, a) of the speed-limit study, and its fixed-point search grid
PREACT_STIM = (0.2, 0.25, 0.3)
PREACT_GAIN = (0.75, 1.0, 1.25, 1.5)
PREACT_FP_GRID = (21, 46)  # (speeds, directions): 0.66 m/s and 2 deg apart
#: speed of the pre-activated fixed-point scan (m/s): its search covers 0.3-2.5 times this
PREACT_V0 = 5.0
#: speed of the activation-set scan (m/s)
ACT_V0 = 6.0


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
    #: pre-activated muscle: forward-run grid (v0 count 0: the main grid's), fixed-point angles
    preact_phi: tuple[float, float, int] = (0.0, 20.0, 81)
    preact_phi_fp: tuple[float, float, int] = (5.0, 10.0, 21)
    #: activation-set study: (stim0, a) sets and leg angles
    act_sets: tuple[tuple[float, float], ...] = tuple(
        (s0, a) for s0 in PREACT_STIM for a in PREACT_GAIN)
    act_phi: tuple[float, float, int] = (5.0, 14.0, 19)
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
        return Plan(quick=True, n_main=23, time=100.0, time_muscle=20.0, n_fp=12,
                    n_fp_muscle=0, n_coarse=14, n_band=451, preact_phi=(5.0, 10.0, 11),
                    preact_phi_fp=(6.0, 8.0, 5), act_sets=((0.2, 1.25), (0.3, 1.0)),
                    act_phi=(7.5, 11.0, 3), n_engine=8)
    return Plan(quick=False, n_main=61, time=100.0, time_muscle=100.0, n_fp=41, n_fp_muscle=5,
                n_coarse=31, n_band=901, rest_angles=(160.0, 170.0, 175.0),
                masses=(60.0, 70.0, 80.0, 90.0, 100.0))


def preactivated_values() -> dict[str, float]:
    """The pre-activated muscle: STIM0, a, and the CE at its optimum at touchdown."""
    return dict(PREACTIVATED, knee_ref_angle=MODELS["muscle"]().touchdown_knee_angle)


def _params(model: str, **values) -> ModelParams:
    return MODELS[model]().with_values(**values)


def _spec(model: str, v, phi, time: float, **kw) -> SweepSpec:
    values = kw.pop("values", {})
    return SweepSpec(params=_params(model, **values), v0=v, phi0_deg=phi, time=time, **kw)


def _engine_comparison(plan: Plan, t_of: dict) -> dict[str, SweepSpec]:
    """The Fig. 5 grid in the engine not used for the studies, and the other's on the same
    grid where the main Fig. 5 can't serve (a different grid or engine)."""
    Ve, Pe = lin(*plan.v_range, plan.n_engine), lin(*plan.phi_range, plan.n_engine)
    out = {}
    for m in MODELS_3:
        for name, engine in zip(engine_pairs(plan)[m], ("reference", "mujoco")):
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
    t_of = {m: plan.time_muscle if m == "muscle" else plan.time for m in MODELS_3}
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
    for m in MODELS_3:                                          # 5. mass
        out[f"mass-{m}"] = _spec(m, Vc, Pc, t_of[m], mass=plan.masses)
    for s0, a in STIM_SETS:                                     # 6. activation sets
        out[f"muscle-stim{s0:g}-a{a:g}"] = _spec("muscle", Vc, Pc, plan.time_muscle,
                                                 values={"stim0": s0, "feedback_gain": a})
    pre = preactivated_values()                                 # 6b. pre-activated muscle
    out["muscle-preactivated"] = _spec("muscle", Vc if plan.quick else V,
                                       lin(*plan.preact_phi), plan.time_muscle, values=pre)
    out["fp-muscle-preactivated"] = _spec("muscle", (PREACT_V0,), lin(*plan.preact_phi_fp),
                                          plan.time_muscle, fixed_points=True, values=pre)
    for s0, a in plan.act_sets:                                 # 6c. speed limit vs activation
        out[f"fp-muscle-preactivated-stim{s0:g}-a{a:g}"] = _spec(
            "muscle", (ACT_V0,), lin(*plan.act_phi), plan.time_muscle, fixed_points=True,
            fp_grid=PREACT_FP_GRID, values=dict(pre, stim0=s0, feedback_gain=a))
    if plan.engine != "reference":  # every study in the chosen engine
        import dataclasses

        out = {k: v if k in _engine_comparison(plan, t_of) else
               dataclasses.replace(v, engine=plan.engine) for k, v in out.items()}
    return out
