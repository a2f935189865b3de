"""The one way config values are checked, by the env, the robot and sensor presets and the
planners' configs: a clear error naming the owner, the field, the allowed range and the value."""

from __future__ import annotations

import math
from typing import Any

import numpy as np


def check_bool(owner: str, name: str, value: Any, error: type[Exception] = ValueError) -> bool:
    """Raise ``error`` unless ``value`` is a bool; return it as a Python bool."""
    if not isinstance(value, (bool, np.bool_)):
        raise error(f"{owner}: {name} must be True or False, got {value!r}")
    return bool(value)


def check_number(
    owner: str,
    name: str,
    value: Any,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    high_open: bool = False,
    integer: bool = False,
    unit: str = "",
    error: type[Exception] = ValueError,
) -> float:
    """Raise ``error`` unless ``value`` is a finite number (of an integer type if
    ``integer``) in the range from ``low`` to ``high`` (None: unbounded; ``*_open``: the bound
    excluded); return it as a float. ``unit`` is appended to the range in the message."""
    kind = "an integer" if integer else "a number"
    types = (int, np.integer) if integer else (int, float, np.integer, np.floating)
    if isinstance(value, bool) or not isinstance(value, types):
        raise error(f"{owner}: {name} must be {kind}, got {value!r}")
    v = float(value)
    if not math.isfinite(v):
        raise error(f"{owner}: {name} must be finite, got {value!r}")
    bad = (low is not None and (v < low or (low_open and v == low))) or (
        high is not None and (v > high or (high_open and v == high))
    )
    if bad:
        lo = "-inf" if low is None else f"{low:g}"
        hi = "inf" if high is None else f"{high:g}"
        opens = "(" if low_open or low is None else "["
        closes = ")" if high_open or high is None else "]"
        interval = f"{opens}{lo}, {hi}{closes}" + (f" {unit}" if unit else "")
        raise error(f"{owner}: {name} must lie in {interval}, got {value!r}")
    return v
