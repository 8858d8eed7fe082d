"""The README's parameter table tells the truth about the defaults."""

import math
import re
from pathlib import Path

import pytest

from bipedmj.params import MODELS

README = Path(__file__).resolve().parents[1] / "README.md"


@pytest.mark.skipif(not README.exists(), reason="README not shipped")
@pytest.mark.parametrize("model", sorted(MODELS))
def test_parameter_table_matches_the_dataclasses(model):
    text = README.read_text()
    block = text.split(f"**{model}**", 1)[1].split("\n\n", 2)[1]
    rows = {}
    for line in block.splitlines():
        m = re.match(r"\| `([a-z0-9_]+)` \| ([^|]+) \| ([^|]+) \|", line)
        if m:
            rows[m.group(1)] = (float(m.group(2)), m.group(3).strip())
    described = MODELS[model].describe()
    assert set(rows) == {r["name"] for r in described}
    for r in described:
        value, unit = rows[r["name"]]
        assert math.isclose(value, r["default"], rel_tol=1e-5), r["name"]
        assert unit == r["unit"], r["name"]
