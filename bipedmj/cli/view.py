"""``bipedmj view``: the runner live in MuJoCo's interactive viewer, or headless for N steps.

The window is ``mujoco.viewer.launch_passive``: MuJoCo's own viewer on the runner's scene,
stepped by this command at real time with the runner's callbacks installed (a push with
the mouse, Ctrl + right drag on the body, goes through MuJoCo's perturbation and the
runner recovers or falls). Each touchdown prints as it happens. ``--steps N`` runs the same
loop without a window.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time

from .common import UsageError, add_model, add_set, dump_json, params_from

HELP = "run the gait in MuJoCo's viewer (or --steps N without a window)"


def register(sub) -> None:
    p = sub.add_parser("view", help=HELP, description=HELP + ". Without --v0/--phi0, the "
                       "leg's default stable gait (its model file's `touchdown` keyframe).")
    add_model(p)
    p.add_argument("--v0", type=float, default=None, help="touchdown speed (m/s)")
    p.add_argument("--phi0", type=float, default=None,
                   help="leg angle to the vertical at touchdown (deg)")
    p.add_argument("--delta0", type=float, default=None,
                   help="touchdown velocity direction below horizontal (deg); default 0, or "
                        "the default gait's when --v0 and --phi0 are not given")
    add_set(p)
    p.add_argument("--timestep", type=float, default=None,
                   help="MuJoCo's timestep (s), default the model file's (1e-4)")
    p.add_argument("--steps", type=int, default=None, metavar="N",
                   help="run N steps without a window and print the touchdowns")
    p.add_argument("--json", action="store_true", help="with --steps: print one JSON object")
    p.add_argument("--duration", type=float, default=None, metavar="S",
                   help="close the window after S simulated seconds (default: when closed)")
    p.add_argument("--screenshot", default=None, metavar="FILE.png",
                   help="at the end, save the side camera's view of the runner (PNG)")


def _gait(args, leg) -> tuple[float, float, float]:
    v, phi, delta = leg.gait
    if args.v0 is None and args.phi0 is None:
        return v, phi, delta if args.delta0 is None else args.delta0
    if args.v0 is None or args.phi0 is None:
        raise UsageError("give both --v0 and --phi0, or neither (the leg's default gait)")
    return args.v0, args.phi0, 0.0 if args.delta0 is None else args.delta0


def run(args: argparse.Namespace) -> int:
    from .. import legs, runner

    if args.steps is not None and args.steps < 1:
        raise UsageError(f"--steps must be >= 1, got {args.steps}")
    if args.json and args.steps is None:
        raise UsageError("--json needs --steps N (the window prints as it runs)")
    if args.duration is not None and not (math.isfinite(args.duration) and args.duration > 0):
        raise UsageError(f"--duration must be > 0 s, got {args.duration:g}")
    if args.screenshot is not None:
        _check_screenshot(args.screenshot)
    params = params_from(args.model, args.sets, args.preset)
    v0, phi0, delta0 = _gait(args, legs.get(args.model))
    for name, value in (("--v0", v0), ("--phi0", phi0), ("--delta0", delta0)):
        if not math.isfinite(value):
            raise UsageError(f"{name} must be a finite number, got {value!r}")
    if args.steps is None and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        # before: MuJoCo's "could not initialize GLFW", exit 0 and MUJOCO_LOG.TXT written
        raise UsageError("no display for MuJoCo's viewer (DISPLAY is not set); run headless "
                         "with --steps N, or under xvfb-run")
    m, d = runner.mujoco_runner(params, v0=v0, phi0_deg=phi0, delta0_deg=delta0,
                                timestep=args.timestep)
    if args.steps is None:
        return _window(m, d, args)
    tds = _headless(m, d, args.steps, None if args.json else _print_touchdown)
    if args.screenshot:
        _screenshot(m, d, args.screenshot)
    if args.json:
        print(dump_json(_document(args, params, (v0, phi0, delta0), m, d, tds)))
    else:
        fell = " (fell)" if d.sensor("fallen").data[0] else ""
        print(f"{args.model}: {len(tds)} touchdowns in {args.steps} steps, "
              f"{d.time:.4f} s{fell}")
    return 0


def _print_touchdown(td) -> None:
    print(f"touchdown t = {td.t:9.4f} s   v = {td.v:.6f} m/s   delta = "
          f"{math.degrees(td.delta):.5f} deg", flush=True)


def _headless(m, d, steps: int, on_touchdown) -> list:
    """``steps`` steps of the loop; the touchdowns, the one at the start included."""
    from ..runner import last_touchdown, run

    out = []
    if d.sensor("touchdown").data[0] > 0:  # the first touchdown, at the start
        out.append(last_touchdown(m, d))
        if on_touchdown is not None:
            on_touchdown(out[-1])
    return out + run(m, d, steps=steps, on_touchdown=on_touchdown, until_fall=False)


def _document(args, params, gait, m, d, tds) -> dict:
    return {"model": args.model, "engine": "mujoco-loop", "v0": gait[0], "phi0_deg": gait[1],
            "delta0_deg": gait[2], "timestep": float(m.opt.timestep), "steps": args.steps,
            "time": float(d.time), "fallen": bool(d.sensor("fallen").data[0]),
            "params": params.cli_dict(),
            "touchdowns": [{"t": t.t, "v": t.v, "delta_deg": math.degrees(t.delta)}
                           for t in tds]}


def _window(m, d, args) -> int:
    """The viewer at real time until its window closes; touchdowns printed as they come."""
    import mujoco
    import mujoco.viewer

    from ..runner import callbacks, last_touchdown

    a = m.sensor("touchdown").adr[0]
    with callbacks(m):
        try:
            viewer = mujoco.viewer.launch_passive(m, d)
        except Exception as exc:  # no display, no GL: say so, no traceback
            raise UsageError(f"cannot open MuJoCo's viewer ({exc}); run headless with "
                             f"--steps N, or under xvfb-run") from None
        with viewer:
            viewer.cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
            viewer.cam.fixedcamid = m.camera("side").id
            seen, start, t0 = d.sensordata[a], time.perf_counter(), d.time
            end = math.inf if args.duration is None else t0 + args.duration
            while viewer.is_running() and d.time < end:
                ahead = (d.time - t0) - (time.perf_counter() - start)
                if ahead > 0:
                    time.sleep(min(ahead, 0.02))
                    continue
                with viewer.lock():
                    for _ in range(max(1, int(0.005 / m.opt.timestep))):
                        mujoco.mj_step(m, d)
                if d.sensordata[a] != seen:
                    seen = d.sensordata[a]
                    _print_touchdown(last_touchdown(m, d))
                viewer.sync()
    if args.screenshot:
        _screenshot(m, d, args.screenshot)
    sys.stdout.flush()
    return 0


def _check_screenshot(path: str) -> None:
    """--screenshot's path, checked before the run: a .png in an existing folder."""
    from pathlib import Path

    if not path.endswith(".png"):
        raise UsageError(f"--screenshot must name a .png file, got {path!r}")
    parent = Path(path).parent
    if not parent.is_dir():
        raise UsageError(f"--screenshot {path}: no such folder {str(parent)!r}")


def _screenshot(m, d, path: str) -> None:
    """The side camera's view (the viewer's) of the current state, as a PNG written whole
    (a temporary file renamed into place), rendered offscreen (EGL without a display, as
    render does; a missing GL backend is one line, not MuJoCo's FatalError)."""
    import mujoco
    import numpy as np
    from PIL import Image

    from ..files import temp_beside
    from ..render import RenderBackendError, open_renderer

    mujoco.mj_forward(m, d)
    try:
        r = open_renderer(m, 640, 360)
    except RenderBackendError as e:
        raise UsageError(f"--screenshot: {e}") from None
    with r:
        r.update_scene(d, camera="side")
        pixels = np.asarray(r.render())
    tmp = temp_beside(path, ".png")
    try:
        Image.fromarray(pixels).save(tmp, format="PNG")
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
