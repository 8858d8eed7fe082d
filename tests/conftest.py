import math

import pytest

from bipedmj import SegmentedParams, SlipParams

#: representative stable gaits of the conservative models (v0 m/s, phi0 rad)
GAITS = {
    "slip": (SlipParams(), 5.0, math.radians(22.0)),
    "segmented": (SegmentedParams(), 5.0, math.radians(22.0)),
}


@pytest.fixture(params=sorted(GAITS))
def conservative_gait(request):
    return GAITS[request.param]
