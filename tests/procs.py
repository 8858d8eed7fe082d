"""Processes as /proc shows them (Linux): the tests' way to find a sweep's workers and to
tell whether they are still alive."""

from __future__ import annotations

import os


def children(pid: int) -> list[int]:
    """The pids of the processes whose parent is ``pid``."""
    kids = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as fh:
                    ppid = int(fh.read().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
            if ppid == pid:
                kids.append(int(entry))
    return kids


def alive(pid: int) -> bool:
    """Whether ``pid`` runs (a zombie, already ended, does not)."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


#: the processes the tests started (spawn), ended by their process group after each test
_SPAWNED: list = []


def _child_signals() -> None:
    """In the child before exec: SIGINT back to its default. A job that a shell started in
    the background (``nohup bash .ci/run &``) inherits SIGINT ignored, and Python then
    installs no KeyboardInterrupt handler, so a test's Ctrl-C would not reach the run."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)


def spawn(argv, **kw):
    """subprocess.Popen with the signal dispositions the tests rely on, in a process group of
    its own, which reap() ends (pass or fail: no sweep or worker outlives its test)."""
    import subprocess

    proc = subprocess.Popen(argv, preexec_fn=_child_signals, start_new_session=True, **kw)
    _SPAWNED.append(proc)
    return proc


def reap() -> None:
    """SIGKILL every process group spawn() started that still has a member, and wait."""
    import signal

    while _SPAWNED:
        proc = _SPAWNED.pop()
        try:
            os.killpg(proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        try:
            proc.wait(timeout=10)
        except Exception:  # noqa: BLE001 - a test already failed; do not hide it
            pass
        for stream in (proc.stdout, proc.stderr, proc.stdin):
            if stream is not None:
                stream.close()
