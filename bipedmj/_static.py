"""Compile-time records of compiled functions: how the kernels are specialised on a leg.

A :class:`Static` holds named numba functions, constants (ints, bools, floats) and other
Statics. Passed to (or closed over by) a compiled function, it is a value of no size: each
``rec.f(...)`` is a direct call of the function it names, resolved when the caller is
compiled and inlined, and ``rec.n`` a constant. So a kernel written once against a leg's
record compiles, for each leg, into code that holds only that leg's functions, and, unlike
a tuple of numba dispatchers (which lowers each as the address of a Python object), it can
be cached on disk.
"""

from __future__ import annotations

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

_IDS = itertools.count()
_LOCK = threading.Lock()
_METHODS: set[str] = set()


class Static:
    """A named, immutable record of compiled functions, constants and Statics."""

    __slots__ = ("name", "fields", "uid")

    def __init__(self, name: str, **fields) -> None:
        for key, value in fields.items():
            if not (hasattr(value, "py_func") or isinstance(value, (Static, bool, int, float))):
                raise TypeError(f"{name}.{key}: a Static holds compiled functions, numbers "
                                f"and Statics, got {value!r}")
        object.__setattr__(self, "name", name)
        object.__setattr__(self, "fields", dict(fields))
        object.__setattr__(self, "uid", next(_IDS))
        for key, value in fields.items():
            if hasattr(value, "py_func"):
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
        return Static(self.name, **{**self.fields, **fields})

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


register_model(StaticType)(models.OpaqueModel)


@typeof_impl.register(Static)
def _typeof(value, context):
    return StaticType(value)


@lower_constant(StaticType)
def _constant(context, builder, ty, value):
    return context.get_dummy_value()


def _constant_type(value):
    if isinstance(value, Static):
        return StaticType(value)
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


@lower_getattr_generic(StaticType)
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

    @overload_method(StaticType, name)
    def _call(rec, *args):
        f = rec.record.fields.get(name)
        if not hasattr(f, "py_func"):
            return None

        def impl(rec, *args):
            return f(*args)

        return impl
