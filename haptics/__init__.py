"""Force-to-haptic-command mapping, band gating, warnings and the virtual Omega 7."""

from haptics.errors import HapticsError

__all__ = ["HapticsError"]
