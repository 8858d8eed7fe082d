"""A stride-to-stride controller of the muscle's activation: the paper's last sentence, the
activation "adapted during action by a feedback controller".

At each touchdown the controller measures the touchdown state x = (ln v, delta) and sets a
leg parameter u (by default STIM0, the pre-stimulation) for the coming stance by the linear
law u = u* + K (x - x*) about an orbit x* of the open-loop map at u*. The gain K is
designed on the touchdown map's linearisation x' - x* = A (x - x*) + B (u - u*) (central
differences on the map itself, the package's ``jacobian``; B from the map at u* -+ h):

* ``deadbeat``: both eigenvalues of A + B K at zero (Ackermann's formula; B and A B must
  span the plane);
* ``lqr``: the discrete LQR gain of the costs Q (on x) and R (on u).

:class:`ControlledMap` is the closed-loop touchdown map of either engine (a ReturnMap: the
analysis functions take it as they take any map); the parameter is clamped into ``bounds``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import InputError
from ..maps import make_map
from ..params import ModelParams
from ..section import OK, Stride
from .fixed_points import FD_RTOL, FD_STEP, jacobian

#: the step of B's central difference, relative to the parameter's value: large enough that
#: the map's integration error (rtol FD_RTOL) stays far below the response
U_STEP = 1e-3


@dataclass(frozen=True)
class StrideController:
    """u = u0 + gain . (ln v - ln v0, delta - delta0), clamped into bounds."""

    param: str
    u0: float
    v0: float
    delta0: float
    gain: tuple[float, float]
    bounds: tuple[float, float] = (0.0, 1.0)

    def u(self, v: float, delta: float) -> float:
        du = self.gain[0] * (math.log(v) - math.log(self.v0)) + self.gain[1] * (delta - self.delta0)
        return min(max(self.u0 + du, self.bounds[0]), self.bounds[1])


class ControlledMap:
    """The closed-loop touchdown map: each stride runs with the controller's parameter value
    for the touchdown state it starts from (a ReturnMap of the given engine)."""

    def __init__(self, params: ModelParams, phi0: float, controller: StrideController, *,
                 engine: str = "reference", v_scale: float | None = None) -> None:
        if controller.param not in type(params).__dataclass_fields__:
            raise InputError(f"the controller sets {controller.param!r}, not a parameter of "
                             f"the {params.model} leg")
        self.params, self.phi0, self.engine = params, float(phi0), engine
        self.controller = controller
        self.v_scale = controller.v0 if v_scale is None else v_scale

    def params_at(self, v: float, delta: float) -> ModelParams:
        """The leg of the stride from touchdown (v, delta): the nominal set with the
        controller's value of its parameter, its anatomy held (:func:`actuated`)."""
        return actuated(self.params, self.controller.param, self.controller.u(v, delta))

    def _map(self, v: float, delta: float):
        return fine_map(self.params_at(v, delta), self.phi0, self.engine, self.v_scale)

    def step(self, v: float, delta: float, **terrain) -> Stride:
        """One controlled stride (``terrain``: the engine's step options, e.g. the
        reference's ``ground`` height)."""
        return self._map(v, delta).step(v, delta, **terrain)

    def __call__(self, v: float, delta: float) -> tuple[int, float, float]:
        return self._map(v, delta)(v, delta)


def actuated(params: ModelParams, param: str, u: float) -> ModelParams:
    """The nominal leg with ``param`` = u and every derived parameter held at its nominal
    value (ModelParams.pinned): a controller of the muscle's STIM0 keeps psi_ref, so the
    MTC's touchdown length stays and the CE's touchdown length follows u (its rest state at
    act = u on that length), instead of the CE staying at ce_touchdown_length and the
    tendon's attachment moving."""
    return params.pinned().with_values(**{param: u})


def fine_map(params, phi0, engine, v):
    """The map the linearisation differences: the reference at FD_RTOL (as the package's
    multipliers), the MuJoCo engine at its settings."""
    opts = {"rtol": FD_RTOL} if engine == "reference" else {}
    return make_map(params, phi0, engine=engine, v_scale=v, **opts)


def linearisation(params: ModelParams, phi0: float, v: float, delta: float, *,
                  param: str = "stim0", engine: str = "reference"
                  ) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of the touchdown map about (v, delta) in x = (ln v, delta): A = dP/dx (step
    FD_STEP), B = dP/du for u the leg parameter ``param`` (step U_STEP relative)."""
    if param not in type(params).__dataclass_fields__:
        raise InputError(f"the controller sets {param!r}, not a parameter of the "
                         f"{params.model} leg")
    u0 = float(getattr(params, param))
    A = jacobian(fine_map(params, phi0, engine, v), v, delta, FD_STEP)
    du = U_STEP * max(abs(u0), 1e-3)
    out = []
    for s in (+1, -1):
        m = fine_map(actuated(params, param, u0 + s * du), phi0, engine, v)
        code, v1, d1 = m(v, delta)
        if code != OK:
            raise InputError(f"the map fails next to the orbit when {param} is moved by "
                             f"{du:g}: no linearisation")
        out.append((math.log(v1), d1))
    if A is None:
        raise InputError("the map fails next to the orbit: no linearisation")
    B = (np.array(out[0]) - np.array(out[1])) / (2 * du)
    return A, B.reshape(2, 1)


def deadbeat_gain(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """K with both eigenvalues of A + B K at zero (Ackermann): K = -[0 1] C^-1 A^2,
    C = [B, A B]."""
    C = np.hstack([B, A @ B])
    if abs(np.linalg.det(C)) < 1e-12 * max(1.0, np.abs(C).max() ** 2):
        raise InputError("the parameter cannot steer both directions of the touchdown state "
                         "(B and A B are parallel): no deadbeat gain")
    return -(np.array([[0.0, 1.0]]) @ np.linalg.inv(C) @ A @ A)


def lqr_gain(A: np.ndarray, B: np.ndarray, Q=None, R: float = 1.0) -> np.ndarray:
    """The discrete LQR gain (u = K x) of the costs x' Q x + R u^2."""
    from scipy.linalg import solve_discrete_are

    Q = np.eye(2) if Q is None else np.asarray(Q, dtype=float)
    P = solve_discrete_are(A, B, Q, np.array([[R]]))
    return -np.linalg.solve(np.array([[R]]) + B.T @ P @ B, B.T @ P @ A)


def design(params: ModelParams, phi0: float, v: float, delta: float, *, param: str = "stim0",
           method: str = "deadbeat", engine: str = "reference",
           bounds: tuple[float, float] = (0.0, 1.0)) -> StrideController:
    """A controller about the orbit (v, delta) of the open-loop map at the parameter's value
    in ``params``, its gain by ``method`` (deadbeat or lqr) on the map's linearisation."""
    if method not in ("deadbeat", "lqr"):
        raise InputError(f"unknown method {method!r}; choose deadbeat or lqr")
    A, B = linearisation(params, phi0, v, delta, param=param, engine=engine)
    K = deadbeat_gain(A, B) if method == "deadbeat" else lqr_gain(A, B)
    return StrideController(param, float(getattr(params, param)), float(v), float(delta),
                            (float(K[0, 0]), float(K[0, 1])), bounds)
