"""What every leg's parameter set is: frozen, validated once at construction, SI.

Each leg module defines its own set (``bipedmj.legs.slip.SlipParams`` ...) as a subclass of
:class:`ModelParams`, with :func:`parameter` fields and the validators below.

All fields are SI with angles in radians. A field whose metadata says ``deg=True`` is
addressed from the command line as ``<name>_deg`` in degrees (``knee_rest_angle_deg``).
Variations are made with :func:`dataclasses.replace` (or :meth:`ModelParams.with_values`),
which re-runs the validation.

Dimensionless groups of the paper (eqs. 1-2): with the touchdown leg length ``r0`` as length
scale and the touchdown speed ``v0`` as speed scale (time scale ``r0/v0``)::

    kappa = r0 * F_hat / (m * v0**2)      gamma = g * r0 / v0**2

where ``F_hat`` is the model's reference force (:meth:`ModelParams.reference_force`).
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass, field
from typing import Any, ClassVar

from .errors import InputError, ParameterError

#: seconds simulated per run unless told otherwise: the paper's span ("solutions next to
#: periodic orbits after simulation of 100 s", Sect. 3, Fig. 5(f))
TIME_SPAN = 100.0


def parameter(default: float, unit: str, doc: str, source: str, *, deg: bool = False,
       derived: bool = False) -> Any:
    """A parameter field with its unit, doc and source. ``derived``: NaN (the default) means
    "derived from the others"."""
    return field(default=default, metadata={"unit": unit, "doc": doc, "source": source, "deg": deg,
                                            "derived": derived})


def is_real(x: Any) -> bool:
    """A real number (numpy's included), not a bool."""
    return isinstance(x, numbers.Real) and not isinstance(x, bool)


def is_whole(x: Any) -> bool:
    """A whole number (numpy's included), not a bool: a count of strides, points, cells."""
    return isinstance(x, numbers.Integral) and not isinstance(x, bool)


def _check_finite(obj: Any) -> None:
    for f in dataclasses.fields(obj):
        value = getattr(obj, f.name)
        if not is_real(value):
            raise ParameterError(f.name, f"{f.name} must be a number, got {shown(value)}")
        if math.isnan(value) and f.metadata.get("derived"):
            continue
        if not math.isfinite(value):
            raise ParameterError(f.name, f"{f.name} must be finite, got {shown(value)}")


def positive(obj: Any, *names: str) -> None:
    for name in names:
        value = getattr(obj, name)
        if not value > 0:
            raise ParameterError(name, f"{name} must be > 0, got {shown(value)}")


def require(ok: bool, name: str, message: str) -> None:
    """Raise a ParameterError for field ``name`` unless ``ok``."""
    if not ok:
        raise ParameterError(name, message)


def angle_in(obj: Any, name: str, lo: float, hi: float) -> None:
    """An angle field (rad) in the open interval (lo, hi); the message speaks degrees, the unit
    in which every angle parameter is addressed on the command line (``<name>_deg``)."""
    value = getattr(obj, name)
    require(lo < value < hi, name,
             f"{name}_deg must lie in ({math.degrees(lo):g}, {math.degrees(hi):g}) deg, got "
             f"{math.degrees(value):.6g} deg ({name} = {value:.6g} rad)")


@dataclass(frozen=True)
class ModelParams:
    """Fields every model shares. Subclasses add their leg."""

    model: ClassVar[str] = ""

    mass: float = parameter(80.0, "kg", "body mass, lumped in the centre of mass",
                            "Seyfarth, Geyer & Herr 2003 (J Exp Biol 206:2547)")
    gravity: float = parameter(9.81, "m/s^2", "gravitational acceleration", "standard")

    def __post_init__(self) -> None:
        _check_finite(self)
        positive(self, "mass", "gravity")
        self._validate()

    def _validate(self) -> None:  # pragma: no cover - overridden
        pass

    # -- geometry shared by every model ---------------------------------------------------
    @property
    def touchdown_length(self) -> float:
        """Leg length at touchdown r0 (m): the length scale of the dimensionless equations."""
        raise NotImplementedError

    def reference_force(self) -> float:
        """The force scale F_hat (N) of the dimensionless leg force f_leg = F / F_hat."""
        raise NotImplementedError

    def kappa(self, v0: float) -> float:
        r0 = self.touchdown_length
        return r0 * self.reference_force() / (self.mass * v0 * v0)

    def gamma(self, v0: float) -> float:
        return self.gravity * self.touchdown_length / (v0 * v0)

    # -- generic helpers ------------------------------------------------------------------
    def with_values(self, **values: float) -> ModelParams:
        return dataclasses.replace(self, **values)

    def derived_values(self) -> dict[str, float]:
        """The values the derived parameters (NaN: derived from the others) take in this
        set, by field name; {} for a leg without any."""
        return {}

    def pinned(self) -> ModelParams:
        """This set with every derived parameter fixed at the value it takes here: the same
        leg, whose anatomy no longer follows a change of another parameter (a controller
        of the muscle's stimulation cannot move its tendon's attachment)."""
        return self.with_values(**self.derived_values()) if self.derived_values() else self

    def as_dict(self) -> dict[str, float]:
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}

    def cli_dict(self) -> dict[str, float]:
        """Parameter values under their command-line names (degrees where the CLI takes them)."""
        out = {}
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if f.metadata.get("deg"):
                out[f.name + "_deg"] = math.degrees(value)
            else:
                out[f.name] = value
        return out

    @classmethod
    def describe(cls) -> list[dict[str, Any]]:
        """Rows of (CLI name, unit, default, doc, source) for ``bipedmj params``."""
        rows = []
        for f in dataclasses.fields(cls):
            deg = f.metadata.get("deg", False)
            default = None if math.isnan(f.default) else f.default  # None: derived
            rows.append({
                "name": f.name + ("_deg" if deg else ""),
                "unit": "deg" if deg else f.metadata["unit"],
                "default": math.degrees(default) if deg and default is not None else default,
                "doc": f.metadata["doc"],
                "source": f.metadata["source"],
            })
        return rows

    @classmethod
    def cli_name(cls, field_name: str) -> str:
        """The command-line name of a field (``<name>_deg`` for angles)."""
        f = next(f for f in dataclasses.fields(cls) if f.name == field_name)
        return field_name + ("_deg" if f.metadata.get("deg") else "")

    @classmethod
    def from_cli(cls, values: dict[str, str], base: ModelParams | None = None) -> ModelParams:
        """Build from ``--set NAME=VALUE`` strings (on top of ``base``, default the defaults).

        Raises InputError naming the item as typed, e.g. ``--set knee_rest_angle_deg=190``.
        """
        names = {f.name: f for f in dataclasses.fields(cls)}
        kwargs: dict[str, float] = {}
        typed: dict[str, str] = {}
        for key, text in values.items():
            target = key[:-4] if key.endswith("_deg") else key
            f = names.get(target)
            if f is None or bool(f.metadata.get("deg")) != key.endswith("_deg"):
                known = ", ".join(r["name"] for r in cls.describe())
                raise InputError(f"unknown parameter {key!r} for model {cls.model}; known: {known}")
            try:
                value = float(text)
            except (TypeError, ValueError):
                raise InputError(f"--set {key}={text}: cannot parse {text!r} as a number") from None
            kwargs[target] = math.radians(value) if key.endswith("_deg") else value
            typed[target] = f"{key}={text}"
        try:
            return dataclasses.replace(base, **kwargs) if base is not None else cls(**kwargs)
        except ParameterError as e:
            where = f"--set {typed[e.field]}: " if e.field in typed else ""
            raise InputError(f"{where}{e}") from None


