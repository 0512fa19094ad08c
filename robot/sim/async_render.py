"""Endoscope rendering overlapped with physics: the GL work runs on a worker thread.

`mj_step` and the GL render both release the GIL, so on two cores the next physics steps run
while the previous frame is drawn. The scene is captured (`mjv_updateScene`) on the caller's
thread at the frame's state, so the images are the same as synchronous rendering; only the
GL calls (which need the context current on one thread) move to the worker, which creates
and owns the context.
"""

from __future__ import annotations

import os
from concurrent.futures import Future, ThreadPoolExecutor

import mujoco

from robot.errors import InvalidSimOption, RenderUnavailable
from robot.sim.optics import EndoscopeOptics, OpticsConfig
from robot.sim.render import Frame, endoscope_scene_option

__all__ = ["AsyncEndoscopeRenderer"]


class AsyncEndoscopeRenderer:
    """`submit` a frame (captured now, drawn in the background); `result` gives it back.

    One frame in flight: `submit` first waits for the previous one. Use `close()` or `with`.
    The lens (`optics`, robot.sim.optics) applies on the worker thread too.
    """

    def __init__(
        self,
        model: mujoco.MjModel,
        camera: str,
        size_px: int = 384,
        optics: OpticsConfig | None = None,
    ) -> None:
        if not isinstance(size_px, int) or not 16 <= size_px <= 2048:
            raise InvalidSimOption("size_px", size_px, "an int in [16, 2048]")
        cid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        if cid < 0:
            raise InvalidSimOption(
                "camera", camera, [model.camera(i).name for i in range(model.ncam)]
            )
        self.model, self.camera_id, self.size_px = model, cid, size_px
        self._option = endoscope_scene_option()
        self._lens = (
            None
            if optics is None or optics.identity
            else EndoscopeOptics(optics, size_px, float(model.cam_fovy[cid]))
        )
        self._pool: ThreadPoolExecutor | None = None
        self._renderer: mujoco.Renderer | None = None
        self._pending: Future | None = None
        self._meta: tuple[float, int] = (0.0, 0)

    def _open(self) -> tuple[mujoco.Renderer, ThreadPoolExecutor]:
        if self._renderer is None or self._pool is None:
            m = self.model
            m.vis.global_.offwidth = max(m.vis.global_.offwidth, self.size_px)
            m.vis.global_.offheight = max(m.vis.global_.offheight, self.size_px)
            self._pool = ThreadPoolExecutor(1, thread_name_prefix="endoscope-render")
            try:  # the context is created (and made current) on the worker thread
                self._renderer = self._pool.submit(
                    mujoco.Renderer, m, self.size_px, self.size_px
                ).result()
            except Exception as exc:
                self.close()
                raise RenderUnavailable(os.environ.get("MUJOCO_GL", "(unset)"), str(exc)) from exc
        return self._renderer, self._pool

    def submit(self, data: mujoco.MjData, t_exposure_s: float, index: int) -> Frame | None:
        """Capture the scene of `data` now and draw it in the background.

        Returns the previous frame (finished), or None if there was none.
        """
        renderer, pool = self._open()
        previous = self.result()
        mujoco.mj_camlight(self.model, data)
        # CPU only: safe on this thread.
        renderer.update_scene(data, camera=self.camera_id, scene_option=self._option)
        lens = self._lens
        if lens is None:
            self._pending = pool.submit(renderer.render)
        else:
            self._pending = pool.submit(lambda: lens.apply(renderer.render(), int(index)))
        self._meta = (float(t_exposure_s), int(index))
        return previous

    def result(self) -> Frame | None:
        """Wait for the frame in flight and return it (None when nothing is in flight)."""
        if self._pending is None:
            return None
        image = self._pending.result()
        self._pending = None
        return Frame(image, *self._meta)

    def close(self) -> None:
        """Finish the frame in flight, release the GL context on its own thread."""
        if self._pool is not None:
            if self._pending is not None:
                self._pending.result()
                self._pending = None
            if self._renderer is not None:
                self._pool.submit(self._renderer.close).result()
                self._renderer = None
            self._pool.shutdown(wait=True)
            self._pool = None

    def __enter__(self) -> AsyncEndoscopeRenderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
