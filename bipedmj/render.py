"""Offscreen gait videos: a sampled :class:`~bipedmj.trajectory.GaitTrajectory` drawn by MuJoCo.

The scene (``models/visual_<model>.xml``) is visual only: mocap bodies for the body, the
leg's parts, the ground and a camera rig are placed at every frame and ``mj_forward``
updates the scene; no physics is stepped here, so any engine's trajectory renders the same.

* the camera rig follows the body horizontally (cameras ``side``, ``close``, ``wide``;
  ``fixed`` is world-fixed);
* the leg is grey in flight and goes from yellow to red with the leg force in stance;
* a strip chart of the leg force in body weights, labelled, is drawn into the lower right
  corner of frames large enough to read it (:data:`MIN_PLOT`; not in smaller ones).

Rendering is offscreen through ``mujoco.Renderer``. ``MUJOCO_GL`` defaults to ``egl``: it is
set, unless the caller chose a backend, when this module first imports mujoco (on first use,
not at import). If mujoco was imported elsewhere first, its backend was fixed then; the
renderer then switches to the headless backend itself (see :func:`_adopt_backend`).
"""

from __future__ import annotations

import contextlib
import functools
import math
import os
import shutil
import time as _time
from collections.abc import Iterator
from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import numpy as np

from .errors import InputError
from .trajectory import GaitTrajectory

#: output formats and the mediapy codec writing them
FORMATS = {".mp4": "h264", ".gif": "gif"}
#: force that saturates the stance colour and the strip chart's default range (body weights)
FORCE_SCALE_BW = 3.0
#: time window of the force strip chart (s of simulation time)
PLOT_WINDOW = 1.5
#: colours (rgba) of the leg in flight and at zero / full force in stance
FLIGHT_RGBA = np.array([0.55, 0.6, 0.7, 1.0])
STANCE_LOW_RGBA = np.array([1.0, 0.8, 0.2, 1.0])
STANCE_HIGH_RGBA = np.array([0.85, 0.1, 0.1, 1.0])
#: SLIP drawing (fractions of the touchdown length): tube from the body, rod from the foot,
#: and the coil between their anchors
_TUBE, _ROD, _COIL_TOP, _COIL_BOTTOM, _COIL_WIDTH = 0.42, 0.42, 0.3, 0.3, 0.05
#: fraction of the thigh (from the hip) and of the shank (from the knee) where the MTC
#: attaches in the drawing; it runs in front of the knee at the model's lever arm
_MTC_THIGH, _MTC_SHANK = 0.45, 0.18


class RenderBackendError(RuntimeError):
    """The OpenGL backend for offscreen rendering could not be initialised."""


#: the mujoco module, imported on first use: importing it fixes the GL backend and fails
#: when the backend's system library is missing, which must be a clear error, not a traceback
mujoco = None


def _mj():
    global mujoco
    if mujoco is None:
        if not os.environ.get("MUJOCO_GL", "").strip():  # unset or empty: headless EGL
            os.environ["MUJOCO_GL"] = "egl"
        backend = os.environ.get("MUJOCO_GL", "").strip().lower()
        try:
            import mujoco as _m
        except (ImportError, AttributeError, OSError, RuntimeError) as e:
            raise RenderBackendError(_backend_hint(backend, e)) from e
        _adopt_backend(backend)
        mujoco = _m
    return mujoco


def _adopt_backend(backend: str) -> None:
    """Use the headless backend even if mujoco was imported before MUJOCO_GL was set.

    mujoco picks its GL context class once, at import, from MUJOCO_GL; imported earlier by
    another module with the variable unset it chose GLFW, which needs a display. The
    Renderer looks the class up at construction, so selecting it here is what setting the
    variable in time would have done. An explicit choice of the user is never overridden.
    """
    import importlib

    try:
        from mujoco.rendering.classic import gl_context
    except ImportError:  # another layout of the bindings: leave it alone
        return
    chosen = getattr(gl_context, "_MUJOCO_GL", backend)
    if chosen == backend or chosen != "" or backend not in ("egl", "osmesa"):
        return
    try:
        gl_context.GLContext = importlib.import_module(f"mujoco.{backend}").GLContext
    except (ImportError, AttributeError, OSError, RuntimeError) as e:
        raise RenderBackendError(_backend_hint(backend, e)) from e
    gl_context._MUJOCO_GL = backend


