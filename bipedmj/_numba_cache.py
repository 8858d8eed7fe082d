"""numba's on-disk cache for bipedmj's kernels, invalidated when *any* bipedmj source changes.

numba keys a cached function on its own file only: a kernel in ``reference/stance.py`` that
inlines a force law from ``laws/legs.py`` would keep running the old law after that law is
edited. The locators below add a stamp of every source file kernels can depend on
(:data:`KERNEL_SOURCES`) and the installed MuJoCo version to the key, so a change to any of
them recompiles every kernel on next use. They apply only to functions defined in
this package and must be registered before its first ``@njit(cache=True)`` is decorated:
every module that defines kernels imports this one first (through ``bipedmj.laws`` or
directly).
"""

from __future__ import annotations

import functools
from pathlib import Path

from numba.core.caching import CacheImpl, InTreeCacheLocator, UserWideCacheLocator

_PACKAGE = Path(__file__).resolve().parent
#: the sources compiled kernels can depend on (the rest of the package is plain Python)
KERNEL_SOURCES = ("laws", "reference", "engine", "convergence.py", "section.py", "params.py",
                  "_numba_cache.py")


@functools.lru_cache(maxsize=1)
def package_stamp() -> tuple:
    """(relative path, mtime_ns, size) of every source file kernels can depend on."""
    files = []
    for name in KERNEL_SOURCES:
        path = _PACKAGE / name
        files += sorted(path.rglob("*.py")) if path.is_dir() else [path]
    rows = []
    for p in files:
        st = p.stat()
        rows.append((p.relative_to(_PACKAGE).as_posix(), st.st_mtime_ns, st.st_size))
    # the engine's kernels embed struct offsets of the installed MuJoCo build
    rows.append(("mujoco", _version("mujoco")))
    return tuple(rows)


def _version(dist: str) -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(dist)
    except PackageNotFoundError:
        return ""


def _inside(py_file: str) -> bool:
    try:
        Path(py_file).resolve().relative_to(_PACKAGE)
    except (ValueError, OSError):
        return False
    return True


class _PackageStamp:
    def get_source_stamp(self):
        return (super().get_source_stamp(), package_stamp())

    @classmethod
    def from_function(cls, py_func, py_file):
        if not _inside(py_file):
            return None
        return super().from_function(py_func, py_file)


class InTreePackageLocator(_PackageStamp, InTreeCacheLocator):
    """Next to the sources (``__pycache__``), where writable."""


class UserWidePackageLocator(_PackageStamp, UserWideCacheLocator):
    """The user's cache directory otherwise (a read-only installation)."""


def register() -> None:
    for cls in (UserWidePackageLocator, InTreePackageLocator):  # in-tree ends up first
        if cls not in CacheImpl._locator_classes:
            CacheImpl._locator_classes.insert(0, cls)


register()
