"""An optional PNG strip of the endoscope view: frames the loop renders anyway, evenly spaced."""

from __future__ import annotations

import numpy as np

from robot.sim.render import Frame
from teleop.outputs import OutputDir
from teleop.tick import TickState

__all__ = ["StripRecorder"]


class StripRecorder:
    """Keeps every `every`-th estimator frame (up to `max_frames`) and writes them side by
    side as view_strip.png. A TickObserver with `on_frame` (the loop renders the estimator's
    frames for it, never all 60 FPS)."""

    wants_all_frames = False

    def __init__(self, every: int = 6, max_frames: int = 8) -> None:
        self.every, self.max_frames = every, max_frames
        self.frames: list[Frame] = []
        self._seen = 0

    def on_frame(self, frame: Frame) -> None:
        if self._seen % self.every == 0 and len(self.frames) < self.max_frames:
            self.frames.append(frame)
        self._seen += 1

    def on_tick(self, state: TickState) -> None:
        pass

    def close(self) -> None:
        pass

    def write(self, out: OutputDir, name: str = "view_strip.png") -> str | None:
        if not self.frames:
            return None
        import cv2

        strip = np.concatenate([f.image for f in self.frames], axis=1)
        ok, png = cv2.imencode(".png", strip[:, :, ::-1])
        if not ok:
            return None
        out.write_bytes(name, png.tobytes())
        return name
