"""Faults the way they happen, each ending in a dataset identical to a one-go run or in a
clean refusal: signals at every phase of a sweep, a killed worker, corrupted checkpoint
chunks, two runs on one output, a full disk (a real tmpfs), a scheduler that is not Dask.

Every command runs in a folder outside the checkout (``cwd``), so that ``python -m bipedmj``
imports the installed package, as the tests' own process does: the checkout's copy hashes
to another sweep key (its MJCF files live beside the package, not in it).

The sweeps are small (4 x 4 SLIP points, 5 s each, ~1 s of compute) so that each fault's
whole story -- run, fault, rerun, compare -- takes seconds. The command-line runs are real
``bipedmj sweep`` processes; where a fault must strike at a given moment, a hook script
holds the run there (a gate file releases it), which is the only thing it changes.
"""

from __future__ import annotations

import contextlib
import glob
import logging
import math
import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from procs import alive, children, spawn

from bipedmj import SweepSpec, params_for
from bipedmj.errors import InputError, RunError
from bipedmj.sweep import load, run_sweep
from bipedmj.sweep.checkpoint import DIGEST, Checkpoint, chunk_digest

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="uses /proc")

V0, PHI0 = "4:5.5:4", "20:26:4"
ARGS = ["sweep", "slip", "--v0", V0, "--phi0", PHI0, "--time", "5", "--workers", "2",
        "--chunk-size", "4", "--no-progress"]
SPEC = SweepSpec(params=params_for("slip"), v0=np.linspace(4, 5.5, 4),
                 phi0_deg=np.linspace(20, 26, 4), time=5.0)
#: attributes that say how a run went, not what it computed
RUN_ATTRS = ("command_line", "wall_time_s")
#: seconds within which every fault must have ended (the issue's bound)
FAULT_LIMIT = 30

#: the command with a hold at one phase (BIPEDMJ_TEST_HOLD) until the file BIPEDMJ_TEST_GATE
#: exists; each hold first creates BIPEDMJ_TEST_GATE.<pid> to say it is holding
HOOK = """
import os, sys, time
phase, gate = os.environ["BIPEDMJ_TEST_HOLD"], os.environ["BIPEDMJ_TEST_GATE"]
def hold():
    open(f"{gate}.{os.getpid()}", "w").close()
    t = time.monotonic()
    while not os.path.exists(gate) and time.monotonic() - t < 60:
        time.sleep(0.01)
import bipedmj.sweep.executors as ex, bipedmj.sweep.run as run
real_chunk, real_assemble, real_fsync = ex.run_chunk, run.assemble, os.fsync
def chunk(spec, idx):
    if phase == "first" or (phase in ("mid", "worker") and idx[0] > 0):
        hold()
    return real_chunk(spec, idx)
def assemble(*a, **k):
    hold()
    return real_assemble(*a, **k)
def fsync(fd):
    if ".nc.tmp" in os.readlink(f"/proc/self/fd/{fd}"):
        hold()
    return real_fsync(fd)
ex.run_chunk = chunk
if phase == "last":
    run.assemble = assemble
if phase == "write":
    os.fsync = fsync
from bipedmj.cli import main
sys.exit(main(sys.argv[1:]))
"""


def _same(a, b) -> bool:
    """Identical datasets but for the attributes that describe the run."""
    a, b = a.copy(), b.copy()
    for ds in (a, b):
        for k in RUN_ATTRS:
            ds.attrs.pop(k, None)
    return a.identical(b)


@pytest.fixture(scope="module")
def one_go(tmp_path_factory):
    """The sweep run in one go, undisturbed (the CLI's, so its attrs are the CLI's too)."""
    out = tmp_path_factory.mktemp("one-go") / "s.nc"
    r = subprocess.run([sys.executable, "-m", "bipedmj", *ARGS, "--out", str(out)],
                       capture_output=True, text=True, timeout=300, cwd=out.parent)
    assert r.returncode == 0, r.stderr
    return load(str(out))


