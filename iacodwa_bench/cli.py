"""Argument types shared by the scripts: clear errors for malformed values."""

from __future__ import annotations

import argparse
import math
from collections.abc import Sequence
from typing import Any

import yaml


def positive_int(text: str) -> int:
    """An integer >= 1."""
    try:
        value = int(text)
    except ValueError:
        value = 0
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected a positive integer, got {text!r}")
    return value


def nonneg_int(text: str) -> int:
    """An integer >= 0."""
    try:
        value = int(text)
    except ValueError:
        value = -1
    if value < 0:
        raise argparse.ArgumentTypeError(f"expected an integer >= 0, got {text!r}")
    return value


def point(text: str) -> tuple[float, float]:
    """``X,Y`` in metres, two finite numbers."""
    parts = text.split(",")
    try:
        if len(parts) != 2:
            raise ValueError
        x, y = (float(p) for p in parts)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected X,Y in metres (e.g. 3.5,0.5), got {text!r}"
        ) from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise argparse.ArgumentTypeError(f"coordinates must be finite, got {text!r}")
    return (x, y)


def parse_key_values(pairs: Sequence[str], option: str = "--env-kwargs") -> dict[str, Any]:
    """``["map=caves", "map_size=20"]`` -> ``{"map": "caves", "map_size": 20}``.

    Each value goes through ``yaml.safe_load`` (numbers, lists, booleans; never ``eval``).

    Raises:
        ValueError: a pair without ``=``, an empty key, or a value YAML cannot read; the
            message names ``option``.
    """
    out: dict[str, Any] = {}
    for pair in pairs:
        key, sep, text = pair.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ValueError(f"{option}: expected KEY=VALUE, got {pair!r}")
        try:
            out[key] = yaml.safe_load(text)
        except yaml.YAMLError as err:
            raise ValueError(f"{option}: cannot read the value of {key!r}: {err}") from None
    return out


def key_value(text: str) -> tuple[str, Any]:
    """argparse type for one ``KEY=VALUE`` (value read as YAML)."""
    try:
        ((key, value),) = parse_key_values([text], option="KEY=VALUE").items()
    except ValueError as err:
        raise argparse.ArgumentTypeError(str(err)) from None
    return key, value
