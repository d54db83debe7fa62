"""Headless frames, PNG snapshots and videos of movements, for any environment.

A movement is rendered by kinematic playback of its `Trajectory` (the per-step joints, gripper
state, stick handles and ends, objects and animals) on the scene's MJCF model, seen by the
scene's video camera (`Scene.camera`: the 2-D scene's `top`, orthographic and straight down; the
3-D scene's `perspective`, from the front-top). The same code renders the reference env and the
MuJoCo env, in 2-D and 3-D: for the MuJoCo env the trajectory is the simulated one (the
contact worlds draw their simulated state instead, `ContactSimulation.frames`). Requests are
checked once, in `RenderMixin`, before anything runs.

OpenGL: the backend is `MUJOCO_GL` when the user set it, else EGL when libEGL is installed,
else OSMesa; on a machine without a display, importing this module sets `MUJOCO_GL` (and
`PYOPENGL_PLATFORM`) accordingly when they are unset, so that dm_control picks the same backend.
On a machine with neither library, `RenderError` says what to install (Debian: `apt-get install
libegl1 libgl1-mesa-dri`, or `libosmesa6` for OSMesa). EGL works on CPU-only machines through
Mesa's software rasteriser.

Videos: mp4 (libx264, yuv420p, so even sizes) through imageio's bundled ffmpeg binary, or gif.
All files are written atomically (`macob.atomic.write_with`).
"""

from __future__ import annotations

import ctypes.util
import os
import weakref
from collections.abc import Callable, Iterable, Sequence
from pathlib import Path
from typing import Any

import imageio.v2 as imageio
import numpy as np

from macob.atomic import write_with
from macob.dmp import N_STEPS
from macob.limits import MAX_RENDER_SIZE

INSTALL_HINT = (
    "install the EGL libraries (Debian / Ubuntu: apt-get install libegl1 "
    "libgl1-mesa-dri) or OSMesa (apt-get install libosmesa6, then MUJOCO_GL=osmesa)"
)
VIDEO_SUFFIXES = (".mp4", ".gif")


class RenderError(RuntimeError):
    """Offscreen rendering is not possible on this machine, or a frame request is invalid."""


def gl_backend() -> str:
    """The OpenGL backend for offscreen rendering: the user's MUJOCO_GL, else egl, else osmesa."""
    chosen = os.environ.get("MUJOCO_GL", "").strip().lower()
    if chosen:
        return chosen
    if ctypes.util.find_library("EGL"):
        return "egl"
    if ctypes.util.find_library("OSMesa"):
        return "osmesa"
    raise RenderError(
        f"no headless OpenGL library found (neither libEGL nor libOSMesa): {INSTALL_HINT}"
    )


def _default_backend() -> None:
    """Set MUJOCO_GL / PYOPENGL_PLATFORM for the rest of the process when they are unset and
    there is no display (with one, dm_control's viewer wants its default, GLFW)."""
    if (
        os.environ.get("MUJOCO_GL")
        or os.environ.get("DISPLAY")
        or os.environ.get("WAYLAND_DISPLAY")
    ):
        return
    try:
        backend = gl_backend()
    except RenderError:
        return
    os.environ["MUJOCO_GL"] = backend
    os.environ.setdefault("PYOPENGL_PLATFORM", backend)


_default_backend()

import mujoco  # noqa: E402  (after MUJOCO_GL is set)

from macob.envs.base import Trajectory  # noqa: E402
from macob.envs.world import ToolWorld  # noqa: E402
from macob.scene import Scene  # noqa: E402


def _context_class() -> Any:
    """The GLContext of the OpenGL backend, imported lazily: only that backend's libraries may be
    installed."""
    backend = gl_backend()
    try:
        if backend == "egl":
            from mujoco.egl import GLContext
        elif backend == "osmesa":
            from mujoco.osmesa import GLContext
        elif backend in ("glfw", "glx", "1", "on", "true", "enable", "enabled"):
            from mujoco.glfw import GLContext
        else:
            raise RenderError(
                f"MUJOCO_GL={backend!r} is not a headless backend this module "
                f"knows; use egl or osmesa"
            )
    except ImportError as error:
        raise RenderError(
            f"cannot load the {backend} OpenGL backend ({error}); {INSTALL_HINT}"
        ) from error
    return GLContext


