"""What a reproduction runs (:class:`ReproConfig`, ``PARTS``) and the small helpers every part
shares: the task of a map, captions, progress lines, the tables folder."""

from __future__ import annotations

import math
import platform
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from iacodwa_bench.runner import RunOptions
from iacodwa_bench.summary import write_table as _write_table_file
from iacodwa_gym.maps import OccupancyGrid
from planners.fusion import PRESETS

ROOT = Path(__file__).resolve().parents[2]
DEFAULT_SHARED = ROOT.parent / "shared"
PARTS = ("speed", "table1", "dwa", "fusion", "movingai", "barn", "barn-ros", "crowds")
#: The parts whose tables come from stored rows only (episodes, planner runs), which
#: ``from_store`` rebuilds; the others (``speed``, ``table1``) time code on this machine.
STORE_PARTS = ("dwa", "fusion", "movingai", "barn", "barn-ros", "crowds")
BARN_SETS = ("test", "all")


@dataclass(frozen=True)
class ReproConfig:
    """What :func:`reproduce` runs.

    Attributes:
        out: output folder; tables go to ``out/tables``, figures to ``out/figures``.
        runs: seeded runs per row (the article: 20); None: 20, or 2-3 with ``quick``.
        seed: run i uses seed ``seed + i``.
        workers: processes for the episodes (1 = serial). Table 1's timings always run
            serially.
        quick: CI mode: a few runs per row and small maps.
        shared: the folder holding ``benchmarks/`` (Moving AI, BARN); None: the ``shared``
            folder beside the repository. The quality parts are skipped if it is absent.
        parts: which parts to run, a subset of ``PARTS``.
        command: the command line to print above each table.
        progress: print one line per finished part to stderr.
        store: the results store (SQLite) of every episode the parts play; None: none.
        backend: where episodes run: ``local`` (``workers`` processes) or ``ray``.
        address: ray: the cluster to join (None: a local Ray instance).
        from_store: play no episode: the episode parts' tables from ``store`` alone.
        barn: a folder laid out as the BARN release (``grid_files/``, ``path_files/``);
            None: ``benchmarks/barn`` under ``shared``.
        barn_set: ``test`` (the challenge's 50 test worlds 0, 6, ..., 294) or ``all``.
        barn_runs: seeded runs per BARN world (the challenge: 10); None: 10, or 1 with
            ``quick``.
    """

    out: Path = Path("docs")
    runs: int | None = None
    seed: int = 0
    workers: int = 1
    quick: bool = False
    shared: Path | None = None
    parts: tuple[str, ...] = PARTS
    command: str = "python scripts/reproduce_paper.py"
    progress: bool = True
    store: Path | None = None
    backend: str = "local"
    address: str | None = None
    from_store: bool = False
    barn: Path | None = None
    barn_set: str = "test"
    barn_runs: int | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "out", Path(self.out))
        for name in ("store", "barn"):
            if getattr(self, name) is not None:
                object.__setattr__(self, name, Path(getattr(self, name)))
        if self.barn_set not in BARN_SETS:
            raise ValueError(f"ReproConfig.barn_set: {self.barn_set!r}; valid: {BARN_SETS}")
        if self.barn_runs is not None and (
            isinstance(self.barn_runs, bool)
            or not isinstance(self.barn_runs, int)
            or self.barn_runs < 1
        ):
            raise ValueError(f"ReproConfig.barn_runs must be >= 1, got {self.barn_runs!r}")
        if self.shared is not None:
            object.__setattr__(self, "shared", Path(self.shared))
        if self.runs is not None and (
            isinstance(self.runs, bool) or not isinstance(self.runs, int) or self.runs < 1
        ):
            raise ValueError(f"ReproConfig.runs must be a positive integer, got {self.runs!r}")
        for name in ("seed", "workers"):
            value = getattr(self, name)
            low = 0 if name == "seed" else 1
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise ValueError(f"ReproConfig.{name} must be an integer >= {low}, got {value!r}")
        unknown = sorted(set(self.parts) - set(PARTS))
        if unknown:
            raise ValueError(f"ReproConfig.parts: unknown part(s) {unknown}; valid: {list(PARTS)}")
        # the runner's own checks (backend, address, from_store without a store) fail here,
        # not at the first episode
        _ = self.run_options

    def n_runs(self, full: int = 20, quick: int = 2) -> int:
        """Runs per row: ``runs`` if given, else ``quick`` in quick mode, else ``full``."""
        if self.runs is not None:
            return self.runs
        return quick if self.quick else full

    @property
    def run_options(self) -> RunOptions:
        """Where the parts' episodes run and are stored (a :class:`RunOptions`)."""
        return RunOptions(
            store=self.store,
            backend=self.backend,
            address=self.address,
            workers=self.workers,
            progress=self.progress,
            from_store=self.from_store,
            label=self.command,
        )

    def play(
        self,
        specs: Sequence[Any],
        episode_fn: Callable[[Any], dict[str, Any]] | None = None,
        kind: str | None = None,
    ) -> list[dict[str, Any]]:
        """The episodes of ``specs`` through the runner (:func:`iacodwa_bench.runner.run`):
        stored in ``store`` as they finish, read back when stored, on ``backend``."""
        return self.run_options.play(specs, episode_fn=episode_fn, kind=kind)

    @property
    def barn_dir(self) -> Path:
        """The BARN folder: ``barn``, or ``benchmarks/barn`` under the shared folder."""
        return self.shared_dir / "benchmarks" / "barn" if self.barn is None else self.barn

    @property
    def shared_dir(self) -> Path:
        """The folder holding ``benchmarks/``."""
        return DEFAULT_SHARED if self.shared is None else self.shared


