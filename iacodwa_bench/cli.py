"""Argument types shared by the scripts: clear errors for malformed values."""

from __future__ import annotations

import argparse
import math
import re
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
    """``X,Y`` in metres, two finite numbers (negative ones too: see :func:`join_points`)."""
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


# --------------------------------------------------------------------- exit codes
def exit_codes(failure: str) -> str:
    """The ``--help`` epilog of a command: its exit codes (``failure``: what status 1 means)."""
    return (
        "exit status:\n"
        "  0  done\n"
        f"  1  the result is a failure: {failure}\n"
        "  2  bad input (an argument, a file, an output path), with a one-line message"
    )


# --------------------------------------------------------------------- negative points
_NUMBER = re.compile(r"^[-+]?(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?$")


def _is_number(text: str) -> bool:
    return bool(_NUMBER.match(text.strip()))


def join_points(argv: Sequence[str], options: Sequence[str] = ("--start", "--goal")) -> list[str]:
    """``argv`` with every point option written as ``--start=X,Y``, so that a point typed as
    ``--start -2.25,3.0`` or ``--start -2.25 3.0`` (two numbers) reaches the parser (which
    otherwise takes ``-2.25,3.0`` for an option)."""
    out: list[str] = []
    args = list(argv)
    i = 0
    while i < len(args):
        tok = args[i]
        if tok in options and i + 1 < len(args):
            nxt = args[i + 1]
            parts = nxt.split(",")
            if "," in nxt and all(_is_number(x) for x in parts if x.strip()):
                out.append(f"{tok}={nxt}")
                i += 2
                continue
            if i + 2 < len(args) and _is_number(nxt) and _is_number(args[i + 2]):
                out.append(f"{tok}={nxt},{args[i + 2]}")
                i += 3
                continue
        out.append(tok)
        i += 1
    return out


def check_workers(workers: int, jobs: int) -> int:
    """``workers`` clamped to ``jobs`` (no idle process is started).

    Raises:
        ValueError: more than ``4 x os.cpu_count()`` workers (a typo, not a machine).
    """
    import os

    limit = 4 * (os.cpu_count() or 1)
    if workers > limit:
        raise ValueError(
            f"--workers {workers} is more than 4 x the {os.cpu_count()} CPUs of this machine"
            f" ({limit})"
        )
    return max(1, min(workers, jobs))
