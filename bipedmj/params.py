"""Frozen parameter sets of the three running models, validated once at construction.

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


def _f(default: float, unit: str, doc: str, source: str, *, deg: bool = False,
       derived: bool = False) -> Any:
    """A parameter field. ``derived``: NaN (the default) means "derived from the others"."""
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
            raise ParameterError(f.name, f"{f.name} must be a number, got {value!r}")
        if math.isnan(value) and f.metadata.get("derived"):
            continue
        if not math.isfinite(value):
            raise ParameterError(f.name, f"{f.name} must be finite, got {value!r}")


def _positive(obj: Any, *names: str) -> None:
    for name in names:
        value = getattr(obj, name)
        if not value > 0:
            raise ParameterError(name, f"{name} must be > 0, got {value!r}")


def _require(ok: bool, name: str, message: str) -> None:
    """Raise a ParameterError for field ``name`` unless ``ok``."""
    if not ok:
        raise ParameterError(name, message)


def _angle_in(obj: Any, name: str, lo: float, hi: float) -> None:
    """An angle field (rad) in the open interval (lo, hi); the message speaks degrees, the unit
    in which every angle parameter is addressed on the command line (``<name>_deg``)."""
    value = getattr(obj, name)
    _require(lo < value < hi, name,
             f"{name}_deg must lie in ({math.degrees(lo):g}, {math.degrees(hi):g}) deg, got "
             f"{math.degrees(value):.6g} deg ({name} = {value:.6g} rad)")


@dataclass(frozen=True)
class ModelParams:
    """Fields every model shares. Subclasses add their leg."""

    model: ClassVar[str] = ""

    mass: float = _f(80.0, "kg", "body mass, lumped in the centre of mass",
                     "Seyfarth, Geyer & Herr 2003 (J Exp Biol 206:2547)")
    gravity: float = _f(9.81, "m/s^2", "gravitational acceleration", "standard")

    def __post_init__(self) -> None:
        _check_finite(self)
        _positive(self, "mass", "gravity")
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


@dataclass(frozen=True)
class SlipParams(ModelParams):
    """Spring-mass model (SLIP): f_leg = (1 - rho)^nu, eqs. (3)-(4)."""

    model: ClassVar[str] = "slip"

    leg_length: float = _f(1.0, "m", "rest (= touchdown) leg length r0",
                           "Seyfarth, Geyer, Blickhan & Lipfert 2002 (J Biomech 35:649)")
    stiffness: float = _f(20000.0, "N/m", "leg stiffness k", "Seyfarth et al. 2002")
    exponent: float = _f(1.0, "1", "exponent nu of f = (1 - rho)^nu, eq. (4); 1 is eq. (3)",
                         "paper eq. (3); nu != 1 is the paper's uninvestigated extension")

    def _validate(self) -> None:
        _positive(self, "leg_length", "stiffness", "exponent")

    @property
    def touchdown_length(self) -> float:
        return self.leg_length

    def reference_force(self) -> float:
        return self.stiffness * self.leg_length


@dataclass(frozen=True)
class SegmentedParams(ModelParams):
    """Passive two-segment leg with a linear knee torsion spring, eqs. (5)-(6)."""

    model: ClassVar[str] = "segmented"

    segment_length: float = _f(0.5, "m", "length s of thigh and of shank",
                               "Geyer et al. 2003; Rummel & Seyfarth 2008")
    knee_rest_angle: float = _f(math.radians(170.0), "rad",
                                "torque-free knee angle psi0, also the touchdown knee angle",
                                "vibly/nslip re-implementation of Rummel & Seyfarth 2008", deg=True)
    knee_stiffness: float = _f(705.0, "N m/rad", "knee torsion-spring stiffness c",
                               "vibly/nslip re-implementation of Rummel & Seyfarth 2008")

    def _validate(self) -> None:
        _positive(self, "segment_length", "knee_stiffness")
        _angle_in(self, "knee_rest_angle", 0.0, math.pi)

    @property
    def touchdown_length(self) -> float:
        return 2.0 * self.segment_length * math.sin(0.5 * self.knee_rest_angle)

    def reference_force(self) -> float:
        # torque per radian over the segment length: the force scale of eq. (6)
        return self.knee_stiffness / self.segment_length


#: Source of the muscle defaults found by the activation search (README, "Muscle defaults").
_TUNED = "bipedmj tune muscle --objective area (seed 0, 720 evaluations), rounded"


@dataclass(frozen=True)
class MuscleParams(ModelParams):
    """Two-segment leg driven by one muscle-tendon complex with delayed positive force feedback.

    The muscle of Geyer, Seyfarth & Blickhan 2003 (Proc R Soc B 270:2173) as read in public
    re-implementations (see README), at the paper's operating point: the CE rests at
    ``ce_touchdown_length`` (l_opt) at touchdown, where "primarily the nonlinearity of the
    force-strain-rate dependency has an effect" (paper, Sect. 2.3). The reference knee angle
    psi_ref is derived from the touchdown geometry, so it follows ``leg_length`` and
    ``segment_length``. Geyer et al.'s hopping sets are presets (:data:`PRESETS`).
    """

    model: ClassVar[str] = "muscle"

    segment_length: float = _f(0.5, "m", "length s of thigh and of shank", "Geyer et al. 2003")
    leg_length: float = _f(0.99, "m", "leg length at touchdown r0 (knee angle from geometry)",
                           "Geyer et al. 2003")
    lever_arm: float = _f(0.04, "m", "effective knee lever arm d of the MTC, eq. (7)",
                          "Geyer et al. 2003")
    mtc_ref_length: float = _f(0.5, "m", "MTC length l_ref at the reference knee angle",
                               "Geyer et al. 2003")
    knee_ref_angle: float = _f(math.nan, "rad",
                               "reference knee angle psi_ref: l_mtc = l_ref - d (psi - psi_ref); "
                               "nan (default): derived, the CE resting at ce_touchdown_length "
                               "at touchdown",
                               "derived (Geyer et al. 2003: 110 deg, preset geyer2003)",
                               deg=True, derived=True)
    ce_touchdown_length: float = _f(0.9286, "l_opt",
                                    "CE length at touchdown, at rest at stim0 (sets psi_ref "
                                    "unless knee_ref_angle is given)",
                                    _TUNED + "; paper Sect. 2.3: on the plateau of f_l")
    max_force: float = _f(22000.0, "N", "maximum isometric force F_max", "Geyer et al. 2003")
    ce_opt_length: float = _f(0.10, "m", "optimal CE length l_opt", "Geyer et al. 2003")
    se_slack_length: float = _f(0.40, "m", "SE slack length l_slack", "Geyer et al. 2003")
    ce_max_velocity: float = _f(1.2, "m/s", "maximum CE shortening velocity v_max (12 l_opt/s)",
                                "Geyer et al. 2003")
    fv_curvature: float = _f(5.0, "1", "force-velocity curvature K", "Geyer et al. 2003")
    fv_eccentric: float = _f(1.5, "1", "eccentric force-enhancement N", "Geyer et al. 2003")
    se_ref_strain: float = _f(0.04, "1", "SE strain at F_max: f_ee = (eps/eps_ref)^2",
                              "Geyer et al. 2003")
    fl_width: float = _f(0.4, "1", "width w of the force-length relation", "Geyer et al. 2003")
    fl_residual: float = _f(0.05, "1", "f_l at l_ce = l_opt (1 +- w): c = ln(this)",
                            "Geyer et al. 2003")
    activation_time: float = _f(0.01109, "s", "activation time constant T, eq. (10)",
                                _TUNED + " (Geyer et al. 2003: 0.01)")
    stim0: float = _f(0.2344, "1", "pre-stimulation STIM0, eq. (11)",
                      _TUNED + " (Geyer et al. 2003: 0.01-0.145, presets)")
    feedback_gain: float = _f(2.153, "1", "dimensionless reflex gain a = G F_max, eq. (11)",
                              _TUNED + " (Geyer et al. 2003: 1.84-2.94)")
    delay: float = _f(0.02923, "s", "reflex delay tau_delay, eq. (11)",
                      _TUNED + " (Geyer et al. 2003: 0.015)")
    fv_regularization: float = _f(0.95, "1",
                                  "fraction of the eccentric asymptote above which the inverse "
                                  "force-velocity relation is continued linearly",
                                  "this package (documented regularisation)")
    activation_floor: float = _f(1e-3, "1",
                                 "lower bound of act*f_l in the CE velocity inversion",
                                 "this package (documented regularisation)")

    def _validate(self) -> None:
        _positive(self, "segment_length", "leg_length", "lever_arm", "mtc_ref_length",
                  "max_force", "ce_opt_length", "se_slack_length", "ce_max_velocity",
                  "fv_curvature", "se_ref_strain", "fl_width", "activation_time", "delay",
                  "activation_floor")
        _require(self.leg_length < 2.0 * self.segment_length, "leg_length",
                 f"leg_length must be < 2*segment_length = {2 * self.segment_length:g} m "
                 f"(the segments can't reach it), got {self.leg_length:g} m")
        if math.isfinite(self.knee_ref_angle):
            _angle_in(self, "knee_ref_angle", 0.0, math.pi)
        _require(1.0 - self.fl_width < self.ce_touchdown_length < 1.0 + self.fl_width,
                 "ce_touchdown_length",
                 f"ce_touchdown_length must lie in (1 - fl_width, 1 + fl_width) = "
                 f"({1 - self.fl_width:g}, {1 + self.fl_width:g}) l_opt, got "
                 f"{self.ce_touchdown_length!r}")
        _require(self.fv_eccentric > 1.0, "fv_eccentric",
                 f"fv_eccentric must be > 1, got {self.fv_eccentric!r}")
        _require(0.0 < self.fl_residual < 1.0, "fl_residual",
                 f"fl_residual must lie in (0, 1), got {self.fl_residual!r}")
        _require(0.0 <= self.stim0 <= 1.0, "stim0", f"stim0 must lie in [0, 1], got {self.stim0!r}")
        _require(self.feedback_gain >= 0.0, "feedback_gain",
                 f"feedback_gain must be >= 0, got {self.feedback_gain!r}")
        _require(0.0 < self.fv_regularization < 1.0, "fv_regularization",
                 f"fv_regularization must lie in (0, 1), got {self.fv_regularization!r}")
        _require(self.activation_floor < 1.0, "activation_floor",
                 f"activation_floor must be < 1, got {self.activation_floor!r}")
        _require(self.touchdown_mtc_length > self.se_slack_length, "mtc_ref_length",
                 f"MTC length at touchdown {self.touchdown_mtc_length:g} m must exceed "
                 f"se_slack_length {self.se_slack_length:g} m")

    @property
    def touchdown_length(self) -> float:
        return self.leg_length

    @property
    def touchdown_knee_angle(self) -> float:
        """Knee angle psi at touchdown (rad), from rho = 2 s sin(psi/2)."""
        return 2.0 * math.asin(self.leg_length / (2.0 * self.segment_length))

    @property
    def reference_knee_angle(self) -> float:
        """psi_ref (rad): ``knee_ref_angle`` if given, else derived from the touchdown rest
        state: with the CE at lambda = ce_touchdown_length (l_opt) and v_ce = 0 at act =
        stim0, the SE carries f = max(stim0 f_l(lambda), activation_floor) (eqs. 8, 12), so
        l_mtc(psi_td) = lambda l_opt + l_slack (1 + eps_ref sqrt(f)) fixes psi_ref."""
        if math.isfinite(self.knee_ref_angle):
            return self.knee_ref_angle
        lam = self.ce_touchdown_length
        f_l = math.exp(math.log(self.fl_residual) * abs((lam - 1.0) / self.fl_width) ** 3)
        f = max(self.stim0 * f_l, self.activation_floor)
        l_mtc = lam * self.ce_opt_length + self.se_slack_length * (
            1.0 + self.se_ref_strain * math.sqrt(f))
        return self.touchdown_knee_angle + (l_mtc - self.mtc_ref_length) / self.lever_arm

    @property
    def touchdown_mtc_length(self) -> float:
        return self.mtc_ref_length - self.lever_arm * (self.touchdown_knee_angle
                                                       - self.reference_knee_angle)

    def reference_force(self) -> float:
        # F_max acting through the lever arm d on a segment of length s
        return self.max_force * self.lever_arm / self.segment_length


#: parameter classes by model name: the paper's three, and every leg registered with
#: bipedmj.legs (register_leg adds its class here)
MODELS: dict[str, type[ModelParams]] = {
    "slip": SlipParams,
    "segmented": SegmentedParams,
    "muscle": MuscleParams,
}


#: Geyer et al. 2003's geometry and activation dynamics (their hopping muscle)
_GEYER = {"knee_ref_angle": math.radians(110.0), "activation_time": 0.01, "delay": 0.015}
#: named parameter sets per model: (description, values over the defaults)
PRESETS: dict[str, dict[str, tuple[str, dict[str, float]]]] = {
    "muscle": {
        "geyer2003": ("Geyer et al. 2003's hopping muscle: psi_ref 110 deg, (STIM0, G) = "
                      "(0.01, 2.64/F_max); the CE at 0.62 l_opt at touchdown",
                      {**_GEYER, "stim0": 0.01, "feedback_gain": 2.64}),
        "geyer2003-stim0.03": ("Geyer et al. 2003's geometry with the published set "
                               "(STIM0, G) = (0.03, 2.94/F_max)",
                               {**_GEYER, "stim0": 0.03, "feedback_gain": 2.94}),
        "geyer2003-stim0.145": ("Geyer et al. 2003's geometry with the published set "
                                "(STIM0, G) = (0.145, 1.84/F_max)",
                                {**_GEYER, "stim0": 0.145, "feedback_gain": 1.84}),
        # full precision: the orbit's multiplier 1 - 1.3e-3 moves it ~750x any change of the
        # map, so the 2-4 digits the README rounds to would shift it by ~0.1 m/s
        "vmax": ("the fastest stable orbit of `tune muscle --objective vmax` (seed 0, 400 "
                 "evaluations; renders/tune-vmax/best.json): 11.535 m/s at phi0 9.25 deg",
                 {"stim0": 0.36910393536947506, "feedback_gain": 0.9403743909477652,
                  "activation_time": 0.008209994234031199, "delay": 0.0055191509319079245,
                  "ce_touchdown_length": 1.0223533976528956}),
    },
}


def preset_values(model: str, name: str) -> dict[str, float]:
    """The values of a named preset of ``model`` (InputError naming the known ones)."""
    known = PRESETS.get(model, {})
    if name not in known:
        names = ", ".join(known) or "none"
        raise InputError(f"unknown preset {name!r} for model {model}; known: {names}")
    return dict(known[name][1])


def params_for(model: str, preset: str | None = None, **values: float) -> ModelParams:
    """The parameters of ``model``: defaults, then the named ``preset``, then ``values``."""
    try:
        cls = MODELS[model]
    except KeyError:
        raise InputError(f"unknown model {model!r}; choose one of {', '.join(MODELS)}") from None
    base = preset_values(model, preset) if preset is not None else {}
    return cls(**{**base, **values})


def check_params(params: Any) -> None:
    """TypeError unless ``params`` is a model's parameter set (a :class:`ModelParams`)."""
    if not isinstance(params, ModelParams):
        hint = (f"; use params_for({params!r})" if isinstance(params, str) and params in MODELS
                else "")
        raise TypeError(f"params must be a model's parameters (a ModelParams such as "
                        f"SlipParams() or params_for('slip')), got {params!r}{hint}")


def check_gait(v0: float, phi0: float, delta0: float = 0.0) -> None:
    """Validate a touchdown condition: speed (m/s), leg angle and velocity direction (rad)."""
    for name, value in (("v0", v0), ("phi0", phi0), ("delta0", delta0)):
        if not (is_real(value) and math.isfinite(value)):
            raise InputError(f"{name} must be a finite number, got {value!r}")
    if not v0 > 0:
        raise InputError(f"v0 must be > 0 m/s, got {v0!r}")
    if not 0.0 <= phi0 < math.pi / 2:
        raise InputError(f"phi0 must lie in [0 deg, 90 deg), got {math.degrees(phi0):g} deg")
    if not 0.0 <= delta0 <= math.pi / 2:  # the section: touchdown height, descending
        raise InputError(f"delta0 must lie in [0 deg, 90 deg] (a descending touchdown), got "
                         f"{math.degrees(delta0):g} deg")
