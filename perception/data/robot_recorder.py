"""Records labelled robot-view frames while the loop runs (a frame observer of the loop).

The loop calls `on_frame(frame)` for each frame it renders for its estimator (every 10th of
the 60 FPS stream: 6 Hz, the cadence the CNN sees in the loop) and `on_tick(state)` once per
control tick; the recorder keeps every n-th of those frames and writes one row per
instrument: the true tip-tissue contact force [N], the tip's projected pixel, its
visibility (ray cast from the lens: hidden behind the other instrument or the robot counts
as not visible; its own shaft end, which always covers the tip's centre from this view, does
not), the image scale at its depth [px/m] and its indentation depth [m] (along the
shell's normal below the undeformed surface). The second instrument's row links the same
image file. Reads the simulation (robot.sim.simulation.Simulation) it is given; imports no
teleop.
"""

from __future__ import annotations

import numpy as np

from perception.data.dataset import DatasetWriter
from perception.data.projection import TipProjector
from perception.data.robot_plan import RobotSequencePlan
from robot.geometry import SIDES

__all__ = ["RobotFrameRecorder"]


class RobotFrameRecorder:
    """Keeps every `every`-th frame of a run and writes its per-instrument labels."""

    wants_all_frames = False

    def __init__(self, sim, writer: DatasetWriter, plan: RobotSequencePlan, every: int) -> None:
        self.sim, self.writer, self.plan, self.every = sim, writer, plan, max(1, int(every))
        cfg = sim.scene.config
        self._tip_radius_m = float(cfg.tip_radius_m)
        self._normal = np.asarray(sim._normal_w, np.float64)
        centre = np.asarray(sim._tissue_centre_w, np.float64)
        self._surface = centre + float(cfg.tissue.radius_m) * self._normal
        self._project = TipProjector(sim)
        self.frames = 0
        self._seen = 0

    def depth_m(self, tip_w: np.ndarray) -> float:
        """Indentation of the tip's lowest point below the undeformed surface [m] (> 0 in)."""
        low = tip_w - self._tip_radius_m * self._normal
        return float(np.dot(self._surface - low, self._normal))

    def on_frame(self, frame) -> None:
        k, self._seen = self._seen, self._seen + 1
        if k % self.every:
            return
        reading = self.sim.reading()
        tips_w = {side: reading.tools[side].T_world_tip[:3, 3] for side in SIDES}
        views = self._project(tips_w, frame.image.shape[1])
        first = None
        for side in SIDES:
            tool, px, tip_w = reading.tools[side], views[side], tips_w[side]
            rec = self.writer.add(
                frame.image,
                max(float(tool.contact.force_n), 0.0),
                self.plan.sequence_id,
                "endoscope",
                frame.t_exposure_s,
                tool=side,
                tip_px=(px.u_px, px.v_px),
                tip_visible=px.visible,
                tip_px_per_m=px.px_per_m,
                depth_m=self.depth_m(tip_w),
                same_image_as=first,
            )
            first = first or rec
        self.frames += 1

    def on_tick(self, state) -> None:
        """Nothing per tick (the frames carry the labels)."""

    def close(self) -> None:
        """Nothing to release (the writer belongs to the generator)."""
