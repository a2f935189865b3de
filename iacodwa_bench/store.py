"""The results store: one SQLite file, one row per finished episode, keyed by a hash of the
episode's spec and of the code that played it.

A run (:func:`iacodwa_bench.runner.run`) looks its episodes up here first and plays only the
missing ones, each written as it finishes; so a rerun skips what is stored, an interrupted run
resumes, and tables are rebuilt from the rows without replaying. The schema is in
docs/BENCHMARKS.md ("The results store"); the file is plain SQLite, so ``sqlite3 FILE`` and
``SELECT policy, avg(success) FROM episodes GROUP BY policy`` work.

choice: SQLite rather than DuckDB. It is in the standard library (the core stays
dependency-free, a wheel install has it), its WAL mode lets several processes of one machine
append while others read, and ``INSERT OR IGNORE`` on the key makes a second writer of the
same episode a no-op. DuckDB is faster at scans of millions of rows, but allows one writing
process per file, and 24,000 episode rows scan in milliseconds with SQLite.
"""

from __future__ import annotations

import contextlib
import hashlib
import importlib.metadata
import json
import math
import os
import socket
import sqlite3
import time
import zlib
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np

from iacodwa_bench.summary import to_json
from iacodwa_gym.maps import OccupancyGrid

#: The schema's version; a store of another version is refused (naming the file).
SCHEMA_VERSION = 1

#: Episode fields copied into columns of their own (for plain SQL); every field is also in
#: the ``episode`` JSON column.
METRIC_COLUMNS: tuple[tuple[str, str], ...] = (
    ("success", "INTEGER"),
    ("collision", "INTEGER"),
    ("timeout", "INTEGER"),
    ("reason", "TEXT"),
    ("path_length", "REAL"),
    ("turns", "REAL"),
    ("total_heading_change", "REAL"),
    ("max_curvature", "REAL"),
    ("min_clearance", "REAL"),
    ("mean_clearance", "REAL"),
    ("time_s", "REAL"),
    ("wall_time_s", "REAL"),
)

_SCHEMA = f"""
CREATE TABLE IF NOT EXISTS meta (
    name  TEXT PRIMARY KEY,
    value TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS episodes (
    key          TEXT PRIMARY KEY,
    code_version TEXT NOT NULL,
    policy       TEXT NOT NULL,
    seed         INTEGER NOT NULL,
    map          TEXT,
    robot        TEXT,
    spec         TEXT NOT NULL,
    {", ".join(f"{name} {kind}" for name, kind in METRIC_COLUMNS)},
    episode_return REAL,
    episode      TEXT NOT NULL,
    nonfinite    TEXT,
    trajectory   BLOB,
    run          TEXT,
    backend      TEXT,
    host         TEXT,
    finished_at  TEXT NOT NULL
);
CREATE INDEX IF NOT EXISTS episodes_policy ON episodes (policy, code_version);
CREATE TABLE IF NOT EXISTS trials (
    key          TEXT PRIMARY KEY,
    code_version TEXT NOT NULL,
    algo         TEXT NOT NULL,
    seed         INTEGER NOT NULL,
    params       TEXT NOT NULL,
    spec         TEXT NOT NULL,
    success_rate REAL,
    episodes     INTEGER,
    metrics      TEXT NOT NULL,
    run_dir      TEXT,
    run          TEXT,
    host         TEXT,
    finished_at  TEXT NOT NULL
);
CREATE TABLE IF NOT EXISTS failures (
    key         TEXT NOT NULL,
    policy      TEXT NOT NULL,
    seed        INTEGER NOT NULL,
    spec        TEXT NOT NULL,
    error       TEXT NOT NULL,
    attempts    INTEGER NOT NULL,
    run         TEXT,
    backend     TEXT,
    failed_at   TEXT NOT NULL
);
"""


class StoreError(ValueError):
    """A store file that is not a store, has another schema, or cannot be written."""


