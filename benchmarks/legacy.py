"""An earlier revision of bipedmj, imported next to the current one for side-by-side
benchmarks: ``git archive REV bipedmj`` unpacked to a temporary directory as the package
``bipedmj_legacy``."""

from __future__ import annotations

import importlib
import os
import subprocess
import sys
import tempfile


def legacy_package(rev: str):
    """The package bipedmj of git revision ``rev``, importable as ``bipedmj_legacy``."""
    root = subprocess.run(["git", "rev-parse", "--show-toplevel"], capture_output=True,
                          text=True, check=True).stdout.strip()
    tmp = tempfile.mkdtemp(prefix="bipedmj-legacy-")
    archive = subprocess.run(["git", "-C", root, "archive", rev, "bipedmj"], capture_output=True,
                             check=True).stdout
    subprocess.run(["tar", "-x", "-C", tmp], input=archive, check=True)
    os.rename(os.path.join(tmp, "bipedmj"), os.path.join(tmp, "bipedmj_legacy"))
    # its MJCF files (the top-level models/ folder, shipped as bipedmj.models) as its own
    # subpackage: the installed package's models may have another layout
    models = subprocess.run(["git", "-C", root, "archive", rev, "models"], capture_output=True)
    if models.returncode == 0:
        subprocess.run(["tar", "-x", "-C", tmp], input=models.stdout, check=True)
        dest = os.path.join(tmp, "bipedmj_legacy", "models")
        if not os.path.exists(dest):
            os.rename(os.path.join(tmp, "models"), dest)
        open(os.path.join(dest, "__init__.py"), "a").close()
    for dirpath, _, files in os.walk(os.path.join(tmp, "bipedmj_legacy")):
        for f in files:
            if f.endswith(".py"):
                p = os.path.join(dirpath, f)
                text = open(p).read().replace('files("bipedmj.models")',
                                              'files("bipedmj_legacy.models")')
                text = text.replace('files("bipedmj")', 'files("bipedmj_legacy")')
                text = text.replace('"bipedmj.models"', '"bipedmj_legacy.models"')
                open(p, "w").write(text)
    sys.path.insert(0, tmp)
    return importlib.import_module("bipedmj_legacy")
