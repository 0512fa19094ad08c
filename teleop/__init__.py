"""Master devices, master-slave mapping, scenarios, the loop, sessions and the silsim CLI."""

from teleop.errors import ConfigError, TeleopError

__all__ = ["ConfigError", "TeleopError"]
