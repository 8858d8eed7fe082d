"""Gait videos: the sampled trajectory's physics, real offscreen EGL frames, decoded files, and
argument errors caught before anything is rendered.

Frames are tiny (96x64) so the module stays fast on a software renderer.
"""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys

os.environ.setdefault("MUJOCO_GL", "egl")  # before anything imports mujoco

import numpy as np  # noqa: E402
import pytest  # noqa: E402

from bipedmj import (
    ReferenceMap,  # noqa: E402
    render,  # noqa: E402
)
from bipedmj.cli import main  # noqa: E402
from bipedmj.laws.legs import segmented_force  # noqa: E402
from bipedmj.legs.segmented import SegmentedParams  # noqa: E402
from bipedmj.legs.slip import SlipParams  # noqa: E402
from bipedmj.trajectory import gait_from_results, sample_reference  # noqa: E402

W, H = 96, 64
PHI0 = math.radians(22.0)
#: touchdown direction of the stable SLIP orbit at v0 = 5 m/s, phi0 = 22 deg: a regression
#: value (bipedmj's fixed point, 6.6868 deg, rounded), used only as a start near the orbit;
#: the orbit itself is checked against independent facts in test_analysis/test_reference
SLIP_DELTA = math.radians(6.687)


def _decode(path):
    """(width, height, frames) of a video file, decoded by imageio-ffmpeg's ffmpeg."""
    import imageio_ffmpeg

    gen = imageio_ffmpeg.read_frames(str(path))
    meta = next(gen)
    w, h = meta["size"]
    frames = [np.frombuffer(b, np.uint8).reshape(h, w, 3) for b in gen]
    return w, h, frames


def _blue_centroid(img):
    """Column centroid of the body sphere's pixels (strongly blue)."""
    rgb = img.astype(int)
    mask = (rgb[..., 2] > rgb[..., 0] + 50) & (rgb[..., 2] > rgb[..., 1] + 30)
    cols = np.nonzero(mask)[1]
    return cols.mean() if len(cols) else math.nan, int(mask.sum())


# ---------------------------------------------------------------------------------------
# the sampled trajectory


@pytest.fixture(scope="module")
def slip_traj():
    return sample_reference(SlipParams(), 5.0, PHI0, delta0=SLIP_DELTA, dt=1 / 400, strides=3)


def test_flight_is_ballistic_and_touchdown_at_its_height(slip_traj):
    tr, p = slip_traj, SlipParams()
    # touchdown at t = 0: the body at height r0 cos(phi0), the foot at x = 0
    assert tr.stance[0] and tr.z[0] == pytest.approx(p.leg_length * math.cos(PHI0), abs=1e-12)
    assert tr.foot_x[0] == pytest.approx(0.0, abs=1e-12)
    # flight in closed form: the second difference of z is -g dt^2 to rounding
    fl = ~tr.stance
    inner = fl[:-2] & fl[1:-1] & fl[2:]
    d2 = (tr.z[2:] - 2 * tr.z[1:-1] + tr.z[:-2])[inner]
    dt = tr.t[1] - tr.t[0]
    assert len(d2) > 20
    np.testing.assert_allclose(d2, -p.gravity * dt * dt, rtol=1e-6)
    # and x is linear in flight
    d2x = (tr.x[2:] - 2 * tr.x[1:-1] + tr.x[:-2])[inner]
    np.testing.assert_allclose(d2x, 0.0, atol=1e-12)


@pytest.mark.parametrize("params, delta_deg", [(SlipParams(), 6.687),
                                               (SegmentedParams(), 16.82)])
def test_stance_samples_follow_an_independent_solution(params, delta_deg):
    """The sampled body positions in stance agree with a Cartesian solve_ivp solution (rtol
    1e-12) at the sample times. The error is the cubic Hermite interpolation between the
    reference's DOP853 steps (~20 ms apart): h^4/384 |d4x/dt4| ~ 4e-6 m, measured 3.7e-6 /
    6.8e-6 m (x / z, SLIP) and 1.8e-6 / 2.1e-6 m (segmented); 2e-5 m allowed (a pixel of a
    640 px video spans ~5 mm)."""
    from bipedmj.baseline import baseline_stance

    d = math.radians(delta_deg)
    tr = sample_reference(params, 5.0, PHI0, delta0=d, dt=1 / 400, strides=1)
    st = tr.stance
    assert st.sum() > 50 and tr.foot_x[0] == 0.0
    xz = baseline_stance(params, PHI0, 5.0, d, tr.t[st])
    np.testing.assert_allclose(tr.x[st], xz[:, 0], rtol=0, atol=2e-5)
    np.testing.assert_allclose(tr.z[st], xz[:, 1], rtol=0, atol=2e-5)


