"""Range checks of configuration values, shared by every config dataclass of the package."""

from __future__ import annotations

import math

from haptics.errors import ConfigError

__all__ = ["number"]


def number(
    name: str,
    value: object,
    lo: float,
    hi: float,
    *,
    lo_open: bool = False,
    hi_open: bool = False,
    allow_inf: bool = False,
) -> None:
    """Raise ConfigError unless value is a real number in the interval (lo|[lo, hi]|hi)."""
    lb, rb = ("(" if lo_open else "["), (")" if hi_open else "]")
    valid = f"a number in {lb}{lo}, {hi}{rb}" + (" (inf allowed)" if allow_inf else "")
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ConfigError(name, value, valid)
    try:
        v = float(value)
    except OverflowError:  # an int beyond the float range
        raise ConfigError(name, value, valid) from None
    if math.isnan(v) or (math.isinf(v) and not allow_inf):
        raise ConfigError(name, value, valid)
    if math.isinf(v) and v > 0:
        return  # +inf reaches here only where allowed, and means "no limit"
    if (v <= lo if lo_open else v < lo) or (v >= hi if hi_open else v > hi):
        raise ConfigError(name, value, valid)
