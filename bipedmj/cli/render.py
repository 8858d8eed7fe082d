"""``bipedmj render``: an offscreen video of a gait (argument parsing; the work is in render.py)."""

from __future__ import annotations

import argparse
import logging
import math
import sys

from ..engines import ENGINES, REFERENCE
from ..params import ModelParams
from .common import UsageError, add_model, add_set, params_from

log = logging.getLogger(__name__)

#: the length of a video when neither --strides nor --time is given
DEFAULT_STRIDES = 4


HELP = "offscreen video (mp4 or gif) of a gait, drawn by MuJoCo"


def register(sub) -> None:
    p = sub.add_parser("render", help=HELP, description=HELP)
    add_model(p)
    p.add_argument("--v0", type=float, help="touchdown speed (m/s)")
    p.add_argument("--phi0", type=float, help="leg angle to the vertical at touchdown (deg)")
    p.add_argument("--delta0", type=float, default=None,
                   help="touchdown velocity direction below horizontal (deg), default 0")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--strides", type=int, default=None,
                   help=f"length in strides (default {DEFAULT_STRIDES})")
    g.add_argument("--time", type=float, default=None, help="length in simulated seconds")
    add_set(p)
    p.add_argument("--from", dest="results", metavar="RESULTS",
                   help="a saved sweep (netCDF) to take the gait from, with --at")
    p.add_argument("--at", metavar="V,PHI0", help="grid point of --from: speed (m/s), angle (deg)")
    p.add_argument("--out", required=True, metavar="FILE", help="output FILE.mp4 or FILE.gif")
    p.add_argument("--fps", type=float, default=None,
                   help="video frame rate (default 60 for .mp4, 50 for .gif); a GIF plays at "
                        "a rate 100/n (frame delays are whole centiseconds): the nearest is used")
    p.add_argument("--width", type=int, default=640, help="pixels (default 640)")
    p.add_argument("--height", type=int, default=360, help="pixels (default 360)")
    p.add_argument("--slowmo", type=float, default=1.0,
                   help="slow-motion factor: F seconds of video per simulated second")
    p.add_argument("--engine", choices=list(ENGINES), default=REFERENCE,
                   help="who simulates the gait: the reference ODE (default) or MuJoCo")
    p.add_argument("--camera", default="side",
                   help="side (default, tracks the body), close, wide, or fixed (the leg's own "
                        "scene: side only)")
    p.add_argument("--scene", choices=("visual", "model"), default="visual",
                   help="visual: the stylised scene (default); model: the leg's own MuJoCo scene "
                        "(models/<leg>/scene.xml, what `bipedmj view` and a MuJoCo user run)")
    p.add_argument("--no-plot", dest="plot", action="store_false",
                   help="leave out the leg-force strip chart")


def _parse_at(text: str | None) -> tuple[float, float]:
    if text is None:
        raise UsageError("--from needs --at V,PHI0")
    parts = text.split(",")
    try:
        if len(parts) != 2:
            raise ValueError
        v, phi = float(parts[0]), float(parts[1])
    except ValueError:
        raise UsageError(f"--at expects V,PHI0 (two numbers), got {text!r}") from None
    if not (math.isfinite(v) and math.isfinite(phi)):
        raise UsageError(f"--at expects finite numbers, got {text!r}")
    return v, phi


#: the longest video render makes: its frames are sampled into memory first (about 3.5 MB
#: a simulated second at the defaults), so an unbounded --time filled the memory
MAX_FRAMES, MAX_STRIDES = 36_000, 2_000
#: the fastest frame rate a video is written at (players show at most a few hundred)
MAX_FPS = 240.0


