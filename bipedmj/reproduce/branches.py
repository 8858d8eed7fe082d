"""Where a muscle set's stable orbits end, by continuation in phi0 (analysis.continuation2d):
the fastest stable orbit of the branch through a gait, located at the bifurcation that ends
the stable part, or at the branch's speed maximum inside it. The default and the fastest
set's branches (the report's boundary study), and in a quick run claim 3c's activation sets,
each a call for a worker of the sweeps' pool.
"""

from __future__ import annotations

import logging
import math

from ..errors import InputError
from . import claims as C

log = logging.getLogger(__name__)

#: the leg angles (deg) claim 3c's branches are continued over: the full run's scan's
ACT_WINDOW = (0.0, 20.0)
#: the golden-section search's relative bracket for a speed maximum inside a stable part
SPEED_MAX_XTOL = 1e-5


def branch_end(label: str, params, v: float, phi0_deg: float,
               window: tuple[float, float] | None = None,
               speeds: tuple[float, float] = (0.0, math.inf),
               classify: bool = True) -> C.BranchEnd | None:
    """The fastest stable orbit of the set's branch through the fixed point next to (v,
    phi0), continued over the leg angles ``window`` (deg; default phi0 -+ 8 deg) and the
    ``speeds`` (m/s): at the fastest bifurcation that bounds its stable part, or at its
    speed maximum inside it if that is faster. None without a fixed point there or a
    stable part on the branch. ``classify``: the class of a flip ending it (a forward run
    past it)."""
    from ..analysis.continuation2d import bounds_stable, continue_2d
    from ..analysis.fixed_points import nearest_fixed_point

    phi = math.radians(phi0_deg)
    fp = nearest_fixed_point(params, phi, v, math.radians(4.0))
    if fp is None:
        return None
    lo, hi = (max(0.0, phi - math.radians(8.0)), phi + math.radians(8.0)) if window is None \
        else (math.radians(window[0]), math.radians(window[1]))
    pts, bifs = continue_2d(params, phi, fp.v, fp.delta, lo=lo, hi=hi, speeds=speeds)
    stable = [p for p in pts if p.stable]
    ends = [b for b in bifs if bounds_stable(pts, b)]
    if not ends or not stable:
        return None
    b = max(ends, key=lambda b: b.v)
    top = _speed_maximum(params, pts)
    if top is not None and top[1] > b.v:
        (at, fastest, multipliers), kind, cls = top, "speed maximum", ""
    else:
        kind, at, fastest, multipliers = b.type, b.phi0, b.v, b.multipliers
        cls = _flip_class(params, b, pts) if classify and b.type == "flip" else ""
    # the band: between the bifurcations that bound it (its sampled points lie inside)
    band = [e.phi0 for e in ends] + [p.phi0 for p in stable]
    from ..tune.space import SPACE

    return C.BranchEnd(label, fastest, kind, math.degrees(at),
                       tuple(float(abs(z)) for z in multipliers), cls,
                       (math.degrees(min(band)), math.degrees(max(band))),
                       tuple((x.name, float(getattr(params, x.name))) for x in SPACE))


def _flip_class(params, b, pts) -> str:
    """supercritical or subcritical (flips.classify_flip), or unclassified where its
    normal form cannot be computed (the reason is logged)."""
    from ..analysis.flips import classify_flip, unstable_side

    side = unstable_side([p.phi0 for p in pts], [p.stable for p in pts], b.phi0)
    try:
        return classify_flip(params, b.v, b.delta, b.phi0, unstable_side=side,
                             two_d=True).kind
    except InputError as e:  # the map is not smooth next to it: no normal form
        log.info("the flip at phi0 = %.6f deg is not classified: %s", math.degrees(b.phi0), e)
        return "unclassified"


def _speed_maximum(params, pts) -> tuple[float, float, tuple[complex, complex]] | None:
    """The fastest stable point of the branch where it is a maximum of the speed inside the
    stable part (both neighbours stable and slower): located by golden-section search in
    phi0 between the neighbours, each trial the fixed point found afresh from the sampled
    one (the speed need not be smooth there); (phi0 rad, v m/s, its multipliers), or None
    where there is no such maximum."""
    from scipy.optimize import minimize_scalar

    from ..analysis.fixed_points import nearest_fixed_point

    k = max((i for i, p in enumerate(pts) if p.stable), key=lambda i: pts[i].v, default=None)
    if k is None or not 0 < k < len(pts) - 1:
        return None
    a, m, c = pts[k - 1], pts[k], pts[k + 1]
    if not (a.stable and c.stable and a.phi0 != c.phi0):
        return None
    found = {}

    def minus_v(phi: float) -> float:
        fp = nearest_fixed_point(params, phi, m.v, m.delta)
        found[phi] = fp
        return -fp.v if fp is not None and fp.stable else -m.v

    lo, hi = sorted((a.phi0, c.phi0))
    r = minimize_scalar(minus_v, bracket=(lo, m.phi0, hi), method="golden",
                        options={"xtol": SPEED_MAX_XTOL})
    fp = found.get(r.x)
    if fp is None or not fp.stable or fp.v <= m.v:
        return m.phi0, m.v, m.multipliers
    return float(r.x), float(fp.v), fp.multipliers


def branch_call(label: str, params, v: float, phi0_deg: float, **kw) -> tuple:
    """branch_end's call for the sweeps' pool (sweep.pool.call_all)."""
    return (branch_end, (label, params, v, phi0_deg), kw,
            f"the branch of {label} from v = {v:g} m/s, phi0 = {phi0_deg:g} deg")


def activation_calls(factors, gait: tuple[float, float]) -> list[tuple]:
    """Claim 3c's branches: each (STIM0, a) set of ``factors`` continued over ACT_WINDOW
    and the scans' speeds (plan.ORBIT_SPEEDS) from the fixed point next to the default's
    gait (v m/s, phi0 deg)."""
    from .. import legs
    from .plan import ORBIT_SPEEDS, act_values

    base = legs.get("muscle").params()
    return [branch_call(f"STIM0 x{f:g}, a x{g:g}", base.with_values(**act_values(f, g)), *gait,
                        window=ACT_WINDOW, speeds=ORBIT_SPEEDS, classify=False)
            for f, g in factors]