def scene_path(model: str) -> Path:
    """The packaged visual scene of a leg: its own (``Leg.visual``), else the telescopic
    leg's for a leg whose length is a slider and the two-segment leg's for one with a knee."""
    from . import legs

    leg = legs.get(model)
    name = leg.visual or ("visual_slip.xml" if leg.joints[1] == "leg_length"
                          else "visual_segmented.xml")
    ref = resources.files("bipedmj.models") / name
    with resources.as_file(ref) as p:
        return Path(p)


#: the scenes a video can be drawn in: the stylised visual scene (``visual_<model>.xml``,
#: the default) or the leg's own MuJoCo scene (``models/<leg>/scene.xml``: the model a MuJoCo
#: user runs, its drawn leg posed from the trajectory)
SCENES = ("visual", "model")


def load_scene(model: str, scene: str = "visual", params=None) -> mujoco.MjModel:
    """The visual scene of ``model``, or (scene "model") its own MuJoCo scene set up from
    ``params`` (default: its defaults)."""
    _mj()
    if scene not in SCENES:
        raise InputError(f"unknown scene {scene!r}; choose one of {', '.join(SCENES)}")
    if scene == "model":
        from . import legs, runner

        return runner.load(params if params is not None else legs.params_for(model))
    path = scene_path(model)
    if not path.exists():
        raise InputError(f"no visual scene for model {model!r} ({path.name} missing)")
    return mujoco.MjModel.from_xml_path(str(path))


def camera_names(m: mujoco.MjModel) -> list[str]:
    return [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_CAMERA, i) for i in range(m.ncam)]


def check_frame_size(m: mujoco.MjModel, width: int, height: int) -> None:
    bw, bh = m.vis.global_.offwidth, m.vis.global_.offheight
    for name, value, limit in (("width", width, bw), ("height", height, bh)):
        if not isinstance(value, (int, np.integer)) or value < 1:
            raise InputError(f"{name} must be a positive number of pixels, got {value!r}")
        if value > limit:
            raise InputError(f"{name} {value} exceeds the offscreen buffer ({limit} px)")
    if width % 2 or height % 2:
        raise InputError(f"width and height must be even for video encoding, got {width}x{height}")


def check_camera(m: mujoco.MjModel, camera: str) -> None:
    names = camera_names(m)
    if camera not in names:
        raise InputError(f"unknown camera {camera!r}; choose one of {', '.join(names)}")


def _backend_hint(backend: str, err: BaseException) -> str:
    if backend == "osmesa":
        lib = ("libOSMesa.so (Debian/Ubuntu: apt install libosmesa6)", "MUJOCO_GL=egl")
    else:
        lib = ("libEGL.so.1 with a Mesa or vendor driver (Debian/Ubuntu: apt install libegl1 "
               "libgl1-mesa-dri)", "MUJOCO_GL=osmesa (needs libOSMesa.so, apt install libosmesa6)")
    detail = " ".join(str(err).split()) or type(err).__name__
    return (f"cannot initialise offscreen rendering with MUJOCO_GL={backend}: {detail}; "
            f"it needs the system library {lib[0]}, or try {lib[1]}")


def open_renderer(m: mujoco.MjModel, width: int, height: int) -> mujoco.Renderer:
    """A ``mujoco.Renderer``; a missing GL backend raises :class:`RenderBackendError`."""
    backend = os.environ.get("MUJOCO_GL", "").strip().lower() or "glfw"
    _mj()
    try:
        return mujoco.Renderer(m, height=height, width=width)
    except (ImportError, RuntimeError, OSError, AttributeError, mujoco.FatalError) as e:
        raise RenderBackendError(_backend_hint(backend, e)) from e
    except Exception as e:  # PyOpenGL raises its own error types for a failed EGL call
        if type(e).__module__.startswith("OpenGL"):
            raise RenderBackendError(_backend_hint(backend, e)) from e
        raise


# ---------------------------------------------------------------------------------------
# placing the scene


@dataclass
class _Ids:
    body: dict[str, int]
    geom: dict[str, int]