def _check_numbers(args: argparse.Namespace) -> None:
    if args.fps is not None and not (math.isfinite(args.fps) and 0 < args.fps <= MAX_FPS):
        raise UsageError(f"--fps must lie in (0, {MAX_FPS:g}], got {args.fps:g}")
    if not (math.isfinite(args.slowmo) and args.slowmo > 0):
        raise UsageError(f"--slowmo must be a finite number > 0, got {args.slowmo:g}")
    if args.strides is not None and not 1 <= args.strides <= MAX_STRIDES:
        raise UsageError(f"--strides must lie in 1..{MAX_STRIDES}, got {args.strides}")
    if args.time is not None and not (math.isfinite(args.time) and args.time > 0):
        raise UsageError(f"--time must be a finite number > 0 s, got {args.time:g}")
    if args.time is not None:
        from ..render import default_fps

        fps = args.fps or default_fps(args.out)
        frames = args.time * fps * args.slowmo
        if frames > MAX_FRAMES:
            raise UsageError(f"--time {args.time:g} s makes {frames:.3g} frames at {fps:g} "
                             f"fps and slow motion x{args.slowmo:g}, more than {MAX_FRAMES} "
                             f"(10 min at 60 fps); shorten it or render pieces")
    if args.results is None and args.at is not None:
        raise UsageError("--at needs --from RESULTS")


def _gait(args: argparse.Namespace) -> tuple[ModelParams, float, float, float, str]:
    """(params, v0, phi0 [rad], delta0 [rad], note) from the arguments or a saved sweep."""
    from ..params import check_gait

    if args.results is None:
        if args.v0 is None or args.phi0 is None:
            raise UsageError("give --v0 and --phi0, or --from RESULTS --at V,PHI0")
        params = params_from(args.model, args.sets, args.preset)
        delta0 = 0.0 if args.delta0 is None else args.delta0
        check_gait(args.v0, math.radians(args.phi0), math.radians(delta0))
        return params, args.v0, math.radians(args.phi0), math.radians(delta0), ""
    if args.v0 is not None or args.phi0 is not None:
        raise UsageError("--v0/--phi0 come from the grid point with --from; leave them out")
    from ..trajectory import gait_from_results

    at = _parse_at(args.at)
    point = gait_from_results(args.results, args.model, at, delta0_deg=args.delta0,
                              sets=dict(args.sets or []))
    return point.params, point.v_td, point.phi0, point.delta_td, point.note


def run(args: argparse.Namespace) -> int:
    _check_numbers(args)
    from .. import render
    from ..trajectory import sample_gait

    out = render.check_output(args.out)
    try:
        params, v0, phi0, delta0, note = _gait(args)
        scene = render.load_scene(args.model, args.scene, params)
        render.check_frame_size(scene, args.width, args.height)
        render.check_camera(scene, args.camera)
        renderer = render.open_renderer(scene, args.width, args.height)
    except render.RenderBackendError as e:
        print(f"bipedmj: error: {e}", file=sys.stderr)
        return 2
    try:
        asked = render.default_fps(out) if args.fps is None else args.fps
        fps = render.playback_fps(out, asked)
        if fps != asked:
            log.info("GIF frame delays are whole centiseconds: %g fps, the nearest to %g",
                     fps, asked)
        dt = 1.0 / (fps * args.slowmo)  # simulated seconds between frames
        strides = args.strides if args.time is None and args.strides is not None else None
        if args.time is None and strides is None:
            strides = DEFAULT_STRIDES
        traj = sample_gait(params, v0, phi0, engine=args.engine, delta0=delta0, dt=dt,
                           strides=strides, time=args.time)
        if note:
            print(note)
        stats = render.write_video(traj, out, fps=fps, width=args.width,
                                   height=args.height, camera=args.camera,
                                   weight=params.mass * params.gravity,
                                   r0=params.touchdown_length,
                                   lever=getattr(params, "lever_arm", 0.04),
                                   overlay=args.plot, renderer=renderer, params=params)
    finally:
        renderer.close()
    end = "" if traj.outcome == "RUNNING" else f"; the gait ended: {traj.outcome}"
    print(f"{out}: {stats.frames} frames {stats.width}x{stats.height} at {stats.fps:g} fps "
          f"({traj.t[-1]:.3f} s simulated, slow motion x{args.slowmo:g}), "
          f"{stats.bytes / 1024:.0f} KiB, drawn at {stats.render_fps:.0f} frames/s{end}")
    return 0
