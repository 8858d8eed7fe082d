"""Files written whole or not at all: a temporary file beside the target, renamed onto it."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

#: characters of the target's name kept in the temporary one: with mkstemp's 8 random
#: characters and the suffix it stays within a file system's 255 (a 251-character --out
#: failed with "File name too long" on the temporary name alone)
NAME_KEPT = 96


def temp_beside(path: str | os.PathLike, suffix: str = ".tmp") -> str:
    """A new empty file in ``path``'s folder, named after it, with the mode a plain
    ``open`` would give (the umask's, not mkstemp's 0600, which would survive the rename)."""
    p = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{p.stem[:NAME_KEPT]}.", suffix=suffix,
                               dir=str(p.parent) if str(p.parent) else ".")
    os.close(fd)
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp, 0o666 & ~umask)
    return tmp


def missing_folder(parent: str | os.PathLike) -> str:
    """Why ``parent`` cannot hold an output: "is a file, not a folder" or "does not exist"."""
    p = Path(parent)
    for up in (p, *p.parents):
        if up.exists():
            return (f"{str(up)!r} is a file, not a folder" if not up.is_dir() else
                    f"{str(p)!r} does not exist")
    return f"{str(p)!r} does not exist"