def _ids(m: mujoco.MjModel) -> _Ids:
    bodies, geoms = {}, {}
    for i in range(m.nbody):
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_BODY, i)
        if name and m.body_mocapid[i] >= 0:
            bodies[name] = int(m.body_mocapid[i])
    for i in range(m.ngeom):
        name = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, i)
        if name:
            geoms[name] = i
    return _Ids(bodies, geoms)


def _quat_y(theta: float) -> np.ndarray:
    """Rotation about +y taking the z axis to (sin theta, 0, cos theta)."""
    return np.array([math.cos(0.5 * theta), 0.0, math.sin(0.5 * theta), 0.0])


class _Scene:
    """Writes one sample of a trajectory into the visual model and data."""

    def __init__(self, m: mujoco.MjModel, traj: GaitTrajectory, r0: float, lever: float):
        self.m, self.d = m, mujoco.MjData(m)
        self.ids = _ids(m)
        self.r0 = r0
        self.lever = lever
        self.model = traj.model
        self.coils = sorted(k for k in self.ids.geom if k.startswith("coil"))
        self.leg_geoms = [g for g in ("tube", "rod", "thigh", "shank", "knee_spring", "mtc")
                          if g in self.ids.geom] + self.coils
        # the reference weight of the colour scale: FORCE_SCALE_BW body weights
        self.f_ref = None

    def _put(self, body: str, pos, quat=None) -> None:
        k = self.ids.body[body]
        self.d.mocap_pos[k] = pos
        if quat is not None:
            self.d.mocap_quat[k] = quat

    def _segment(self, name: str, p: np.ndarray, q: np.ndarray) -> None:
        """Place capsule ``name`` (body and geom of that name) between points p and q."""
        dvec = q - p
        length = float(np.hypot(dvec[0], dvec[2]))
        self._put(name, 0.5 * (p + q), _quat_y(math.atan2(dvec[0], dvec[2])))
        self.m.geom_size[self.ids.geom[name], 1] = max(0.5 * length, 1e-4)

    def set(self, traj: GaitTrajectory, i: int, colour: np.ndarray) -> None:
        x, z = float(traj.x[i]), float(traj.z[i])
        phi, r = float(traj.leg_angle[i]), float(traj.leg_length[i])
        body = np.array([x, 0.0, z])
        u = np.array([math.sin(phi), 0.0, math.cos(phi)])  # foot -> body
        foot = body - r * u
        self._put("body", body)
        self._put("foot", foot)
        self._put("rig", [x, 0.0, 0.0])
        self._put("ground", [math.floor(x), 0.0, 0.0])
        if "tube" in self.ids.geom:
            self._slip(body, foot, u, r)
        else:
            self._segmented(traj, i, body, foot, u, r)
        for g in self.leg_geoms:
            self.m.geom_rgba[self.ids.geom[g]] = colour
        mujoco.mj_forward(self.m, self.d)

    def _slip(self, body, foot, u, r) -> None:
        r0 = self.r0
        self._segment("tube", body, body - _TUBE * r0 * u)
        self._segment("rod", foot, foot + _ROD * r0 * u)
        top, bottom = body - _COIL_TOP * r0 * u, foot + _COIL_BOTTOM * r0 * u
        n = len(self.coils)
        perp = np.array([u[2], 0.0, -u[0]])
        pts = [top + (bottom - top) * k / n + (0 if k in (0, n) else
               (1 if k % 2 else -1) * _COIL_WIDTH * perp) for k in range(n + 1)]
        for k, name in enumerate(self.coils):
            self._segment(name, pts[k], pts[k + 1])

    def _segmented(self, traj, i, body, foot, u, r) -> None:
        s = float(traj.segment_length[i])
        half = 0.5 * r
        h = math.sqrt(max(s * s - half * half, 0.0))
        forward = np.array([u[2], 0.0, -u[0]])  # perpendicular to the leg, pointing ahead
        knee = foot + half * u + h * forward
        self._segment("thigh", body, knee)
        self._segment("shank", knee, foot)
        self._put("knee", knee, _quat_y(math.atan2(u[0], u[2])))
        if "mtc" in self.ids.geom:
            a = body + _MTC_THIGH * (knee - body)
            b = knee + _MTC_SHANK * (foot - knee)
            off_a = _normal_forward(knee - body) * self.lever * 1.5
            off_b = _normal_forward(foot - knee) * self.lever * 1.5
            self._segment("mtc", a + off_a, b + off_b)


