"""What a sweep computes: the grid, the model and everything that determines its results."""

from __future__ import annotations

import functools
import hashlib
import inspect
import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import __version__, legs
from ..errors import InputError
from ..maps import ENGINES
from ..params import TIME_SPAN, ModelParams, check_gait, is_real, is_whole

#: the largest grid a sweep accepts (points over all axes): its assembled dataset, about
#: 150 bytes a point without fixed points, stays well inside a laptop's memory, and a study
#: beyond it is better split along an axis into several sweeps
MAX_GRID_POINTS = 1_000_000


def parse_range(text: str, name: str) -> np.ndarray:
    """``START:STOP:N`` -> N evenly spaced values from START to STOP inclusive.

    A single number means one point. Raises InputError with a one-line message.
    """
    parts = text.split(":")
    try:
        if len(parts) == 1:
            start = stop = float(parts[0])
            n = 1
        elif len(parts) == 3:
            start, stop = float(parts[0]), float(parts[1])
            n_f = float(parts[2])
            if n_f != int(n_f):
                raise ValueError
            n = int(n_f)
        else:
            raise ValueError
    except ValueError:
        raise InputError(f"--{name} expects START:STOP:N (N an integer) or a number, got "
                         f"{text!r}") from None
    if not (math.isfinite(start) and math.isfinite(stop)):
        raise InputError(f"--{name}: START and STOP must be finite, got {text!r}")
    if n < 1:
        raise InputError(f"--{name}: N must be >= 1, got {n}")
    if n > MAX_GRID_POINTS:
        raise InputError(f"--{name}: N = {n} is more than a sweep may hold "
                         f"({MAX_GRID_POINTS} points); split the study")
    if start > stop:
        raise InputError(f"--{name}: START must be <= STOP, got {start:g} > {stop:g}")
    if n == 1 and start != stop:
        raise InputError(f"--{name}: N = 1 needs START == STOP, got {text!r}")
    if n > 1 and start == stop:
        raise InputError(f"--{name}: N = {n} values from {start:g} to {stop:g} are all the "
                         f"same point; give START < STOP or N = 1")
    values = np.linspace(start, stop, n)
    if len(np.unique(values)) != n:  # steps below the resolution of a double
        raise InputError(f"--{name}: {text!r} gives repeated values; use fewer points")
    return values


#: the distributions whose versions can change a grid point's result (the integrators'
#: arithmetic, numba's code generation, MuJoCo's physics), with the interpreter's version
#: and the machine: part of the sweep key, so a checkpoint never mixes two of them
DEPENDENCIES = ("numpy", "scipy", "numba", "llvmlite", "mujoco")


@functools.lru_cache(maxsize=1)  # the sources are fixed for the life of a process
def code_fingerprint() -> str:
    """A digest of every Python source of the package and of its MJCF files: a change to
    any of them changes the sweep key, so a checkpoint (or a reused dataset) never mixes two
    versions of the code (before, a listed subset left out files the physics uses, such as
    the event root-finder's roots.py)."""
    return sources_digest(Path(__file__).resolve().parent.parent, _model_files())


def sources_digest(root: Path, models: list[tuple[str, bytes]]) -> str:
    """The digest of every ``*.py`` under ``root`` (a package's folder) and the ``models``."""
    h = hashlib.sha256()
    for f in sorted(p for p in root.rglob("*.py") if "__pycache__" not in p.parts):
        h.update(f.relative_to(root).as_posix().encode() + b"\0" + f.read_bytes())
    for name, data in models:
        h.update(b"models/" + name.encode() + b"\0" + data)
    return h.hexdigest()[:16]


def _model_files() -> list[tuple[str, bytes]]:
    """(path, bytes) of the packaged MJCF files, wherever the install keeps them (an
    editable install maps bipedmj.models to the top-level models/ folder)."""
    import importlib.resources

    out: list[tuple[str, bytes]] = []

    def walk(node, prefix: str) -> None:
        for child in sorted(node.iterdir(), key=lambda c: c.name):
            if child.is_dir():
                if child.name != "__pycache__":
                    walk(child, f"{prefix}{child.name}/")
            elif child.name.endswith((".xml", ".py")):
                out.append((prefix + child.name, child.read_bytes()))

    walk(importlib.resources.files("bipedmj.models"), "")
    return out


