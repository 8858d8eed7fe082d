"""One run per output: an exclusive lock on ``<out>.lock`` held for the run's whole life.

The lock is ``flock(2)`` on a small file beside the output, so the operating system releases
it when the process ends in any way (SIGKILL and the OOM killer included): a stale lock file
never blocks a rerun. A second run on the same output is refused at once, naming the process
that holds it. The file is removed when the run ends; a run that finds the lock file replaced
under it (removed by the holder between its open and its lock) starts over, so two runs can
never both believe they hold it.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import socket
import stat
import sys
import time

from ..errors import InputError


def lock_path(out: str) -> str:
    return f"{out}.lock"


def _is_lock_note(fd: int) -> bool:
    """Whether the open file holds a note of this module's (``pid N on HOST ...``)."""
    head = os.pread(fd, 64, 0)
    return head.startswith(b"pid ") or head == b""


def _holder(path: str) -> str:
    try:
        with open(path) as fh:
            text = fh.read().strip()
    except OSError:
        return "another process"
    return text or "another process"


@contextlib.contextmanager
def output_lock(out: str):
    """Hold the lock of ``out`` for the ``with`` block; InputError if another run holds it."""
    path = lock_path(out)
    while True:
        try:  # never through a link: the file is written and removed
            fd = os.open(path, os.O_RDWR | os.O_CREAT | os.O_NOFOLLOW | os.O_NONBLOCK, 0o644)
        except OSError as e:
            raise InputError(f"cannot create the lock file {path}: {e.strerror}") from None
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode) or (st.st_size and not _is_lock_note(fd)):
            os.close(fd)
            raise InputError(f"{path} exists and is not a bipedmj lock file; move it away")
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            raise InputError(f"{out} is being written by another run ({_holder(path)}); "
                             f"wait for it to finish or stop it") from None
        try:
            same = os.fstat(fd).st_ino == os.stat(path).st_ino
        except FileNotFoundError:
            same = False
        if same:
            break
        os.close(fd)  # the holder removed the file after we opened it: take the new one
    try:
        note = (f"pid {os.getpid()} on {socket.gethostname()}, since "
                f"{time.strftime('%Y-%m-%d %H:%M:%S')}: {' '.join(sys.argv)}")[:500]
        with contextlib.suppress(OSError):
            os.ftruncate(fd, 0)
            os.write(fd, note.encode(errors="replace") + b"\n")
        yield path
    finally:
        with contextlib.suppress(OSError):
            os.remove(path)  # while still locked: a waiting opener sees a new inode
        os.close(fd)
