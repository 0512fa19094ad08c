"""Options of the meshcat view and the replay page (SI units, validated)."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from robot.geometry import GEOMETRY
from teleop.view.errors import InvalidViewOption

__all__ = ["ViewConfig"]


@dataclass(frozen=True)
class ViewConfig:
    """How the run is drawn: cue sizes [m, m/N], rates [Hz], the endoscope frustum, frames."""

    arrow_m_per_n: float = 0.008
    """Force arrow length per newton [m/N] (5 N: 40 mm)."""
    force_full_scale_n: float = 5.0
    """Arrow lengths are clipped here [N] (the estimator's clip)."""
    arrow_radius_m: float = 0.0018
    cue_offset_m: float = 0.007
    """The cue stands this far beside its tip (away from the endoscope axis) [m], so the
    instrument's shaft does not hide it."""
    frustum_depth_m: float = 0.032
    fovy_deg: float = GEOMETRY.camera_fovy_deg
    """The endoscope's vertical field of view [deg] (the simulation's camera)."""
    aspect: float = 1.0
    """Width / height of the endoscope image."""
    live_rate_hz: float = 10.0
    """The live view redraws at most this often per wall-clock second (the latest state
    wins: the loop never waits for the viewer)."""
    replay_rate_hz: float = 30.0
    """The replay keeps the robot and tissue at this rate of simulated time [Hz]."""
    tissue_rate_hz: float = 10.0
    """The replay keeps the tissue's shape at this rate of simulated time [Hz] (each shape is
    a morph target the page blends between)."""
    frame_rate_hz: float = 10.0
    """Endoscope frames kept for the replay page, per simulated second [Hz]."""
    frame_max_px: int = 256
    """Frames larger than this (either side) are scaled down for the page [px]."""
    frame_jpeg_quality: int = 80
    event_show_s: float = 0.5
    """An event marker stays lit this long in the 3D view [s]."""

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise InvalidViewOption(f.name, v, "a finite number")
        positive = (
            "arrow_m_per_n",
            "force_full_scale_n",
            "arrow_radius_m",
            "frustum_depth_m",
            "aspect",
            "live_rate_hz",
            "replay_rate_hz",
            "tissue_rate_hz",
            "frame_rate_hz",
            "event_show_s",
        )
        for name in positive:
            if not getattr(self, name) > 0:
                raise InvalidViewOption(name, getattr(self, name), "> 0")
        if not 0 <= self.cue_offset_m <= 0.05:
            raise InvalidViewOption("cue_offset_m", self.cue_offset_m, "in [0, 0.05] m")
        if not 10.0 <= self.fovy_deg <= 150.0:
            raise InvalidViewOption("fovy_deg", self.fovy_deg, "in [10, 150] deg")
        if not 1.0 <= self.live_rate_hz <= 60.0:
            raise InvalidViewOption("live_rate_hz", self.live_rate_hz, "in [1, 60] Hz")
        if not 1.0 <= self.replay_rate_hz <= 120.0:
            raise InvalidViewOption("replay_rate_hz", self.replay_rate_hz, "in [1, 120] Hz")
        if not 0.1 <= self.tissue_rate_hz <= self.replay_rate_hz:
            raise InvalidViewOption(
                "tissue_rate_hz",
                self.tissue_rate_hz,
                f"in [0.1, replay_rate_hz = {self.replay_rate_hz}] Hz",
            )
        if not isinstance(self.frame_max_px, int) or not 16 <= self.frame_max_px <= 1024:
            raise InvalidViewOption("frame_max_px", self.frame_max_px, "an int in [16, 1024]")
        q = self.frame_jpeg_quality
        if not isinstance(q, int) or not 10 <= q <= 100:
            raise InvalidViewOption("frame_jpeg_quality", q, "an int in [10, 100]")