# --------------------------------------------------------------------- keys
#: The harness files whose bytes make the code version: the episode loop and every function
#: that plays a row of some kind (besides the env and planners packages).
_CODE_MODULES = (
    "evaluation.py",
    "rollout.py",
    "bench_fusion.py",
    "bench_planners.py",
    "closed_loop.py",
    "sweep.py",
    "reproduce/sec62.py",
    "reproduce/quality.py",
)
#: The data files of the shipped maps and models that the version covers.
_DATA_SUFFIXES = {".json", ".pt", ".zip", ".yaml", ".yml", ".map", ".txt", ".npy", ".pgm", ".png"}


#: An environment variable that pins the code version (see :func:`code_version`).
CODE_VERSION_ENV = "IACODWA_CODE_VERSION"


def code_version() -> str:
    """``<package version>+<sha256 of the code, 16 hex digits>``: what a row's key binds it to.

    choice: a hash of the source (the env and planners packages with their shipped maps and
    models, and the harness's episode loop and row builder), not ``git describe``: it works
    in a wheel install without git, and an uncommitted edit changes it too. It is
    conservative: any edit of those files (a docstring too) makes earlier rows another
    version's, never a wrong reuse. Computed once per process (about 5 MB of files).

    ``IACODWA_CODE_VERSION=TEXT`` in the environment pins it to ``TEXT`` instead: for a tree
    being edited while a run goes on (tests), or nodes whose files differ in ways that do not
    change an episode. Whoever sets it vouches that the code is the same.
    """
    pinned = os.environ.get(CODE_VERSION_ENV)
    return pinned if pinned else _source_version()


@lru_cache(maxsize=1)
def _source_version() -> str:
    import iacodwa_bench
    import iacodwa_gym
    import iacodwa_gym.maps.data as maps_data  # the shipped maps' folder
    import planners

    gym_root = Path(iacodwa_gym.__file__).parent
    planners_root = Path(planners.__file__).parent
    maps_root = Path(next(iter(maps_data.__path__)))
    bench_root = Path(iacodwa_bench.__file__).parent
    # The same names in a checkout (maps/ at the top) and in a wheel (iacodwa_gym/maps/data),
    # and only the files a wheel installs: the sources, the shipped maps and models.
    files: list[tuple[str, Path]] = []
    for prefix, root in (("iacodwa_gym", gym_root), ("planners", planners_root)):
        for path in sorted(root.rglob("*.py")):
            if "__pycache__" not in path.parts and maps_root not in path.parents:
                files.append((f"{prefix}/{path.relative_to(root).as_posix()}", path))
    for prefix, root in (("maps", maps_root), ("models", planners_root / "models")):
        for path in sorted(root.rglob("*")):
            if path.is_file() and path.suffix in _DATA_SUFFIXES:
                files.append((f"{prefix}/{path.relative_to(root).as_posix()}", path))
    files += [(f"iacodwa_bench/{m}", bench_root / m) for m in _CODE_MODULES]
    h = hashlib.sha256()
    for name, path in sorted(files):
        h.update(name.encode() + b"\0" + path.read_bytes() + b"\0")
    try:
        version = importlib.metadata.version("iacodwa-gym")
    except importlib.metadata.PackageNotFoundError:
        version = "0+unknown"
    return f"{version}+{h.hexdigest()[:16]}"


def _file_digest(path: Path) -> str:
    """sha256 of a file, or of a folder's files (sorted names, not recursive)."""
    h = hashlib.sha256()
    if path.is_dir():
        for p in sorted(path.iterdir()):
            if p.is_file():
                h.update(p.name.encode() + b"\0" + p.read_bytes())
    else:
        h.update(path.read_bytes())
    return h.hexdigest()


def _grid_ref(grid: OccupancyGrid) -> dict[str, Any]:
    cells = np.ascontiguousarray(grid.cells)
    digest = hashlib.sha256(str(cells.dtype).encode() + str(cells.shape).encode())
    digest.update(cells.tobytes())
    return {
        "grid": grid.meta.name,
        "sha256": digest.hexdigest(),
        "resolution": float(grid.resolution),
        "origin": [float(v) for v in grid.origin],
    }


