"""The README tells the truth: its parameter table is the dataclasses', its Python examples
run, and its two set-up commands are the ones CI and newcomers use."""

import math
import re
from pathlib import Path

import pytest

from bipedmj import legs

README = Path(__file__).resolve().parents[1] / "README.md"
pytestmark = pytest.mark.skipif(not README.exists(), reason="README not shipped")


@pytest.mark.parametrize("model", legs.names())
def test_parameter_table_matches_the_dataclasses(model):
    text = README.read_text()
    block = text.split(f"**{model}**", 1)[1].split("\n\n", 2)[1]
    rows = {}
    for line in block.splitlines():
        m = re.match(r"\| `([a-z0-9_]+)` \| ([^|]+) \| ([^|]+) \|", line)
        if m:  # "derived": a parameter whose default is computed from the others
            value = None if m.group(2).strip() == "derived" else float(m.group(2))
            rows[m.group(1)] = (value, m.group(3).strip())
    described = legs.get(model).params.describe()
    assert set(rows) == {r["name"] for r in described}
    for r in described:
        value, unit = rows[r["name"]]
        if r["default"] is None:
            assert value is None, r["name"]
        else:
            assert math.isclose(value, r["default"], rel_tol=1e-5), r["name"]
        assert unit == r["unit"], r["name"]


def test_python_examples_run(tmp_path, monkeypatch):
    """Every ```python block of the README, in order, in one namespace (they build on each
    other), in an empty working directory; the blocks' own asserts check the physics."""
    text = README.read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert len(blocks) >= 3
    # a block shown as a file of the user's own (```python file=NAME) is written there, on
    # the import path, as a user would
    for name, body in re.findall(r"```python file=(\S+)\n(.*?)```", text, flags=re.S):
        (tmp_path / name).write_text(body)
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.chdir(tmp_path)
    namespace: dict = {}
    try:
        for block in blocks:
            exec(compile(block, str(README), "exec"), namespace)  # noqa: S102
    finally:
        if "progressive" in legs.names():
            legs.unregister_leg("progressive")
    assert (tmp_path / "slip.gif").stat().st_size > 1000


def test_two_setup_commands():
    text = README.read_text()
    for marker in ("<!-- main-command -->", "<!-- test-command -->"):
        assert text.count(marker) == 1
        block = text.split(marker, 1)[1].split("```", 2)[1]
        assert block.startswith("sh\n") and len(block.strip().splitlines()) == 2
