"""One array for everything a call of the reference's return map reads and writes.

A call from Python pays numba's dispatch for every argument: unboxing an array costs about
0.1 us, a float 17 ns, against a SLIP stride of 4 us inside numba. The map's entry therefore
takes one array and the touchdown state: the stance's work (:func:`.dop853.new_work`), the
stride's output (``layout.N_OUT``), the map's constants (its speed scale, leg angle and
tolerances: ``H_*``), an optional stance trajectory (``n_traj`` rows of 7) and the packed
parameters, in that order. :func:`new_buffer` makes it with views of its parts for Python;
the compiled entry splits it again (:func:`split`).
"""

from __future__ import annotations

from typing import NamedTuple

import numba as nb
import numpy as np

from .layout import N_OUT, W_COLS, W_ROWS

#: the map's constants in the buffer, after the output
H_VS, H_PHI0, H_RTOL, H_ATOL, H_NTRAJ = range(5)
N_HEAD = 5
#: columns of a stance trajectory row (t, rho, phi, rho', phi', act, l_ce/l_opt)
TRAJ_COLS = 7


class Buffer(NamedTuple):
    """An entry's array and the views of its parts."""

    buf: np.ndarray
    work: np.ndarray
    out: np.ndarray
    traj: np.ndarray
    p: np.ndarray


def new_buffer(memory_rows: int, p: np.ndarray, constants: tuple[float, float, float, float],
               n_traj: int = 0) -> Buffer:
    """A buffer for a leg whose memory needs ``memory_rows`` work rows, holding a copy of the
    packed parameters ``p``, the map's ``constants = (vs, phi0, rtol, atol)`` and room for
    ``n_traj`` trajectory rows; its parts are the views :func:`split` makes of it."""
    head = (W_ROWS + memory_rows) * W_COLS + N_OUT
    buf = np.zeros(head + N_HEAD + n_traj * TRAJ_COLS + p.size)
    set_constants(memory_rows, buf, constants)
    buf[head + H_NTRAJ] = n_traj
    work, out, traj, p_view, _ = getattr(split, "py_func", split)(memory_rows, buf)
    p_view[:] = p
    return Buffer(buf, work, out, traj, p_view)


def set_constants(memory_rows: int, buf: np.ndarray,
                  constants: tuple[float, float, float, float]) -> None:
    """Write the map's constants (vs, phi0, rtol, atol) into a :func:`new_buffer`."""
    head = (W_ROWS + memory_rows) * W_COLS + N_OUT
    buf[head + H_VS], buf[head + H_PHI0], buf[head + H_RTOL], buf[head + H_ATOL] = constants


@nb.njit(inline="always")
def split(memory_rows, buf):
    """(work, out, traj, p, (vs, phi0, rtol, atol)): the parts of a :func:`new_buffer`."""
    rows = W_ROWS + memory_rows
    n_work = rows * W_COLS
    head = n_work + N_OUT
    n_traj = int(buf[head + H_NTRAJ])
    at = head + N_HEAD + n_traj * TRAJ_COLS
    constants = (buf[head + H_VS], buf[head + H_PHI0], buf[head + H_RTOL], buf[head + H_ATOL])
    return (buf[:n_work].reshape((rows, W_COLS)), buf[n_work:head],
            buf[head + N_HEAD:at].reshape((n_traj, TRAJ_COLS)), buf[at:], constants)
