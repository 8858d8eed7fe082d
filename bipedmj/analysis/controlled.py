"""What the stride-to-stride controller (:mod:`.control`) buys over the open-loop muscle:
claim 3e, "a feedback controller moves the limit".

* **Along the branch of orbits** (:func:`controlled_branch`): the default muscle's orbits,
  continued in phi0 (:func:`.continuation2d.continue_2d`), each with its open-loop Floquet
  multipliers, the LQR controller designed on its linearisation, the closed-loop
  multipliers (central differences on the controlled map itself), and its ground-reaction
  force (touchdown jump and peak, body weights). The fastest orbit the controller makes
  stable, beside the fastest stable one without it.
* **Over the Fig. 5(e, f) grid** (:func:`controlled_region`): each start (v0, phi0) with a
  horizontal touchdown runs the time span under the controller about the controller-
  stabilised orbit at its leg angle nearest its speed (the column's orbits found on the
  branch); a column with no such orbit has no controller, its runs are the open-loop ones.
  A cell runs if its run converges or survives next to its target orbit (within
  NEAR_ORBIT), as Fig. 5(e, f) counts the open-loop muscle.

The controller sets STIM0 at each touchdown, clamped into [0, 1]. Its touchdown force is
STIM0's resting MTC force, so the physiological limits (``tune --physiological``) are
checked on each orbit's GRF at its own STIM0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..convergence import NEAR_ORBIT, distance
from ..errors import InputError
from ..params import TIME_SPAN, ModelParams
from ..section import Outcome
from .control import ControlledMap, StrideController, design, fine_map
from .fixed_points import FD_STEP, jacobian, nearest_fixed_point
from .metrics import is_near_orbit

#: a closed loop counts as stable when its spectral radius is below this: 1 - 1e-3 keeps
#: out orbits whose perturbations decay by less than e in 1000 strides (the branch's
#: fastest orbits are neutral to ~1e-4 in speed, where the central differences' error is
#: of the same size)
STABLE_RADIUS = 1.0 - 1e-3


@dataclass(frozen=True)
class ControlledOrbit:
    """One orbit of the branch, open and closed loop."""

    phi0: float                          #: rad
    v: float                             #: m/s
    delta: float                         #: rad
    open_loop: tuple[complex, complex]   #: Floquet multipliers without the controller
    closed_loop: tuple[complex, complex] | None  #: with it (None: no gain could be designed)
    gain: tuple[float, float] | None     #: K of u = u* + K (ln v - ln v*, delta - delta*)
    touchdown_bw: float                  #: vertical GRF at the instant of touchdown (BW)
    peak_bw: float                       #: its peak over the stance (BW)

    @property
    def stable_open(self) -> bool:
        return max(abs(m) for m in self.open_loop) < 1.0

    @property
    def stable_closed(self) -> bool:
        return self.closed_loop is not None and max(abs(m) for m in self.closed_loop) < STABLE_RADIUS

    def controller(self, params: ModelParams, param: str = "stim0") -> StrideController:
        if self.gain is None:
            raise InputError(f"no controller at phi0 = {math.degrees(self.phi0):g} deg")
        return StrideController(param, float(getattr(params, param)), self.v, self.delta,
                                self.gain)


def controlled_orbit(params: ModelParams, phi0: float, v: float, delta: float,
                     open_loop=None, *, engine: str = "reference") -> ControlledOrbit:
    """The orbit (v, delta) at phi0 (rad) with its LQR controller and both loops'
    multipliers; the GRF on the reference's stance."""
    from .grf import stance_grf

    if open_loop is None:
        J = jacobian(fine_map(params, phi0, engine, v), v, delta, FD_STEP)
        open_loop = tuple(complex(z) for z in np.linalg.eigvals(J)) if J is not None else (
            complex(math.nan), complex(math.nan))
    gain = closed = None
    try:
        c = design(params, phi0, v, delta, method="lqr", engine=engine)
    except InputError:
        c = None
    if c is not None:
        gain = c.gain
        J = jacobian(ControlledMap(params, phi0, c, engine=engine), v, delta, FD_STEP)
        closed = None if J is None else tuple(complex(z) for z in np.linalg.eigvals(J))
    g = stance_grf(params, v, delta, phi0)
    return ControlledOrbit(float(phi0), float(v), float(delta), tuple(open_loop), closed,
                           gain, g.touchdown_bw, g.peak_bw)