class Offscreen:
    """An offscreen MuJoCo renderer of one model at one size, from one camera.

    size: (width, height) in pixels. `render(data) -> (height, width, 3) uint8`.
    """

    def __init__(
        self, model: mujoco.MjModel, size: Sequence[int] = (480, 480), camera: str = "top"
    ) -> None:
        width, height = (int(v) for v in size)
        if not (2 <= width <= MAX_RENDER_SIZE and 2 <= height <= MAX_RENDER_SIZE):
            raise RenderError(
                f"frame width and height must be 2..{MAX_RENDER_SIZE} pixels, got {size!r}"
            )
        self.model = model
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, width)
        model.vis.global_.offheight = max(model.vis.global_.offheight, height)
        try:
            self._gl = _context_class()(width, height)
            self._gl.make_current()
        except RenderError:
            raise
        except Exception as error:  # the GL library exists but gives no context
            raise RenderError(
                f"cannot create a {gl_backend()} OpenGL context ({error}); {INSTALL_HINT}"
            ) from error
        self._context = mujoco.MjrContext(model, mujoco.mjtFontScale.mjFONTSCALE_100)
        mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN, self._context)
        self._scene = mujoco.MjvScene(model, maxgeom=max(100, 2 * model.ngeom))
        self._option = mujoco.MjvOption()
        self._camera = mujoco.MjvCamera()
        camera_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        if camera_id < 0:
            raise RenderError(f"the model has no camera named {camera!r}")
        self._camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._camera.fixedcamid = camera_id
        self._rect = mujoco.MjrRect(0, 0, width, height)
        self._pixels = np.empty((height, width, 3), dtype=np.uint8)

    def render(self, data: mujoco.MjData) -> np.ndarray:
        self._gl.make_current()
        mujoco.mjv_updateScene(
            self.model,
            data,
            self._option,
            None,
            self._camera,
            mujoco.mjtCatBit.mjCAT_ALL,
            self._scene,
        )
        mujoco.mjr_render(self._rect, self._scene, self._context)
        mujoco.mjr_readPixels(self._pixels, None, self._rect, self._context)
        return np.flipud(self._pixels).copy()

    def close(self) -> None:
        if getattr(self, "_gl", None) is not None:
            self._gl.make_current()
            self._context.free()
            self._gl.free()
            self._gl = None

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:  # interpreter shutdown: nothing left to free
            pass


class Player:
    """Kinematic playback of trajectories on a scene's model (its own MjModel / MjData)."""

    def __init__(self, scene: Scene) -> None:
        model = mujoco.MjModel.from_xml_path(str(scene.path))
        if scene.dim == 3:
            emphasise_arm(model, scene)
        self.scene = scene
        self.world = ToolWorld(scene, model, mujoco.MjData(model))
        self._renderers: dict[tuple[int, int, str], Offscreen] = {}

    def renderer(self, size: Sequence[int], camera: str | None = None) -> Offscreen:
        """The renderer of one frame size and camera (default: the scene's video camera)."""
        camera = self.scene.camera if camera is None else camera
        key = (int(size[0]), int(size[1]), camera)
        if key not in self._renderers:
            self._renderers[key] = Offscreen(self.world.model, key[:2], camera=camera)
        return self._renderers[key]

    def pose(self, trajectory: Trajectory, t: int) -> None:
        """Pose the model at step t of a trajectory."""
        p = trajectory.positions
        sticks = [s.name for s in self.scene.sticks]
        self.world.set_pose(
            joints=trajectory.joints[t],
            gripper=trajectory.gripper[t],
            handles={name: trajectory.handles[name][t] for name in sticks},
            ends={name: p[name][t] for name in sticks},
            objects={o.name: p[o.name][t] for o in self.world.objects},
            animals={a.name: p[a.name][t] for a in self.scene.animals},
        )
        mujoco.mj_camlight(self.world.model, self.world.data)  # cameras and lights follow

    def frames(
        self,
        trajectory: Trajectory,
        size: Sequence[int] = (480, 480),
        steps: Iterable[int] | None = None,
        camera: str | None = None,
    ) -> np.ndarray:
        """Frames (n, height, width, 3) uint8 of a trajectory's steps (default: all)."""
        steps = range(len(trajectory.gripper)) if steps is None else steps
        renderer = self.renderer(size, camera)
        frames = []
        for t in steps:
            self.pose(trajectory, t)
            frames.append(renderer.render(self.world.data))
        return np.stack(frames)


