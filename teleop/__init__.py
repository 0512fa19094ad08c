"""Master devices, master-slave mapping, scenarios, the loop, sessions and the silsim CLI."""

# robot's import sets the headless MUJOCO_GL default; it runs before any teleop module
# imports mujoco (teleop.realtime.mj_renderer does), and mujoco reads it once, when imported
import robot  # noqa: F401
from teleop.errors import ConfigError, TeleopError

__all__ = ["ConfigError", "TeleopError"]
