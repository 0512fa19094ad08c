"""The real-time mode of the loop: paced threads for physics, capture, inference, haptic I/O.

See docs/realtime.md. The runner (teleop.realtime.runner) drives the loop's stages through
the interfaces in teleop.realtime.stages.
"""

import robot  # noqa: F401  (first: it makes headless EGL MuJoCo's GL default before MuJoCo loads)
from teleop.realtime.config import RealtimeConfig
from teleop.realtime.dilation import DilationPolicy
from teleop.realtime.errors import InvalidRealtimeOption, RealtimeError
from teleop.realtime.result import RealtimeResult
from teleop.realtime.ring import FrameRing
from teleop.realtime.runner import RealtimeRunner

__all__ = [
    "DilationPolicy",
    "FrameRing",
    "InvalidRealtimeOption",
    "RealtimeConfig",
    "RealtimeError",
    "RealtimeResult",
    "RealtimeRunner",
]
