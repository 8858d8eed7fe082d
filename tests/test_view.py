"""``bipedmj view``: the runner in MuJoCo's own loop from the command line, headless (CI)
and in MuJoCo's viewer window under a virtual X display (Debian's xvfb)."""

from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import sys

import numpy as np
import pytest

from bipedmj import legs
from bipedmj.cli import main


def run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_view_steps_json_runs_the_default_gait(capsys):
    """30 000 steps (3 s) of the SLIP's default gait headless: the touchdowns from the
    start on, each on the reference's fixed point (5 m/s, 6.6868 deg) to the loop's event
    resolution (the 100 s run's bounds, tests/test_runner.py)."""
    code, out, err = run(capsys, "view", "slip", "--steps", "30000", "--json")
    assert code == 0, err
    doc = json.loads(out)
    v0, phi0, delta0 = legs.get("slip").gait
    assert (doc["model"], doc["phi0_deg"], doc["timestep"], doc["fallen"]) == \
        ("slip", phi0, 1e-4, False)
    tds = doc["touchdowns"]
    assert tds[0]["t"] == 0.0 and 10 <= len(tds) <= 12
    assert np.isclose(doc["time"], 3.0, rtol=0, atol=1e-9)
    for td in tds:
        assert abs(td["v"] - v0) <= 1e-7 * v0 and abs(td["delta_deg"] - delta0) <= 5e-5
    periods = np.diff([td["t"] for td in tds])
    assert np.ptp(periods) < 2e-4  # one stride period, to a step


def test_view_prints_touchdowns_and_takes_the_options(capsys):
    """A table run with --set and an off-orbit start: one line per touchdown, then the
    summary; the stiffer leg runs a different orbit."""
    code, out, err = run(capsys, "view", "slip", "--v0", "5", "--phi0", "22", "--set",
                         "stiffness=21000", "--steps", "5000")
    assert code == 0, err
    lines = out.strip().splitlines()
    assert lines[-1].startswith("slip: 2 touchdowns in 5000 steps")
    assert lines[0].startswith("touchdown t =    0.0000 s   v = 5.000000 m/s   delta = 0.00000")


@pytest.mark.parametrize("argv,message", [
    (["--steps", "0"], "--steps must be >= 1"),
    (["--json"], "--json needs --steps"),
    (["--v0", "5"], "both --v0 and --phi0"),
    (["--steps", "10", "--timestep", "-1"], "timestep must be > 0"),
    (["--steps", "10", "--screenshot", "x.jpg"], ".png"),
    (["--v0", "5", "--phi0", "95", "--steps", "10"], "phi0 must lie in"),
    (["--steps", "10", "--screenshot", "/nonexistent/x.png"], "no such folder"),  # before the run
])
def test_view_bad_input_exits_2_naming_it(capsys, argv, message):
    code, out, err = run(capsys, "view", "slip", *argv)
    assert code == 2 and message in err and "Traceback" not in err


@pytest.mark.skipif(shutil.which("xvfb-run") is None,
                    reason="Debian's xvfb (xvfb-run) is not installed: no virtual display")
def test_viewer_window_runs_the_runner_under_xvfb(tmp_path):
    """MuJoCo's viewer (launch_passive) opens on a virtual display, the runner runs in it at
    real time for 1.5 s with its touchdowns printed, and the side camera's view saved at the
    end shows the runner: the body's orange and the leg's blue are in the picture."""
    from PIL import Image

    shot = tmp_path / "view.png"
    env = {**os.environ, "MUJOCO_GL": os.environ.get("MUJOCO_GL", "egl")}
    proc = subprocess.run(
        ["xvfb-run", "-a", "-s", "-screen 0 1024x768x24", sys.executable, "-m", "bipedmj",
         "view", "slip", "--duration", "1.5", "--screenshot", str(shot)],
        capture_output=True, text=True, timeout=300, env=env)
    assert proc.returncode == 0, proc.stderr
    lines = [ln for ln in proc.stdout.splitlines() if ln.startswith("touchdown")]
    assert len(lines) >= 5
    v0, phi0, delta0 = legs.get("slip").gait
    assert all(abs(float(ln.split("delta =")[1].split()[0]) - delta0) < 1e-4 for ln in lines)
    px = np.asarray(Image.open(shot).convert("RGB")).astype(int)
    r, g, b = px[..., 0], px[..., 1], px[..., 2]
    orange = (r > 180) & (g > 100) & (g < 190) & (b < 110)   # the body, rgba 0.9 0.6 0.2
    blue = (b > 140) & (r < 120) & (g < 120)                  # the leg, rgba 0.3 0.3 0.8
    assert orange.sum() > 50 and blue.sum() > 50, (orange.sum(), blue.sum())
    assert not math.isnan(float(px.mean()))


