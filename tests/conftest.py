import math
import signal

import pytest
from procs import reap

from bipedmj import SegmentedParams, SlipParams

#: representative stable gaits of the conservative models (v0 m/s, phi0 rad)
GAITS = {
    "slip": (SlipParams(), 5.0, math.radians(22.0)),
    "segmented": (SegmentedParams(), 5.0, math.radians(22.0)),
}


@pytest.fixture(params=sorted(GAITS))
def conservative_gait(request):
    return GAITS[request.param]


@pytest.fixture(autouse=True)
def _run_outside_the_checkout(tmp_path_factory, monkeypatch):
    """Every test runs in an empty working directory: subprocesses then import the installed
    package, not the checkout's source folder (whose bipedmj/ lacks the models/ mapping), and
    nothing is written into the checkout."""
    monkeypatch.chdir(tmp_path_factory.mktemp("cwd"))


@pytest.fixture(autouse=True, scope="session")
def _ctrl_c_handled():
    """The tests of Ctrl-C need Python's KeyboardInterrupt handler, which a job started in
    the background by a shell does not get (SIGINT arrives ignored): install it."""
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)
    yield


@pytest.fixture(autouse=True)
def _reap_spawned():
    """End every process group a test started with procs.spawn, pass or fail."""
    yield
    reap()