def _held(tmp_path: Path, phase: str, out: Path, extra=()):
    gate = tmp_path / "gate"
    env = dict(os.environ, BIPEDMJ_TEST_HOLD=phase, BIPEDMJ_TEST_GATE=str(gate))
    proc = spawn([sys.executable, "-c", HOOK, *ARGS, *extra, "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                            cwd=tmp_path)
    return proc, gate


def _wait_holding(proc, gate: Path, n: int) -> None:
    deadline = time.monotonic() + 180  # a fresh machine compiles the kernels first
    while len(glob.glob(f"{gate}.*")) < n:
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, "the run never reached its hold"
        time.sleep(0.02)


def _rerun(out: Path, *extra) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "bipedmj", "-v", *ARGS, *extra,
                           "--out", str(out)], capture_output=True, text=True, timeout=300,
                          cwd=out.parent)


def _leftovers(out: Path) -> list[str]:
    """Files beside the output that a finished run must not leave."""
    return sorted(glob.glob(f"{out}.partial-*") + glob.glob(f"{out}.tmp*")
                  + glob.glob(f"{out}.lock"))


# phase -> (how many holds to wait for, chunks saved when it strikes)
PHASES = {"first": (2, 0), "mid": (2, 1), "last": (1, 4), "write": (1, 4)}


@pytest.mark.parametrize("phase,sig", [
    ("first", signal.SIGINT), ("first", signal.SIGKILL),
    ("mid", signal.SIGINT),
    ("last", signal.SIGTERM), ("last", signal.SIGKILL),
    ("write", signal.SIGINT), ("write", signal.SIGKILL),
], ids=lambda x: x if isinstance(x, str) else signal.Signals(x).name)
def test_a_sweep_stopped_at_any_phase_resumes_to_the_one_go_dataset(tmp_path, one_go, phase,
                                                                   sig):
    out = tmp_path / "s.nc"
    proc, gate = _held(tmp_path, phase, out)
    holds, saved = PHASES[phase]
    _wait_holding(proc, gate, holds)
    workers = children(proc.pid)
    t0 = time.monotonic()
    proc.send_signal(sig)
    rc = proc.wait(timeout=FAULT_LIMIT)
    expected = {signal.SIGINT: 130, signal.SIGTERM: 143, signal.SIGKILL: -signal.SIGKILL}[sig]
    _, err = proc.communicate()
    assert rc == expected, err
    assert "Traceback" not in err
    while any(alive(w) for w in workers) and time.monotonic() - t0 < 5:
        time.sleep(0.02)
    assert not [w for w in workers if alive(w)], "a worker outlived its sweep"
    assert not out.exists()
    assert len(glob.glob(f"{out}.partial-*/chunk-*.npz")) == saved
    rerun = _rerun(out)
    assert rerun.returncode == 0, rerun.stderr
    if saved:
        assert f"{4 * saved} of 16 points done" in rerun.stderr
    assert _same(load(str(out)), one_go)
    assert _leftovers(out) == []


def test_a_killed_worker_is_replaced_and_its_chunk_recomputed(tmp_path, one_go):
    """SIGKILL (as the OOM killer sends it) to a worker in the middle of a chunk."""
    out = tmp_path / "s.nc"
    proc, gate = _held(tmp_path, "worker", out)
    _wait_holding(proc, gate, 2)  # both workers hold a chunk after the first
    victim = children(proc.pid)[0]
    os.kill(victim, signal.SIGKILL)
    time.sleep(0.5)
    gate.touch()  # the retried chunk and the rest run through
    _, err = proc.communicate(timeout=FAULT_LIMIT)
    assert proc.returncode == 0, err
    assert "died (killed by SIGKILL)" in err and "retrying" in err and "grid index" in err
    assert _same(load(str(out)), one_go)
    assert _leftovers(out) == []