@pytest.mark.parametrize("leg", ["slip", "segmented"])
def test_video_in_the_legs_own_scene_poses_the_mjcf_leg_on_the_gait(leg):
    """Drawn in the leg's own MuJoCo scene (render --scene model), every sample of a stride
    puts the MJCF leg's hip site on the body and its foot where the trajectory has it (to
    1e-9 m): the video shows the model a MuJoCo user runs, in the gait's pose."""
    from bipedmj import render
    from bipedmj.trajectory import sample_gait

    P = legs.params_for(leg)
    v0, phi0, delta0 = legs.get(leg).gait
    traj = sample_gait(P, v0, math.radians(phi0), delta0=math.radians(delta0), dt=0.01,
                       strides=1)
    m = render.load_scene(leg, "model", P)
    scene = render._ModelScene(m, P)
    for i in range(len(traj)):
        scene.set(traj, i, render.leg_colour(bool(traj.stance[i]), 1.0))
        body = np.array([traj.x[i], 0.0, traj.z[i]])
        np.testing.assert_allclose(scene.d.site("hip").xpos, body, rtol=0, atol=1e-9)
        np.testing.assert_allclose(scene.d.xpos[m.body("foot").id][[0, 2]],
                                   [traj.foot_x[i], traj.foot_z[i]], rtol=0, atol=1e-9)
    assert traj.stance.any() and not traj.stance.all()


def test_render_cli_draws_in_the_legs_own_scene(tmp_path, capsys):
    out = tmp_path / "slip.gif"
    code, stdout, err = run(capsys, "render", "slip", "--v0", "5", "--phi0", "22", "--scene",
                            "model", "--strides", "1", "--width", "320", "--height", "180",
                            "--out", str(out))
    assert code == 0, err
    assert out.stat().st_size > 10_000 and "frames 320x180" in stdout
    code, _, err = run(capsys, "render", "slip", "--v0", "5", "--phi0", "22", "--scene",
                       "model", "--camera", "close", "--out", str(tmp_path / "x.gif"))
    assert code == 2 and "close" in err and not (tmp_path / "x.gif").exists()


def test_without_a_display_view_says_what_to_do_and_writes_nothing(tmp_path):
    # before: MuJoCo's "could not initialize GLFW", exit 0, MUJOCO_LOG.TXT in the folder;
    # and --screenshot without a display a mujoco.FatalError traceback: it renders offscreen
    import os
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY",
                                                            "MUJOCO_GL")}
    r = subprocess.run([sys.executable, "-m", "bipedmj", "view", "slip"], capture_output=True,
                       text=True, timeout=120, cwd=tmp_path, env=env)
    assert r.returncode == 2 and "run headless with --steps N, or under xvfb-run" in r.stderr
    assert r.stderr.count("\n") == 1 and os.listdir(tmp_path) == []
    shot = tmp_path / "shot.png"
    r = subprocess.run([sys.executable, "-m", "bipedmj", "view", "slip", "--steps", "100",
                        "--screenshot", str(shot)], capture_output=True, text=True,
                       timeout=300, cwd=tmp_path, env=env)
    assert r.returncode == 0, r.stderr
    assert shot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and sorted(os.listdir(tmp_path)) == ["shot.png"]
