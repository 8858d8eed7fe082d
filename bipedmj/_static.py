"""Compile-time records of compiled functions: how the kernels are specialised on a leg.

A :class:`Static` holds named numba functions, constants (ints, bools, floats) and other
Statics. Passed to (or closed over by) a compiled function, it is a value of no size: each
``rec.f(...)`` is a direct call of the function it names, resolved when the caller is
compiled and inlined, and ``rec.n`` a constant. So a kernel written once against a leg's
record compiles, for each leg, into code that holds only that leg's functions, and, unlike
a tuple of numba dispatchers (which lowers each as the address of a Python object), it can
be cached on disk.

A record made with ``inline=True`` (the reference's records of a leg) has its calls inlined
by numba where they are made: a field name then has one arity in every such record. The
engine's records keep plain calls (LLVM inlines what it chooses).
"""

from __future__ import annotations

import inspect
import itertools
import threading

from numba.core import types
from numba.core.imputils import lower_constant
from numba.core.typing.templates import AttributeTemplate
from numba.extending import (
    infer_getattr,
    lower_getattr_generic,
    models,
    overload_method,
    register_model,
    typeof_impl,
)

from ._inner import JIT_OPTIONS as _JIT  # a record's call: only compiled callers make it

_IDS = itertools.count()
_LOCK = threading.Lock()
_METHODS: set[str] = set()


class Static:
    """A named, immutable record of compiled functions, constants and Statics."""

    __slots__ = ("name", "fields", "uid", "inline")

    def __init__(self, name: str, *, inline: bool = False, **fields) -> None:
        for key, value in fields.items():
            if not (hasattr(value, "py_func") or isinstance(value, (Static, bool, int, float))):
                raise TypeError(f"{name}.{key}: a Static holds compiled functions, numbers "
                                f"and Statics, got {value!r}")
        object.__setattr__(self, "name", name)
        object.__setattr__(self, "fields", dict(fields))
        object.__setattr__(self, "uid", next(_IDS))
        object.__setattr__(self, "inline", bool(inline))
        for key, value in fields.items():
            if hasattr(value, "py_func"):
                if inline:
                    _inline_method(key, len(inspect.signature(value.py_func).parameters))
                else:
                    _method(key)

    def __getattr__(self, key: str):
        try:
            return object.__getattribute__(self, "fields")[key]
        except KeyError:
            raise AttributeError(f"{self.name} has no field {key!r}") from None

    def __setattr__(self, key, value):
        raise AttributeError("a Static is immutable")

    def __repr__(self) -> str:
        return f"Static({self.name}: {', '.join(self.fields)})"

    def replace(self, **fields) -> Static:
        return Static(self.name, inline=self.inline, **{**self.fields, **fields})

    def functions(self) -> list:
        """Every compiled function in this record and the records inside it."""
        out = []
        for value in self.fields.values():
            out += value.functions() if isinstance(value, Static) else (
                [value] if hasattr(value, "py_func") else [])
        return out


class StaticType(types.Type):
    """The numba type of one Static (each record its own type)."""

    def __init__(self, record: Static) -> None:
        self.record = record
        super().__init__(name=f"Static({record.name}#{record.uid})")

    @property
    def key(self):
        return (self.record.name, self.record.uid)


class InlineStaticType(StaticType):
    """The numba type of a Static whose calls numba inlines where they are made."""


register_model(StaticType)(models.OpaqueModel)
register_model(InlineStaticType)(models.OpaqueModel)


@typeof_impl.register(Static)
def _typeof(value, context):
    return InlineStaticType(value) if value.inline else StaticType(value)


@lower_constant(StaticType)
@lower_constant(InlineStaticType)
def _constant(context, builder, ty, value):
    return context.get_dummy_value()


def _constant_type(value):
    if isinstance(value, Static):
        return InlineStaticType(value) if value.inline else StaticType(value)
    if isinstance(value, bool):
        return types.boolean
    if isinstance(value, int):
        return types.intp
    if isinstance(value, float):
        return types.float64
    return None


@infer_getattr
class _Fields(AttributeTemplate):
    key = StaticType

    def generic_resolve(self, ty, attr):
        return _constant_type(ty.record.fields.get(attr))


@infer_getattr
class _InlineFields(_Fields):
    key = InlineStaticType


@lower_getattr_generic(StaticType)
@lower_getattr_generic(InlineStaticType)
def _field(context, builder, ty, value, attr):
    field = ty.record.fields[attr]
    if isinstance(field, Static):
        return context.get_dummy_value()
    return context.get_constant(_constant_type(field), field)


def _method(name: str) -> None:
    """Make ``rec.<name>(...)`` a direct call of the function the record holds there."""
    with _LOCK:
        if name in _METHODS:
            return
        _METHODS.add(name)

    @overload_method(StaticType, name, jit_options=_JIT)
    def _call(rec, *args):
        f = rec.record.fields.get(name)
        if not hasattr(f, "py_func"):
            return None

        def impl(rec, *args):
            return f(*args)

        return impl


_INLINE: dict[str, int] = {}


def _inline_method(name: str, arity: int) -> None:
    """``rec.<name>(...)`` on an inline record: typing and implementation of the function's
    fixed arity, inlined by numba where the call is made. One arity per name."""
    with _LOCK:
        if name in _INLINE:
            if _INLINE[name] != arity:
                raise TypeError(f"an inline Static field {name!r} takes {_INLINE[name]} "
                                f"arguments in another record, not {arity}")
            return
        _INLINE[name] = arity
    args = ", ".join(f"a{i}" for i in range(arity))
    namespace = {"name": name}
    exec(f"def _call(rec, {args}):\n"  # noqa: S102
         f"    f = rec.record.fields.get(name)\n"
         f"    if not hasattr(f, 'py_func'):\n"
         f"        return None\n"
         f"    return _forward(f)\n"
         f"def _forward(f):\n"
         f"    def impl(rec, {args}):\n"
         f"        return f({args})\n"
         f"    return impl\n", namespace)
    overload_method(InlineStaticType, name, inline="always", jit_options=_JIT)(namespace["_call"])
