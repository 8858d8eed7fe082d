"""``@inner`` helpers (bipedmj._inner): compiled to LLVM IR only, linked into their compiled
callers, which alone get machine code; cached on disk as IR and linked from there by a caller
compiled in another process. Every stride of the suite runs through such helpers; these
tests pin the mechanism itself, on small functions whose results are known exactly."""

from __future__ import annotations

import math
import subprocess
import sys

import numba as nb
import numpy as np

from bipedmj import _inner
from bipedmj._inner import inner


@inner(error_model="numpy")
def _norm(v):
    s = 0.0
    for x in v:
        s += x * x
    return math.sqrt(s)


@inner
def _scaled_norm(v, k):
    return k * _norm(v)


@nb.njit
def _entry(v):
    return _scaled_norm(v, 2.0) + 1.0


def test_the_link_only_path_is_the_one_numba_takes():
    """On the installed numba the helpers take the link-only path (a numba whose code
    library lacks what it overrides would silently fall back to plain compiles)."""
    assert _inner.LINK_ONLY, "numba's JITCodeLibrary changed: the helpers compile in full"
    assert _inner.JIT_OPTIONS["pipeline_class"] is _inner.InnerCompiler


def test_a_caller_links_its_helpers_which_have_no_machine_code_of_their_own():
    """3-4-12 is a Pythagorean quadruple: |(3, 4, 12)| = 13 exactly, so 2 * 13 + 1 = 27."""
    assert _entry(np.array([3.0, 4.0, 12.0])) == 27.0
    for helper in (_norm, _scaled_norm):
        (cres,) = helper.overloads.values()
        assert type(cres.library) is _inner._LinkOnlyLibrary
        # not in the execution engine: the helper's symbol has no address there
        assert not cres.library._codegen._engine.is_symbol_defined(cres.fndesc.mangled_name)
    (entry,) = _entry.overloads.values()
    assert type(entry.library) is not _inner._LinkOnlyLibrary
    assert entry.library._codegen._engine.is_symbol_defined(entry.fndesc.mangled_name)


#: a module of a cached helper (``@inner`` or ``@shared``) and two cached callers of it
_MODULE = '''
import math
import numba as nb
from bipedmj._inner import {decorator}

@{decorator}(cache=True)
def hyp(a, b):
    return math.sqrt(a * a + b * b)

@nb.njit(cache=True)
def first(a, b):
    return hyp(a, b)

@nb.njit(cache=True)
def second(a, b):
    return 10.0 * hyp(a, b)
'''

_RUN = '''
import sys
sys.path.insert(0, sys.argv[1])
import linked
f = getattr(linked, sys.argv[2])
print(f(5.0, 12.0), sum(linked.hyp.stats.cache_hits.values()),
      sum(linked.hyp.stats.cache_misses.values()))
'''


def _run(folder, name: str) -> tuple[float, int, int]:
    p = subprocess.run([sys.executable, "-c", _RUN, str(folder), name], capture_output=True,
                       text=True, check=True, timeout=120)
    value, hits, misses = p.stdout.split()
    return float(value), int(hits), int(misses)


def test_a_helper_cached_on_disk_as_ir_links_into_a_caller_compiled_in_another_process(tmp_path):
    """The first process compiles ``first`` and its helper (cached as IR); the second
    compiles ``second``, loading the helper from disk instead of compiling it. 5-12-13: the
    values are exact."""
    (tmp_path / "linked.py").write_text(_MODULE.format(decorator="inner"))
    assert _run(tmp_path, "first") == (13.0, 0, 1)  # the helper compiled, and cached
    assert _run(tmp_path, "second") == (130.0, 1, 0)  # loaded from disk, linked


@inner(error_model="python")
def _checked_inverse(x):
    if x < 0.0:
        raise ValueError("negative")
    return 1.0 / x


@nb.njit
def _inverse_plus_one(x):
    return _checked_inverse(x) + 1.0


def test_a_helper_raises_its_constant_exceptions_through_its_caller():
    """Exceptions with constant arguments (and numba's own, a division by zero) reach Python
    from a helper as themselves; tests/test_house.py keeps the helpers to those."""
    import pytest

    assert _inverse_plus_one(4.0) == 1.25
    with pytest.raises(ValueError, match="negative"):
        _inverse_plus_one(-1.0)
    with pytest.raises(ZeroDivisionError):
        _inverse_plus_one(0.0)


@_inner.shared(error_model="numpy")
def _hypot(a, b):
    return math.sqrt(a * a + b * b)


@nb.njit
def _twice_hypot(a, b):
    return 2.0 * _hypot(a, b)


def test_a_shared_function_runs_from_python_and_links_a_helper_copy_into_its_callers():
    """@shared: Python's call compiles the function with its entry wrappers and machine code
    (as numba.njit does); a compiled caller links the function's @inner copy instead, whose
    library has no machine code of its own. 5-12-13: the values are exact."""
    assert _twice_hypot(5.0, 12.0) == 26.0
    copy = _hypot.linked()
    (cres,) = copy.overloads.values()
    assert type(cres.library) is _inner._LinkOnlyLibrary
    assert not _hypot.overloads, "the caller compiled the copy, not the Python-callable function"
    assert _hypot(5.0, 12.0) == 13.0
    (own,) = _hypot.overloads.values()
    assert type(own.library) is not _inner._LinkOnlyLibrary
    assert copy.py_func.__qualname__ == _hypot.py_func.__qualname__ + ".linked"


_RUN_SHARED = '''
import sys
sys.path.insert(0, sys.argv[1])
import linked
f = getattr(linked, sys.argv[2])
value = f(5.0, 12.0)
copy = linked.hyp.linked()
print(value, linked.hyp(5.0, 12.0), sum(copy.stats.cache_hits.values()),
      sum(copy.stats.cache_misses.values()))
'''


def test_a_shared_functions_copy_is_cached_apart_from_the_function(tmp_path):
    """The copy compiled callers link is cached on disk under a name of its own: a second
    process links it from there, and the Python-callable function (cached as machine code
    under the function's own name) is not mistaken for it."""
    (tmp_path / "linked.py").write_text(_MODULE.format(decorator="shared"))

    def run(name):
        p = subprocess.run([sys.executable, "-c", _RUN_SHARED, str(tmp_path), name],
                           capture_output=True, text=True, check=True, timeout=120)
        value, own, hits, misses = p.stdout.split()
        return float(value), float(own), int(hits), int(misses)

    assert run("first") == (13.0, 13.0, 0, 1)  # the copy compiled, and cached
    assert run("second") == (130.0, 13.0, 1, 0)  # loaded from disk, linked
    names = sorted(f.name.split("-")[0] for f in (tmp_path / "__pycache__").glob("*.nbi"))
    assert names == ["linked.first", "linked.hyp", "linked.hyp.linked", "linked.second"]
