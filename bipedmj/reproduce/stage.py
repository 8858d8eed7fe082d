"""A reproduction's report and figures change together: drawn and written into a staging
folder inside the output, then moved into place under a commit record, so that a run
stopped at any moment (SIGKILL included) leaves either the old report with its old figures
or, once the record is written, the new ones, which the next run completes.

* ``out/.staging/``: the new figures and REPRODUCTION.md as they are written;
* ``out/.staging/COMMIT``: written (flushed to disk) once all of them are; it lists them;
* then each is renamed onto its place in ``out``, and the staging folder removed.

:func:`recover` runs at the start of every reproduction: a staging folder with its commit
record is moved into place (the new state was complete), one without is deleted (the old
state was never touched).
"""

from __future__ import annotations

import json
import os
import shutil

STAGING = ".staging"
COMMIT = "COMMIT"


def staging(out: str) -> str:
    """The staging folder of ``out``, created empty."""
    path = os.path.join(out, STAGING)
    _remove(path)
    os.makedirs(path)
    return path


def commit(out: str, names: list[str]) -> None:
    """Move the staged ``names`` (file names in the staging folder) into ``out``."""
    stage = os.path.join(out, STAGING)
    record = os.path.join(stage, COMMIT)
    tmp = record + ".tmp"
    with open(tmp, "w") as fh:
        json.dump(sorted(names), fh)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, record)
    _finish(out)


def recover(out: str) -> str | None:
    """Complete or discard what a stopped run left in the staging folder: "completed",
    "discarded", or None if there was nothing."""
    stage = os.path.join(out, STAGING)
    if not os.path.lexists(stage):
        return None
    if os.path.isdir(stage) and not os.path.islink(stage) \
            and os.path.exists(os.path.join(stage, COMMIT)):
        _finish(out)
        return "completed"
    _remove(stage)
    return "discarded"


def _finish(out: str) -> None:
    stage = os.path.join(out, STAGING)
    with open(os.path.join(stage, COMMIT)) as fh:
        names = json.load(fh)
    for name in names:
        src = os.path.join(stage, name)
        if os.path.exists(src):  # (moved already by a run stopped half-way through)
            os.replace(src, os.path.join(out, name))
    _remove(stage)


def _remove(path: str) -> None:
    if os.path.islink(path) or os.path.isfile(path):
        os.unlink(path)  # never follow a link out of the output's folder
    elif os.path.isdir(path):
        shutil.rmtree(path)
