"""The meshcat view of a run: live (`LiveView`, served on loopback) and as a replay page
(`ReplayRecorder` writes the run's `replay.npz`; `write_page` makes the self-contained HTML).

meshcat is imported only when a scene is drawn (the `view` extra).
"""

from teleop.view.config import ViewConfig
from teleop.view.cue import BANDS, CUE_COLOURS, CUE_RGB, Cue, cue_of
from teleop.view.errors import (
    InvalidViewOption,
    ReplayFormatError,
    ReplayNotFound,
    ViewError,
    ViewerUnavailable,
)
from teleop.view.live import LiveView
from teleop.view.mesh import flex_faces, grid_faces
from teleop.view.page import PageInfo, build_page, write_page
from teleop.view.recorder import ReplayRecorder
from teleop.view.replay_data import REPLAY_NAME, ReplayData, load_replay

__all__ = [
    "BANDS",
    "CUE_COLOURS",
    "CUE_RGB",
    "REPLAY_NAME",
    "Cue",
    "InvalidViewOption",
    "LiveView",
    "PageInfo",
    "ReplayData",
    "ReplayFormatError",
    "ReplayNotFound",
    "ReplayRecorder",
    "ViewConfig",
    "ViewError",
    "ViewerUnavailable",
    "build_page",
    "cue_of",
    "flex_faces",
    "grid_faces",
    "load_replay",
    "write_page",
]