@dataclass(frozen=True)
class Edge:
    """A located bifurcation of the branch and whether it bounds its open-loop stable part
    (a neighbouring branch point is stable)."""

    type: str              #: fold, flip or neimark_sacker
    phi0: float            #: rad
    v: float               #: m/s
    bounds_stable: bool


def controlled_branch(params: ModelParams, phi0: float, v: float, delta: float, *,
                      lo: float, hi: float, v_max: float = math.inf,
                      engine: str = "reference") -> tuple[list[ControlledOrbit], list[Edge]]:
    """The branch through the orbit next to (v, delta) at phi0, continued in phi0 within
    [lo, hi] (rad): its orbits up to v_max m/s, open and closed loop, and its located
    bifurcations."""
    from .continuation2d import bounds_stable, continue_2d

    points, bifs = continue_2d(params, phi0, v, delta, lo=lo, hi=hi, engine=engine)
    edges = [Edge(b.type, b.phi0, b.v, bounds_stable(points, b)) for b in bifs]
    return [controlled_orbit(params, p.phi0, p.v, p.delta, p.multipliers, engine=engine)
            for p in points if p.v <= v_max], edges


def fastest(orbits: list[ControlledOrbit], *, closed: bool, touchdown_bw: float | None = None,
            peak_bw: float | None = None) -> ControlledOrbit | None:
    """The fastest orbit stable open loop (``closed`` False) or with the controller, within
    the GRF limits given (BW); None if there is none."""
    ok = [o for o in orbits if (o.stable_closed if closed else o.stable_open)
          and (touchdown_bw is None or o.touchdown_bw <= touchdown_bw)
          and (peak_bw is None or o.peak_bw <= peak_bw)]
    return max(ok, key=lambda o: o.v) if ok else None


def column_orbits(params: ModelParams, branch: list[ControlledOrbit], phi0: float, *,
                  engine: str = "reference") -> list[ControlledOrbit]:
    """The controller-stabilised orbits at the leg angle phi0 (rad): where the branch
    crosses phi0, each refined by Newton's method at phi0 and its controller designed
    there."""
    out = []
    for a, b in zip(branch[:-1], branch[1:]):
        if (a.phi0 - phi0) * (b.phi0 - phi0) > 0 or a.phi0 == b.phi0:
            continue
        s = (phi0 - a.phi0) / (b.phi0 - a.phi0)
        fp = nearest_fixed_point(params, phi0, a.v + s * (b.v - a.v),
                                 a.delta + s * (b.delta - a.delta), engine=engine)
        if fp is None or any(abs(fp.v - o.v) <= 1e-6 * fp.v for o in out):
            continue
        o = controlled_orbit(params, phi0, fp.v, fp.delta, engine=engine)
        if o.stable_closed:
            out.append(o)
    return out


@dataclass(frozen=True)
class ControlledRun:
    outcome: int           #: the run's Outcome
    target_v: float        #: the orbit it was controlled about (m/s)
    distance: float        #: its last touchdown's distance from that orbit
    strides: int

    @property
    def runs(self) -> bool:
        """Converged, or survived next to its orbit (Fig. 5(e, f)'s count)."""
        return self.outcome == Outcome.PERIODIC or bool(
            is_near_orbit(np.array(self.outcome == Outcome.RUNNING), np.array(self.distance)))


def controlled_run(params: ModelParams, phi0: float, v0: float, targets: list[ControlledOrbit],
                   *, time: float = TIME_SPAN, engine: str = "reference") -> ControlledRun:
    """The run from (v0, horizontal touchdown) under the controller about the target orbit
    nearest v0 in ln v."""
    from .iterate import simulate_map

    o = min(targets, key=lambda o: abs(math.log(o.v / v0)))
    res = simulate_map(ControlledMap(params, phi0, o.controller(params), engine=engine), v0,
                       0.0, time=time)
    td = res.touchdowns
    d = distance(float(td[-1, 1]), float(td[-1, 2]), o.v, o.delta) if len(td) else math.nan
    return ControlledRun(int(res.outcome), o.v, d, int(res.strides))


def _run_cell(job):
    i, j, params, phi0, v0, targets, time = job
    return i, j, controlled_run(params, phi0, v0, targets, time=time)