def _canonical(value: Any) -> Any:
    if isinstance(value, OccupancyGrid):
        return _grid_ref(value)
    if isinstance(value, dict):
        return {str(k): _canonical(v) for k, v in sorted(value.items(), key=lambda kv: str(kv[0]))}
    if isinstance(value, (list, tuple)):
        return [_canonical(v) for v in value]
    if isinstance(value, np.ndarray):
        return _canonical(value.tolist())
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, float) and not math.isfinite(value):
        return repr(value)
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    raise StoreError(
        f"an episode spec holds a {type(value).__name__} ({value!r}), which has no canonical"
        " form for its key; use numbers, strings, lists, dicts or an OccupancyGrid"
    )


def canonical_spec(spec: Any) -> dict[str, Any]:
    """The spec as plain, sorted JSON values: what its key hashes.

    A map given as an :class:`OccupancyGrid` is named by a hash of its cells, resolution and
    origin; a map or model given as an existing file (or run folder) adds a hash of its bytes,
    so an edited file is not mistaken for the stored one.
    """
    doc = {
        "policy": spec.policy,
        "seed": int(spec.seed),
        "env": _canonical(dict(spec.env_kwargs)),
        "policy_kwargs": _canonical(dict(spec.policy_kwargs)),
        "record_trajectory": bool(spec.record_trajectory),
    }
    files = {}
    for where, name in (("env", "map"), ("policy_kwargs", "model")):
        value = doc[where].get(name)
        if isinstance(value, str) and os.path.exists(value):
            files[f"{where}.{name}"] = _file_digest(Path(value))
    if files:
        doc["files"] = files
    return doc


def spec_json(spec: Any) -> str:
    """The canonical JSON text of a spec (sorted keys, no spaces)."""
    return json.dumps(canonical_spec(spec), sort_keys=True, separators=(",", ":"))


def spec_key(spec: Any, version: str | None = None, kind: str | None = None) -> str:
    """The store key of a spec: sha256 of the code version, the spec's canonical JSON and,
    when given, the ``kind`` of row (what plays it, when not the default episode)."""
    version = code_version() if version is None else version
    text = f"{version}\n{spec_json(spec)}" + ("" if kind is None else f"\nkind:{kind}")
    return hashlib.sha256(text.encode()).hexdigest()


# --------------------------------------------------------------------- rows
def _pack_trajectory(traj: Any) -> bytes | None:
    if traj is None:
        return None
    a = np.asarray(traj, dtype="<f8")
    header = np.array(a.shape, dtype="<i8")
    return zlib.compress(np.int64(a.ndim).tobytes() + header.tobytes() + a.tobytes())


def _unpack_trajectory(blob: bytes | None) -> Any:
    if blob is None:
        return None
    raw = zlib.decompress(blob)
    ndim = int(np.frombuffer(raw[:8], dtype="<i8")[0])
    shape = tuple(int(v) for v in np.frombuffer(raw[8 : 8 + 8 * ndim], dtype="<i8"))
    return np.frombuffer(raw[8 + 8 * ndim :], dtype="<f8").reshape(shape).tolist()


def _column(episode: dict[str, Any], name: str) -> Any:
    value = episode.get(name)
    if isinstance(value, bool):
        return int(value)
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


@dataclass(frozen=True)
class Stored:
    """One finished episode, ready to insert: its key, spec and row."""

    key: str
    spec: Any
    episode: dict[str, Any]


