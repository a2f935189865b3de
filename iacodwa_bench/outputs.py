"""Output files that lose no finished work: paths checked before a run and atomic writes.
Finished episodes live in the results store (:mod:`iacodwa_bench.store`), which a rerun reads
back to resume. The rules are in docs/RELIABILITY.md.
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path
from typing import Any

from iacodwa_bench.summary import to_json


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
    succeeds (``os.replace``); on an error it is removed and ``path`` is left as it was. The
    result has the permissions of a file ``open`` creates (0666 less the umask), not
    ``mkstemp``'s private 0600."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=path.suffix, dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o666 & ~_umask())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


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
