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
import hashlib
import inspect
from pathlib import Path

from numba.core.caching import CacheImpl, FunctionCache, InTreeCacheLocator, UserWideCacheLocator

_PACKAGE = Path(__file__).resolve().parent
#: the sources compiled kernels can depend on (the rest of the package is plain Python)
KERNEL_SOURCES = ("laws", "legs", "reference", "engine", "convergence.py", "section.py",
                  "params.py", "roots.py", "_static.py", "_numba_cache.py", "_inner.py")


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


class _SpecialisedCache(FunctionCache):
    """The on-disk cache of an entry point specialised on a leg (a closure over the leg's
    compiled functions): keyed on the leg's :func:`leg_stamp` instead of numba's pickle of
    the closure's cells, which holds a fresh id in every process and never hits."""

    def __init__(self, py_func, key: str) -> None:
        self._key = key
        super().__init__(py_func)

    def _index_key(self, sig, codegen):
        code = hashlib.sha256(self._py_func.__code__.co_code).hexdigest()
        return (sig, codegen.magic_tuple(), (code, self._key))


def leg_stamp(name: str, record) -> str:
    """A key of a leg's compiled functions: its name, their names and the (mtime, size) of
    every file that defines one (a leg outside this package included), so editing a leg
    recompiles the kernels specialised on it."""
    rows = [name, package_stamp()]
    for py in sorted({id(f): f.py_func for f in record.functions()}.values(),
                     key=lambda f: (f.__module__, f.__qualname__)):
        path = Path(inspect.getfile(py))
        st = path.stat()
        rows.append((py.__module__, py.__qualname__, str(path), st.st_mtime_ns, st.st_size))
    return hashlib.sha256(repr(rows).encode()).hexdigest()


def specialised(py_func, qualname: str, key: str, **options):
    """``numba.njit(**options)`` of ``py_func`` (an entry point closing over a leg's compiled
    functions) renamed ``qualname``, cached on disk under ``key`` (:func:`leg_stamp`)."""
    import numba as nb

    py_func.__qualname__ = py_func.__name__ = qualname
    dispatcher = nb.njit(**options)(py_func)
    dispatcher._cache = _SpecialisedCache(py_func, key)
    return dispatcher


def specialised_cfunc(py_func, qualname: str, key: str, sig, **options):
    """``numba.cfunc(sig, **options)`` of ``py_func`` (a C callback closing over a leg's
    compiled functions) renamed ``qualname``, compiled now and cached on disk under ``key``."""
    from numba.core import sigutils
    from numba.core.ccallback import CFunc

    py_func.__qualname__ = py_func.__name__ = qualname
    cf = CFunc(py_func, sigutils.normalize_signature(sig), locals={},
               options=dict(nopython=True, **options))
    cf._cache = _SpecialisedCache(py_func, key)
    cf.compile()
    return cf


def cached(py_func, qualname: str, key: str) -> bool:
    """Will :func:`specialised` (or :func:`specialised_cfunc`) of ``py_func`` as ``qualname``
    under ``key`` load from disk instead of compiling?"""
    py_func.__qualname__ = py_func.__name__ = qualname
    try:
        index = _SpecialisedCache(py_func, key)._cache_file._load_index()
    except Exception:  # no cache location, an unreadable index: numba compiles
        return False
    return any(k[2][1] == key for k in index if len(k) == 3 and len(k[2]) == 2)


#: set in a process whose compiling its parent has announced (reproduce.warm's workers,
#: whose lines would cut into the studies' progress bars)
NOTICES = {"quiet": False}


def compile_notice(what: str, seconds: float) -> None:
    """One line on stderr before a leg's kernels compile (once per install and leg): the
    first run of a leg would otherwise sit silent for that long."""
    import sys

    if NOTICES["quiet"]:
        return
    sys.stderr.write(f"bipedmj: compiling the {what} kernels, once per install: ~{seconds:.0f} s\n")
    sys.stderr.flush()


def register() -> None:
    for cls in (UserWidePackageLocator, InTreePackageLocator):  # in-tree ends up first
        if cls not in CacheImpl._locator_classes:
            CacheImpl._locator_classes.insert(0, cls)


register()