#: parameter classes by model name: filled by the registry of legs (bipedmj.legs) as each
#: leg is loaded or registered
MODELS: dict[str, type[ModelParams]] = {}


def shown(x) -> str:
    """A value for a message: a numpy scalar as the Python number it holds ("inf", not
    "np.float64(inf)")."""
    item = getattr(x, "item", None)
    if item is not None and getattr(x, "shape", None) == ():
        x = item()
    return repr(x)


def check_touchdown(v: float, delta: float) -> None:
    """Validate a stride's start on the section, as a map's ``step`` takes it: numbers (a
    bool is none), a speed > 0 m/s and a descending direction in [0, pi) rad (beyond pi/2
    backwards: BACKDROPPED). A non-finite value passes: its stride is the classified
    outcome NUMERICAL (NONFINITE)."""
    if type(v) is float and type(delta) is float and 0.0 < v < math.inf \
            and 0.0 <= delta <= 0.5 * math.pi:
        return  # the common case at a tenth of a microsecond (the stride costs ~15 us)
    if not is_real(v):
        raise InputError(f"v must be a number (m/s), got {shown(v)}")
    if not is_real(delta):
        raise InputError(f"delta must be a number (rad), got {shown(delta)}")
    if math.isfinite(v) and not v > 0:
        raise InputError(f"v must be > 0 m/s, got {shown(v)}")
    if math.isfinite(delta) and not 0.0 <= delta < math.pi:
        # (pi/2, pi): descending backwards, a classified BACKDROPPED before any stance
        raise InputError(f"delta must lie in [0, pi) rad (a descending touchdown), got "
                         f"{shown(delta)}")


def check_gait(v0: float, phi0: float, delta0: float = 0.0) -> None:
    """Validate a touchdown condition: speed (m/s), leg angle and velocity direction (rad)."""
    for name, value in (("v0", v0), ("phi0", phi0), ("delta0", delta0)):
        if not (is_real(value) and math.isfinite(value)):
            raise InputError(f"{name} must be a finite number, got {shown(value)}")
    if not v0 > 0:
        raise InputError(f"v0 must be > 0 m/s, got {shown(v0)}")
    if not 0.0 <= phi0 < math.pi / 2:
        raise InputError(f"phi0 must lie in [0 deg, 90 deg), got {math.degrees(phi0):g} deg")
    if not 0.0 <= delta0 <= math.pi / 2:  # the section: touchdown height, descending
        raise InputError(f"delta0 must lie in [0 deg, 90 deg] (a descending touchdown), got "
                         f"{math.degrees(delta0):g} deg")