@functools.lru_cache(maxsize=1)
def dependency_versions() -> dict[str, str]:
    """The versions that can change a result: DEPENDENCIES, Python, the machine."""
    import platform
    from importlib.metadata import PackageNotFoundError, version

    out = {"python": platform.python_version(), "machine": platform.machine()}
    for name in DEPENDENCIES:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = "absent"
    return out


def leg_fingerprint(model: str) -> str | None:
    """A digest of the sources of a leg defined outside this package (its parameter class and
    compiled functions' files), so editing a user's leg changes the key too; None for the
    package's own legs (code_fingerprint covers them)."""
    leg = legs.get(model)
    here = Path(__file__).resolve().parent.parent
    functions = leg.reference.functions() + (leg.engine.functions() if leg.engine else [])
    files = {Path(inspect.getfile(f.py_func)).resolve() for f in functions}
    files.add(Path(inspect.getfile(leg.params)).resolve())
    outside = sorted(f for f in files if here not in f.parents)
    if not outside:
        return None
    h = hashlib.sha256()
    for f in outside:
        h.update(str(f).encode() + b"\0" + f.read_bytes())
    return h.hexdigest()[:16]


@dataclass(frozen=True)
class SweepSpec:
    """Everything that determines a sweep's results (not how or where it runs)."""

    params: ModelParams
    v0: tuple[float, ...]                 #: touchdown speeds (m/s)
    phi0_deg: tuple[float, ...]           #: leg angles to the vertical (deg)
    mass: tuple[float, ...] | None = None  #: body masses (kg); None: params.mass, no dimension
    delta0: float = 0.0                   #: initial touchdown direction below horizontal (rad)
    time: float = TIME_SPAN               #: simulated time span per point (s)
    engine: str = "reference"
    fixed_points: bool = False            #: also record every fixed point and its multipliers
    #: resolution of the fixed-point search (n_v, n_delta); None: fixed_points' defaults
    fp_grid: tuple[int, int] | None = None
    #: at every stable point: the largest step down and up survived (analysis.robustness)
    robustness: bool = False
    #: at every stable point of a conservative leg: the size of the orbit's basin
    basins: bool = False
    #: at every stable point: the orbit's ground-reaction force at touchdown and its peak
    grf: bool = False

    def __post_init__(self) -> None:
        legs.of(self.params)  # TypeError for anything but a leg's parameters
        for axis in ("v0", "phi0_deg", "mass"):
            if getattr(self, axis) is not None:
                object.__setattr__(self, axis, _axis(axis, getattr(self, axis)))
        if self.size > MAX_GRID_POINTS:
            raise InputError(f"the grid has {self.size} points, more than a sweep may hold "
                             f"({MAX_GRID_POINTS}); split the study")
        if self.fp_grid is not None:
            grid = tuple(self.fp_grid)
            if len(grid) != 2 or not all(
                    is_whole(n) and n >= least
                    for n, least in zip(grid, (2, 3))):
                raise InputError(f"fp_grid must be two integers, n_v >= 2 (rows per default "
                                 f"window) and n_delta >= 3, "
                                 f"got {self.fp_grid!r}")
            object.__setattr__(self, "fp_grid", tuple(int(n) for n in grid))
        for v in self.v0:
            if not v > 0:
                raise InputError(f"--v0: speeds must be > 0 m/s, got {v:g}")
        for p in self.phi0_deg:
            if not 0.0 <= p < 90.0:
                raise InputError(f"--phi0: leg angles must lie in [0, 90) deg, got {p:g}")
        for m in self.mass or ():
            if not m > 0:
                raise InputError(f"--mass: masses must be > 0 kg, got {m:g}")
            self.params.with_values(mass=m)  # validates
        check_gait(self.v0[0], math.radians(self.phi0_deg[0]), self.delta0)
        if not (isinstance(self.time, (int, float)) and math.isfinite(self.time)
                and self.time > 0):
            raise InputError(f"--time must be a finite number of seconds > 0, got {self.time!r}")
        if self.engine not in ENGINES:
            raise InputError(f"unknown engine {self.engine!r}; choose one of {', '.join(ENGINES)}")

    @property
    def model(self) -> str:
        return self.params.model

    @property
    def shape(self) -> tuple[int, ...]:
        s = (len(self.v0), len(self.phi0_deg))
        return s + (len(self.mass),) if self.mass is not None else s

    @property
    def dims(self) -> tuple[str, ...]:
        return ("v0", "phi0_deg", "mass") if self.mass is not None else ("v0", "phi0_deg")

    @property
    def size(self) -> int:
        return int(np.prod(self.shape))

    def point(self, i: int) -> tuple[float, float, float]:
        """(v0 [m/s], phi0 [deg], mass [kg]) of flat index i."""
        idx = np.unravel_index(i, self.shape)
        m = self.mass[idx[2]] if self.mass is not None else self.params.mass
        return self.v0[idx[0]], self.phi0_deg[idx[1]], m

    def describe_point(self, i: int) -> str:
        """The grid point as a user would name it: model, v0, phi0 [, mass], engine."""
        v0, phi, m = self.point(i)
        mass = f", mass = {m:g} kg" if self.mass is not None else ""
        return (f"{self.model} ({self.engine}) at v0 = {v0:g} m/s, phi0 = {phi:g} deg{mass} "
                f"(grid index {i})")

    def canonical(self) -> dict:
        return {
            "model": self.model, "params": self.params.as_dict(), "v0": list(self.v0),
            "phi0_deg": list(self.phi0_deg), "mass": None if self.mass is None else list(self.mass),
            "delta0": self.delta0, "time": self.time, "engine": self.engine,
            "fixed_points": self.fixed_points, "version": __version__, "code": code_fingerprint(),
            "deps": dependency_versions(),
            **({"fp_grid": list(self.fp_grid)} if self.fp_grid is not None else {}),
            **({"robustness": True} if self.robustness else {}),
            **({"basins": True} if self.basins else {}),
            **({"grf": True} if self.grf else {}),
            **({"leg": fp} if (fp := leg_fingerprint(self.model)) is not None else {}),
        }

    def key(self) -> str:
        text = json.dumps(self.canonical(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()[:16]


def _axis(name: str, values) -> tuple[float, ...]:
    """A grid axis as floats: a non-empty sequence of real numbers (a string is refused, not
    read as its characters: v0='45' was the grid (4, 5)), strictly increasing (the
    dataset's coordinate order, which every reader relies on)."""
    if isinstance(values, (str, bytes)) or not hasattr(values, "__iter__"):
        raise InputError(f"the {name} axis must be a sequence of numbers, got {values!r}")
    values = list(values)
    bad = [x for x in values if not is_real(x)]
    if bad:
        raise InputError(f"the {name} axis must hold numbers, got {bad[0]!r}")
    out = tuple(float(x) for x in values)
    if not out:
        raise InputError("every grid axis needs at least one value")
    if len(set(out)) != len(out):
        raise InputError(f"the {name} axis repeats a value: {list(out)!r}")
    if any(b <= a for a, b in zip(out, out[1:])):
        raise InputError(f"the {name} axis must increase, got {list(out)!r}")
    return out


def spec_from_args(model: str, params: ModelParams, *, v0: str, phi0: str, mass: str | None,
                   delta0_deg: float, time: float, engine: str, fixed_points: bool,
                   robustness: bool = False, basins: bool = False, grf: bool = False
                   ) -> SweepSpec:
    """Build and validate a spec from command-line range strings (InputError on bad input)."""
    if model not in legs.names():
        raise InputError(f"unknown model {model!r}")
    v = parse_range(v0, "v0")
    p = parse_range(phi0, "phi0")
    m = parse_range(mass, "mass") if mass is not None else None
    if not 0.0 <= delta0_deg <= 90.0:  # as params.check_gait: a descending touchdown
        raise InputError(f"--delta0 must lie in [0, 90] deg, got {delta0_deg:g}")
    return SweepSpec(params=params, v0=tuple(v), phi0_deg=tuple(p),
                     mass=None if m is None else tuple(m), delta0=math.radians(delta0_deg),
                     time=time, engine=engine, fixed_points=fixed_points,
                     robustness=robustness, basins=basins, grf=grf)
