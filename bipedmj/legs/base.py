"""What a leg is: the record every leg module fills in, and the packed-vector slots all share.

A leg module (``bipedmj/legs/slip.py``, or a researcher's own file) defines, once, everything
about its leg and publishes it as one :class:`Leg`:

* its parameter dataclass (a :class:`bipedmj.params.ModelParams` with units, sources and
  bounds in its fields' metadata) and :meth:`Leg.pack`, the float64 vector its compiled
  functions read (the shared slots ``P_R0, P_MASS, P_G, P_GROUND`` first, its own from
  ``P_LEG`` on);
* its compiled functions for the reference's stance (:func:`reference_leg`) and for the
  MuJoCo engine: force law, lift-off event, extra states and their
  rates, the step bounds of its stiffness;
* whether it conserves energy (and its elastic energy if it does), hence the dimension of
  its touchdown map;
* its MJCF file and visual, its engine settings, its figure colour and label.

Nothing outside the leg modules asks which leg it has: everything reads these fields.
"""

from __future__ import annotations

import dataclasses
import os
import posixpath
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ..params import ModelParams
from ..slots import MAX_PARAMS, P_G, P_LEG, P_MASS, P_R0

if TYPE_CHECKING:
    from .._static import Static


def reference_leg(name: str, *, n_states: int, touchdown, rhs, liftoff, report,
                  memory: Static, tangential=None, rough=None) -> Static:
    """A leg's compiled functions for the reference stance, as the record the kernels are
    specialised on (:mod:`bipedmj._static`); ``p`` is the packed vector, ``y`` the stance
    state (rho, phi, rho', phi', then the leg's own states, dimensionless, time unit
    r0/v_s), ``vs`` the speed scale (m/s):

    * ``n_states``: the stance state's length, 4 + the leg's own states (at most 6);
    * ``touchdown(p, y)``: set the leg's own states y[4:n_states] at touchdown;
    * ``rhs(p, vs, md, t, y, dy, line) -> F``: the compressive leg force (N), continued
      smoothly past lift-off, with the rates of the leg's own states into dy[4:] (``md``
      the frozen mode, ``line`` the delay line window (times, rows, count));
    * ``liftoff(p, y) -> g``: positive while the leg is loaded, zero at lift-off;
    * ``report(p, y) -> (a, b)``: the leg's own states as trajectories and the lift-off
      record report them (the muscle: activation, CE length l_ce/l_opt; else 0, 0);
    * ``memory``: its memory and modes (:func:`bipedmj.legs.memoryless.memory`);
    * ``tangential(p, vs, y) -> T``: optional, a force (N) on the mass across the leg,
      positive forwards (in the direction of increasing phi: a hip torque tau gives tau / r);
    * ``rough(p) -> bool``: optional, is the force law not smooth where the leg unloads (a
      power law (1 - rho)^nu, nu != 1)? Then a step found to cross lift-off is re-taken to
      end just past it: the stages beyond a non-smooth lift-off spoil the step's solution
      before it, and its error estimate can miss that (a SLIP stride at nu = 1.0053 and
      rtol 1e-10 was 4.6e-7 m/s off, 200x its neighbours'; tests/test_smooth.py).
    """
    from .._static import Static  # numba: not imported by the registry's listing

    if not 4 <= n_states <= 6:
        raise ValueError(f"leg {name}: n_states must lie in 4..6, got {n_states}")
    from .memoryless import no_tangential, smooth

    return Static(f"{name}.reference", inline=True, n_states=n_states, touchdown=touchdown, rhs=rhs,
                  liftoff=liftoff, report=report, memory=memory, rough=rough or smooth,
                  tangential=tangential or no_tangential, torque=tangential is not None,
                  lift=Static(f"{name}.liftoff", inline=True, value=liftoff))


def engine_leg(name: str, *, force, place, liftoff, n_act: int = 0, n_userdata: int = 0,
               step=None, land=None, touchdown=None, feedback=None, after_step=None,
               finite=None, act_dyn=None, tangential=None) -> Static:
    """A leg's compiled functions for the MuJoCo engine (:mod:`bipedmj.engine.kernels`), as
    a record the engine's stride and callbacks are specialised on. ``p`` is the packed
    vector, ``r`` the leg length (m), ``rdot`` its rate (m/s), ``t`` the time since
    touchdown (s), ``s`` the leg's own states in ``mjData.act`` (``n_act`` of them from the
    leg actuator's first), ``ext`` the leg's own ``n_userdata`` userdata slots:

    * ``force(p, r, rdot, s) -> F``: the compressive leg force (N), continued smoothly past
      lift-off (the control callback applies it along the leg);
    * ``tangential(p, r, rdot, s) -> T``: optional, a force (N) on the mass across the leg,
      positive forwards (a hip torque tau between leg and body: T = tau / r);
    * ``place(p, r, phi) -> (qa, ql)``: the MJCF joints (leg angle, leg length: slider or
      knee) of a leg of length r at angle phi;
    * ``liftoff(p, r, rdot, s) -> (g, dg/dt)``: the lift-off event function, positive while
      loaded, and its time derivative;
    * ``step(p, r, rdot, t, s, theta) -> h``: the leg's own bound on the next stance step
      (1e300: none); ``land(p, t, h) -> h``: the step cut to land on the leg's breakpoints;
    * ``touchdown(p, r, rdot, s, ext)``: its states at touchdown; ``feedback(p, t, ext)``:
      before a stance step from t (the muscle's feedback switch-on);
      ``after_step(p, t, h, r, rdot, s, ext) -> ok``: after an accepted step (False: its
      memory overflowed); ``finite(s) -> ok``: are its states steppable;
    * ``act_dyn(p, r, t, s, sdot, ext)``: the rates of its states in stance (mjcb_act_dyn).

    Hooks not given are those of a leg without states (:mod:`.memoryless`).
    """
    from .._static import Static
    from . import memoryless as ml

    hooks = dict(step=step or ml.no_step, land=land or ml.no_land,
                 touchdown=touchdown or ml.no_touchdown, feedback=feedback or ml.no_feedback,
                 after_step=after_step or ml.no_after_step, finite=finite or ml.no_finite,
                 act_dyn=act_dyn or ml.no_act_dyn,
                 tangential=tangential or ml.no_engine_tangential, torque=tangential is not None)
    if n_act and act_dyn is None:
        raise ValueError(f"leg {name}: a leg with activation states needs act_dyn")
    return Static(f"{name}.engine", force=force, place=place, liftoff=liftoff,
                  n_act=int(n_act), n_userdata=int(n_userdata), **hooks)


