"""Every command's output meets its environment's failures with one line: a full disk, a
closed stdout, an ASCII-only terminal, a name at the file system's limit, the umask."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
from test_faults import _fill, _tmpfs


def _bipedmj(*argv, cwd, **kw):
    kw.setdefault("stdout", subprocess.PIPE)
    return subprocess.run([sys.executable, "-m", "bipedmj", *argv], stderr=subprocess.PIPE,
                          text=True, timeout=300, cwd=cwd, **kw)


def _one_line(r, code, fragment):
    assert r.returncode == code, r.stderr
    assert fragment in r.stderr and r.stderr.count("\n") == 1, r.stderr
    assert "Traceback" not in r.stderr


def test_a_full_stdout_and_a_closed_one_are_one_line_exit_1(tmp_path):
    with open("/dev/full", "w") as full:
        r = _bipedmj("params", "slip", "--json", cwd=tmp_path, stdout=full)
    _one_line(r, 1, "No space left on device")
    r = subprocess.run(f"{sys.executable} -m bipedmj params slip >&-", shell=True,
                       capture_output=True, text=True, timeout=120, cwd=tmp_path)
    _one_line(r, 1, "standard output is closed")


def test_an_ascii_terminal_and_a_non_ascii_out(tmp_path):
    # before: the file written, then a UnicodeEncodeError traceback and exit 1
    out = tmp_path / "é.json"
    r = _bipedmj("continue", "slip", "--from", "5,22", "--param", "phi0", "--range", "20.5:24",
                 "--out", str(out), cwd=tmp_path, env={**os.environ, "PYTHONIOENCODING": "ascii"})
    assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr
    assert out.exists() and "located flip" in r.stdout


def test_a_name_at_the_file_systems_limit_and_the_umask(tmp_path):
    # a 251-character name: the temporary name beside it used to pass 255 characters
    out = tmp_path / ("a" * 247 + ".png")
    r = _bipedmj("figure", "fig3", "--out", str(out), "-q", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert out.exists() and sorted(os.listdir(tmp_path)) == [out.name]
    # continue --out follows the umask as every other output (it was written 0600)
    js = tmp_path / "c.json"
    r = subprocess.run(f"umask 022 && {sys.executable} -m bipedmj continue slip --from 5,22 "
                       f"--param phi0 --range 20.5:24 --out {js} -q", shell=True,
                       capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (js.stat().st_mode & 0o777) == 0o644


@pytest.mark.parametrize("argv", [
    ["figure", "fig3", "--out", "{disk}/f.png"],
    ["continue", "slip", "--from", "5,22", "--param", "phi0", "--range", "20.5:24", "--out",
     "{disk}/c.json"],
])
def test_a_full_disk_is_one_line_exit_1_and_leaves_nothing(tmp_path, argv):
    with _tmpfs(tmp_path / "disk", "1m") as disk:
        _fill(disk, 0)
        r = _bipedmj(*[a.format(disk=disk) for a in argv], cwd=tmp_path)
        assert r.returncode == 1, r.stderr
        assert "No space left on device" in r.stderr and r.stderr.count("\n") == 1, r.stderr
        assert [p for p in os.listdir(disk) if not p.startswith("filler")] == []