ARM_RADIUS_3D = 0.035  # m: the links' radius in 3-D frames (the simulated one is 0.02)
TABLE_ALPHA_3D = 0.3  # the table's opacity in 3-D frames (an arm below it stays visible)


def emphasise_arm(model: mujoco.MjModel, scene: Scene) -> None:
    """Make the arm stand out in a spatial scene's frames, seen from the oblique camera: its
    link capsules thicker (ARM_RADIUS_3D) and a geom named "table" more transparent. The model
    is the renderer's own copy: the simulation is not changed."""
    for joint in scene.arm.joints:
        body = model.joint(joint).bodyid[0]
        for geom in range(
            model.body_geomadr[body], model.body_geomadr[body] + model.body_geomnum[body]
        ):
            if model.geom_type[geom] == mujoco.mjtGeom.mjGEOM_CAPSULE:
                model.geom_size[geom, 0] = max(model.geom_size[geom, 0], ARM_RADIUS_3D)
    table = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "table")
    if table >= 0:
        model.geom_rgba[table, 3] = min(model.geom_rgba[table, 3], TABLE_ALPHA_3D)


def reach_rows(env: Any, size: Sequence[int]) -> int:
    """How many rows of a (width, height) frame of the scene's video camera to keep: for an
    orthographic camera looking straight down (the 2-D scene's "top"), down to 5 cm below the
    hand's lowest reach (the arm's base minus its length), so that the band no movement of the
    hand can enter is cropped; for any other camera, all rows."""
    model = player(env).world.model
    camera = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, env.scene.camera)
    height = int(size[1])
    looks_down = np.allclose(model.cam_quat[camera], [1, 0, 0, 0])
    if (
        model.cam_projection[camera] != mujoco.mjtProjection.mjPROJ_ORTHOGRAPHIC
        or not looks_down
        or env.scene.dim != 2
    ):
        return height
    fovy, centre = model.cam_fovy[camera], model.cam_pos[camera, 1]
    lowest = env.scene.arm.base[1] - sum(env.scene.arm.lengths) - 0.05
    rows = int(np.ceil((centre + fovy / 2 - lowest) / fovy * height))
    return min(height, rows + rows % 2)  # even, for mp4


_players: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()  # env -> its Player


def player(env: Any) -> Player:
    """The `Player` of an environment's scene, built on first use and kept while env lives (GL
    contexts are not part of the environment: it pickles without them)."""
    found = _players.get(env)
    if found is None or found.scene is not env.scene:
        found = _players[env] = Player(env.scene)
    return found


Size = tuple[int, int]


def playback(
    env: Any, m: np.ndarray, size: Size, camera: str | None, steps: Sequence[int] | None
) -> np.ndarray:
    """Frames (n, height, width, 3) uint8 of one clipped command m (motor_dim,) by kinematic
    playback of `env.trajectory(m)` (same rules and random stream as `execute`) on the scene's
    model: the frames of the reference env and the rule-based MuJoCo worlds."""
    return player(env).frames(env.trajectory(m), size, steps=steps, camera=camera)


