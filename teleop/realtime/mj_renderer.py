"""MuJoCo snapshot renderer: `mjv_updateScene` into a scene buffer on the physics thread,
`mjr_render` of that buffer on the capture thread (which creates and owns the GL context).

Each buffer is an independent `MjvScene`, so the physics thread can fill one while another
is drawn. The images equal `robot.sim.render.EndoscopeRenderer`'s (same scene update, same
visual options: `endoscope_scene_option`, which skips the geoms the endoscope can never see,
the same vertical flip of the read-back).
"""

from __future__ import annotations

import os

import mujoco
import numpy as np

from robot.errors import RenderUnavailable
from robot.sim.render import endoscope_scene_option
from teleop.realtime.errors import InvalidRealtimeOption

__all__ = ["MjSnapshotRenderer"]


class MjSnapshotRenderer:
    """Renders `camera` of `model` at size_px x size_px from MjvScene snapshots."""

    def __init__(self, model: mujoco.MjModel, camera: str, size_px: int = 128) -> None:
        if isinstance(size_px, bool) or not isinstance(size_px, int) or not 16 <= size_px <= 2048:
            raise InvalidRealtimeOption("size_px", size_px, "an int in [16, 2048]")
        cid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        if cid < 0:
            names = [model.camera(i).name for i in range(model.ncam)]
            raise InvalidRealtimeOption("camera", camera, f"one of {names}")
        self.model, self.size_px = model, size_px
        # the offscreen buffer must hold the image; it is read when the context is made
        model.vis.global_.offwidth = max(model.vis.global_.offwidth, size_px)
        model.vis.global_.offheight = max(model.vis.global_.offheight, size_px)
        self._option = endoscope_scene_option()
        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_FIXED
        self._camera.fixedcamid = cid
        self._rect = mujoco.MjrRect(0, 0, size_px, size_px)
        self._gl: mujoco.GLContext | None = None
        self._ctx: mujoco.MjrContext | None = None

    def new_buffer(self) -> mujoco.MjvScene:
        return mujoco.MjvScene(self.model, maxgeom=10000)

    def fill(self, scene: mujoco.MjvScene, data: mujoco.MjData) -> None:
        """Snapshot the state of `data` into `scene` (call on the thread that steps data)."""
        mujoco.mj_camlight(self.model, data)
        mujoco.mjv_updateScene(
            self.model, data, self._option, None, self._camera, mujoco.mjtCatBit.mjCAT_ALL, scene
        )

    def open(self) -> None:
        """Create the GL context on the calling (capture) thread."""
        if self._ctx is not None:
            return
        try:
            self._gl = mujoco.GLContext(self.size_px, self.size_px)
            self._gl.make_current()
            self._ctx = mujoco.MjrContext(self.model, mujoco.mjtFontScale.mjFONTSCALE_150.value)
            mujoco.mjr_setBuffer(mujoco.mjtFramebuffer.mjFB_OFFSCREEN.value, self._ctx)
        except Exception as exc:  # GL failures come as several exception types
            self.close()
            raise RenderUnavailable(os.environ.get("MUJOCO_GL", "(unset)"), str(exc)) from exc

    def render(self, scene: mujoco.MjvScene) -> np.ndarray:
        """RGB uint8 (size, size, 3) of a filled scene (on the thread that called open)."""
        if self._ctx is None:
            self.open()
        buf = np.empty((self.size_px, self.size_px, 3), dtype=np.uint8)
        mujoco.mjr_render(self._rect, scene, self._ctx)
        mujoco.mjr_readPixels(buf, None, self._rect, self._ctx)
        return np.ascontiguousarray(buf[::-1])

    def close(self) -> None:
        """Release the GL context (on the thread that opened it)."""
        if self._ctx is not None:
            self._ctx.free()
            self._ctx = None
        if self._gl is not None:
            self._gl.free()
            self._gl = None
