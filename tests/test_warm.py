"""The reproduction's compile step before its studies (bipedmj.reproduce.warm): it must
know which kernels are on disk by the same keys the maps compile them under, or a warm
install would start processes for nothing and a fresh one compile twice."""

import pytest

from bipedmj.engines import ENGINES
from bipedmj.reproduce.warm import compile_kernels, pending, prewarm


@pytest.mark.parametrize("engine", ENGINES)
def test_kernels_made_by_the_maps_are_seen_as_cached(engine):
    # using the leg once (as the studies do) makes its kernels, loaded or compiled
    assert compile_kernels(("slip", engine)) == f"slip {engine}"
    assert pending(["slip"], [engine]) == []


def test_a_warm_install_starts_no_process():
    for engine in ENGINES:
        compile_kernels(("slip", engine))
    assert prewarm(["slip"], ENGINES, workers=2) == []