class _ModelScene:
    """Writes one sample of a trajectory into the leg's own MuJoCo scene: the body's slides
    and the drawn leg's joints (the leg's ``place``), then ``mj_forward``; the leg's geoms
    take the stance colour."""

    def __init__(self, m: mujoco.MjModel, params):
        from . import legs

        self.m, self.d = m, mujoco.MjData(m)
        leg = legs.of(params)
        self.place, self.p = leg.engine.place, leg.pack(params)
        names = ("body_x", "body_z", "foot_x", "foot_z", *leg.joints)
        self.q = [int(m.joint(n).qposadr[0]) for n in names]
        self.leg_geoms = [i for i in range(m.ngeom) if m.geom_bodyid[i] not in
                          (0, m.body("body").id) and m.geom_group[i] < 3]

    def set(self, traj: GaitTrajectory, i: int, colour: np.ndarray) -> None:
        x, z = float(traj.x[i]), float(traj.z[i])
        phi, r = float(traj.leg_angle[i]), float(traj.leg_length[i])
        qx, qz, fx, fz, qa, ql = self.q
        self.d.qpos[qx], self.d.qpos[qz] = x, z
        # the trajectory's leg angle is the body's lean ahead of the foot, the MJCF's the
        # foot's ahead of the body
        self.d.qpos[fx], self.d.qpos[fz] = x - r * math.sin(phi), z - r * math.cos(phi)
        self.d.qpos[qa], self.d.qpos[ql] = self.place(self.p, r, -phi)
        for g in self.leg_geoms:
            self.m.geom_rgba[g] = colour
        mujoco.mj_forward(self.m, self.d)


def _normal_forward(d: np.ndarray) -> np.ndarray:
    n = np.array([d[2], 0.0, -d[0]])
    n /= max(np.linalg.norm(n), 1e-12)
    return n if n[0] >= 0 else -n


def leg_colour(stance: bool, force_bw: float) -> np.ndarray:
    if not stance:
        return FLIGHT_RGBA
    w = min(max(force_bw / FORCE_SCALE_BW, 0.0), 1.0)
    return (1 - w) * STANCE_LOW_RGBA + w * STANCE_HIGH_RGBA


# ---------------------------------------------------------------------------------------
# force strip chart, drawn with numpy


#: smallest strip chart (px) whose labels can be read; in smaller frames it is left out
MIN_PLOT = (150, 64)
#: label height (px) of the strip chart
_LABEL_PX = 9


