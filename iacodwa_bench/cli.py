"""Argument types shared by the scripts: clear errors for malformed values."""

from __future__ import annotations

import argparse
import math
import re
import sys
from collections.abc import Sequence
from pathlib import Path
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


def add_run_options(parser: argparse.ArgumentParser, workers: int = 1) -> None:
    """Add the runner's options (``--workers``, ``--store``, ``--from-store``, ``--backend``,
    ``--address``) to a command that plays episodes; :func:`run_options` reads them."""
    from iacodwa_bench.runner import BACKENDS

    parser.add_argument(
        "--workers", type=positive_int, default=workers, help=f"processes (default: {workers})"
    )
    parser.add_argument(
        "--store",
        type=Path,
        help="results store (SQLite): each episode stored as it finishes, stored ones read"
        " back, so a rerun resumes (docs/BENCHMARKS.md, 'The results store')",
    )
    parser.add_argument(
        "--from-store",
        action="store_true",
        help="play nothing: every row from --store (an error naming what is missing)",
    )
    parser.add_argument("--backend", choices=BACKENDS, default="local", help="local or ray")
    parser.add_argument("--address", help="ray: the cluster to join (default: a local Ray)")


def run_options(
    parser: argparse.ArgumentParser,
    args: argparse.Namespace,
    progress: bool,
    argv: Sequence[str] | None,
) -> Any:
    """The :class:`~iacodwa_bench.runner.RunOptions` of :func:`add_run_options`'s arguments,
    labelled with the command line (``parser.prog`` and ``argv``, None: ``sys.argv``); a bad
    combination is ``parser.error`` (exit status 2) naming the option."""
    import shlex

    from iacodwa_bench.runner import RunOptions

    label = shlex.join([parser.prog, *(sys.argv[1:] if argv is None else argv)])
    if args.from_store and args.store is not None and not args.store.is_file():
        parser.error(f"--from-store: --store {args.store}: no such file")
    try:
        return RunOptions(
            store=args.store,
            backend=args.backend,
            address=args.address,
            workers=args.workers,
            progress=progress,
            from_store=args.from_store,
            label=label,
        )
    except ValueError as err:
        parser.error(str(err))


def run_failure(prog: str, err: Exception, store: Path | None = None) -> int:
    """Report a run the runner stopped (``err`` one of
    :data:`iacodwa_bench.runner.RUN_ERRORS`) on stderr; its exit status: 2 for a bad or
    incomplete store, 1 for episodes that failed or were lost (the others are stored)."""
    from iacodwa_bench.runner import EpisodesFailed, EpisodesLost

    message = " ".join(str(err).split())
    if isinstance(err, (EpisodesFailed, EpisodesLost)):
        kept = f"; the finished episodes are in {store}: rerun to resume" if store else ""
        print(f"{prog}: error: {message}{kept}", file=sys.stderr)
        return 1
    print(f"{prog}: error: {message}", file=sys.stderr)
    return 2
