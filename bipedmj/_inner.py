"""``@inner``: ``numba.njit`` for a helper that only compiled code calls.

numba builds two entry wrappers for every function it compiles: one that unboxes Python
arguments (a helper taking a tuple of eight arrays gets a large one) and a C-callable one.
The kernels' helpers are never called from Python, so building those wrappers was a fifth of
a fresh install's first compile (``bipedmj simulate slip``: 15.0-16.2 s with them, 12.0-12.1
s without; ``benchmarks/bench_compile.py``). A helper made with ``@inner`` has neither; called
from Python (where the missing wrapper would crash the interpreter) it raises a TypeError.
"""

from __future__ import annotations

import numba as nb
from numba.core.registry import CPUDispatcher


class InnerDispatcher(CPUDispatcher):
    """A dispatcher compiled without its Python and C entry wrappers (see :func:`inner`)."""

    def __call__(self, *args, **kwargs):
        raise TypeError(f"{self.py_func.__module__}.{self.py_func.__qualname__} is compiled "
                        "for the kernels only: call it from a numba-compiled function")


def inner(func=None, **options):
    """``numba.njit(**options)`` without the entry wrappers: usable bare or with options."""

    def decorate(f):
        d = nb.njit(no_cpython_wrapper=True, no_cfunc_wrapper=True, **options)(f)
        if isinstance(d, CPUDispatcher):  # not with NUMBA_DISABLE_JIT (a plain function)
            d.__class__ = InnerDispatcher
        return d

    return decorate(func) if func is not None else decorate
