"""A study never mixes code or dependency versions, and deleting never follows a link.

Facts: the sweep key covers every source of the package (a one-line change to the event
root-finder's roots.py, outside the physics list the key used to hash, changes it), the
MJCF files wherever the install keeps them, and the versions of the dependencies that can
change a result; a checkpoint of the same study from another version is not resumed, and
the log says which version differs; a symbolic link named like a checkpoint folder is never
followed when checkpoints are cleaned.
"""

from __future__ import annotations

import logging
import os
import shutil
import subprocess
import sys
from pathlib import Path

from bipedmj import SweepSpec, params_for
from bipedmj.sweep import load, run_sweep
from bipedmj.sweep import spec as S
from bipedmj.sweep.checkpoint import Checkpoint

PKG = Path(S.__file__).resolve().parent.parent


def test_the_key_covers_every_source_and_the_mjcf(tmp_path):
    # a copy of the package with roots.py's iteration cap changed by one character: another
    # digest (the earlier list of physics sources left roots.py out: the same key)
    copy = tmp_path / "bipedmj"
    shutil.copytree(PKG, copy, ignore=shutil.ignore_patterns("__pycache__"))
    models = S._model_files()
    assert any(name.endswith(".xml") for name, _ in models)  # found in an editable install too
    before = S.sources_digest(copy, models)
    assert before == S.code_fingerprint()
    roots = copy / "roots.py"
    text = roots.read_text()
    assert "for it in range(max_iter)" in text
    roots.write_text(text.replace("for it in range(max_iter)", "for it in range(2)", 1))
    assert S.sources_digest(copy, models) != before
    name, data = models[0]
    assert S.sources_digest(copy, [(name, data + b" ")] + models[1:]) != S.sources_digest(copy, models)


def _spec():
    return SweepSpec(params=params_for("slip"), v0=(4.0, 4.5, 5.0, 5.5), phi0_deg=(22.0,), time=2.0)


def test_a_checkpoint_from_another_dependency_version_is_not_resumed(tmp_path, monkeypatch,
                                                                     caplog):
    # a study stopped after one chunk, resumed under another numpy (simulated): the key
    # differs, nothing of the old chunk is loaded, the log says which version differs, and
    # the result is the one-go run's
    out = str(tmp_path / "s.nc")
    one_go = str(tmp_path / "one.nc")
    run_sweep(_spec(), one_go, workers=1, progress=False)
    run_sweep(_spec(), out, workers=1, chunk_size=1, progress=False, stop_after_chunks=1)
    old = Checkpoint(out, _spec()).path
    assert os.path.isdir(old)
    real = S.dependency_versions()
    monkeypatch.setattr(S, "dependency_versions", lambda: {**real, "numpy": "0.0.1"})
    assert _spec().key() != os.path.basename(old).split("partial-")[1]
    with caplog.at_level(logging.WARNING, logger="bipedmj"):
        run_sweep(_spec(), out, workers=1, chunk_size=1, progress=False)
    msg = " ".join(r.getMessage() for r in caplog.records)
    assert "not resumed" in msg and "dependency version" in msg
    assert f"numpy {real['numpy']} then, 0.0.1 now" in msg
    assert os.path.isdir(old)  # kept until --clean-partials: nothing deleted unasked
    a, b = load(out), load(one_go)
    assert (a["outcome"].values == b["outcome"].values).all()
    assert (a["delta_td_deg"].values == b["delta_td_deg"].values).all()


def test_clean_partials_never_follows_a_symbolic_link(tmp_path):
    # `ln -s userdir s.nc.partial-0123456789abcdef`: --clean-partials must not delete the
    # user's files through it; one line, exit 2, the files untouched
    user = tmp_path / "userdir"
    user.mkdir()
    for name in ("chunk-0-3.npz", "spec.json"):
        (user / name).write_text("mine")
    os.symlink(user, tmp_path / "s.nc.partial-0123456789abcdef")
    r = subprocess.run([sys.executable, "-m", "bipedmj", "sweep", "slip", "--v0", "5", "--phi0",
                        "22", "--time", "1", "--workers", "1", "--no-progress", "--out",
                        str(tmp_path / "s.nc"), "--force", "--clean-partials"],
                       capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert r.returncode == 2, r.stderr
    assert "is a symbolic link" in r.stderr and r.stderr.count("\n") == 1
    assert sorted(os.listdir(user)) == ["chunk-0-3.npz", "spec.json"]
    assert (user / "spec.json").read_text() == "mine"
