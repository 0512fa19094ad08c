"""Offscreen endoscope rendering (headless EGL by default) and 60 FPS sim-time frame pacing.

Rendering reads the model/data and writes only camera/light poses (`mj_camlight`), which
physics never reads, so rendering does not change a simulated trace. The endoscope's lens
and sensor (barrel distortion, vignetting, white balance, noise: robot.sim.optics) apply to
every frame when an `OpticsConfig` is given; segmentation maps move through the same lens.
Geoms in `ENDOSCOPE_HIDDEN_GROUP` (parts the lens can never see) are not drawn.
"""

from __future__ import annotations

import math
import os
from typing import NamedTuple

import mujoco
import numpy as np

from robot.errors import InvalidSimOption, RenderUnavailable
from robot.sim.optics import EndoscopeOptics, OpticsConfig

__all__ = [
    "ENDOSCOPE_HIDDEN_GROUP",
    "EndoscopeRenderer",
    "Frame",
    "FramePacer",
    "endoscope_scene_option",
]

ENDOSCOPE_HIDDEN_GROUP = 2
"""Geom group the endoscope renderer skips (MuJoCo's viewers still draw it)."""


def endoscope_scene_option() -> mujoco.MjvOption:
    """The default visual options minus `ENDOSCOPE_HIDDEN_GROUP`."""
    opt = mujoco.MjvOption()
    opt.geomgroup[ENDOSCOPE_HIDDEN_GROUP] = 0
    return opt


class Frame(NamedTuple):
    """One rendered endoscope frame."""

    image: np.ndarray
    """RGB uint8, (H, W, 3)."""
    t_exposure_s: float
    """Simulated time of the state shown (instantaneous exposure, so mid-exposure) [s]."""
    index: int
    """Frame number since the start of the run (frame k is due at k / rate_hz)."""


class FramePacer:
    """Which physics steps produce a frame at `rate_hz` of simulated time.

    Frame k is due at t_k = k / rate_hz and is taken from the first state whose time is
    >= t_k (integer arithmetic on step indices, so no float drift over long runs).
    """

    def __init__(self, dt_s: float, rate_hz: float = 60.0) -> None:
        if not dt_s > 0:
            raise InvalidSimOption("dt_s", dt_s, "> 0")
        if not 0 < rate_hz <= 1.0 / dt_s + 1e-9:
            raise InvalidSimOption("rate_hz", rate_hz, f"in (0, 1/dt_s = {1 / dt_s:.4g}] Hz")
        self.dt_s, self.rate_hz = float(dt_s), float(rate_hz)

    def step_of_frame(self, k: int) -> int:
        """Index of the state (number of steps taken) that frame k shows."""
        return math.ceil(k / (self.rate_hz * self.dt_s) - 1e-9)

    def frame_at_step(self, step: int) -> int | None:
        """The frame number state `step` produces, or None when no frame is due there."""
        k = math.floor(step * self.rate_hz * self.dt_s + 1e-9)
        return k if self.step_of_frame(k) == step else None

    def frames_until(self, n_steps: int) -> list[int]:
        """Step indices in [0, n_steps) that produce a frame."""
        steps: list[int] = []
        k = 0
        while (s := self.step_of_frame(k)) < n_steps:
            steps.append(s)
            k += 1
        return steps