def test_the_foot_advances_a_constant_stride_on_the_orbit(slip_traj):
    # on the periodic orbit every stride is the same length: delta0 is the fixed point to 4
    # digits (6.687 deg, error < 5e-4 deg), which changes a 1.34 m stride by ~1e-5 m
    # (measured ptp 6.4e-6 m over three strides); 1e-4 m allowed
    tr = slip_traj
    st = tr.stance
    starts = np.nonzero(st & ~np.r_[False, st[:-1]])[0]
    feet = tr.foot_x[starts]
    assert len(feet) == 3
    steps = np.diff(feet)
    assert steps.min() > 1.0
    assert np.ptp(steps) < 1e-4


def test_sampled_force_matches_the_stride_peak_and_the_stance_nodes():
    p = SegmentedParams()
    delta = math.radians(16.82)
    stride, rows = ReferenceMap(p, PHI0, v_scale=5.0).stance_trajectory(5.0, delta)
    tr = sample_reference(p, 5.0, PHI0, delta0=delta, dt=1e-4, strides=1)
    # the stride's peak is the largest force at the integrator's accepted steps, a lower
    # bound of the true peak between them; the interpolant, sampled every 0.1 ms, finds a
    # peak at least as high and within the ~0.5% a cubic misses over a 5 ms step (the rows:
    # touchdown, then four Gauss nodes and the end of each step; the steps' ends are rows[::5])
    nodes = np.array([segmented_force(r * p.touchdown_length, p.segment_length,
                                      p.knee_stiffness, p.knee_rest_angle) for r in rows[::5, 1]])
    assert nodes.max() == pytest.approx(stride.peak_force, rel=1e-9)
    assert stride.peak_force * (1 - 1e-6) <= tr.leg_force.max() <= stride.peak_force * 1.01
    # stance duration: the last stance sample lies within one dt of the lift-off
    t_last = tr.t[tr.stance][-1]
    assert stride.t_stance - 1e-4 <= t_last <= stride.t_stance + 1e-12
    # the interpolant passes through the integrator's nodes (leg length at node times)
    node = rows[len(rows) // 2]
    i = int(np.argmin(np.abs(tr.t - node[0])))
    assert abs(tr.t[i] - node[0]) <= 0.5e-4
    assert tr.leg_length[i] == pytest.approx(node[1] * p.touchdown_length, abs=1e-4)


# ---------------------------------------------------------------------------------------
# frames through the real EGL path


def test_frames_are_drawn_and_the_body_moves_across_a_fixed_camera():
    p = SlipParams()
    tr = sample_reference(p, 5.0, PHI0, delta0=SLIP_DELTA, dt=1 / 30, strides=2)
    # the world-fixed camera sees ~11 m of track: 256 px keep the 0.22 m body ~5 px wide
    w, h = 256, 144
    frames = list(render.frames(tr, width=w, height=h, camera="fixed", params_weight=p.mass
                                * p.gravity, r0=p.leg_length, overlay=False))
    assert len(frames) == len(tr) and frames[0].shape == (h, w, 3)
    for f in frames:
        assert f.std() > 10  # not blank: sky, ground and body differ
    x0, n0 = _blue_centroid(frames[0])
    x1, n1 = _blue_centroid(frames[-1])
    assert n0 > 3 and n1 > 3
    # the body runs ~2.4 m towards +x, i.e. to the right in the fixed side view
    assert x1 - x0 > 0.1 * w


def test_tracking_camera_keeps_the_body_centred_while_the_ground_moves():
    p = SlipParams()
    tr = sample_reference(p, 5.0, PHI0, delta0=SLIP_DELTA, dt=1 / 30, strides=2)
    frames = list(render.frames(tr, width=W, height=H, camera="side", params_weight=p.mass
                                * p.gravity, r0=p.leg_length, overlay=False))
    xs = [_blue_centroid(f)[0] for f in frames]
    assert max(abs(x - W / 2) for x in xs) < 0.1 * W
    # the ground (lower third) changes from frame to frame: forward motion is visible
    diffs = [np.abs(a[2 * H // 3:].astype(int) - b[2 * H // 3:].astype(int)).mean()
             for a, b in zip(frames[:-1], frames[1:])]
    assert min(diffs) > 0.5


def test_force_chart_is_labelled_where_it_can_be_read_and_absent_where_not():
    # the strip chart carries its unit and tick labels at whole body weights; the chart's
    # trace peaks where the sampled force does. Below MIN_PLOT it is not drawn at all.
    p = SlipParams()
    tr = sample_reference(p, 5.0, PHI0, delta0=SLIP_DELTA, dt=1 / 50, strides=2)
    kw = dict(params_weight=p.mass * p.gravity, r0=p.leg_length)
    assert render.plot_fits(640, 360) and not render.plot_fits(320, 180)
    small = list(render.frames(tr, width=320, height=180, **kw))
    plain = list(render.frames(tr, width=320, height=180, overlay=False, **kw))
    assert all(np.array_equal(a, b) for a, b in zip(small, plain))
    big = render.frames(tr, width=640, height=360, **kw)
    bare = render.frames(tr, width=640, height=360, overlay=False, **kw)
    a, b = np.asarray(list(big)[-1], dtype=int), np.asarray(list(bare)[-1], dtype=int)
    changed = np.abs(a - b).sum(axis=2) > 0
    rows, cols = np.flatnonzero(changed.any(axis=1)), np.flatnonzero(changed.any(axis=0))
    assert rows.min() > 360 * 0.7 and cols.min() > 640 * 0.65  # only the lower right corner
    # the title's glyphs: near-white pixels in the chart's top rows
    top = a[rows.min():rows.min() + render._text("leg force (body weights)", 9).shape[0] + 2,
            cols.min():cols.max()]
    assert (top.min(axis=2) > 200).sum() > 40
    weight_ticks = [render._text(str(k), 9) for k in range(3)]
    assert all(t.shape[0] >= 5 for t in weight_ticks)


def test_stance_and_flight_colour_the_leg_differently():
    assert not np.allclose(render.leg_colour(True, 2.0), render.leg_colour(False, 0.0))
    assert not np.allclose(render.leg_colour(True, 0.2), render.leg_colour(True, 2.8))


# ---------------------------------------------------------------------------------------
# the command


@pytest.mark.parametrize("suffix", [".mp4", ".gif"])
def test_cli_writes_a_video_with_the_expected_frames(tmp_path, capsys, suffix):
    out = tmp_path / f"slip{suffix}"
    fps = 50.0  # a whole number of centiseconds per frame, so the GIF plays at this rate
    rc = main(["render", "slip", "--v0", "5", "--phi0", "22", "--delta0", "6.687",
               "--strides", "1", "--fps", "50", "--slowmo", "2", "--width", str(W),
               "--height", str(H), "--out", str(out)])
    assert rc == 0
    expect = sample_reference(SlipParams(), 5.0, PHI0, delta0=SLIP_DELTA,
                              dt=1 / (fps * 2), strides=1)
    w, h, frames = _decode(out)
    assert (w, h) == (W, H)
    assert len(frames) == len(expect)
    assert str(out) in capsys.readouterr().out
    assert [p.name for p in tmp_path.iterdir()] == [out.name]  # no temporary left behind


def _tiny_sweep(path, *, model="slip"):
    import xarray as xr

    v0, phi = np.array([4.0, 5.0]), np.array([20.0, 22.0])
    outcome = np.array([[3, 3], [3, 1]], dtype=np.int8)  # STUMBLED except (5, 22) PERIODIC
    v_td = np.where(outcome == 1, 5.0, 0.0)
    d_td = np.where(outcome == 1, 6.687, 0.0)
    ds = xr.Dataset({"v_td": (("v0", "phi0_deg"), v_td),
                     "delta_td_deg": (("v0", "phi0_deg"), d_td),
                     "outcome": (("v0", "phi0_deg"), outcome)},
                    coords={"v0": v0, "phi0_deg": phi},
                    attrs={"model": model, "delta0_deg": 0.0,
                           "params_json": json.dumps(SlipParams(stiffness=21000.0).cli_dict()),
                           "outcome_names": json.dumps({"1": "PERIODIC", "3": "STUMBLED"})})
    ds.to_netcdf(path)
    return path


def test_from_results_starts_from_the_steady_state_or_says_it_falls_back(tmp_path):
    f = _tiny_sweep(tmp_path / "sweep.nc")
    g = gait_from_results(str(f), "slip", (5.2, 21.6))
    assert g.periodic and g.v0 == 5.0 and g.phi0 == pytest.approx(PHI0)
    assert g.delta_td == pytest.approx(SLIP_DELTA) and "steady" in g.note
    assert g.params.stiffness == 21000.0  # the sweep's parameters, not the defaults
    g = gait_from_results(str(f), "slip", (4.1, 20.2), delta0_deg=3.0)
    assert not g.periodic and g.v_td == 4.0 and g.delta_td == pytest.approx(math.radians(3.0))
    assert "STUMBLED" in g.note and "delta0 = 3" in g.note


def test_cli_from_results_renders_the_grid_point(tmp_path, capsys):
    f = _tiny_sweep(tmp_path / "sweep.nc")
    out = tmp_path / "grid.gif"
    rc = main(["render", "slip", "--from", str(f), "--at", "5,22", "--strides", "1",
               "--fps", "25", "--width", str(W), "--height", str(H), "--out", str(out)])
    assert rc == 0
    text = capsys.readouterr().out
    assert "grid point v0 = 5 m/s, phi0 = 22 deg" in text and "steady" in text
    assert out.stat().st_size > 0


@pytest.mark.parametrize("extra, needle", [
    (["--camera", "top"], "unknown camera 'top'"),
    (["--width", "0"], "width must be a positive"),
    (["--height", "0"], "height must be a positive"),
    (["--width", "4000"], "exceeds the offscreen buffer"),
    (["--fps", "0"], "--fps must lie in (0, 240]"),
    (["--slowmo", "-1"], "--slowmo must be a finite number > 0"),
    (["--strides", "0"], "--strides must lie in 1..2000"),
    (["OUT=missing/dir/x.mp4"], "does not exist"),
    (["OUT=x.avi"], "must end in .mp4 or .gif"),
    (["--from", "SWEEP", "--at", "5"], "--at expects V,PHI0"),
    (["--from", "SWEEP", "--at", "a,b"], "--at expects V,PHI0"),
    (["--from", "SWEEP", "--at", "9,22"], "outside the grid"),
    (["--from", "SWEEP"], "--from needs --at"),
    (["--from", "nowhere.nc", "--at", "5,22"], "no such data file"),
    (["--from", "SWEEP", "--at", "5,22", "--v0", "5"], "leave them out"),
    (["--set", "bogus=1"], "unknown parameter 'bogus'"),
])
def test_bad_arguments_fail_in_one_line_before_rendering(tmp_path, capsys, monkeypatch,
                                                         extra, needle):
    sweep = _tiny_sweep(tmp_path / "sweep.nc")
    out = tmp_path / "x.mp4"
    args = ["render", "slip", "--strides", "1", "--width", str(W), "--height", str(H)]
    if "--from" not in extra:
        args += ["--v0", "5", "--phi0", "22"]
    for e in extra:
        if e.startswith("OUT="):
            out = tmp_path / e[4:]
        else:
            args.append(str(sweep) if e == "SWEEP" else e)
    args += ["--out", str(out)]

    def boom(*a, **k):
        raise AssertionError("rendering started despite bad arguments")

    monkeypatch.setattr(render, "open_renderer", boom)
    monkeypatch.setattr(render, "write_video", boom)
    before = sorted(p.name for p in tmp_path.iterdir())
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0 and err.startswith("bipedmj: error:") and needle in err, err
    assert sorted(p.name for p in tmp_path.iterdir()) == before


def test_missing_egl_is_a_clear_error(tmp_path):
    """With no EGL vendor library to load, the command names it and the alternative."""
    env = dict(os.environ, MUJOCO_GL="egl", __EGL_VENDOR_LIBRARY_FILENAMES="/nonexistent.json")
    out = tmp_path / "x.gif"
    r = subprocess.run([sys.executable, "-m", "bipedmj", "render", "slip", "--v0", "5",
                        "--phi0", "22", "--width", str(W), "--height", str(H),
                        "--out", str(out)], env=env, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 2, r.stderr
    lines = r.stderr.strip().splitlines()
    assert len(lines) == 1 and "libEGL" in lines[0] and "MUJOCO_GL=osmesa" in lines[0]
    assert not out.exists()


def test_renders_headless_even_if_mujoco_was_imported_first():
    """Another module (the engine) may import mujoco before MUJOCO_GL is set."""
    code = ("import mujoco, math\n"
            "from bipedmj import render\n"
            "from bipedmj.legs.slip import SlipParams\n"
            "from bipedmj.trajectory import sample_reference\n"
            "p = SlipParams()\n"
            "tr = sample_reference(p, 5.0, math.radians(22), dt=0.05, strides=1)\n"
            "f = next(render.frames(tr, width=64, height=48, params_weight=784.8, r0=1.0))\n"
            "print(f.shape, int(f.std() > 10))\n")
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM")}
    env.pop("DISPLAY", None)
    r = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip() == "(48, 64, 3) 1"


def test_mujoco_engine_fills_the_same_record_as_the_reference():
    """Switching the renderer's engine changes nothing visible on a passive leg's orbit."""
    pytest.importorskip("bipedmj.engine")
    from bipedmj.trajectory import sample_gait

    p = SlipParams()
    a = sample_gait(p, 5.0, PHI0, delta0=SLIP_DELTA, dt=0.01, strides=2)
    b = sample_gait(p, 5.0, PHI0, delta0=SLIP_DELTA, dt=0.01, strides=2, engine="mujoco")
    assert b.engine == "mujoco" and len(a) == len(b)
    np.testing.assert_array_equal(a.stance, b.stance)
    # the engine's default step resolves the orbit to ~1e-5 m; 1e-4 m is far below a pixel
    np.testing.assert_allclose(b.z, a.z, atol=1e-4)
    np.testing.assert_allclose(b.x - b.x[0], a.x - a.x[0], atol=1e-4)
    np.testing.assert_allclose(b.leg_angle, a.leg_angle, atol=1e-4)
    np.testing.assert_allclose(b.leg_force, a.leg_force, atol=2e-3 * a.leg_force.max())


def _gif_delays_ms(path):
    """Every frame's delay in a GIF (ms), as Pillow reads the file."""
    from PIL import Image

    delays = []
    with Image.open(path) as im:
        for k in range(im.n_frames):
            im.seek(k)
            delays.append(im.info["duration"])
    return delays


@pytest.mark.parametrize("fps_args, delay_cs", [
    ([], 2),                 # the GIF default: 50 fps
    (["--fps", "60"], 2),    # 60 fps is no GIF rate; 50 is the nearest (100 is 40 away)
    (["--fps", "70"], 2),    # 50 (20 away), not 100 (30 away)
    (["--fps", "30"], 3),    # 33.3 fps (3.3 away), not 25 (5 away)
    (["--fps", "25"], 4),    # a GIF rate itself
])
def test_gif_plays_at_the_nearest_rate_it_can_without_a_warning(tmp_path, capsys, fps_args,
                                                                delay_cs):
    import logging

    records = []
    handler = logging.Handler()
    handler.emit = records.append
    logger = logging.getLogger("bipedmj.cli.render")
    logger.addHandler(handler)
    out = tmp_path / "slip.gif"
    try:
        rc = main(["-v", "render", "slip", "--v0", "5", "--phi0", "22", "--delta0", "6.687",
                   "--strides", "1", "--width", str(W), "--height", str(H), "--out", str(out),
                   *fps_args])
    finally:
        logger.removeHandler(handler)
    assert rc == 0
    assert not [r for r in records if r.levelno >= logging.WARNING]
    fps = 100.0 / delay_cs
    asked = float(fps_args[1]) if fps_args else 50.0
    infos = [r.getMessage() for r in records if r.levelno == logging.INFO]
    assert (f"{fps:g} fps" in " ".join(infos)) is (fps != asked)  # says the rate it used
    assert f"at {fps:g} fps" in capsys.readouterr().out
    delays = _gif_delays_ms(out)
    assert set(delays) == {10 * delay_cs}
    # and the gait was sampled at that rate: one frame per 1/fps simulated seconds
    expect = sample_reference(SlipParams(), 5.0, PHI0, delta0=SLIP_DELTA, dt=1 / fps, strides=1)
    assert len(delays) == len(expect)


def test_nearest_gif_rate():
    assert render.playback_fps("a.gif", 60.0) == 50.0
    assert render.playback_fps("a.gif", 75.0) == 100.0  # equally near 50 and 100: the higher
    assert render.playback_fps("a.gif", 1000.0) == 100.0
    assert render.playback_fps("a.gif", 1e-9) == 100.0 / render.GIF_MAX_DELAY
    assert render.playback_fps("a.mp4", 60.0) == 60.0
    assert render.default_fps("a.GIF") == 50.0 and render.default_fps("a.mp4") == 60.0