def test_a_chunk_whose_worker_always_dies_stops_the_sweep_naming_it(tmp_path, monkeypatch,
                                                                     one_go):
    """A chunk that kills its worker on every try (a crash in native code) ends the sweep
    with a RunError naming its grid points, within seconds; the other chunks are kept and
    the rerun (the crash gone) completes the one-go dataset."""
    import bipedmj.sweep.executors as ex

    real = ex.run_chunk

    def crash(spec, idx):
        if 0 in idx:
            import faulthandler

            faulthandler.disable()  # pytest's would print the crash's stack: the crash is meant
            os.kill(os.getpid(), signal.SIGSEGV)
        return real(spec, idx)

    monkeypatch.setattr(ex, "run_chunk", crash)
    out = tmp_path / "s.nc"
    t0 = time.monotonic()
    with pytest.raises(RunError, match=r"SIGSEGV\) on each of 3 tries at the chunk of 4 grid "
                                       r"point\(s\) slip \(reference\) at v0 = 4 m/s, phi0 = "
                                       r"20 deg \(grid index 0\)"):
        run_sweep(SPEC, str(out), workers=2, chunk_size=4, progress=False)
    assert time.monotonic() - t0 < FAULT_LIMIT
    assert len(glob.glob(f"{out}.partial-*/chunk-*.npz")) == 3
    monkeypatch.setattr(ex, "run_chunk", real)
    run_sweep(SPEC, str(out), workers=2, chunk_size=4, progress=False,
              command=one_go.attrs["command_line"])
    assert _same(load(str(out)), one_go)


def _rewrite(path: str, arrays: dict) -> None:
    with open(path, "wb") as fh:
        np.savez(fh, **arrays)


def _flip_bytes(path: str) -> None:
    data = bytearray(Path(path).read_bytes())
    mid = len(data) // 2
    data[mid:mid + 8] = bytes(b ^ 0xFF for b in data[mid:mid + 8])
    Path(path).write_bytes(bytes(data))


def _with_digest(key: str, arrays: dict) -> dict:
    return {**arrays, DIGEST: np.array(chunk_digest(key, arrays))}


def _corrupt(kind: str, files: list[str], key: str) -> None:
    f = files[0]
    with np.load(f) as z:
        arrays = {k: z[k] for k in z.files if k != DIGEST}
        digest = z[DIGEST]
    if kind == "truncated":
        Path(f).write_bytes(Path(f).read_bytes()[:1000])
    elif kind == "flipped":
        _flip_bytes(f)
    elif kind == "changed values":  # a well-formed file whose numbers changed
        arrays["v_last"] = arrays["v_last"] + 1e-3
        _rewrite(f, {**arrays, DIGEST: digest})
    elif kind == "missing variable":  # consistent digest, a variable gone
        del arrays["v_last"]
        _rewrite(f, _with_digest(key, arrays))
    elif kind == "index out of range":
        arrays["index"] = arrays["index"] + 1000
        _rewrite(f, _with_digest(key, arrays))
    elif kind == "overlapping":  # a second file holding the same points
        _rewrite(f.replace("chunk-", "chunk-9"), {**arrays, DIGEST: digest})
    elif kind == "other sweep":  # a chunk of another sweep's key
        _rewrite(f, _with_digest("0" * 16, arrays))
    elif kind == "no checksum":
        _rewrite(f, arrays)
    elif kind == "a directory":
        os.remove(f)
        os.mkdir(f)
        Path(f, "x").touch()
    elif kind == "a fifo":  # would block a plain read for ever
        os.remove(f)
        os.mkfifo(f)


@pytest.mark.parametrize("kind", ["truncated", "flipped", "changed values", "missing variable",
                                  "index out of range", "overlapping", "other sweep",
                                  "no checksum", "a directory", "a fifo"])
def test_a_corrupted_chunk_is_named_discarded_and_recomputed(tmp_path, one_go, caplog, kind):
    out = str(tmp_path / "s.nc")
    assert run_sweep(SPEC, out, workers=1, chunk_size=4, progress=False,
                     stop_after_chunks=3) is None
    ck = Checkpoint(out, SPEC)
    _corrupt(kind, ck.files(), ck.key)
    with caplog.at_level(logging.WARNING, logger="bipedmj"):
        run_sweep(SPEC, out, workers=1, chunk_size=4, progress=False,
                  command=one_go.attrs["command_line"])
    discarded = [r.getMessage() for r in caplog.records if "discarding checkpoint" in
                 r.getMessage()]
    assert len(discarded) == 1 and "chunk-" in discarded[0], caplog.text
    assert _same(load(out), one_go)