class ResultStore:
    """The SQLite results store (WAL mode; safe for several writing processes).

    Args:
        path: the store file; created with its folder if absent (unless ``create`` is False).
        create: create a missing store (False: a missing file is a :class:`StoreError`).
        run: a label written with every row (e.g. the command line).
        backend: the backend name written with every row.

    Raises:
        StoreError: naming the file: not SQLite, not a store, another schema version, missing
            (``create=False``) or not writable.
    """

    def __init__(
        self, path: str | Path, *, create: bool = True, run: str = "", backend: str = ""
    ) -> None:
        self.path = Path(path)
        self.run = run
        self.backend = backend
        self.host = socket.gethostname()
        if self.path.is_dir():
            raise StoreError(f"store {self.path}: is a directory, not a file")
        if not self.path.exists():
            if not create:
                raise StoreError(f"store {self.path}: no such file")
            try:
                self.path.parent.mkdir(parents=True, exist_ok=True)
            except OSError as err:
                raise StoreError(f"store {self.path}: cannot create its folder: {err}") from None
        try:
            self._db = sqlite3.connect(self.path, timeout=60.0, isolation_level=None)
            self._check_and_create()
        except sqlite3.DatabaseError as err:
            raise StoreError(
                f"store {self.path}: not a results store (SQLite says: {err})"
            ) from None

    def _check_and_create(self) -> None:
        db = self._db
        db.execute("PRAGMA busy_timeout = 60000")
        tables = {r[0] for r in db.execute("SELECT name FROM sqlite_master WHERE type='table'")}
        if tables and "meta" not in tables:
            raise StoreError(
                f"store {self.path}: an SQLite file but not a results store (tables:"
                f" {', '.join(sorted(tables))})"
            )
        if "meta" not in tables:  # a new store: the schema in one transaction
            if db.execute("PRAGMA journal_mode").fetchone()[0] != "wal":
                db.execute("PRAGMA journal_mode = WAL")
            db.executescript(
                f"BEGIN IMMEDIATE;{_SCHEMA}"
                f"INSERT OR IGNORE INTO meta VALUES ('schema_version', '{SCHEMA_VERSION}');"
                "COMMIT;"
            )
        row = db.execute("SELECT value FROM meta WHERE name = 'schema_version'").fetchone()
        found = None if row is None else row[0]
        if found != str(SCHEMA_VERSION):
            raise StoreError(
                f"store {self.path}: schema version {found}, this code reads version"
                f" {SCHEMA_VERSION}; use another store file (or an older iacodwa-gym)"
            )
        db.execute("PRAGMA synchronous = NORMAL")

    # ---------------------------------------------------------------- reading
    def _select(self, columns: str, table: str, keys: Iterable[str]) -> Iterator[tuple]:
        """``SELECT key, <columns> FROM <table>`` for the distinct ``keys``, 500 at a time."""
        keys = list(dict.fromkeys(keys))
        for i in range(0, len(keys), 500):
            chunk = keys[i : i + 500]
            marks = ",".join("?" * len(chunk))
            yield from self._db.execute(
                f"SELECT key, {columns} FROM {table} WHERE key IN ({marks})", chunk
            )

    def get(self, keys: Iterable[str]) -> dict[str, dict[str, Any]]:
        """The stored episodes of ``keys`` (those present), as rows equal to the played ones."""
        found: dict[str, dict[str, Any]] = {}
        for key, text, nonfinite, blob in self._select(
            "episode, nonfinite, trajectory", "episodes", keys
        ):
            episode = json.loads(text)
            for name, value in json.loads(nonfinite or "{}").items():
                episode[name] = float(value)
            if blob is not None:
                episode["trajectory"] = _unpack_trajectory(blob)
            found[key] = episode
        return found

    def get_trials(self, keys: Iterable[str]) -> dict[str, dict[str, Any]]:
        """The stored training trials of ``keys``: ``{key: {"params", "metrics", "run_dir"}}``."""
        return {
            key: {"params": json.loads(params), "metrics": json.loads(metrics), "run_dir": run_dir}
            for key, params, metrics, run_dir in self._select(
                "params, metrics, run_dir", "trials", keys
            )
        }

    def put_trial(
        self,
        key: str,
        algo: str,
        seed: int,
        params: dict[str, Any],
        spec: dict[str, Any],
        metrics: dict[str, Any],
        run_dir: str,
    ) -> int:
        """Insert one finished training trial (kept as it is if its key is stored)."""
        with self._transaction():
            before = self._db.total_changes
            self._db.execute(
                "INSERT OR IGNORE INTO trials VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (
                    key,
                    code_version(),
                    algo,
                    int(seed),
                    json.dumps(to_json(params), sort_keys=True),
                    json.dumps(to_json(spec), sort_keys=True),
                    metrics.get("success_rate"),
                    metrics.get("episodes"),
                    json.dumps(to_json(metrics), sort_keys=True, allow_nan=False),
                    run_dir,
                    self.run,
                    self.host,
                    _now(),
                ),
            )
            return self._db.total_changes - before

    def count(self) -> int:
        """Rows in the ``episodes`` table."""
        return int(self._db.execute("SELECT count(*) FROM episodes").fetchone()[0])

    def failures(self) -> list[dict[str, Any]]:
        """The ``failures`` table's rows (oldest first)."""
        cur = self._db.execute("SELECT * FROM failures ORDER BY rowid")
        names = [d[0] for d in cur.description]
        return [dict(zip(names, row)) for row in cur]

    # ---------------------------------------------------------------- writing
    def put(self, items: Sequence[Stored]) -> int:
        """Insert finished episodes in one transaction; a key already stored is kept as it
        is (never overwritten). Returns the rows inserted."""
        rows = [self._row(item) for item in items]
        names = (
            ["key", "code_version", "policy", "seed", "map", "robot", "spec"]
            + [n for n, _ in METRIC_COLUMNS]
            + ["episode_return", "episode", "nonfinite", "trajectory", "run", "backend", "host"]
            + ["finished_at"]
        )
        sql = (
            f"INSERT OR IGNORE INTO episodes ({', '.join(names)})"
            f" VALUES ({', '.join('?' * len(names))})"
        )
        with self._transaction():
            before = self._db.total_changes
            self._db.executemany(sql, rows)
            return self._db.total_changes - before

    def _row(self, item: Stored) -> tuple[Any, ...]:
        episode = dict(item.episode)
        trajectory = episode.pop("trajectory", None)
        nonfinite = {
            k: repr(v) for k, v in episode.items() if isinstance(v, float) and not math.isfinite(v)
        }
        env = item.spec.env_kwargs
        m = env.get("map")
        map_name = m.meta.name if isinstance(m, OccupancyGrid) else (None if m is None else str(m))
        return (
            item.key,
            code_version(),
            item.spec.policy,
            int(item.spec.seed),
            map_name,
            None if env.get("robot") is None else str(env.get("robot")),
            spec_json(item.spec),
            *(_column(episode, n) for n, _ in METRIC_COLUMNS),
            _column(episode, "return"),
            json.dumps(to_json(episode), allow_nan=False, sort_keys=True),
            json.dumps(nonfinite) if nonfinite else None,
            _pack_trajectory(trajectory),
            self.run,
            self.backend,
            self.host,
            _now(),
        )

    def record_failure(self, key: str, spec: Any, error: str, attempts: int) -> None:
        """Write one episode that failed ``attempts`` times (the ``failures`` table)."""
        with self._transaction():
            self._db.execute(
                "INSERT INTO failures VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (
                    key,
                    spec.policy,
                    int(spec.seed),
                    spec_json(spec),
                    error,
                    attempts,
                    self.run,
                    self.backend,
                    _now(),
                ),
            )

    @contextlib.contextmanager
    def _transaction(self) -> Iterator[None]:
        try:
            self._db.execute("BEGIN IMMEDIATE")
        except sqlite3.OperationalError as err:
            raise StoreError(f"store {self.path}: cannot write: {err}") from None
        try:
            yield
        except BaseException:
            self._db.execute("ROLLBACK")
            raise
        self._db.execute("COMMIT")

    def close(self) -> None:
        self._db.close()

    def __enter__(self) -> ResultStore:
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


def _now() -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime())
