"""Output files that lose no finished work: paths checked before a run, atomic writes, and
the JSON Lines journal of episodes (one line per episode, written as it finishes, locked
against a second run, read back to resume). The rules are in docs/RELIABILITY.md.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import math
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from iacodwa_bench.summary import to_json

JOURNAL_SUFFIX = ".episodes.jsonl"
#: Episode fields that may be null in a journal line (not a number written as null).
_NULLABLE = ("global_path", "key_nodes", "trajectory", "model")


class OutputError(ValueError):
    """An output path that cannot be written, exists (without ``force``), or is locked."""


def check_output(path: Path, option: str, force: bool = False) -> None:
    """Check, before any work, that ``path`` can be written: its folder exists or can be
    created and is writable, the path is not a folder, and it does not exist unless ``force``.

    Raises:
        OutputError: naming the option and the path.
    """
    path = Path(path)
    if path.is_dir():
        raise OutputError(f"{option} {path}: is a directory, not a file")
    if path.exists() and not force:
        raise OutputError(f"{option} {path}: exists; give --force to overwrite it")
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise OutputError(f"{option} {path}: cannot create its folder: {err.strerror}") from None
    if not os.access(path.parent, os.W_OK | os.X_OK) or (
        path.exists() and not os.access(path, os.W_OK)
    ):
        raise OutputError(f"{option} {path}: not writable")


@contextlib.contextmanager
def atomic_path(path: Path) -> Iterator[Path]:
    """A temporary path beside ``path`` (same suffix) that replaces ``path`` when the block
    succeeds (``os.replace``); on an error it is removed and ``path`` is left as it was."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` atomically (a temporary file, then ``os.replace``)."""
    with atomic_path(path) as tmp:
        with tmp.open("w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())


def strict_json(obj: Any, **kwargs: Any) -> str:
    """``json.dumps`` of :func:`~iacodwa_bench.summary.to_json` (NaN, inf -> null), checked
    with ``allow_nan=False``: never a non-standard NaN."""
    return json.dumps(to_json(obj), allow_nan=False, **kwargs)


def journal_path(json_path: Path | None, csv_path: Path | None) -> Path | None:
    """The default journal: ``<json or csv stem>.episodes.jsonl`` beside it."""
    base = json_path if json_path is not None else csv_path
    return None if base is None else base.with_name(base.stem + JOURNAL_SUFFIX)


def episode_key(spec: Any) -> str:
    """What identifies an episode in a journal: policy, seed, env and policy keywords."""
    return json.dumps(
        [spec.policy, spec.seed, spec.env_kwargs, spec.policy_kwargs, spec.record_trajectory],
        sort_keys=True,
        default=str,
    )


class Journal:
    """A JSON Lines file of finished episodes, one line ``{"key": ..., "episode": ...}`` each,
    flushed and synced as each finishes; held under an exclusive ``fcntl`` lock on
    ``<file>.lock`` for the whole run, so a second run on the same file is refused.

    Args:
        path: the journal.
        force: start afresh (truncate) instead of resuming.

    Raises:
        OutputError: the journal is locked by another run, unreadable or malformed.
    """

    def __init__(self, path: Path, force: bool = False) -> None:
        self.path = Path(path)
        check_output(self.path, "--jsonl", force=True)
        self._lock_file = open(self.path.with_name(self.path.name + ".lock"), "w")  # noqa: SIM115
        try:
            fcntl.flock(self._lock_file, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            self._lock_file.close()
            raise OutputError(
                f"{self.path}: another run is writing these results (its lock"
                f" {self._lock_file.name} is held); wait for it or choose other output files"
            ) from None
        if force:
            self.path.unlink(missing_ok=True)
        self.done = self._read()
        self._file = self.path.open("a")

    def _read(self) -> dict[str, dict[str, Any]]:
        done: dict[str, dict[str, Any]] = {}
        if not self.path.exists():
            return done
        text = self.path.read_text()
        if not text.endswith("\n") and "\n" in text or (text and "\n" not in text):
            # a line cut short by a crash: drop it (its episode is played again)
            text = text[: text.rfind("\n") + 1]
            with self.path.open("r+") as f:
                f.truncate(len(text.encode()))
        lines = text.split("\n")
        for no, line in enumerate(lines, start=1):
            if not line.strip():
                continue
            try:
                row = json.loads(line)
                key, episode = row["key"], row["episode"]
                if not isinstance(episode, dict):
                    raise TypeError
            except (ValueError, KeyError, TypeError):
                if no == len(lines):  # a line cut short by a crash: play it again
                    break
                raise OutputError(
                    f"{self.path}:{no}: not a journal line; give --force to start afresh"
                ) from None
            done[key] = {
                k: (math.nan if v is None and k not in _NULLABLE else v) for k, v in episode.items()
            }
        return done

    def check_keys(self, keys: set[str]) -> None:
        """Refuse a journal holding episodes of another command (``--force`` starts afresh)."""
        other = [k for k in self.done if k not in keys]
        if other:
            raise OutputError(
                f"{self.path}: holds {len(other)} episode(s) of another run (other policies,"
                " seeds or env keywords); give --force to start afresh, or another file"
            )

    def append(self, key: str, episode: dict[str, Any]) -> None:
        """Write one finished episode (flushed and synced before returning)."""
        self._file.write(strict_json({"key": key, "episode": episode}) + "\n")
        self._file.flush()
        os.fsync(self._file.fileno())
        self.done[key] = episode

    def close(self) -> None:
        self._file.close()
        self._lock_file.close()

    def __enter__(self) -> Journal:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()