@functools.lru_cache(maxsize=64)
def _text(text: str, px: int) -> np.ndarray:
    """``text`` rasterised by matplotlib's Agg (no pyplot) as an alpha mask (h, w), ~px tall."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(4, 0.5), dpi=100)
    fig.patch.set_alpha(0.0)
    canvas = FigureCanvasAgg(fig)
    fig.text(0.0, 0.5, text, fontsize=px * 72 / 100 / 0.9, va="center", ha="left",
             color="white", family="DejaVu Sans")
    canvas.draw()
    a = np.asarray(canvas.buffer_rgba())[..., 3].astype(float) / 255.0
    rows, cols = np.flatnonzero(a.max(axis=1) > 0), np.flatnonzero(a.max(axis=0) > 0)
    return a[rows[0]:rows[-1] + 1, cols[0]:cols[-1] + 1]


def _blit(box: np.ndarray, mask: np.ndarray, x: int, y: int, colour=(235, 235, 235)) -> None:
    """Alpha-blend a text mask into box with its top-left corner at (x, y), clipped."""
    x, y = max(x, 0), max(y, 0)
    h, w = mask.shape
    h, w = min(h, box.shape[0] - y), min(w, box.shape[1] - x)
    if h <= 0 or w <= 0:
        return
    m = mask[:h, :w, None]
    region = box[y:y + h, x:x + w]
    region[:] = (region * (1 - m) + np.array(colour) * m).astype(np.uint8)


def plot_fits(width: int, height: int) -> bool:
    """Is a frame large enough for a readable force strip chart?"""
    pw, ph = int(0.3 * width), int(0.22 * height)
    return pw >= MIN_PLOT[0] and ph >= MIN_PLOT[1]


def _draw_force_plot(img: np.ndarray, traj: GaitTrajectory, i: int, weight: float,
                     f_max_bw: float) -> None:
    """Leg force in body weights over the last PLOT_WINDOW s, in the lower right corner: a
    title with the unit, tick labels at whole body weights, the time span; red in stance."""
    H, W = img.shape[:2]
    pw, ph = int(0.3 * W), int(0.22 * H)
    x0, y0 = W - pw - max(W // 64, 1), H - ph - max(H // 36, 1)
    box = img[y0:y0 + ph, x0:x0 + pw]
    box[:] = (0.35 * box + 0.65 * 30).astype(np.uint8)  # darkened backdrop
    title = _text("leg force (body weights)", _LABEL_PX)
    span = _text(f"last {PLOT_WINDOW:g} s", _LABEL_PX)
    top, left = title.shape[0] + 3, _text("0", _LABEL_PX).shape[1] + 4
    bottom = span.shape[0] + 3
    _blit(box, title, 2, 1)
    _blit(box, span, pw - span.shape[1] - 2, ph - span.shape[0] - 1)
    chart = box[top:ph - bottom, left:]
    ch, cw = chart.shape[:2]
    t_now = traj.t[i]
    cols = t_now - PLOT_WINDOW + PLOT_WINDOW * (np.arange(cw) + 0.5) / cw
    valid = cols >= traj.t[0]
    f = np.interp(cols, traj.t[:i + 1], traj.leg_force[:i + 1] / weight)
    st = np.interp(cols, traj.t[:i + 1], traj.stance[:i + 1].astype(float)) > 0.5
    yscale = (ch - 2) / f_max_bw

    def row(v):
        return np.clip((ch - 1 - v * yscale).round().astype(int), 0, ch - 1)

    step = max(1, int(math.ceil(f_max_bw / 4)))  # at most ~4 labelled lines
    for bw in range(0, int(f_max_bw) + 1, step):
        r = int(row(np.array([float(bw)]))[0])
        chart[r, ::3] = (110, 110, 110) if bw else (160, 160, 160)
        label = _text(f"{bw}", _LABEL_PX)
        _blit(box, label, left - label.shape[1] - 2,
              min(max(top + r - label.shape[0] // 2, 0), ph - label.shape[0]))
    y = row(f)
    prev = np.r_[y[:1], y[:-1]]
    prev = np.where(np.r_[False, valid[:-1]], prev, y)  # join each column to the one before
    lo, hi = np.minimum(y, prev) - 1, np.maximum(y, prev)
    rows = np.arange(ch)[:, None]
    mask = (rows >= lo) & (rows <= hi) & valid
    colour = np.where(st[None, :, None], np.array([255, 90, 60]), np.array([170, 190, 230]))
    chart[mask] = np.broadcast_to(colour, (ch, cw, 3))[mask]
    chart[:, cw - 1] = (230, 230, 230)  # "now" marker at the right edge


# ---------------------------------------------------------------------------------------
# frames and files


def frames(traj: GaitTrajectory, *, width: int, height: int, camera: str = "side",
           params_weight: float, r0: float, lever: float = 0.04, overlay: bool = True,
           renderer: mujoco.Renderer | None = None, params=None) -> Iterator[np.ndarray]:
    """One RGB frame (height, width, 3, uint8) per trajectory sample; in the leg's own
    MuJoCo scene (a renderer of :func:`load_scene` with scene "model") given ``params``."""
    m = renderer.model if renderer is not None else load_scene(traj.model)
    check_camera(m, camera)
    own = renderer is None
    rend = open_renderer(m, width, height) if own else renderer
    if m.nmocap == 0:  # the leg's own scene
        if params is None:
            raise InputError("drawing in the leg's own scene needs its parameters")
        scene = _ModelScene(m, params)
    else:
        scene = _Scene(m, traj, r0, lever)
    f_bw = traj.leg_force / params_weight
    f_max_bw = max(FORCE_SCALE_BW, float(np.max(f_bw)) * 1.1 if len(f_bw) else 0.0)
    try:
        for i in range(len(traj)):
            scene.set(traj, i, leg_colour(bool(traj.stance[i]), float(f_bw[i])))
            rend.update_scene(scene.d, camera=camera)
            img = rend.render()
            if overlay and plot_fits(width, height):
                img = np.array(img, copy=True)
                _draw_force_plot(img, traj, i, params_weight, f_max_bw)
            yield img
    finally:
        if own:
            rend.close()


def use_bundled_ffmpeg() -> str:
    """The ffmpeg mediapy will call: the one on PATH, else imageio-ffmpeg's binary."""
    import mediapy

    exe = shutil.which("ffmpeg")
    if exe is None:
        import imageio_ffmpeg

        exe = imageio_ffmpeg.get_ffmpeg_exe()
        mediapy.set_ffmpeg(exe)
    return exe


