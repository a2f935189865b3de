"""The one way config values are checked, by the env, the robot and sensor presets and the
planners' configs: a clear error naming the owner, the field, the allowed range and the value."""

from __future__ import annotations

import difflib
import math
from collections.abc import Iterable
from typing import Any

import numpy as np


class ConfigError(ValueError):
    """A configuration value or keyword that is not valid (the one config error of every layer:
    the env, the planners and the harness raise it or a subclass of it)."""


def reject_unknown(
    owner: str,
    given: Iterable[Any],
    valid: Iterable[Any],
    what: str = "key",
    error: type[Exception] = ConfigError,
) -> None:
    """Raise ``error`` naming the first name of ``given`` that is not in ``valid``, with a
    close match when there is one, and listing the valid names (in their given order).

    Args:
        owner: who is checking, e.g. ``"IndoorAGV-v0"`` or a file's path.
        given: the names supplied (keys of a mapping, or a single-element list).
        valid: the names accepted.
        what: what a name is, for the message (``"key"``, ``"robot field"``, ``"policy"``).
        error: the exception class to raise.
    """
    valid = [str(v) for v in valid]
    for name in given:
        if str(name) in valid:
            continue
        close = difflib.get_close_matches(str(name), valid, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else ""
        raise error(f"{owner}: unknown {what} {name!r}{hint}; valid: {', '.join(valid)}")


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
