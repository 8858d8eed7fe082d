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
    assert pending([("slip", engine)]) == []


def test_a_warm_install_starts_no_process():
    for engine in ENGINES:
        compile_kernels(("slip", engine))
    assert prewarm([("slip", e) for e in ENGINES], workers=2) is None


# --- the compiling beside the studies (Warming, and the runner's order of studies) ---------

import os  # noqa: E402
import signal  # noqa: E402
import types  # noqa: E402

from bipedmj import legs  # noqa: E402
from bipedmj.reproduce import warm  # noqa: E402
from bipedmj.reproduce.run import _Runner  # noqa: E402


def _fake_compile(marker_dir):
    """A compile job that leaves a file per pair; the first try of ('segmented', 'mujoco')
    kills its worker (SIGKILL, as the OOM killer would); ('muscle', 'bad') raises."""
    def compile_kernels(job):
        from bipedmj._numba_cache import compile_notice

        compile_notice(" ".join(job), 1.0)  # silent in a compile worker
        if job == ("muscle", "bad"):
            raise ValueError("a bug")
        path = os.path.join(marker_dir, "-".join(job))
        if job == ("segmented", "mujoco") and not os.path.exists(path + ".tried"):
            open(path + ".tried", "w").close()
            os.kill(os.getpid(), signal.SIGKILL)
        open(path, "w").close()
        return " ".join(job)
    return compile_kernels


def test_the_first_two_kernels_compiled_side_by_side_are_of_different_engines():
    by_use = [(m, e) for e in ENGINES for m in ("slip", "segmented", "muscle")]
    # the muscle's (a delay line: the slowest) MuJoCo kernels beside the first reference ones
    assert warm.schedule(by_use) == [("slip", "reference"), ("muscle", "mujoco"),
                                     ("segmented", "reference"), ("muscle", "reference"),
                                     ("slip", "mujoco"), ("segmented", "mujoco")]
    assert warm.schedule(by_use[:3]) == by_use[:3]  # one engine: the studies' order


def test_warming_compiles_every_pair_once_retrying_a_killed_worker(tmp_path, monkeypatch,
                                                                  capfd):
    monkeypatch.setattr(warm, "compile_kernels", _fake_compile(str(tmp_path)))
    jobs = [("slip", "reference"), ("segmented", "mujoco"), ("muscle", "reference")]
    w = warm.Warming(jobs, workers=2)
    try:
        assert w.ready("slip", "mujoco")  # not compiled by this run: always ready
        w.wait("muscle", "reference")
        assert os.path.exists(tmp_path / "muscle-reference")
        w.wait()
        assert w.ready("segmented", "mujoco")
        # every pair done, the killed one on its second try, and no worker left
        assert sorted(p.name for p in tmp_path.iterdir()) == [
            "muscle-reference", "segmented-mujoco", "segmented-mujoco.tried", "slip-reference"]
        assert w.seconds > 0 and w._pool.pool == []
    finally:
        w.close()
    # one line announces them all; the workers print none (it would cut into progress bars)
    err = capfd.readouterr().err
    assert err.count("bipedmj: compiling") == 1, err
    assert "slip reference, segmented mujoco, muscle reference kernels beside the studies" in err


def test_a_compile_jobs_error_is_raised_naming_the_kernels(tmp_path, monkeypatch):
    monkeypatch.setattr(warm, "compile_kernels", _fake_compile(str(tmp_path)))
    w = warm.Warming([("slip", "reference"), ("muscle", "bad")], workers=2)
    try:
        with pytest.raises(ValueError, match="a bug") as e:
            w.wait()
        assert "(compiling the muscle bad kernels)" in e.value.__notes__
    finally:
        w.close()
    assert all(not wk.proc.is_alive() for wk in w._pool.pool)


class _FakeWarming:
    """Pairs become ready only when waited for (a compile still running)."""

    def __init__(self, slow):
        self.slow, self.waited = set(slow), []

    def ready(self, model, engine):
        return (model, engine) not in self.slow

    def wait(self, model=None, engine=None):
        self.waited.append((model, engine))
        self.slow.discard((model, engine))


class _Recorder(_Runner):
    def __init__(self):
        self.order = []

    def __call__(self, name, spec):
        self.order.append(name)
        return name.upper()


def _spec(model, engine="reference"):
    return types.SimpleNamespace(params=legs.get(model).params(), engine=engine)


def test_studies_whose_kernels_are_ready_run_first_and_a_side_job_as_soon_as_it_can():
    specs = {"a-muscle": _spec("muscle"), "b-slip-mj": _spec("slip", "mujoco"),
             "c-slip": _spec("slip"), "d-seg": _spec("segmented")}
    warming = _FakeWarming({("muscle", "reference"), ("slip", "mujoco")})
    run = _Recorder()
    seen = {}
    side = {"after-slip": (["c-slip"], [("slip", "reference")],
                           lambda data: seen.setdefault("data", dict(data)) and "side")}
    data, done = run.all(specs, warming, side)
    # the ready ones in the plan's order, the side job right after its study, then the
    # waits in the plan's order
    assert run.order == ["c-slip", "d-seg", "a-muscle", "b-slip-mj"]
    assert seen["data"] == {"c-slip": "C-SLIP"} and done == {"after-slip": "side"}
    assert warming.waited == [("muscle", "reference"),  # the first study left, each pair
                              ("slip", "mujoco"), ("slip", "reference")]
    assert list(data) == list(specs) and data["a-muscle"] == "A-MUSCLE"
