"""Shipped TOML presets of the haptics package (load them with haptics.load_preset)."""

__all__: list[str] = []
