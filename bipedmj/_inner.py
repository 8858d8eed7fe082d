"""``@inner``: ``numba.njit`` for a helper that only compiled code calls.

numba builds two entry wrappers for every function it compiles: one that unboxes Python
arguments (a helper taking a tuple of eight arrays gets a large one) and a C-callable one.
The kernels' helpers are never called from Python, so building those wrappers was a fifth of
a fresh install's first compile (``bipedmj simulate slip``: 15.0-16.2 s with them, 12.0-12.1
s without; ``benchmarks/bench_compile.py``). A helper made with ``@inner`` has neither; called
from Python (where the missing wrapper would crash the interpreter) it raises a TypeError.

Nor does a helper get machine code of its own. numba links a helper's LLVM module into every
caller, optimises each caller's whole linked module and makes machine code of it; a
helper's own module-wide optimisation and machine code (of everything it calls, again)
would only ever serve Python calls. Its library (:class:`_LinkOnlyLibrary`) stops at LLVM
IR optimised function by function, which its callers link, and is cached on disk as that
IR (numba's "bitcode" form; a process that loads it makes it machine code). The first
``bipedmj simulate slip`` of a fresh install: 11.6-13.2 s before, 8.9-10.1 s after
(bench_compile, side by side, two pairs an hour apart); every stride bit-identical. The
records of :mod:`._static` compile their calls the same way (:data:`JIT_OPTIONS`).

Never in the execution engine, a helper's numba environment is never set: an exception it
raises with run-time values (which the environment builds into Python objects) would come
out as numba's RuntimeError about its arguments. Helpers raise only with constant
arguments (tests/test_house.py), which need none.

This reaches into numba's code library (``numba.core.codegen``); with a numba whose
library lacks the methods it overrides, helpers compile as plain ``njit`` without wrappers.
"""

from __future__ import annotations

import threading
import types as pytypes

import numba as nb
from numba.core import compiler, typed_passes
from numba.core.caching import NullCache
from numba.core.codegen import JITCodeLibrary
from numba.core.compiler_machinery import LoweringPass, register_pass
from numba.core.registry import CPUDispatcher


class InnerDispatcher(CPUDispatcher):
    """A dispatcher compiled without its Python and C entry wrappers (see :func:`inner`)."""

    def __call__(self, *args, **kwargs):
        raise TypeError(f"{self.py_func.__module__}.{self.py_func.__qualname__} is compiled "
                        "for the kernels only: call it from a numba-compiled function")


class _EnvSink:
    """A library's codegen, except that an environment is not set: the helper's module is not
    in the execution engine (its callers' copies of it are, and set their own)."""

    def __init__(self, codegen) -> None:
        self._codegen = codegen

    def set_env(self, env_name, env) -> None:
        pass

    def __getattr__(self, name):
        return getattr(self._codegen, name)


class _LinkOnlyLibrary(JITCodeLibrary):
    """A code library finalised to optimised LLVM IR only: linked into its callers, never
    added to the execution engine, so no machine code is generated for it."""

    @property
    def codegen(self):
        return _EnvSink(self._codegen)

    def _optimize_final_module(self):
        pass  # its callers optimise the whole they link it into: an optimisation here is redone

    def _finalize_final_module(self):
        self._finalize_dynamic_globals()
        self._verify_declare_only_symbols()
        self._finalized = True

    def get_pointer_to_function(self, name):
        self._ensure_finalized()
        return 0  # no machine code: :class:`InnerDispatcher` refuses Python calls

    def serialize_using_object_code(self):
        # there is no object code: the cache holds the IR (loaded, numba makes it machine code)
        return self.serialize_using_bitcode()


@register_pass(mutates_CFG=False, analysis_only=False)
class _LinkOnly(LoweringPass):
    """Give the lowering a :class:`_LinkOnlyLibrary` to lower into."""

    _name = "bipedmj_link_only_library"

    def __init__(self):  # abstract in numba's CompilerPass
        LoweringPass.__init__(self)

    def run_pass(self, state):
        if state.library is None:
            library = state.targetctx.codegen().create_library(state.func_id.func_qualname)
            library.__class__ = _LinkOnlyLibrary
            library.enable_object_caching()
            state.library = library
        return False