def describe_cell(job) -> str:
    """A controlled run's grid point, for a pool's error message."""
    return f"v0 = {job[4]:g} m/s, phi0 = {math.degrees(job[3]):g} deg"


def controlled_region(params: ModelParams, branch: list[ControlledOrbit], v0s, phis_deg, *,
                      time: float = TIME_SPAN, imap=None, progress: bool = False,
                      edges: list[Edge] = ()):
    """The Fig. 5 grid (speeds v0s m/s x leg angles phis_deg) run under the controller: an
    xarray Dataset of each cell's outcome (-1: no controller-stabilised orbit in its column,
    the open-loop run stands), target orbit and distance from it, the branch's orbits
    (dimension ``orbit``) open and closed loop, and its bifurcations (``edge``). ``imap(fn,
    jobs)`` runs the cells (any order; default: one after another here), e.g. the sweeps'
    pool (bipedmj.sweep.pool.imap_unordered, with describe_cell)."""
    import contextlib
    import json
    import sys

    import xarray as xr
    from tqdm import tqdm

    v0s, phis = np.asarray(v0s, float), np.asarray(phis_deg, float)
    targets = {j: column_orbits(params, branch, math.radians(p)) for j, p in enumerate(phis)}
    jobs = [(i, j) for j in range(len(phis)) if targets[j] for i in range(len(v0s))]
    shape = (len(v0s), len(phis))
    outcome, strides = np.full(shape, -1, np.int8), np.zeros(shape, np.int32)
    target_v, dist = np.full(shape, math.nan), np.full(shape, math.nan)
    args = [(i, j, params, math.radians(phis[j]), float(v0s[i]), targets[j], time)
            for i, j in jobs]
    bar = tqdm(total=len(jobs), unit="run", desc="controlled runs", file=sys.stderr,
               disable=not progress, dynamic_ncols=True)
    results = (map if imap is None else imap)(_run_cell, args)
    with contextlib.closing(bar):
        for i, j, r in results:
            outcome[i, j], strides[i, j] = r.outcome, r.strides
            target_v[i, j], dist[i, j] = r.target_v, r.distance
            bar.update(1)
    n_targets = np.array([len(targets[j]) for j in range(len(phis))], np.int16)
    return xr.Dataset(
        {"outcome": (("v0", "phi0_deg"), outcome, {"long_name": "outcome of the controlled "
                     "run (an Outcome; -1: no controller in this column)"}),
         "target_v": (("v0", "phi0_deg"), target_v, {"units": "m/s"}),
         "orbit_distance": (("v0", "phi0_deg"), dist),
         "strides": (("v0", "phi0_deg"), strides),
         "n_targets": ("phi0_deg", n_targets),
         **_branch_vars(branch),
         "edge_type": ("edge", np.array([e.type for e in edges], dtype=str)),
         "edge_phi0_deg": ("edge", np.array([math.degrees(e.phi0) for e in edges], float)),
         "edge_v": ("edge", np.array([e.v for e in edges], float)),
         "edge_bounds_stable": ("edge", np.array([e.bounds_stable for e in edges], np.int8))},
        coords={"v0": v0s, "phi0_deg": phis},
        attrs={"title": "bipedmj: the muscle under the stride-to-stride controller (claim 3e)",
               "model": params.model, "time_span_s": time,
               "params_json": json.dumps(params.cli_dict(), sort_keys=True),
               "near_orbit": NEAR_ORBIT, "stable_radius": STABLE_RADIUS,
               "controller": "u = STIM0* + K (ln v - ln v*, delta - delta*), LQR (Q = I, R = 1) "
                             "on the touchdown map's linearisation, STIM0 clamped into [0, 1]"})


def _radius(m) -> float:
    return math.nan if m is None else float(max(abs(z) for z in m))


def _branch_vars(branch: list[ControlledOrbit]) -> dict:
    cols = {"orbit_phi0_deg": [math.degrees(o.phi0) for o in branch],
            "orbit_v": [o.v for o in branch],
            "orbit_delta_deg": [math.degrees(o.delta) for o in branch],
            "orbit_radius_open": [_radius(o.open_loop) for o in branch],
            "orbit_radius_closed": [_radius(o.closed_loop) for o in branch],
            "orbit_touchdown_bw": [o.touchdown_bw for o in branch],
            "orbit_peak_bw": [o.peak_bw for o in branch]}
    return {k: ("orbit", np.array(v, float)) for k, v in cols.items()}