def test_a_second_run_on_the_same_output_is_refused_at_once(tmp_path, one_go):
    out = tmp_path / "s.nc"
    proc, gate = _held(tmp_path, "mid", out)
    _wait_holding(proc, gate, 2)
    for other in (ARGS, [*ARGS[:3], "4:6:3", *ARGS[4:]]):  # the same spec, another spec
        t0 = time.monotonic()
        r = subprocess.run([sys.executable, "-m", "bipedmj", *other, "--out", str(out),
                            "--force"], capture_output=True, text=True, timeout=FAULT_LIMIT,
                           cwd=tmp_path)
        assert r.returncode == 2, r.stderr
        assert f"being written by another run (pid {proc.pid}" in r.stderr
        assert r.stderr.count("\n") == 1 and time.monotonic() - t0 < 10
    gate.touch()
    _, err = proc.communicate(timeout=FAULT_LIMIT)
    assert proc.returncode == 0, err
    assert _same(load(str(out)), one_go)
    assert _leftovers(out) == []


def test_partials_of_other_specs_are_listed_and_cleaned_on_request(tmp_path):
    out = str(tmp_path / "s.nc")
    other = SweepSpec(params=params_for("slip"), v0=(4.0, 5.0), phi0_deg=(20.0,), time=5.0)
    run_sweep(other, out, workers=1, chunk_size=1, progress=False, stop_after_chunks=1)
    stale = Checkpoint(out, other).path
    r = _rerun(Path(out))
    assert r.returncode == 0 and stale in r.stderr and "--clean-partials" in r.stderr
    assert os.path.isdir(stale)
    r = _rerun(Path(out), "--force", "--clean-partials")
    assert r.returncode == 0, r.stderr
    assert not os.path.exists(stale) and f"removed {stale}" in r.stderr


@contextlib.contextmanager
def _tmpfs(path: Path, size: str = "1m"):
    path.mkdir()
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(path)],
                       capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here ({r.stderr.strip()})")
    try:
        yield path
    finally:
        subprocess.run(["umount", "-l", str(path)], check=False)


def _fill(disk: Path, leave: int) -> Path:
    """Fill the file system of ``disk`` up to ``leave`` bytes free."""
    filler = disk / "filler"
    st = os.statvfs(disk)
    free = st.f_bavail * st.f_frsize
    with open(filler, "wb") as fh:
        fh.write(b"\0" * max(0, free - leave))
    return filler


@pytest.mark.parametrize("where", ["checkpoint", "final write"])
def test_a_full_disk_ends_in_one_line_and_the_rerun_completes(tmp_path, one_go, where):
    with _tmpfs(tmp_path / "disk") as disk:
        out = disk / "s.nc"
        if where == "final write":  # 3 of 4 chunks saved; room for the last, not the file
            run_sweep(SPEC, str(out), workers=1, chunk_size=4, progress=False,
                      stop_after_chunks=3)
            # the pages of one more chunk and one page more: the file (6 kB, two pages)
            # needs more than that page
            chunk = max(os.path.getsize(f) for f in glob.glob(f"{out}.partial-*/chunk-*.npz"))
            filler = _fill(disk, leave=4096 * (math.ceil(chunk / 4096) + 1))
        else:
            filler = _fill(disk, leave=0)
        r = _rerun(out)
        assert r.returncode == 1, r.stderr
        lines = r.stderr.strip().splitlines()
        assert "Traceback" not in r.stderr and lines[-1].startswith("bipedmj: error: cannot")
        assert "No space left on device" in lines[-1]
        assert not out.exists()
        assert glob.glob(f"{out}.tmp*") == [] and glob.glob(f"{out}.partial-*/tmp-*") == []
        n_saved = len(glob.glob(f"{out}.partial-*/chunk-*.npz"))
        assert n_saved == (4 if where == "final write" else 0)
        os.remove(filler)
        r = _rerun(out)
        assert r.returncode == 0, r.stderr
        assert _same(load(str(out)), one_go)
        assert _leftovers(out) == []