def iacodwa_planner() -> tuple[str, dict[str, Any]]:
    """The registry name and parameters of the ``iacodwa`` preset's global planner."""
    preset = PRESETS["iacodwa"]
    return str(preset.planner), dict(preset.planner_params)


def robot_text(robot: Any) -> str:
    """The robot preset's limits, for captions."""
    return (
        f"robot `{robot.name}` (v_max {robot.v_max:g} m/s, omega_max"
        f" {math.degrees(robot.omega_max):g} deg/s, v_a {robot.lin_acc:g} m/s^2, omega_a"
        f" {math.degrees(robot.ang_acc):g} deg/s^2, radius {robot.radius:g} m, dt {robot.dt:g} s)"
    )


def task_of(
    grid: OccupancyGrid, task: str | None
) -> tuple[tuple[float, float], tuple[float, float]]:
    """The start and goal of ``task`` on ``grid`` (None: the map's default ones)."""
    if task is None:
        if grid.meta.start is None or grid.meta.goal is None:
            raise ValueError(f"map {grid.meta.name!r} has no default start and goal")
        return tuple(grid.meta.start), tuple(grid.meta.goal)
    if task not in grid.meta.tasks:
        raise ValueError(
            f"map {grid.meta.name!r} has no task {task!r}; tasks: {', '.join(grid.meta.tasks)}"
        )
    return grid.meta.tasks[task]


def log(cfg: ReproConfig, text: str) -> None:
    """A progress line on stderr (when ``cfg.progress``)."""
    if cfg.progress:
        print(text, file=sys.stderr, flush=True)


def cpu_name() -> str:
    """The CPU's model name (for captions and provenance)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def write_table(
    cfg: ReproConfig,
    name: str,
    caption: str,
    headers: Sequence[str],
    md_rows: Sequence[Sequence[Any]],
    csv_headers: Sequence[str],
    csv_rows: Sequence[Sequence[Any]],
) -> str:
    """Write ``tables/<name>.md`` (command, caption, table) and ``tables/<name>.csv``."""
    return _write_table_file(
        cfg.out / "tables", name, cfg.command, caption, headers, md_rows, csv_headers, csv_rows
    )
