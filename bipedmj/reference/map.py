"""The reference engine's return map: the compiled stride behind the ReturnMap protocol."""

from __future__ import annotations

import dataclasses
import math
import threading

import numpy as np

from .. import legs
from ..errors import InputError
from ..params import ModelParams, check_gait, check_touchdown, is_real
from ..section import (
    NUMERICAL,
    OK,
    PERIODIC,
    R_STRIDE_CAP,
    RUNNING,
    LiftoffState,
    Outcome,
    Reason,
    SimulationResult,
    Stride,
    touchdown_velocity,
)
from ..slots import P_GROUND, P_R0
from .buffer import Buffer, new_buffer, set_constants
from .kernels import kernels
from .layout import (
    O_APEX,
    O_DPHI_LO,
    O_DPHI_TD,
    O_DRHO_LO,
    O_DRHO_TD,
    O_F_PEAK,
    O_LIFTED,
    O_PHI_LO,
    O_REASON,
    O_RHO_LO,
    O_RHO_MIN,
    O_T_FLIGHT,
    O_T_STANCE,
    O_VX,
    O_VY,
)


class ReferenceMap:
    """The reference engine's return map (compiled stance, analytic flight).

    Thread-safe. A call of the map holds the GIL for the whole compiled stride (the entries
    are compiled without ``nogil``) and takes its results from the kernel's return value,
    so calls need no lock (a ``with lock`` cost about 0.3 us, 6 % of a SLIP stride from
    Python). The methods that read the kernel's output array after it returns (``step``,
    ``stance_trajectory``, ``iterate``) run one at a time, under a lock, on a buffer of their
    own, whose parameters are copied from ``p`` at each call.
    """

    engine = "reference"

    def __init__(self, params: ModelParams, phi0: float, *, v_scale: float = 5.0,
                 rtol: float | None = None, atol: float | None = None) -> None:
        check_gait(v_scale, phi0)
        self.leg = legs.of(params)
        if rtol is None:
            rtol = self.leg.reference_rtol
        for name, tol in (("rtol", rtol), ("atol", atol)):
            if tol is not None and not (is_real(tol) and 0.0 < tol < 1e-2):
                raise InputError(f"{name} must lie in (0, 1e-2), got {tol!r}")
        self.params = params
        self.phi0 = float(phi0)
        self.v_scale = float(v_scale)
        self.rtol = float(rtol)
        self.atol = float(rtol if atol is None else atol)
        #: the calls' buffer (work, output, constants, parameters: buffer.new_buffer); ``p``,
        #: a view of it, is the map's packed parameters, which the other methods copy
        self._buf = self._new_buffer(self.leg.pack(params))
        self.p = self._buf.p
        self._kernels = kernels(self.leg.name, self.leg.reference)
        self._map = None
        self._own = None  # the locked methods' buffer, made on first use
        self._lock = threading.Lock()

    def __reduce__(self):
        # pickled or copied, a map is made anew from what defines it (its compiled kernels,
        # buffers and lock are the process's own): copy.copy shared the buffer before, so
        # two threads on the "copies" overwrote each other's strides
        return _rebuilt, (self.params, self.phi0, self.v_scale, self.rtol, self.atol)

    def _new_buffer(self, p: np.ndarray, n_traj: int = 0) -> Buffer:
        return new_buffer(self.leg.reference.memory.work_rows, p,
                          (self.v_scale, self.phi0, self.rtol, self.atol), n_traj)

    def aim(self, phi0: float, v_scale: float) -> ReferenceMap:
        """This map moved, in place, to leg angle phi0 (rad) and speed scale v_scale (m/s);
        returns it. A continuation whose every stride has its own (phi0, v) pays no new map
        for each (a new muscle map's Python and fresh buffer added a fifth to its stride);
        the strides are a new map's, bit for bit (tests/test_continuation2d.py). Not while
        another thread calls the map."""
        check_gait(v_scale, phi0)
        self.phi0, self.v_scale = float(phi0), float(v_scale)
        constants = (self.v_scale, self.phi0, self.rtol, self.atol)
        for b in (self._buf, self._own):
            if b is not None:
                set_constants(self.leg.reference.memory.work_rows, b.buf, constants)
        return self

    @property
    def time_unit(self) -> float:
        """Seconds per unit of the kernels' dimensionless time, r0 / v_scale."""
        return float(self.p[P_R0]) / self.v_scale  # (inf, not a warning, at v ~ 1e-320)

    def _buffer(self, ground: float = 0.0, n_traj: int = 0) -> Buffer:
        """The locked methods' buffer (one of ``n_traj`` trajectory rows made for the call),
        its parameters copied from the map's and the ground height set; the caller holds
        the lock."""
        if n_traj:
            own = self._new_buffer(self.p, n_traj)
        else:
            if self._own is None:
                self._own = self._new_buffer(self.p)
            own = self._own
            own.p[:] = self.p
        own.p[P_GROUND] = ground
        return own

    def _run(self, v: float, delta: float, ground: float = 0.0, n_traj: int = 0
             ) -> tuple[int, Buffer]:
        """The return map's entry on a buffer of the locked methods (the caller holds the
        lock): (outcome code, the buffer, whose out and traj hold the stride)."""
        own = self._buffer(ground, n_traj)
        return self._kernels.map(own.buf, v, delta)[0], own

    def __call__(self, v: float, delta: float) -> tuple[int, float, float]:
        """Fast path: (outcome code, v', delta'), in one compiled call."""
        if self._map is None:  # made on first use (loaded, or compiled once per install)
            self._map = self._kernels.map
        return self._map(self._buf.buf, v, delta)

    def step(self, v: float, delta: float, ground: float = 0.0) -> Stride:
        """One stride; ``ground``: height (m) of the ground at its closing touchdown above
        the ground it started on (a step or an obstacle). InputError for a start off the
        section (an upward touchdown, a bool for a speed)."""
        check_touchdown(v, delta)
        if not ((type(ground) is float or is_real(ground)) and math.isfinite(ground)):
            raise InputError(f"ground must be a finite height (m), got {ground!r}")
        with self._lock:
            code, own = self._run(v, delta, ground)
            s = self._stride_from_out(code, own.out)
        return dataclasses.replace(s, ground=float(ground) if code == OK else math.nan)

    def stance_trajectory(self, v: float, delta: float, n_max: int = 20000
                          ) -> tuple[Stride, np.ndarray]:
        """The stride and its stance: rows (t [s], rho, phi, rho', phi', act, l_ce/l_opt) at
        touchdown, then per accepted step four rows at its Gauss-Legendre nodes (the step's
        dense output at ``stance.GAUSS_X``) and one at its end; the last is lift-off."""
        with self._lock:
            code, own = self._run(v, delta, n_traj=n_max)
            stride = self._stride_from_out(code, own.out)
        traj = own.traj
        rows = traj[:, 0]
        n = 1 + int(np.argmax(~(rows[1:] > 0))) if n_max > 1 else 1
        out = traj[:n].copy()
        out[:, 0] *= self.time_unit
        return stride, out

    def _stride_from_out(self, code: int, o: np.ndarray) -> Stride:
        tscale = self.time_unit
        r0 = self.p[P_R0]
        ok = code == OK
        lo = None
        if o[O_LIFTED]:
            lo = LiftoffState(o[O_RHO_LO], o[O_PHI_LO], o[O_DRHO_LO], o[O_DPHI_LO])
        return Stride(
            outcome=Outcome(code),
            v=math.hypot(o[O_VX], o[O_VY]) * self.v_scale if ok else math.nan,
            delta=math.atan2(-o[O_VY], o[O_VX]) if ok else math.nan,
            t_stance=o[O_T_STANCE] * tscale,
            t_flight=o[O_T_FLIGHT] * tscale,
            liftoff=lo,
            touchdown_drho=o[O_DRHO_TD],
            touchdown_dphi=o[O_DPHI_TD],
            peak_force=o[O_F_PEAK],
            min_leg_length=o[O_RHO_MIN] * r0,
            apex_height=o[O_APEX] * r0,
            reason=Reason(int(o[O_REASON])),
        )

    def iterate(self, v0: float, delta0: float, *, time: float, strides: int, tol: float,
                max_period: int) -> SimulationResult:
        """Forward iteration in the compiled loop (the rules of bipedmj.convergence).

        ``v0`` must be this map's ``v_scale`` (the loop's time unit is r0 / v0).
        """
        if v0 != self.v_scale:
            raise ValueError(f"iterate needs v0 == v_scale ({self.v_scale}), got {v0}")
        t_max = time / self.time_unit
        cap = min(strides, stride_cap(self.params, v0, time))
        td = np.zeros((cap + 1, 5))
        with self._lock:
            own = self._buffer()
            code, reason, k, period, t_fail, lifted = self._kernels.simulate(
                own.p, v0, (*touchdown_velocity(1.0, delta0), self.phi0),
                (t_max, cap, tol, max_period), (self.rtol, self.atol), td,
                (own.out, own.traj, own.work))
        td = td[:k + 1]
        tu = self.time_unit
        with np.errstate(over="ignore", invalid="ignore"):  # an extreme v0's inf * 0: NaN,
            rows = np.column_stack([td[:, 0] * tu, td[:, 1] * v0, td[:, 2]])  # as classified
        rows[0, 0] = 0.0  # the first touchdown is the clock's origin, whatever the unit
        events = [(rows[j, 0], rows[j, 0] + td[j + 1, 3] * tu, td[j + 1, 3] * tu,
                   td[j + 1, 4] * tu, OK) for j in range(k)]
        if code not in (RUNNING, PERIODIC):  # the failing stride
            events.append((rows[-1, 0], rows[-1, 0] + t_fail * tu if lifted else math.nan,
                           t_fail * tu, math.nan, code))
        if code == RUNNING and period == 0 and k >= cap and cap < strides and rows[-1, 0] < time:
            code, reason = NUMERICAL, R_STRIDE_CAP  # strides shorter than the cap allows
        return SimulationResult(self.params.model, self.engine, Outcome(code), k,
                                float(rows[-1, 0]), rows, period, Reason(reason),
                                np.array(events, dtype=float).reshape(-1, 5))


def stride_cap(params: ModelParams, v0: float, time: float) -> int:
    """Most strides a run of ``time`` seconds may take: generous (a stride lasts at least its
    stance, more than ~0.02 r0/v), bounded so the touchdown array stays small."""
    return int(min(1_000_000, max(1000, 50 * time * max(v0, 1.0) / params.touchdown_length)))


def _rebuilt(params, phi0, v_scale, rtol, atol) -> ReferenceMap:
    """A map equal to a pickled or copied one (ReferenceMap.__reduce__)."""
    return ReferenceMap(params, phi0, v_scale=v_scale, rtol=rtol, atol=atol)
