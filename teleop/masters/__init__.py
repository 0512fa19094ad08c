"""Master devices: the interface, the scripted SpaceMouse, a real SpaceMouse, a scripted trainee."""

from teleop.masters.base import AXES, Master, MasterState
from teleop.masters.scripted import DEFAULT_BUTTONS, HandNoise, ScriptedSpaceMouse
from teleop.masters.segments import SEGMENT_KINDS, Segment, evaluate_segments
from teleop.masters.spacemouse import SpaceMouse

__all__ = [
    "AXES",
    "DEFAULT_BUTTONS",
    "SEGMENT_KINDS",
    "HandNoise",
    "Master",
    "MasterState",
    "ScriptedSpaceMouse",
    "Segment",
    "SpaceMouse",
    "evaluate_segments",
]