def check_video(path: str | Path, size: Sequence[int]) -> Path:
    """A video path, refused unless it ends in .mp4 or .gif and, for an mp4 (yuv420p), the
    (width, height) frame size is even."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in VIDEO_SUFFIXES:
        raise ValueError(f"video path must end in {' or '.join(VIDEO_SUFFIXES)}, got {path.name!r}")
    if suffix == ".mp4" and any(int(v) % 2 for v in size):
        raise ValueError(
            f"an mp4 (yuv420p) needs an even width and height, got {tuple(int(v) for v in size)!r}"
        )
    return path


def check_png(path: str | Path) -> Path:
    """A PNG path, refused unless it ends in .png."""
    path = Path(path)
    if path.suffix.lower() != ".png":
        raise ValueError(f"snapshot path must end in .png, got {path.name!r}")
    return path


def write_video(frames: np.ndarray, path: str | Path, fps: float = 25) -> Path:
    """Write frames (T, height, width, 3) uint8 as an .mp4 (libx264, yuv420p) or .gif."""
    frames = np.asarray(frames)
    if frames.ndim != 4 or frames.shape[-1] != 3 or frames.dtype != np.uint8:
        raise ValueError(
            f"frames must be (T, height, width, 3) uint8, got {frames.shape} {frames.dtype}"
        )
    path = check_video(path, frames.shape[2:0:-1])
    if not (np.isfinite(fps) and fps > 0):
        raise ValueError(f"fps must be a positive number, got {fps!r}")
    suffix = path.suffix.lower()

    def write(tmp: Path) -> None:
        if suffix == ".gif":
            imageio.mimsave(tmp, list(frames), format="GIF", duration=1.0 / fps, loop=0)
            return
        writer = imageio.get_writer(
            tmp,
            format="FFMPEG",
            mode="I",
            fps=fps,
            codec="libx264",
            pixelformat="yuv420p",
            macro_block_size=1,
            ffmpeg_log_level="error",
        )
        try:
            for frame in frames:
                writer.append_data(frame)
        finally:
            writer.close()

    return write_with(path, write, tmp_suffix=suffix)


def write_png(frame: np.ndarray, path: str | Path) -> Path:
    """Write one frame (height, width, 3) uint8 as a PNG, atomically."""
    return write_with(Path(path), lambda tmp: imageio.imwrite(tmp, frame, format="PNG"))


class RenderMixin:
    """`render_frames`, `render_video` and `render_png` for an Environment, the requests
    checked here once; the frames come from `_frames` (kinematic playback of the trajectory,
    unless the environment overrides it: the contact worlds draw their simulated state)."""

    def render_frames(
        self, m: Any, size: Size = (480, 480), camera: str | None = None
    ) -> np.ndarray:
        """Frames of one movement, (50, height, width, 3) uint8; size is (width, height);
        camera: a model camera (default the scene's video camera, `Scene.camera`)."""
        return self._frames(self.check_motor(m, batch=False), size, camera, None)

    def render_video(
        self,
        m: Any,
        path: str | Path,
        fps: float = 25,
        size: Size = (480, 480),
        camera: str | None = None,
    ) -> Path:
        """Write an .mp4 (libx264, yuv420p) or .gif of one movement, 50 frames."""
        path = check_video(path, size)
        return write_video(self.render_frames(m, size, camera), path, fps)

    def render_png(
        self,
        m: Any,
        path: str | Path,
        step: int = -1,
        size: Size = (480, 480),
        camera: str | None = None,
    ) -> Path:
        """Write a PNG snapshot of one movement at one control step (default the last)."""
        path = check_png(path)
        if not -N_STEPS <= step < N_STEPS:
            raise ValueError(f"step must be in [-{N_STEPS}, {N_STEPS - 1}], got {step}")
        m = self.check_motor(m, batch=False)
        return write_png(self._frames(m, size, camera, [step % N_STEPS])[0], path)

    def _frames(
        self, m: np.ndarray, size: Size, camera: str | None, steps: Sequence[int] | None
    ) -> np.ndarray:
        """Frames (n, height, width, 3) of the control steps `steps` (None: all) of one clipped
        command m (motor_dim,)."""
        return playback(self, m, size, camera, steps)

    check_motor: Callable[..., np.ndarray]  # (the Environment's)


def render_frames(
    env: Any, m: Any, size: Size = (480, 480), camera: str | None = None
) -> np.ndarray:
    """`env.render_frames(m, size, camera)`: frames (50, height, width, 3) uint8 of one movement."""
    return env.render_frames(m, size, camera)


def render_video(
    env: Any,
    m: Any,
    path: str | Path,
    fps: float = 25,
    size: Size = (480, 480),
    camera: str | None = None,
) -> Path:
    """`env.render_video(...)`: write a video (.mp4 or .gif) of one movement, 50 frames."""
    return env.render_video(m, path, fps=fps, size=size, camera=camera)


def render_png(
    env: Any,
    m: Any,
    path: str | Path,
    step: int = -1,
    size: Size = (480, 480),
    camera: str | None = None,
) -> Path:
    """`env.render_png(...)`: write a PNG snapshot of one movement at control step `step`."""
    return env.render_png(m, path, step=step, size=size, camera=camera)