class _NotDask:
    """A TCP server that answers every connection the way an HTTP server does."""

    def __init__(self) -> None:
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen()
        self.port = self.sock.getsockname()[1]
        threading.Thread(target=self._serve, daemon=True).start()

    def _serve(self) -> None:
        while True:
            try:
                conn, _ = self.sock.accept()
            except OSError:
                return
            with contextlib.suppress(OSError):
                conn.recv(1024)
                conn.sendall(b"HTTP/1.0 400 Bad Request\r\n\r\n")
            conn.close()


@pytest.mark.parametrize("address", ["tcp://localhost:notaport", "tcp://", "inproc://nothing",
                                     "http-server"])
def test_a_scheduler_that_is_not_dask_is_refused_in_one_line(tmp_path, address):
    if address == "http-server":
        server = _NotDask()
        address = f"tcp://127.0.0.1:{server.port}"
    out = tmp_path / "s.nc"
    t0 = time.monotonic()
    r = subprocess.run([sys.executable, "-m", "bipedmj", *ARGS[:8], "--no-progress",
                        "--scheduler", address, "--out", str(out)],
                       capture_output=True, text=True, timeout=60, cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    assert r.stderr.count("\n") == 1 and address in r.stderr, r.stderr
    assert time.monotonic() - t0 < 20
    assert _leftovers(out) == [] and not out.exists()


def test_an_output_that_is_no_file_or_an_oversized_grid_is_refused(tmp_path):
    for out, what in (("", "must name a file"), ("/dev/null", "not a regular file")):
        with pytest.raises(InputError, match=what):
            run_sweep(SPEC, out, workers=1, progress=False, force=True)
    from bipedmj.sweep import parse_range

    with pytest.raises(InputError, match="more than a sweep may hold"):
        parse_range("1:2:1e9", "v0")
    with pytest.raises(InputError, match="all the same point"):
        parse_range("5:5:3", "v0")
    with pytest.raises(InputError, match="repeats a value"):
        SweepSpec(params=params_for("slip"), v0=(5.0, 5.0), phi0_deg=(20.0,))
    for grid in ((0, 0), (2, 2), (4.5, 9), (True, 9)):  # the 1-D search needs n_delta >= 3
        with pytest.raises(InputError, match="fp_grid"):
            SweepSpec(params=params_for("slip"), v0=(5.0,), phi0_deg=(20.0,), fp_grid=grid)
    for time_span in (math.inf, math.nan, 0.0, -1.0):
        with pytest.raises(InputError, match="--time"):
            SweepSpec(params=params_for("slip"), v0=(5.0,), phi0_deg=(20.0,), time=time_span)
    with pytest.raises(TypeError, match="params_for"):
        SweepSpec(params="slip", v0=(5.0,), phi0_deg=(20.0,))


def test_a_worker_that_dies_right_after_its_result_costs_nothing(tmp_path, monkeypatch, one_go):
    """Killed between its result and its next task: the parent may find its pipe closed
    when it hands over the next chunk (BrokenPipeError), which is a death like any other."""
    import bipedmj.sweep.executors as ex

    real = ex.run_chunk

    def die_after(spec, idx):
        result = real(spec, idx)
        if idx[0] == 0:
            threading.Thread(target=lambda: (time.sleep(0.001),
                                             os.kill(os.getpid(), signal.SIGKILL))).start()
        return result

    monkeypatch.setattr(ex, "run_chunk", die_after)
    out = str(tmp_path / "s.nc")
    run_sweep(SPEC, out, workers=2, chunk_size=4, progress=False)
    assert _same(load(out), one_go)


def test_stops_are_held_over_a_step_that_must_not_be_cut():
    from bipedmj.sweep.pool import deferred_stops

    done = []
    with pytest.raises(KeyboardInterrupt):
        with deferred_stops():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)  # the handler has run by now: it only noted the signal
            done.append(True)
    assert done == [True]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler


def test_ctrl_c_ends_a_run_whose_worker_is_stopped(tmp_path):
    """A worker stopped by SIGSTOP (a debugger, a job-control accident) does not keep a
    Ctrl-C from ending the run at once, and is not left behind."""
    out = tmp_path / "s.nc"
    proc, gate = _held(tmp_path, "worker", out)
    _wait_holding(proc, gate, 2)
    workers = children(proc.pid)
    os.kill(workers[0], signal.SIGSTOP)
    t0 = time.monotonic()
    proc.send_signal(signal.SIGINT)
    assert proc.wait(timeout=FAULT_LIMIT) == 130, proc.communicate()
    assert time.monotonic() - t0 < 5
    time.sleep(0.2)
    assert not [w for w in workers if alive(w)]


def test_an_output_name_with_glob_characters_resumes(tmp_path, one_go):
    out = str(tmp_path / "gl[1]*.nc")
    assert run_sweep(SPEC, out, workers=1, chunk_size=4, progress=False,
                     stop_after_chunks=2) is None
    ck = Checkpoint(out, SPEC)
    assert len(ck.files()) == 2 and len(ck.load()) == 2
    run_sweep(SPEC, out, workers=1, chunk_size=4, progress=False)
    assert _same(load(out), one_go)
    assert not os.path.exists(ck.path)


def test_the_checkpoint_removes_only_its_own_files(tmp_path, caplog):
    out = str(tmp_path / "s.nc")
    run_sweep(SPEC, out, workers=1, chunk_size=4, progress=False, stop_after_chunks=1)
    ck = Checkpoint(out, SPEC)
    notes = Path(ck.path, "NOTES.txt")
    notes.write_text("mine")
    with caplog.at_level(logging.WARNING, logger="bipedmj"):
        run_sweep(SPEC, out, workers=1, chunk_size=4, progress=False)
    assert notes.read_text() == "mine" and os.listdir(ck.path) == ["NOTES.txt"]
    assert "not the checkpoint's" in caplog.text


def test_a_lock_file_that_is_a_link_or_foreign_is_refused(tmp_path):
    out = tmp_path / "s.nc"
    precious = tmp_path / "precious.txt"
    precious.write_text("keep me")
    lock = Path(f"{out}.lock")
    lock.symlink_to(precious)
    with pytest.raises(InputError, match="lock file"):
        run_sweep(SPEC, str(out), workers=1, progress=False)
    assert precious.read_text() == "keep me"
    lock.unlink()
    lock.write_text("someone's notes")
    with pytest.raises(InputError, match="not a bipedmj lock file"):
        run_sweep(SPEC, str(out), workers=1, progress=False)
    assert lock.read_text() == "someone's notes" and not out.exists()


def _slow_square(x: float) -> float:
    time.sleep(0.05 * (3 - x))  # the first calls finish last
    return x * x


def _segfault() -> None:
    import faulthandler

    faulthandler.disable()  # pytest's would print the crash's stack: the crash is meant
    os.kill(os.getpid(), signal.SIGSEGV)


def test_calls_on_the_pool_keep_their_order_and_name_a_failing_or_dying_one():
    """sweep.pool.call_all (the reproduction's continuation studies): results in the calls'
    order whatever order they finish in; a call's bug raised as itself with a note naming
    the call; a call whose worker dies on every try a RunError naming it, within seconds."""
    from bipedmj.sweep.pool import call_all

    calls = [(_slow_square, (x,), {}, f"square {x}") for x in range(4)]
    assert call_all(calls, workers=2) == [0, 1, 4, 9]
    with pytest.raises(ValueError, match="invalid literal") as e:
        call_all(calls[:1] + [(int, ("x",), {}, "the bad one")], workers=2)
    assert "(at the bad one)" in e.value.__notes__
    t0 = time.monotonic()
    with pytest.raises(RunError, match=r"SIGSEGV\) on each of 3 tries at the crash"):
        call_all(calls[:1] + [(_segfault, (), {}, "the crash")], workers=2)
    assert time.monotonic() - t0 < FAULT_LIMIT