#: default frame rates by output format (fps): a GIF's frame delays are whole centiseconds,
#: so its rates are 100 / n; 50 is the one nearest the video default
DEFAULT_FPS = {".mp4": 60.0, ".gif": 50.0}
#: the longest GIF frame delay (centiseconds: a 16-bit field)
GIF_MAX_DELAY = 65535


def default_fps(path: str | os.PathLike) -> float:
    """The frame rate of a video written to ``path`` when none is asked for."""
    return DEFAULT_FPS.get(Path(path).suffix.lower(), 60.0)


def playback_fps(path: str | os.PathLike, fps: float) -> float:
    """The frame rate the file will really play at: for a GIF, whose frame delays are whole
    centiseconds, the rate 100 / n nearest ``fps`` (the higher of two equally near)."""
    if Path(path).suffix.lower() != ".gif":
        return fps
    n = 100.0 / fps
    delays = {min(max(1, k), GIF_MAX_DELAY) for k in (math.floor(n), math.ceil(n))}
    return min((100.0 / k for k in delays), key=lambda r: (abs(r - fps), -r))


def check_output(path: str | os.PathLike) -> Path:
    """Validate an output file name before anything is computed: suffix, directory, rights."""
    p = Path(path)
    if p.suffix.lower() not in FORMATS:
        raise InputError(f"output must end in {' or '.join(FORMATS)}, got {str(p)!r}")
    if p.is_dir():
        raise InputError(f"output {str(p)!r} is a directory")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        from .files import missing_folder

        raise InputError(f"output directory: {missing_folder(parent)}")
    if not os.access(parent, os.W_OK | os.X_OK) or (p.exists() and not os.access(p, os.W_OK)):
        raise InputError(f"output {str(p)!r} is not writable")
    return p


@dataclass(frozen=True)
class RenderStats:
    frames: int
    width: int
    height: int
    fps: float                 #: playback rate of the file
    render_seconds: float      #: wall time of drawing the frames (s)
    bytes: int

    @property
    def render_fps(self) -> float:
        return self.frames / self.render_seconds if self.render_seconds > 0 else math.inf


def write_video(traj: GaitTrajectory, path: str | os.PathLike, *, fps: float, width: int,
                height: int, camera: str = "side", weight: float, r0: float,
                lever: float = 0.04, overlay: bool = True,
                renderer: mujoco.Renderer | None = None, params=None) -> RenderStats:
    """Render and encode; the file appears only when complete (written aside, then renamed)."""
    import mediapy

    out = check_output(path)
    if not (math.isfinite(fps) and fps > 0):
        raise InputError(f"fps must be > 0, got {fps!r}")
    use_bundled_ffmpeg()
    codec = FORMATS[out.suffix.lower()]
    from .files import temp_beside

    tmp = temp_beside(out, out.suffix.lower())
    t_render = 0.0
    try:
        kwargs = {} if codec == "gif" else {"crf": 23.0}
        with mediapy.VideoWriter(tmp, shape=(height, width), fps=fps, codec=codec,
                                 **kwargs) as w:
            it = frames(traj, width=width, height=height, camera=camera,
                        params_weight=weight, r0=r0, lever=lever, overlay=overlay,
                        renderer=renderer, params=params)
            while True:
                t0 = _time.perf_counter()
                img = next(it, None)
                t_render += _time.perf_counter() - t0
                if img is None:
                    break
                w.add_image(img)
        os.replace(tmp, out)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise
    return RenderStats(len(traj), width, height, fps, t_render, out.stat().st_size)
