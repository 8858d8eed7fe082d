"""A sweep stopped by SIGTERM or SIGKILL leaves no worker process behind and resumes.

The sweep runs as a real `bipedmj sweep` command on a pool of two workers. Its first chunk
is computed at once; every later chunk is held up in the worker (a test hook, inherited by
the forked workers), so when the signal comes the workers are in the middle of a task --
the case in which a worker that merely waits for its next task would survive its parent.
The workers are found as the command's child processes in /proc (Linux).
"""

from __future__ import annotations

import signal
import subprocess
import sys
import time

import pytest
import xarray as xr
from procs import alive, children, spawn

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="uses /proc")

ARGS = ["sweep", "slip", "--v0", "4:6:4", "--phi0", "20:26:4", "--time", "5", "--workers", "2",
        "--chunk-size", "2", "--no-progress"]
#: runs the command with every chunk but the first held up for a minute in the workers
HELD = """
import sys, time
import bipedmj.sweep.executors as ex
real = ex.run_chunk
def held(spec, idx):
    if idx[0] > 0:
        time.sleep(60)
    return real(spec, idx)
ex.run_chunk = held
from bipedmj.cli import main
sys.exit(main(sys.argv[1:]))
"""


def _stop_and_check_workers(proc, sig, outlived: str) -> None:
    """Send ``sig`` to the command, whose two workers are busy with held tasks: it exits
    with the signal's status, and its workers (which would live on for a minute) are gone
    within 3 s."""
    workers = children(proc.pid)
    assert len(workers) == 2, workers
    proc.send_signal(sig)
    rc = proc.wait(timeout=30)
    assert rc == (143 if sig == signal.SIGTERM else -signal.SIGKILL), proc.communicate()
    t0 = time.monotonic()
    while any(alive(w) for w in workers) and time.monotonic() - t0 < 3:
        time.sleep(0.02)
    assert not [w for w in workers if alive(w)], outlived


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL], ids=["SIGTERM", "SIGKILL"])
def test_a_stopped_sweep_leaves_no_worker_and_resumes(tmp_path, sig):
    out = tmp_path / "s.nc"
    proc = spawn([sys.executable, "-c", HELD, *ARGS, "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            cwd=tmp_path)  # outside the checkout: the installed package
    deadline = time.monotonic() + 180  # a fresh machine compiles the kernels first
    while not list(tmp_path.glob("s.nc.partial-*/chunk-*.npz")):
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "no chunk saved in time"
        time.sleep(0.02)
    time.sleep(0.2)  # the workers take up their next (held) chunks
    _stop_and_check_workers(proc, sig, "a worker outlived its sweep")
    assert not out.exists()
    # the rerun (nothing held) starts from the checkpoint and finishes the sweep
    rerun = subprocess.run([sys.executable, "-m", "bipedmj", "-v", *ARGS, "--out", str(out)],
                           capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert rerun.returncode == 0, rerun.stderr
    assert "resuming" in rerun.stderr and "2 of 16 points done" in rerun.stderr
    assert not list(tmp_path.glob("s.nc.partial-*"))
    assert (xr.open_dataset(out)["outcome"].values >= 0).all()


#: a reproduction whose kernels all count as not compiled yet, each compile held up for a
#: minute in its (background) worker: the studies wait for them
HELD_COMPILE = """
import sys, time
import bipedmj.reproduce.warm as w
w.pending = lambda pairs: list(pairs)
def held(job):
    time.sleep(60)
    return " ".join(job)
w.compile_kernels = held
from bipedmj.cli import main
sys.exit(main(sys.argv[1:]))
"""


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL], ids=["SIGTERM", "SIGKILL"])
def test_a_reproduction_stopped_while_compiling_leaves_no_worker(tmp_path, sig):
    out = tmp_path / "out"
    proc = spawn([sys.executable, "-c", HELD_COMPILE, "reproduce", "--quick",
                             "--workers", "2", "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            cwd=tmp_path)
    deadline = time.monotonic() + 60
    while len(children(proc.pid)) < 2:  # the two compile workers
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "no compile workers in time"
        time.sleep(0.02)
    time.sleep(0.2)
    _stop_and_check_workers(proc, sig, "a compile worker outlived its run")
    assert not (out / "REPRODUCTION.md").exists() and not list(out.glob("data/*.nc"))


#: two calls of a minute on the sweeps' pool (the reproduction's boundary study's, which
#: takes no initializer of its own)
HELD_CALLS = """
import time
from bipedmj.sweep.pool import call_all
call_all([(time.sleep, (60,), {}, "a long call"), (time.sleep, (60,), {}, "another")], workers=2)
"""


def test_a_pool_worker_busy_when_its_parent_is_killed_dies_with_it(tmp_path):
    # before, such a worker finished its task and then waited for the next one forever
    proc = spawn([sys.executable, "-c", HELD_CALLS], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, cwd=tmp_path)
    deadline = time.monotonic() + 60
    while len(children(proc.pid)) < 2:
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "no workers in time"
        time.sleep(0.02)
    time.sleep(0.2)
    _stop_and_check_workers(proc, signal.SIGKILL, "a pool worker outlived its parent")