#: the methods of numba's JIT code library :class:`_LinkOnlyLibrary` relies on
_OVERRIDDEN = ("_optimize_final_module", "_finalize_final_module", "_finalize_dynamic_globals",
               "_verify_declare_only_symbols", "get_pointer_to_function",
               "serialize_using_object_code", "serialize_using_bitcode")
LINK_ONLY = all(callable(getattr(JITCodeLibrary, m, None)) for m in _OVERRIDDEN)


class InnerCompiler(compiler.CompilerBase):
    """numba's nopython pipeline with a :class:`_LinkOnly` pass before the lowering."""

    def define_pipelines(self):
        pm = compiler.DefaultPassBuilder.define_nopython_pipeline(self.state)
        pm.add_pass_after(_LinkOnly, typed_passes.AnnotateTypes)
        pm.finalize()
        return [pm]


#: numba options of a function only compiled code calls (no entry wrappers, no machine code)
JIT_OPTIONS = {"no_cpython_wrapper": True, "no_cfunc_wrapper": True,
               **({"pipeline_class": InnerCompiler} if LINK_ONLY else {})}


def inner(func=None, **options):
    """``numba.njit(**options)`` without the entry wrappers: usable bare or with options."""

    def decorate(f):
        d = nb.njit(**JIT_OPTIONS, **options)(f)
        if isinstance(d, CPUDispatcher):  # not with NUMBA_DISABLE_JIT (a plain function)
            d.__class__ = InnerDispatcher
        return d

    return decorate(func) if func is not None else decorate


_COPIES = threading.Lock()


class SharedDispatcher(CPUDispatcher):
    """A function called both from Python and from the kernels (:func:`shared`): Python's calls
    compile it as ``numba.njit`` does; compiled callers call a copy made with :func:`inner`."""

    def linked(self) -> InnerDispatcher:
        """The copy compiled callers call (made on first use, cached on disk where this is)."""
        copy = self.__dict__.get("_linked")
        if copy is None:
            with _COPIES:
                copy = self.__dict__.get("_linked")
                if copy is None:
                    copy = self._linked = _copy(self)
        return copy

    def get_call_template(self, args, kws):  # a compiled caller's typing of a call
        return self.linked().get_call_template(args, kws)

    def get_overload(self, sig):  # a compiled caller's lowering of a call
        return self.linked().get_overload(sig)


def _copy(d: CPUDispatcher) -> InnerDispatcher:
    f = d.py_func
    g = pytypes.FunctionType(f.__code__, f.__globals__, f.__name__, f.__defaults__,
                             f.__closure__)
    g.__module__, g.__doc__ = f.__module__, f.__doc__
    g.__qualname__ = f"{f.__qualname__}.linked"  # its own name on disk
    options = {k: v for k, v in d.targetoptions.items() if k != "nopython"}
    copy = inner(**options)(g)
    if not isinstance(d._cache, NullCache):
        copy.enable_caching()
    return copy


def shared(func=None, **options):
    """``numba.njit(**options)`` of a function both Python and the kernels call: the kernels
    link a copy compiled as an :func:`inner` helper (no entry wrappers, no machine code of
    its own), Python calls the function compiled as numba does. Linked into a kernel, a
    function compiled for Python calls would optimise and make machine code of its own module
    as well, which no kernel uses: with the force laws, lift-off events and convergence test
    shared, a first ``bipedmj simulate slip`` took 10.6 s against 11.0 s (bench_compile)."""

    def decorate(f):
        d = nb.njit(**options)(f)
        if isinstance(d, CPUDispatcher) and LINK_ONLY:
            d.__class__ = SharedDispatcher
        return d

    return decorate(func) if func is not None else decorate