class EndoscopeRenderer:
    """Renders a model's cameras offscreen at `size_px` x `size_px` (384 default, as the paper),
    through the endoscope's `optics` (None: the pinhole render as it is).

    Opens no GL context until the first `render`; use `close()` or a `with` block.
    """

    def __init__(
        self, model: mujoco.MjModel, size_px: int = 384, optics: OpticsConfig | None = None
    ) -> None:
        if not isinstance(size_px, int) or not 16 <= size_px <= 2048:
            raise InvalidSimOption("size_px", size_px, "an int in [16, 2048]")
        self.model, self.size_px = model, size_px
        self._renderer: mujoco.Renderer | None = None
        self._count = 0
        self._option = endoscope_scene_option()
        self._optics: OpticsConfig | None = None
        self._lenses: dict[float, EndoscopeOptics] = {}
        self.set_optics(optics)

    @property
    def optics(self) -> OpticsConfig | None:
        """The lens and sensor effects applied to every frame (None: none)."""
        return self._optics

    def set_optics(self, optics: OpticsConfig | None) -> None:
        """Change the lens (e.g. per randomised sequence); maps are rebuilt on the next frame."""
        if optics is not None and not isinstance(optics, OpticsConfig):
            raise InvalidSimOption("optics", optics, "an OpticsConfig or None")
        self._optics = None if optics is None or optics.identity else optics
        self._lenses.clear()

    def lens(self, camera: str | int) -> EndoscopeOptics | None:
        """The lens of `camera` (its fovy) at this size, or None without optics."""
        if self._optics is None:
            return None
        fovy = float(self.model.cam_fovy[self.camera_id(camera)])
        if fovy not in self._lenses:
            self._lenses[fovy] = EndoscopeOptics(self._optics, self.size_px, fovy)
        return self._lenses[fovy]

    def _open(self) -> mujoco.Renderer:
        if self._renderer is None:
            m = self.model
            # The offscreen buffer must hold the image; it is read at context creation.
            m.vis.global_.offwidth = max(m.vis.global_.offwidth, self.size_px)
            m.vis.global_.offheight = max(m.vis.global_.offheight, self.size_px)
            try:
                self._renderer = mujoco.Renderer(m, self.size_px, self.size_px)
            except Exception as exc:  # GL failures come as several exception types
                raise RenderUnavailable(os.environ.get("MUJOCO_GL", "(unset)"), str(exc)) from exc
        return self._renderer

    def camera_id(self, camera: str | int) -> int:
        """The id of a camera given by name or id (raises with the valid names)."""
        m = self.model
        cid = (
            camera
            if isinstance(camera, int)
            else mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        )
        if not 0 <= cid < m.ncam:
            names = [m.camera(i).name for i in range(m.ncam)]
            raise InvalidSimOption("camera", camera, names or ["(model has no camera)"])
        return cid

    def render(
        self,
        data: mujoco.MjData,
        camera: str | int,
        *,
        t_exposure_s: float | None = None,
        index: int | None = None,
    ) -> Frame:
        """Render `camera` for the current state; `t_exposure_s` defaults to `data.time`."""
        cid = self.camera_id(camera)
        renderer = self._open()
        # Camera/light poses follow in-place edits of cam_pos/cam_quat/light_* (randomisation).
        mujoco.mj_camlight(self.model, data)
        renderer.update_scene(data, camera=cid, scene_option=self._option)
        image = renderer.render()  # a new array per call
        k = self._count if index is None else index
        self._count = k + 1
        lens = self.lens(cid)
        if lens is not None:
            image = lens.apply(image, k)
        return Frame(image, float(data.time if t_exposure_s is None else t_exposure_s), k)

    def render_segmentation(self, data: mujoco.MjData, camera: str | int) -> np.ndarray:
        """Per pixel (object id, mjtObj type) of what `camera` sees, int32 (H, W, 2), through
        the same lens as `render`; (-1, -1) where nothing is drawn (the background)."""
        cid = self.camera_id(camera)
        renderer = self._open()
        mujoco.mj_camlight(self.model, data)
        renderer.enable_segmentation_rendering()
        try:
            renderer.update_scene(data, camera=cid, scene_option=self._option)
            seg = renderer.render()
        finally:
            renderer.disable_segmentation_rendering()
        lens = self.lens(cid)
        return seg if lens is None else lens.warp_labels(seg)

    def render_depth(self, data: mujoco.MjData, camera: str | int) -> np.ndarray:
        """Per pixel depth along the optical axis [m], float32 (H, W), through the same lens."""
        cid = self.camera_id(camera)
        renderer = self._open()
        mujoco.mj_camlight(self.model, data)
        renderer.enable_depth_rendering()
        try:
            renderer.update_scene(data, camera=cid, scene_option=self._option)
            depth = renderer.render()
        finally:
            renderer.disable_depth_rendering()
        lens = self.lens(cid)
        return depth if lens is None else lens.warp_labels(depth)

    def T_world_camera(self, data: mujoco.MjData, camera: str | int) -> np.ndarray:
        """Pose of `camera` in world (4x4; it looks along its -z, +y up) for `data`'s state,
        including in-place edits of cam_pos/cam_quat (randomisation)."""
        cid = self.camera_id(camera)
        mujoco.mj_camlight(self.model, data)
        T = np.eye(4)
        T[:3, :3] = data.cam_xmat[cid].reshape(3, 3)
        T[:3, 3] = data.cam_xpos[cid]
        return T

    def close(self) -> None:
        """Release the GL context."""
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __enter__(self) -> EndoscopeRenderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