@dataclass(frozen=True)
class Leg:
    """Everything about one leg (module doc). Register it with :func:`bipedmj.register_leg`
    or through the ``bipedmj.legs`` entry-point group."""

    name: str                               #: the CLI's model name, e.g. "slip"
    params: type[ModelParams]               #: its parameter dataclass
    summary: str                            #: one line for ``bipedmj params`` and the CLI
    pack: Callable[[ModelParams], np.ndarray]  #: parameters -> packed float64 vector
    reference: Static                       #: compiled functions of the reference stance
    #:                                         (:func:`reference_leg`)
    engine: Any                             #: compiled functions of the MuJoCo engine
    #: its MJCF model file (in bipedmj.models, e.g. "slip/slip.xml", or a path); its scene
    #: (floor, light, camera) is the file ``scene.xml`` beside it (:attr:`scene`)
    mjcf: str
    #: set the file's geometry from the parameters: setup(spec, params) on a mujoco.MjSpec
    setup_spec: Callable[[Any, ModelParams], None]
    #: its engine settings: a dict of engine.map.Settings' fields (stance_step, flight_step,
    #: theta: s, s, dimensionless)
    engine_settings: Any = None
    conservative: bool = False              #: does its stance conserve energy?
    #: its elastic energy (J) at leg length r (m): energy(params, r); conservative legs only
    energy: Callable[[ModelParams, float], float] | None = None
    #: its compressive axial force (N), plain Python: force(params, r, state=0, rdot=0) at leg
    #: length r (m), lengthening rate rdot (m/s) and, for a leg with states of its own, the
    #: one that sets its force (the muscle: l_ce/l_opt); 0 in extension
    force: Callable[..., float] | None = None
    #: its force across the leg (N, on the body, positive forwards), plain Python:
    #: cross_force(params, r); None for a leg that has none (a hip torque tau gives tau / r)
    cross_force: Callable[..., float] | None = None
    reference_rtol: float = 1e-10           #: the reference integrator's default tolerance
    label: str = ""                         #: figure label (default: the name)
    colour: str = "C0"                      #: figure colour
    visual: str | None = None               #: its visual MJCF (render), in bipedmj.models
    presets: Mapping[str, tuple[str, dict[str, float]]] = field(default_factory=dict)
    #: extra userdata the engine reserves for the leg (the muscle's delay line)
    engine_userdata: int = 0
    #: the name of the MJCF actuator whose activations carry the leg's own states, if any
    actuator: str | None = None
    #: joints of the leg in the MJCF: (the one at the foot setting the leg angle, the one
    #: setting its length: a slider or a knee)
    joints: tuple[str, str] = ("leg_angle", "leg_length")
    #: its default gait (v0 m/s, phi0 deg, delta0 deg): a touchdown state of its periodic
    #: orbit, its MJCF's keyframe ``touchdown`` and the ``view`` command's default
    gait: tuple[float, float, float] = (5.0, 22.0, 0.0)
    #: plain-Python extras a leg's consumers may read (documented by the leg)
    extras: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not self.name.isidentifier() or self.name != self.name.lower():
            raise ValueError(f"a leg's name must be a lower-case identifier, got {self.name!r}")
        if not (isinstance(self.params, type) and issubclass(self.params, ModelParams)):
            raise TypeError(f"leg {self.name}: params must be a ModelParams subclass")
        if self.params.model != self.name:
            raise ValueError(f"leg {self.name}: its parameter class says model "
                             f"{self.params.model!r}")
        if self.conservative and self.energy is None:
            raise ValueError(f"leg {self.name}: a conservative leg needs its energy function")
        if not self.label:
            object.__setattr__(self, "label", self.name)

    @property
    def has_states(self) -> bool:
        """Has the leg stance states of its own (the muscle's activation and CE length)?"""
        return self.reference.n_states > 4

    @property
    def scene(self) -> str:
        """Its MJCF scene: ``scene.xml`` beside its model file (which the scene includes)."""
        return posixpath.join(posixpath.dirname(self.mjcf.replace(os.sep, "/")), "scene.xml")

    @property
    def map_dim(self) -> int:
        """Dimension of its touchdown map: 1 (speed is conserved) or 2 (v and delta)."""
        return 1 if self.conservative else 2

    def with_values(self, **values: Any) -> Leg:
        return dataclasses.replace(self, **values)


def pack_common(params: ModelParams, n: int) -> np.ndarray:
    """A packed vector of length n with the shared slots filled (ground height 0)."""
    if not P_LEG <= n <= MAX_PARAMS:
        raise ValueError(f"a packed vector needs {P_LEG}..{MAX_PARAMS} slots, got {n}")
    p = np.zeros(n)
    p[P_R0] = params.touchdown_length
    p[P_MASS] = params.mass
    p[P_G] = params.gravity
    return p
