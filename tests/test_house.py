"""The house rules the leg design rests on, checked on the source (AST), so a change that
breaks one fails here rather than in review:

* nothing outside bipedmj/legs/ asks which leg it has: no comparison with a leg's name, no
  isinstance on a leg's parameter class (the registry's Leg records say everything);
* no function longer than 60 lines;
* no compiled function (numba njit / cfunc, or the kernels' ``@inner`` and ``@shared``) with more than 8
  positional arguments (group them into tuples or records instead).
"""

from __future__ import annotations

import ast
from pathlib import Path

from bipedmj import legs

PACKAGE = Path(__file__).resolve().parents[1] / "bipedmj"
MAX_LINES = 60
MAX_ARGS = 8


def _sources(skip_legs: bool = False):
    for path in sorted(PACKAGE.rglob("*.py")):
        if skip_legs and path.parent.name == "legs":
            continue
        yield path, ast.parse(path.read_text(), str(path))


def _leg_names() -> set[str]:
    names = set(legs.names())
    return names | {n.upper() for n in names}


def _param_classes() -> set[str]:
    return {legs.get(n).params.__name__ for n in legs.names()}


def test_no_module_outside_the_legs_branches_on_which_leg_it_is():
    names, classes = _leg_names(), _param_classes()
    hits = []
    for path, tree in _sources(skip_legs=True):
        for node in ast.walk(tree):
            if isinstance(node, ast.Compare) and any(
                    isinstance(o, (ast.Eq, ast.NotEq, ast.In, ast.NotIn, ast.Is, ast.IsNot))
                    for o in node.ops):
                for side in [node.left, *node.comparators]:
                    if (isinstance(side, ast.Constant) and side.value in names) or (
                            isinstance(side, ast.Name) and side.id in names):
                        hits.append(f"{path}:{node.lineno} compares with a leg's name")
            if isinstance(node, ast.Call) and getattr(node.func, "id", "") == "isinstance":
                for arg in ast.walk(ast.Tuple(elts=node.args[1:], ctx=ast.Load())):
                    if isinstance(arg, (ast.Name, ast.Attribute)) and (
                            getattr(arg, "id", None) in classes
                            or getattr(arg, "attr", None) in classes):
                        hits.append(f"{path}:{node.lineno} isinstance on a leg's parameters")
    assert not hits, "\n".join(hits)


def test_the_check_above_sees_a_branch():
    # the walker itself: a comparison with a leg's name and an isinstance on its class
    tree = ast.parse("if model == 'muscle' or isinstance(p, SlipParams):\n    pass\n")
    compares = [n for n in ast.walk(tree) if isinstance(n, ast.Compare)]
    calls = [n for n in ast.walk(tree) if isinstance(n, ast.Call)]
    assert compares[0].comparators[0].value in _leg_names()
    assert calls[0].args[1].id in _param_classes()


def test_no_function_is_longer_than_60_lines():
    long = [f"{path}:{node.lineno} {node.name}: {node.end_lineno - node.lineno + 1} lines"
            for path, tree in _sources() for node in ast.walk(tree)
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
            and node.end_lineno - node.lineno + 1 > MAX_LINES]
    assert not long, "\n".join(long)


def _compiled(node: ast.FunctionDef) -> bool:
    for d in node.decorator_list:
        text = ast.unparse(d)
        if "njit" in text or "cfunc" in text or text.startswith(("nb.jit", "numba.jit", "inner", "shared")):
            return True
    return False


def test_no_compiled_helper_takes_more_than_8_positional_arguments():
    wide = [f"{path}:{node.lineno} {node.name}: {len(node.args.posonlyargs + node.args.args)}"
            for path, tree in _sources() for node in ast.walk(tree)
            if isinstance(node, ast.FunctionDef) and _compiled(node)
            and len(node.args.posonlyargs + node.args.args) > MAX_ARGS]
    assert not wide, "\n".join(wide)


def _inner_helpers():
    """(path, function definition) of every function the package compiles with @inner, or
    with @shared (whose copy the kernels call is an @inner helper)."""
    for path, tree in _sources():
        for fn in ast.walk(tree):
            if isinstance(fn, ast.FunctionDef) and any(
                    ast.unparse(d).startswith(("inner", "shared")) for d in fn.decorator_list):
                yield path, fn


def test_an_inner_helper_called_from_python_raises_instead_of_crashing():
    """@inner helpers have no Python entry wrapper (calling one would jump through a missing
    wrapper): the dispatcher refuses the call with a TypeError naming the helper, while the
    kernels that call it from compiled code run (every stride of the test suite)."""
    import numpy as np
    import pytest

    from bipedmj.reference import stance

    with pytest.raises(TypeError, match=r"bipedmj\.reference\.stance\._turns is compiled for "
                                        r"the kernels only"):
        stance._turns(np.zeros(4), np.zeros(4), 0.0, 0.0)
    assert len(list(_inner_helpers())) > 50, "the kernels' helpers are compiled with @inner"


def _constant_raise(node: ast.Raise) -> bool:
    exc = node.exc
    if exc is None or isinstance(exc, ast.Name):
        return True
    return isinstance(exc, ast.Call) and all(isinstance(a, ast.Constant) for a in exc.args) \
        and not exc.keywords


def test_inner_helpers_raise_only_constant_exceptions():
    """An @inner helper has no environment of its own at run time (its callers' copies of its
    code are never given one), which an exception carrying run-time values needs to build its
    arguments: raised there, it would surface as numba's RuntimeError about its arguments
    instead of itself (tried). The kernels report failures as outcome codes; a helper may
    raise, but only with constant arguments, which need no environment (tests/test_inner.py)."""
    bad = [f"{path.name}:{r.lineno} {fn.name}" for path, fn in _inner_helpers()
           for r in ast.walk(fn) if isinstance(r, ast.Raise) and not _constant_raise(r)]
    assert not bad, bad
